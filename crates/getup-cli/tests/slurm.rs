//! `getup experiment --slurm` against a real Slurm cluster: a one-node one that
//! `scripts/slurm-local.sh` starts (Debian's slurm-wlm and munge, as root). Ignored by a plain
//! `cargo test`, since it needs that cluster: `.ci/run` starts one and runs it after the suite
//! (as root; `GETUP_SLURM_TEST=0` skips it); by hand:
//! `bash scripts/slurm-local.sh && cargo test -p getup-cli --test slurm -- --ignored`.

mod common;
use common::{getup_ok, scratch_run, wait_for};
use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// Tiny runs: a few hundred samples an episode, a checkpoint after every one.
const TINY: &str = r#"samples_per_episode = 200
checkpoint_every = 1
validation_falls = 0
validation_confirm_falls = 0
[task]
failed_start_replay = 0.0
success_bonus = 0.0
[learner]
num_envs = 2
warmup_steps = 200
updates_per_step = 0.05
[sac]
hidden = [16, 16]
batch_size = 16
replay_capacity = 2000
"#;

fn matrix<'a>(cfg: &'a str, out: &'a str, inits: &[&'a str], episodes: &'a str) -> Vec<&'a str> {
    let mut args = vec!["experiment", "--robot", "a1", "--inits"];
    args.extend(inits);
    args.extend([
        "--seeds",
        "0",
        "1",
        "--episodes",
        episodes,
        "--eval-runs",
        "2",
        "--config",
        cfg,
        "--out",
        out,
    ]);
    args
}

/// The job ids `--submit` printed: (training array, summary).
fn submitted(stdout: &str) -> (String, String) {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("submitted:"))
        .unwrap_or_else(|| panic!("no submission in: {stdout}"));
    let ids: Vec<String> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter(|w| !w.is_empty())
        .map(String::from)
        .collect();
    (ids[0].clone(), ids[1].clone())
}

fn queued(job: &str) -> bool {
    let out = Command::new("squeue")
        .args(["-h", "-j", job])
        .output()
        .unwrap();
    !String::from_utf8_lossy(&out.stdout).trim().is_empty()
}

/// A curve without its wall-clock column (the only one that differs between two runs).
fn curve(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    let wall = text
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "wall_seconds")
        .unwrap();
    text.lines()
        .map(|l| {
            let mut cells: Vec<&str> = l.split(',').collect();
            cells.remove(wall);
            cells.join(",")
        })
        .collect()
}

#[test]
#[ignore = "needs Slurm: bash scripts/slurm-local.sh, then cargo test -- --ignored"]
fn a_slurm_array_trains_the_matrix_as_here_and_a_requeued_task_resumes() {
    let (local, cfg) = scratch_run("slurm-local", TINY);
    let (cluster, _) = scratch_run("slurm-cluster", TINY);
    let (c, l, s) = (
        cfg.to_str().unwrap(),
        local.to_str().unwrap(),
        cluster.to_str().unwrap(),
    );
    // The same 2 x 2 matrix here and through Slurm: the same files, the same numbers.
    getup_ok(&matrix(c, l, &["ksi", "rsi"], "3"));
    let mut args = matrix(c, s, &["ksi", "rsi"], "3");
    args.extend(["--slurm", "--submit", "--cpus-per-task", "1", "--mem", "1G"]);
    let (array, summary) = submitted(&getup_ok(&args));
    assert!(
        wait_for(
            || !queued(&array) && !queued(&summary),
            Duration::from_secs(600),
        ),
        "timed out for the Slurm jobs"
    );
    for file in ["summary.csv", "success.csv", "comparison.md"] {
        let here = std::fs::read_to_string(local.join(file)).unwrap();
        let there = std::fs::read_to_string(cluster.join(file))
            .unwrap_or_else(|_| panic!("{file} missing: the summary job failed?"));
        assert_eq!(here, there, "{file}");
    }
    assert!(cluster.join("curves.png").is_file());
    let json = |dir: &Path| {
        std::fs::read_to_string(dir.join("success.json"))
            .unwrap()
            .replace(dir.to_str().unwrap(), "OUT")
    };
    assert_eq!(json(&local), json(&cluster));
    for run in ["ksi-seed0", "ksi-seed1", "rsi-seed0", "rsi-seed1"] {
        assert_eq!(curve(&local.join(run)), curve(&cluster.join(run)), "{run}");
        assert!(
            cluster.join(run).join("best/policy.json").is_file(),
            "{run}"
        );
    }

    // A task requeued while it trains resumes from its checkpoint instead of starting over.
    let (requeued, _) = scratch_run("slurm-requeue", TINY);
    let r = requeued.to_str().unwrap();
    let mut args = matrix(c, r, &["ksi"], "40");
    args.extend(["--slurm", "--submit", "--cpus-per-task", "1", "--mem", "1G"]);
    let (array, summary) = submitted(&getup_ok(&args));
    let run = requeued.join("ksi-seed0");
    assert!(
        wait_for(
            || run.join("checkpoint").is_dir() && curve(&run).len() > 3,
            Duration::from_secs(300),
        ),
        "timed out for the first checkpoints"
    );
    let task = format!("{array}_0");
    let ok = Command::new("scontrol")
        .args(["requeue", &task])
        .status()
        .unwrap();
    assert!(ok.success(), "scontrol requeue {task}");
    // Slurm holds a requeued job back for a while (its begin time); let it start now.
    std::thread::sleep(Duration::from_secs(2));
    Command::new("scontrol")
        .args(["update", &format!("jobid={task}"), "StartTime=now"])
        .status()
        .unwrap();
    assert!(
        wait_for(
            || !queued(&array) && !queued(&summary),
            Duration::from_secs(600),
        ),
        "timed out for the requeued task"
    );
    let out = std::fs::read_to_string(requeued.join("slurm/train-0.out")).unwrap();
    let resumed_at: usize = out
        .lines()
        .find_map(|l| l.strip_prefix("ksi-seed0: resuming at episode "))
        .unwrap_or_else(|| panic!("the requeued task did not resume:\n{out}"))
        .trim()
        .parse()
        .unwrap();
    assert!((1..40).contains(&resumed_at), "{out}");
    assert!(out.contains("DUE TO JOB REQUEUE"), "{out}");
    let log = std::fs::read_to_string(run.join("train.log")).unwrap();
    assert!(
        log.contains("stopped by SIGTERM; the checkpoint is written"),
        "{log}"
    );
    // Every episode once, in order: the run went on, it did not start again.
    let episodes: Vec<usize> = curve(&run)[1..]
        .iter()
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(episodes, (1..=40).collect::<Vec<_>>());
    assert!(requeued.join("summary.csv").is_file());
    for dir in [&local, &cluster, &requeued] {
        std::fs::remove_dir_all(dir).ok();
        std::fs::remove_file(dir.with_extension("toml")).ok();
    }
    std::fs::remove_file(&cfg).ok();
}
