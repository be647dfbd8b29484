//! The journal of a `rung trials --report DIR` run: `DIR/trials.partial.jsonl`, a line naming
//! the run (its replay command and count), then one line per finished trial, appended and
//! flushed as each trial ends. It is what `--resume` picks up after a run was killed; the report
//! removes it once complete. Every report file is written under a temporary name and renamed
//! into place, `index.html` last: a folder with `index.html` holds a complete report, one with
//! the journal an unfinished run.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::Context;
use rung_sim::TrialOutcome;

/// The journal's file name in the report folder.
pub const JOURNAL: &str = "trials.partial.jsonl";

/// The report files that say a report is complete: removed when a run starts, written last.
const COMPLETE_MARKERS: [&str; 2] = ["index.html", "summary.json"];

/// What the journal's first line says.
#[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
struct Header {
    rung_trials_journal: u32,
    run: String,
}

/// The journal of a run under way.
pub struct Journal {
    path: PathBuf,
    file: Mutex<File>,
}

/// One line on a full disk (or any failed write) that names the file and what to do.
pub fn io_context(e: &std::io::Error, path: &Path) -> String {
    let what = if e.kind() == std::io::ErrorKind::StorageFull {
        "; free some space there or give --report a folder on another disk"
    } else {
        ""
    };
    format!("writing {}: {e}{what}", path.display())
}

/// Writes `path` whole or not at all: `write` writes a temporary file beside it (`.partial-`
/// before the name, so the extension stays), which is then renamed into place.
pub fn write_atomically(path: &Path, write: impl FnOnce(&Path) -> anyhow::Result<()>) -> anyhow::Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".partial-{name}"));
    let result = write(&tmp).and_then(|()| {
        std::fs::rename(&tmp, path).with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// [`write_atomically`] of bytes.
pub fn write_file(path: &Path, bytes: impl AsRef<[u8]>) -> anyhow::Result<()> {
    write_atomically(path, |tmp| std::fs::write(tmp, bytes.as_ref()).map_err(|e| anyhow::anyhow!(io_context(&e, path))))
}

impl Journal {
    /// Starts the journal of run `run` in `dir`. Without `resume`: a new run, whose journal
    /// replaces any old one. With `resume`: the trials an unfinished run of the same `run`
    /// finished, by seed (a torn last line, from a kill mid-write, is run again).
    pub fn open(dir: &Path, run: &str, resume: bool) -> anyhow::Result<(Journal, BTreeMap<u64, TrialOutcome>)> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating the report folder {}", dir.display()))?;
        let path = dir.join(JOURNAL);
        let header = Header { rung_trials_journal: 1, run: run.to_string() };
        let mut done = BTreeMap::new();
        if resume {
            done = Self::read(&path, &header)?;
        }
        for marker in COMPLETE_MARKERS {
            let p = dir.join(marker);
            if p.exists() {
                std::fs::remove_file(&p).with_context(|| format!("removing the old {}", p.display()))?;
            }
        }
        let file = if resume { OpenOptions::new().append(true).open(&path) } else { File::create(&path) }
            .map_err(|e| anyhow::anyhow!(io_context(&e, &path)))?;
        let journal = Journal { path, file: Mutex::new(file) };
        if !resume {
            journal.append(&serde_json::to_string(&header)?)?;
        } else if journal.torn()? {
            // A kill mid-line: the next record starts on a line of its own.
            journal.append("")?;
        }
        Ok((journal, done))
    }

    fn read(path: &Path, header: &Header) -> anyhow::Result<BTreeMap<u64, TrialOutcome>> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => anyhow::bail!(
                "--resume: {} has no unfinished run (no {JOURNAL}); run without --resume",
                path.parent().unwrap_or(path).display()
            ),
            Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
        };
        let mut lines = text.lines();
        let first: Option<Header> = lines.next().and_then(|l| serde_json::from_str(l).ok());
        match first {
            Some(h) if h == *header => {}
            Some(h) => anyhow::bail!(
                "--resume: {} is the journal of another run ({}); give the same flags, or run without --resume",
                path.display(),
                h.run
            ),
            None => anyhow::bail!(
                "--resume: {} does not start with a rung trials journal header; run without --resume",
                path.display()
            ),
        }
        let lines: Vec<&str> = lines.collect();
        let mut done = BTreeMap::new();
        for (i, line) in lines.iter().enumerate() {
            if line.is_empty() {
                continue;
            }
            match serde_json::from_str::<TrialOutcome>(line) {
                Ok(o) => {
                    done.insert(o.seed, o);
                }
                // A line cut short by a kill while it was written: that trial runs again.
                Err(_) if i + 1 == lines.len() && !text.ends_with('\n') => {}
                Err(e) => anyhow::bail!(
                    "--resume: line {} of {} is not a trial ({e}); run without --resume",
                    i + 2,
                    path.display()
                ),
            }
        }
        Ok(done)
    }

    /// Whether the journal's last line was cut short.
    fn torn(&self) -> anyhow::Result<bool> {
        let text = std::fs::read(&self.path).with_context(|| format!("reading {}", self.path.display()))?;
        Ok(text.last().is_some_and(|&b| b != b'\n'))
    }

    fn append(&self, line: &str) -> anyhow::Result<()> {
        let mut bytes = line.as_bytes().to_vec();
        bytes.push(b'\n');
        let mut file = self.file.lock().unwrap_or_else(|p| p.into_inner());
        // One write per line: a kill leaves whole lines, or a cut last one.
        file.write_all(&bytes).and_then(|()| file.flush()).map_err(|e| anyhow::anyhow!(io_context(&e, &self.path)))
    }

    /// Records a finished trial.
    pub fn record(&self, outcome: &TrialOutcome) -> anyhow::Result<()> {
        self.append(&serde_json::to_string(outcome)?)
    }

    /// Removes the journal: the report is complete.
    pub fn finish(self) -> anyhow::Result<()> {
        drop(self.file);
        std::fs::remove_file(&self.path).with_context(|| format!("removing {}", self.path.display()))
    }
}
