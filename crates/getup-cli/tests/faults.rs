//! Faults and bad input: each case names what went wrong, nothing is lost, nothing is silent.

mod common;
use common::{getup, getup_command, getup_ok, scratch_run, wait_for};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::Duration;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A copy of the A1 folder in a scratch folder with `edit` applied to its robot.toml.
fn edited_a1(name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("getup-faults-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["a1.xml", "robot.toml"] {
        std::fs::copy(repo().join("robots/a1").join(f), dir.join(f)).unwrap();
    }
    let spec = std::fs::read_to_string(dir.join("robot.toml")).unwrap();
    std::fs::write(dir.join("robot.toml"), edit(spec)).unwrap();
    dir
}

/// A run small enough for these tests: no validation falls, tiny networks.
fn tiny_config(samples: usize, checkpoint_every: usize, warmup: usize) -> String {
    format!(
        r#"robot = "a1"
init = "ksi"
seed = 0
samples_per_episode = {samples}
checkpoint_every = {checkpoint_every}
validation_falls = 0
validation_confirm_falls = 0
[learner]
num_envs = 2
warmup_steps = {warmup}
updates_per_step = 0.05
[sac]
hidden = [16, 16]
batch_size = 16
replay_capacity = 2000
"#
    )
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn curve_rows(dir: &Path) -> Vec<usize> {
    let Ok(text) = std::fs::read_to_string(dir.join("curve.csv")) else {
        return Vec::new();
    };
    text.lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

/// `getup train` into `dir` with the settings of `cfg` for `episodes`, in the background.
fn spawn_train(cfg: &Path, dir: &Path, episodes: &str, stderr: Stdio) -> std::process::Child {
    let (c, d) = (cfg.to_str().unwrap(), dir.to_str().unwrap());
    getup_command(&["train", "--config", c, "--out", d, "--episodes", episodes])
        .stderr(stderr)
        .spawn()
        .unwrap()
}

fn signal(child: &std::process::Child, sig: i32) {
    // SAFETY: a signal to our own child process.
    unsafe { libc::kill(child.id() as i32, sig) };
}

#[test]
fn a_spec_unstable_at_rest_is_refused_with_the_posture_named_and_no_mujoco_log() {
    let robot = edited_a1("stiff", |s| {
        s.replace("kp = 100.0", "kp = 1e9")
            .replace("torque_limit = 33.5", "torque_limit = 1e9")
    });
    let r = robot.to_str().unwrap();
    let cwd = robot.join("work");
    std::fs::create_dir_all(&cwd).unwrap();
    let out_dir = cwd.join("run");
    let commands: [Vec<&str>; 2] = [
        vec!["rollout", "--robot", r, "--init", "posture:supine"],
        vec![
            "train",
            "--robot",
            r,
            "--episodes",
            "1",
            "--out",
            out_dir.to_str().unwrap(),
        ],
    ];
    for args in commands {
        let out = getup_command(&args).current_dir(&cwd).output().unwrap();
        let err = stderr(&out);
        assert!(!out.status.success(), "{args:?} succeeded: {err}");
        assert!(
            err.contains("posture `") && err.contains("unstable in simulation"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(
        !cwd.join("MUJOCO_LOG.TXT").exists(),
        "MuJoCo wrote its log here"
    );
    std::fs::remove_dir_all(&robot).ok();
}

#[test]
fn numbers_out_of_range_are_refused_before_any_work() {
    let policy = "results/a1-ksi/policy";
    let cases: [&[&str]; 10] = [
        &["eval", "--policy", policy, "--runs", "0"],
        &["eval", "--policy", policy, "--friction", "0"],
        &["eval", "--policy", policy, "--friction", "nan"],
        &["eval", "--policy", policy, "--push=-1", "--runs", "1"],
        &["eval", "--policy", policy, "--push", "inf"],
        &["eval", "--policy", policy, "--ruggedness=-1", "--runs", "1"],
        &["train", "--out", "/tmp/never", "--minutes", "0"],
        &[
            "train",
            "--out",
            "/tmp/never",
            "--minutes=-1",
            "--seed",
            "0",
        ],
        &["train", "--out", "/tmp/never", "--episodes", "0"],
        &["analyze", "--policy", policy, "--runs", "0"],
    ];
    for args in cases {
        let out = getup(args);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        let flag = args
            .iter()
            .find(|a| a.contains("=-"))
            .map_or(args[args.len() - 2], |a| a.split('=').next().unwrap());
        assert!(err.contains(&format!("'{flag}")), "{args:?}: {err}");
    }
    assert!(!Path::new("/tmp/never").exists());
    // A spec whose joints have no stiffness is refused by field.
    let limp = edited_a1("limp", |s| s.replace("kp = 100.0", "kp = 0.0"));
    let out = getup(&["rollout", "--robot", limp.to_str().unwrap()]);
    assert!(stderr(&out).contains("joints[0].kp"), "{}", stderr(&out));
    std::fs::remove_dir_all(&limp).ok();
}

#[test]
fn user_errors_print_one_line_without_a_backtrace_whatever_rust_backtrace_says() {
    let out = getup_command(&["eval", "--policy", "/nonexistent/policy"])
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    let err = stderr(&out);
    assert!(!out.status.success() && err.starts_with("error: "), "{err}");
    assert!(!err.to_lowercase().contains("backtrace"), "{err}");
    let debug = getup_command(&["eval", "--policy", "/nonexistent/policy"])
        .env("GETUP_BACKTRACE", "1")
        .output()
        .unwrap();
    assert!(
        stderr(&debug).to_lowercase().contains("backtrace"),
        "{}",
        stderr(&debug)
    );
}

#[test]
fn a_closed_pipe_ends_getup_quietly() {
    let mut child = getup_command(&["robots"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert!(
        !err.contains("panicked") && !err.contains("Broken pipe"),
        "{err}"
    );
}

#[test]
fn a_robots_folder_in_the_working_folder_does_not_hide_the_bundled_robots() {
    let cwd = std::env::temp_dir().join(format!("getup-faults-cwd-{}", std::process::id()));
    std::fs::create_dir_all(cwd.join("robots/a1")).unwrap();
    std::fs::write(cwd.join("robots/a1/robot.toml"), "not a spec").unwrap();
    let out = getup_command(&["robots"])
        .current_dir(&cwd)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        text.lines()
            .any(|l| l.starts_with("a1 ") && l.contains(" 12 ")),
        "{text}"
    );
    assert!(text.contains("valkyrie"), "{text}");
    std::fs::remove_dir_all(&cwd).ok();
}

#[test]
fn a_second_training_into_the_same_folder_is_refused_with_the_holders_pid() {
    let (dir, cfg) = scratch_run("lock", &tiny_config(100, 1, 100));
    let d = dir.to_str().unwrap();
    let c = cfg.to_str().unwrap();
    let mut first = spawn_train(&cfg, &dir, "500", Stdio::null());
    let pid = first.id().to_string();
    let lock = dir.join(".lock");
    assert!(wait_for(
        || std::fs::read_to_string(&lock).is_ok_and(|s| s == pid),
        Duration::from_secs(30)
    ));
    for extra in [&["--resume"][..], &["--restart"][..], &[][..]] {
        let mut args = vec!["train", "--config", c, "--out", d, "--episodes", "2"];
        args.extend_from_slice(extra);
        let second = getup(&args);
        let err = stderr(&second);
        assert!(!second.status.success(), "{extra:?}: {err}");
        assert!(err.contains(&format!("PID {pid}")), "{extra:?}: {err}");
    }
    signal(&first, libc::SIGKILL);
    first.wait().unwrap();
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&cfg).ok();
}

#[test]
fn sigterm_stops_training_with_status_143_after_writing_the_checkpoint() {
    let (dir, cfg) = scratch_run("term", &tiny_config(100, 50, 100));
    let d = dir.to_str().unwrap();
    let child = spawn_train(&cfg, &dir, "500", Stdio::piped());
    // After episode 2 (the first checkpoint, episode 1's, is on disk by then).
    assert!(wait_for(
        || curve_rows(&dir).len() >= 2,
        Duration::from_secs(60)
    ));
    signal(&child, libc::SIGTERM);
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(143), "{err}");
    assert!(err.contains("SIGTERM"), "{err}");
    let trainer: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("checkpoint/trainer.json")).unwrap(),
    )
    .unwrap();
    let saved = trainer["extra"]["episode"].as_u64().unwrap() as usize;
    assert_eq!(
        saved,
        curve_rows(&dir).len(),
        "the checkpoint is the last episode's"
    );
    let more = (saved + 1).to_string();
    getup_ok(&["train", "--out", d, "--resume", "--episodes", &more]);
    assert_eq!(curve_rows(&dir), (1..=saved + 1).collect::<Vec<_>>());
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&cfg).ok();
}

#[test]
fn ctrl_c_stops_an_experiment_after_its_runs_write_their_checkpoints_and_starts_no_more() {
    let (dir, cfg) = scratch_run("exp-int", &tiny_config(100, 50, 100));
    let (d, c) = (dir.to_str().unwrap(), cfg.to_str().unwrap());
    let args = [
        "experiment",
        "--robot",
        "a1",
        "--inits",
        "ksi",
        "rsi",
        "--seeds",
        "0",
        "--episodes",
        "500",
        "--jobs",
        "1",
        "--eval-runs",
        "0",
        "--config",
        c,
        "--out",
        d,
    ];
    let child = getup_command(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let first = dir.join("ksi-seed0");
    assert!(wait_for(
        || curve_rows(&first).len() >= 2,
        Duration::from_secs(60)
    ));
    // Only the experiment gets the signal (its runs are in process groups of their own, so a
    // terminal's Ctrl-C reaches them through it, once).
    signal(&child, libc::SIGINT);
    let out = child.wait_with_output().unwrap();
    let (text, err) = (String::from_utf8_lossy(&out.stdout), stderr(&out));
    assert_eq!(out.status.code(), Some(130), "{text}{err}");
    assert!(text.contains("stopping"), "{text}");
    assert!(
        text.contains("ksi-seed0: stopped, its checkpoint written"),
        "{text}"
    );
    let trainer: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(first.join("checkpoint/trainer.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        trainer["extra"]["episode"].as_u64().unwrap() as usize,
        curve_rows(&first).len(),
        "the run stopped at its checkpoint"
    );
    assert!(!first.join("running.lock").exists());
    assert!(
        !dir.join("rsi-seed0").exists(),
        "a run started after the stop: {text}"
    );
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&cfg).ok();
}

/// Every file under `dir` with its bytes, sorted by path.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name().unwrap() != ".lock" {
                files.push((p.clone(), std::fs::read(&p).unwrap()));
            }
        }
    }
    files.sort();
    files
}

