//! ROS 2's launch parser for the tests, when one is given (`RUNG_LAUNCH_CHECK`).

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The launch parser, if one is given.
pub fn checker() -> Option<PathBuf> {
    std::env::var_os("RUNG_LAUNCH_CHECK").map(PathBuf::from).filter(|p| p.is_file())
}

/// The commands `file` expands to on `distro` with `args`.
pub fn expand(checker: &Path, distro: &str, file: &Path, args: &[String]) -> Vec<String> {
    let out = Command::new(checker)
        .args(["--distro", distro])
        .arg(file)
        .arg("--")
        .args(args)
        .output()
        .expect("the launch parser runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{} on {distro} with {args:?}:\n{text}{}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    text.lines().filter(|l| l.starts_with("       ")).map(|l| l.trim().to_string()).collect()
}
