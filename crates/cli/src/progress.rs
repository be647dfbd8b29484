use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar on stderr for `len` items of work, hidden for small jobs and when stderr is
/// not a terminal.
pub fn bar(len: usize, what: &str) -> ProgressBar {
    if len < 50 {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len} {per_sec} eta {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}