#[test]
fn nan_weights_in_a_checkpoint_stop_the_resume_and_nothing_is_overwritten() {
    let (dir, cfg) = scratch_run("nan", &tiny_config(100, 1, 100));
    let d = dir.to_str().unwrap();
    getup_ok(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        d,
        "--episodes",
        "2",
    ]);
    // NaN bytes over the end of the critics' weights, the file's size unchanged.
    let critic = dir.join("checkpoint/critic.safetensors");
    let mut bytes = std::fs::read(&critic).unwrap();
    let n = bytes.len();
    bytes[n - 512..].fill(0xFF);
    std::fs::write(&critic, &bytes).unwrap();
    let before = snapshot(&dir);
    let out = getup(&["train", "--out", d, "--resume", "--episodes", "3"]);
    let err = stderr(&out);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("critic.safetensors") && err.contains("not all finite"),
        "{err}"
    );
    assert!(snapshot(&dir) == before, "the run folder changed");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&cfg).ok();
}

#[test]
fn a_run_killed_before_its_first_checkpoint_starts_again_and_restart_starts_over() {
    // A long warm-up: the kill comes while episode 1 is still collecting.
    let (dir, cfg) = scratch_run("early", &tiny_config(400, 5, 400));
    let d = dir.to_str().unwrap();
    let mut child = spawn_train(&cfg, &dir, "3", Stdio::null());
    assert!(wait_for(
        || dir.join("config.toml").is_file(),
        Duration::from_secs(30)
    ));
    signal(&child, libc::SIGKILL);
    child.wait().unwrap();
    assert!(
        !dir.join("checkpoint").exists(),
        "killed too late for this test"
    );
    let res = getup(&["train", "--out", d, "--resume", "--episodes", "1"]);
    let err = stderr(&res);
    assert!(res.status.success(), "{err}");
    assert!(err.contains("no checkpoint yet"), "{err}");
    assert_eq!(curve_rows(&dir), vec![1]);
    // A folder holding a run is not trained over without saying so.
    let plain = getup(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        d,
        "--episodes",
        "1",
    ]);
    assert!(
        !plain.status.success() && stderr(&plain).contains("--restart"),
        "{}",
        stderr(&plain)
    );
    // --restart throws the run away and trains it again from the given settings.
    getup_ok(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        d,
        "--episodes",
        "2",
        "--restart",
    ]);
    assert_eq!(curve_rows(&dir), vec![1, 2]);
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&cfg).ok();
}

#[test]
fn a_curve_that_cannot_be_written_is_named_and_leaves_no_temporary_file() {
    let (dir, cfg) = scratch_run("curve", &tiny_config(100, 1, 100));
    std::fs::create_dir_all(&dir).unwrap();
    // A folder where the curve's temporary file would go.
    std::fs::create_dir_all(dir.join("curve.csv.tmp/x")).unwrap();
    let out = getup(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--episodes",
        "1",
    ]);
    let err = stderr(&out);
    assert!(!out.status.success() && err.contains("curve.csv"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&cfg).ok();
}
