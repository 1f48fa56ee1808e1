//! A training killed with SIGKILL at any moment (warm-up, updates, a checkpoint being written)
//! always resumes, loses at most one checkpoint interval, and ends with the episodes an
//! unbroken run ends with.

mod common;
use common::{getup_command, getup_ok, scratch_run};
use rand::{Rng, SeedableRng};
use std::path::Path;
use std::process::Stdio;
use std::time::Instant;

const EPISODES: usize = 6;
const CHECKPOINT_EVERY: usize = 2;
const KILLS: usize = 20;

fn config() -> String {
    format!(
        r#"robot = "a1"
init = "ksi"
seed = 0
samples_per_episode = 100
checkpoint_every = {CHECKPOINT_EVERY}
validation_falls = 0
validation_confirm_falls = 0
[learner]
num_envs = 2
warmup_steps = 150
updates_per_step = 0.1
[sac]
hidden = [16, 16]
batch_size = 16
replay_capacity = 2000
"#
    )
}

fn episodes_in_curve(dir: &Path) -> Vec<usize> {
    std::fs::read_to_string(dir.join("curve.csv"))
        .map(|t| {
            t.lines()
                .skip(1)
                .map(|l| l.split(',').next().unwrap().parse().unwrap())
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_training_killed_at_twenty_random_moments_always_resumes_and_ends_complete() {
    let (dir, cfg) = scratch_run("kill", &config());
    let (d, c) = (dir.to_str().unwrap(), cfg.to_str().unwrap());
    let episodes = EPISODES.to_string();
    let train = |extra: &[&str]| {
        let mut args = vec!["train", "--config", c, "--out", d, "--episodes", &episodes];
        args.extend_from_slice(extra);
        getup_command(&args)
    };
    // The unbroken run: how long it takes and how it ends.
    let start = Instant::now();
    let out = train(&[]).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let span = start.elapsed();
    let unbroken = episodes_in_curve(&dir);
    assert_eq!(unbroken, (1..=EPISODES).collect::<Vec<_>>());

    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(24);
    let mut mid_write = 0;
    for k in 0..KILLS {
        let mut child = train(&["--restart"]).stderr(Stdio::null()).spawn().unwrap();
        let at = span.mul_f64(rng.random_range(0.02..1.0));
        std::thread::sleep(at);
        // SAFETY: a signal to our own child.
        unsafe { libc::kill(child.id() as i32, libc::SIGKILL) };
        child.wait().unwrap();
        let done_at_kill = episodes_in_curve(&dir).len();
        if dir.join("checkpoint.tmp").exists() || dir.join("checkpoint.old").exists() {
            mid_write += 1;
        }
        let res = train(&["--resume"]).output().unwrap();
        let err = String::from_utf8_lossy(&res.stderr);
        assert!(res.status.success(), "kill {k} at {at:?}: {err}");
        // Resumed from a checkpoint at most one interval behind the curve at the kill.
        if let Some(rest) = err.split("at episode ").nth(1) {
            let resumed: usize = rest.split(',').next().unwrap().parse().unwrap();
            assert!(
                resumed + CHECKPOINT_EVERY >= done_at_kill,
                "kill {k}: resumed at {resumed}, {done_at_kill} done"
            );
        }
        assert_eq!(
            episodes_in_curve(&dir),
            unbroken,
            "kill {k} at {at:?}: {err}"
        );
    }
    eprintln!("{KILLS} kills over {span:?}; {mid_write} during a checkpoint write");
    getup_ok(&["eval", "--policy", d, "--runs", "1"]);
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&cfg).ok();
}
