//! Runs the `getup` binary from the repository root (where `robots/` is).

use std::path::PathBuf;
use std::process::Command;

/// `getup` with `args`, ready to run from the repository root.
pub fn getup_command(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_getup"));
    c.args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    c
}

pub fn getup(args: &[&str]) -> std::process::Output {
    getup_command(args).output().expect("getup runs")
}

/// A run folder under the temporary directory, removed if left by an earlier run, and a
/// config file beside it holding `config`.
#[allow(dead_code)]
pub fn scratch_run(name: &str, config: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("getup-cli-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let cfg = dir.with_extension("toml");
    std::fs::write(&cfg, config).unwrap();
    (dir, cfg)
}
