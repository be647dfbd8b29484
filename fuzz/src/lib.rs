//! Helpers shared by the fuzz targets: a scratch folder for the readers that take a path, and
//! the project's error convention (one line) as an oracle.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A folder of this process's own under `$TMPDIR` (point it at a tmpfs, as `make fuzz` does),
/// made once and reused by every run of the target.
pub fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("rung-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch folder");
        dir
    })
}

/// Writes `bytes` to `name` in the scratch folder and returns its path.
pub fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let path = scratch().join(name);
    std::fs::write(&path, bytes).expect("write to the scratch folder");
    path
}

/// The project's convention: an error a user sees is one line. A multi-line message fails the
/// run just as a panic does.
pub fn one_line<T, E: std::fmt::Display>(result: Result<T, E>) {
    if let Err(e) = result {
        let text = e.to_string();
        assert!(!text.contains('\n'), "a multi-line error message: {text:?}");
    }
}
