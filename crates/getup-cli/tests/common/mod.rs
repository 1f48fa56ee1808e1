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

/// `getup` with `args`, which must succeed (else its stderr is the failure): its stdout.
#[allow(dead_code)]
pub fn getup_ok(args: &[&str]) -> String {
    let out = getup(args);
    assert!(
        out.status.success(),
        "getup {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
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

/// Polls `what` until it holds (true) or `limit` has passed (false).
#[allow(dead_code)]
pub fn wait_for(what: impl Fn() -> bool, limit: std::time::Duration) -> bool {
    let start = std::time::Instant::now();
    while start.elapsed() < limit {
        if what() {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    false
}

/// An A1 run small enough for a test (2 envs, 100-sample episodes, tiny networks), checkpointed
/// every `checkpoint_every` episodes.
#[allow(dead_code)]
pub fn tiny_a1_config(checkpoint_every: usize) -> String {
    format!(
        r#"robot = "a1"
init = "ksi"
seed = 0
samples_per_episode = 100
checkpoint_every = {checkpoint_every}
[task]
# The code's defaults, not A1's recipe: these tests are about the run's mechanics.
failed_start_replay = 0.0
success_bonus = 0.0
[learner]
num_envs = 2
warmup_steps = 100
updates_per_step = 0.05
[sac]
hidden = [16, 16]
batch_size = 16
replay_capacity = 2000
"#
    )
}
