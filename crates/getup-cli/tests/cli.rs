//! The `getup` binary end to end: listing robots, clear errors, a tiny training run that resumes.

mod common;
use common::{getup, getup_command, getup_ok, scratch_run, tiny_a1_config};
use std::path::Path;

#[test]
fn robots_lists_a1_with_dof_mass_and_observation_size() {
    let out = getup(&["robots"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let a1 = text
        .lines()
        .find(|l| l.starts_with("a1 "))
        .expect("a1 listed");
    let cols: Vec<&str> = a1.split_whitespace().collect();
    assert_eq!(cols[1], "12");
    assert_eq!(cols[3], "45");
    let mass: f64 = cols[2].parse().unwrap();
    assert!((mass - 12.78).abs() < 0.1, "{mass}");
    let names: Vec<&str> = text
        .lines()
        .skip(1)
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(
        names,
        [
            "a1",
            "b1",
            "jueying_pro",
            "sigmaban",
            "spotmicro",
            "valkyrie"
        ]
    );
}

#[test]
fn holding_the_standing_targets_raises_a1_from_prone_but_not_from_supine() {
    let run = |start: &str| {
        let out = getup(&[
            "rollout",
            "--robot",
            "a1",
            "--init",
            start,
            "--hold",
            "standing",
            "--episodes",
            "1",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    // Holding the standing targets from prone stands A1 up, still on all four feet.
    assert!(run("posture:prone").contains("success true on all feet true"));
    assert!(run("posture:supine").contains("success false on all feet false"));
    let out = getup(&["rollout", "--robot", "a1", "--hold", "handstand"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("handstand"), "{err}");
}

#[test]
fn unknown_robot_and_posture_give_clear_errors() {
    let out = getup(&["rollout", "--robot", "nosuchbot"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("nosuchbot") && err.contains("a1"), "{err}");
    let out = getup(&["rollout", "--robot", "a1", "--init", "posture:handstand"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("handstand") && err.contains("supine"),
        "{err}"
    );
}

#[test]
fn tiny_training_run_writes_its_evidence_and_resumes() {
    // A run small enough for a test: few envs, short episodes of samples, tiny networks. Not the
    // default robot, so that a resume must take the robot from the run, not from the defaults.
    let (dir, cfg) = scratch_run(
        "train",
        r#"robot = "spotmicro"
init = "ksi"
seed = 0
samples_per_episode = 200
checkpoint_every = 1
validation_postures = true
validation_confirm_falls = 2
[task]
failed_start_replay = 0.5
[learner]
num_envs = 2
warmup_steps = 200
updates_per_step = 0.05
seed = 0
[sac]
hidden = [32, 32]
batch_size = 32
replay_capacity = 5000
"#,
    );
    let d = dir.to_str().unwrap();
    let out = getup(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        d,
        "--episodes",
        "2",
    ]);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    // Not a terminal: a plain line per checkpoint (every episode here) instead of the bar.
    for episode in ["episode 1: samples", "episode 2: samples"] {
        assert!(log.contains(episode), "{log}");
    }
    for f in [
        "config.toml",
        "curve.csv",
        "curve.png",
        "policy/actor.safetensors",
        "policy/policy.json",
        "checkpoint/replay.bin",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    // Starting again without --resume refuses to overwrite.
    let again = getup(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        d,
        "--episodes",
        "2",
    ]);
    assert!(!again.status.success() && String::from_utf8_lossy(&again.stderr).contains("--resume"));
    // Resume continues to episode 3.
    let res = getup(&["train", "--out", d, "--episodes", "3", "--resume"]);
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(res.status.success(), "{err}");
    assert!(err.contains("(spotmicro) at episode 2"), "{err}");
    // A checkpoint carried without its replay buffer (the few megabytes worth keeping between
    // machines) resumes too, refilling the buffer first.
    std::fs::remove_file(dir.join("checkpoint/replay.bin")).unwrap();
    let res = getup(&["train", "--out", d, "--episodes", "4", "--resume"]);
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(res.status.success(), "{err}");
    assert!(
        err.contains("at episode 3") && err.contains("refills it with 200 transitions"),
        "{err}"
    );
    assert!(dir.join("checkpoint/replay.bin").is_file());
    let curve = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    assert_eq!(curve.lines().count(), 5, "header + 4 episodes:\n{curve}");
    // Every episode also records how many seeded random falls the policy stood up from.
    let column = curve
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == "validation_success")
        .expect("validation_success column");
    for line in curve.lines().skip(1) {
        let v: f64 = line.split(',').nth(column).unwrap().parse().unwrap();
        assert!((0.0..=1.0).contains(&v), "{line}");
    }
    // And, with `validation_postures`, which key postures it stood up from: names of the robot's
    // postures, as many as the share says, and never supine, which the barely trained policy
    // cannot get up from.
    let header: Vec<&str> = curve.lines().next().unwrap().split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (share, names) = (at("posture_success"), at("stood_from"));
    let postures = [
        "standing",
        "sitting",
        "prone",
        "left_side",
        "right_side",
        "supine",
    ];
    for line in curve.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let stood: Vec<&str> = cells[names].split_whitespace().collect();
        assert!(stood.iter().all(|p| postures.contains(p)), "{line}");
        assert!(!stood.contains(&"supine"), "{line}");
        let share: f64 = cells[share].parse().unwrap();
        assert_eq!(share, stood.len() as f64 / postures.len() as f64, "{line}");
    }
    // Confirmation falls run only for a policy that stood up from some validation falls; their
    // share is over the 8 + 2 falls.
    let (validation, confirmed) = (at("validation_success"), at("confirmed_success"));
    for line in curve.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        if let Ok(c) = cells[confirmed].parse::<f64>() {
            let v: f64 = cells[validation].parse().unwrap();
            assert!(
                v > 0.0 && (c * 10.0 - (c * 10.0).round()).abs() < 1e-9,
                "{line}"
            );
            assert!(c >= v * 8.0 / 10.0 && c <= (v * 8.0 + 2.0) / 10.0, "{line}");
        }
    }
    // With the failed-start replay on, how many starts the two environments keep (32 each),
    // and the checkpoint (written at the last episode) holds just those, per environment.
    let kept = at("kept_failed_starts");
    let mut last_kept = 0;
    for line in curve.lines().skip(1) {
        last_kept = line.split(',').nth(kept).unwrap().parse().unwrap();
        assert!(last_kept <= 64, "{line}");
    }
    let trainer: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("checkpoint/trainer.json")).unwrap(),
    )
    .unwrap();
    let saved = trainer["extra"]["task_state"]["failed_starts"]
        .as_array()
        .unwrap();
    assert_eq!(saved.len(), 2);
    let total: usize = saved.iter().map(|e| e.as_array().unwrap().len()).sum();
    assert_eq!(total, last_kept);
    // Drawn as one bar per posture and episode, by `train` and by `plot --y stood_from`.
    assert!(dir.join("stood-from.png").is_file());
    let png = dir.join("stood.png");
    let plot = |curves: &[&str]| {
        let mut args = vec!["plot", "--curves"];
        args.extend(curves);
        args.extend(["--y", "stood_from", "--out", png.to_str().unwrap()]);
        getup(&args)
    };
    assert!(plot(&[d]).status.success() && png.is_file());
    let two = plot(&[d, d]);
    assert!(!two.status.success() && String::from_utf8_lossy(&two.stderr).contains("one run"));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&cfg).ok();
}

#[test]
fn experiment_trains_each_init_and_seed_then_skips_what_is_done() {
    // The file is laid over train's defaults, as `train --config` lays it: what it does not
    // name (the confirmation falls) keeps train's default.
    let settings = tiny_a1_config(1).replace("success_bonus = 0.0", "success_bonus = 0.25");
    let (dir, cfg) = scratch_run("exp", &settings);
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
        "1",
        "--jobs",
        "2",
        "--eval-runs",
        "2",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ];
    let out = getup(&args);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for run in ["ksi-seed0", "rsi-seed0"] {
        assert!(
            dir.join(run).join("policy/policy.json").is_file(),
            "{run}: {text}"
        );
        let cfg = std::fs::read_to_string(dir.join(run).join("config.toml")).unwrap();
        assert!(cfg.contains(&format!("init = \"{}\"", &run[..3])), "{cfg}");
        assert!(cfg.contains("success_bonus = 0.25"), "{cfg}");
        assert!(cfg.contains("validation_confirm_falls = 24"), "{cfg}");
    }
    let summary = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    assert!(
        summary.contains("\nksi,1,") && summary.contains("\nrsi,1,"),
        "{summary}"
    );
    assert!(dir.join("curves.png").is_file());
    // The success rate of each init's policies over the same 2 seeded falls: one row per seed and
    // one for all, which adds them up.
    let success = std::fs::read_to_string(dir.join("success.csv")).unwrap();
    assert_eq!(
        success.lines().next(),
        Some(
            "init,seed,successes,runs,success_rate,on_all_feet,within_limits,on_all_feet_within_limits"
        ),
        "{success}"
    );
    let rows: Vec<Vec<&str>> = success
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 4, "{success}");
    for init in ["ksi", "rsi"] {
        let seed0 = rows.iter().find(|r| r[0] == init && r[1] == "0").unwrap();
        let all = rows.iter().find(|r| r[0] == init && r[1] == "all").unwrap();
        assert_eq!(seed0[3], "2", "{success}");
        assert_eq!((seed0[2], seed0[3]), (all[2], all[3]), "{success}");
        // Then on all feet, inside the velocity limits, and both: counts of the 2 runs, the
        // last one within each of the two before it.
        assert_eq!(seed0.len(), 8, "{success}");
        let count = |k: usize| seed0[k].parse::<usize>().unwrap();
        assert!(count(5) <= 2 && count(6) <= 2, "{success}");
        assert!(count(7) <= count(5).min(count(6)), "{success}");
        assert_eq!(&seed0[5..], &all[5..], "{success}");
    }
    let runs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("success.json")).unwrap()).unwrap();
    assert_eq!(runs[0]["results"].as_array().unwrap().len(), 2);
    // success.csv's "all" counts are success.json's, init by init (both in the matrix's order).
    let alls: Vec<&Vec<&str>> = rows.iter().filter(|r| r[1] == "all").collect();
    assert_eq!(alls.len(), runs.as_array().unwrap().len());
    for (all, summary) in alls.iter().zip(runs.as_array().unwrap()) {
        assert_eq!(all[6], summary["within_limits"].to_string(), "{success}");
        assert_eq!(
            all[7],
            summary["on_all_feet_within_limits"].to_string(),
            "{success}"
        );
    }
    // The comparison table: both inits with their one seed, the measures from the curves and
    // the evaluation (no p-value from one seed each).
    let table = std::fs::read_to_string(dir.join("comparison.md")).unwrap();
    assert!(
        table.contains("| measure | ksi (1 seed) | rsi (1 seed) | p, rsi vs ksi |"),
        "{table}"
    );
    for measure in [
        "mean test return",
        "IV.E success rate",
        "on all feet (stance test)",
        "on all feet, inside the velocity limits",
    ] {
        assert!(table.contains(&format!("| {measure}")), "{table}");
    }
    assert!(table.contains("| - |"), "{table}");
    // Run again: nothing left to train.
    let again = getup(&args);
    let text = String::from_utf8_lossy(&again.stdout);
    assert!(again.status.success());
    assert_eq!(text.matches("done already").count(), 2, "{text}");
    // A summary while runs are unfinished (asked for 2 episodes): with none finished the table is
    // over all of them; once ksi's run has its 2 episodes (its curve's row written twice here)
    // rsi's unfinished run is left out of the table and named under it.
    let mut summary_args: Vec<&str> = args.to_vec();
    let at = summary_args.iter().position(|a| *a == "1").unwrap();
    summary_args[at] = "2";
    let at = summary_args
        .iter()
        .position(|a| *a == "--eval-runs")
        .unwrap();
    summary_args[at + 1] = "0";
    summary_args.push("--summary-only");
    let summary = |args: &[&str]| {
        let out = getup(args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        std::fs::read_to_string(dir.join("comparison.md")).unwrap()
    };
    let table = summary(&summary_args);
    assert!(
        table.contains("No run has finished its 2 episodes"),
        "{table}"
    );
    assert!(table.contains("| ksi (1 seed) | rsi (1 seed) |"), "{table}");
    let curve_path = dir.join("ksi-seed0/curve.csv");
    let curve = std::fs::read_to_string(&curve_path).unwrap();
    let row = curve.lines().nth(1).unwrap();
    let second = row.replacen("1,", "2,", 1);
    std::fs::write(&curve_path, format!("{curve}{second}\n")).unwrap();
    let table = summary(&summary_args);
    assert!(
        table.contains("left out of the table: rsi-seed0 (1 episodes)"),
        "{table}"
    );
    assert!(
        table.contains("| ksi (1 seed) |") && !table.contains("rsi (1 seed)"),
        "{table}"
    );
    // With the evaluation on, success.csv has the finished run only, as the table has.
    let at = summary_args
        .iter()
        .position(|a| *a == "--eval-runs")
        .unwrap();
    summary_args[at + 1] = "2";
    summary(&summary_args);
    let success = std::fs::read_to_string(dir.join("success.csv")).unwrap();
    assert!(
        success.contains("\nksi,0,") && !success.contains("\nrsi,"),
        "{success}"
    );
}

#[test]
fn until_stands_stops_at_the_first_successful_test_rollout() {
    // A user's robot outside robots/: A1 whose test rollout starts standing, so that the
    // untrained policy (mean actions hold the standing posture) succeeds at once.
    let dir = std::env::temp_dir().join(format!("getup-cli-stands-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let robot = dir.join("a1-standing-test");
    std::fs::create_dir_all(&robot).unwrap();
    let a1 = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/a1");
    std::fs::copy(a1.join("a1.xml"), robot.join("a1.xml")).unwrap();
    let spec = std::fs::read_to_string(a1.join("robot.toml")).unwrap();
    // Success asks only for feet-only contact: any height (below), any tilt ([task] below).
    let spec = spec
        .replace(
            "[initial_states]\n",
            "[initial_states]\ntest_posture = \"standing\"\n",
        )
        .replace("success_height = 0.25", "success_height = 0.01");
    std::fs::write(robot.join("robot.toml"), spec).unwrap();
    let cfg = dir.join("run.toml");
    std::fs::write(
        &cfg,
        format!(
            r#"robot = "{}"
init = "ksi"
samples_per_episode = 100
[task]
failed_start_replay = 0.0
success_bonus = 0.0
success_max_tilt = 3.2
[learner]
num_envs = 1
warmup_steps = 100
updates_per_step = 0.01
[sac]
hidden = [256, 256]
batch_size = 16
replay_capacity = 1000
"#,
            robot.display()
        ),
    )
    .unwrap();
    let out_dir = dir.join("run");
    let (cfg_arg, out_arg) = (cfg.to_str().unwrap(), out_dir.to_str().unwrap());
    // A1's committed policy, held while the critics learn: its first test rollout, from the
    // standing posture, stands (an untrained actor's near-zero actions hold the posture or not
    // by chance: a 2 ms change of when the observation is read decided it).
    let policy = concat!(env!("CARGO_MANIFEST_DIR"), "/../../results/a1/policy");
    let run = |extra: &[&str]| {
        let mut a = vec![
            "train",
            "--config",
            cfg_arg,
            "--out",
            out_arg,
            "--init-policy",
            policy,
        ];
        a.extend_from_slice(extra);
        getup(&a)
    };
    let out = run(&["--episodes", "3", "--until-stands"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let curve = std::fs::read_to_string(out_dir.join("curve.csv")).unwrap();
    assert_eq!(curve.lines().count(), 2, "header + 1 episode:\n{curve}");
    assert!(curve.lines().nth(1).unwrap().contains(",true,"), "{curve}");
    // A run's folder stands for its best policy.
    let json = dir.join("eval.json");
    getup_ok(&[
        "eval",
        "--policy",
        out_arg,
        "--runs",
        "1",
        "--json",
        json.to_str().unwrap(),
    ]);
    let report = std::fs::read_to_string(&json).unwrap();
    assert!(report.contains("run/best"), "{report}");
    // Without the flag the same run goes on to its budget.
    std::fs::remove_dir_all(&out_dir).unwrap();
    let out = run(&["--episodes", "2"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let curve = std::fs::read_to_string(out_dir.join("curve.csv")).unwrap();
    assert_eq!(curve.lines().count(), 3, "header + 2 episodes:\n{curve}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_training_config_names_only_what_it_changes_and_typos_are_named() {
    let dir = std::env::temp_dir().join(format!("getup-cli-cfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out_dir = dir.join("run");
    // Trains one episode with a config file holding `text`; returns the error printed.
    let refused = |file: &str, text: &str| {
        let cfg = dir.join(file);
        std::fs::write(&cfg, text).unwrap();
        let out = getup(&[
            "train",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--episodes",
            "1",
        ]);
        assert!(!out.status.success());
        assert!(
            !out_dir.join("curve.csv").exists(),
            "nothing is trained on a bad config"
        );
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let err = refused("typo.toml", "[sac]\nhiden = [64, 64]\n");
    assert!(err.contains("typo.toml") && err.contains("hiden"), "{err}");
    // A value serde accepts but that cannot work is named with its file too.
    let err = refused("bounds.toml", "[sac]\ninitial_log_std = 3.0\n");
    assert!(
        err.contains("bounds.toml") && err.contains("initial_log_std"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bench_reports_every_figure_for_each_robot() {
    // A budget far too small to stand: the end-to-end line still comes, saying so.
    let out = getup(&[
        "bench",
        "--robots",
        "spotmicro",
        "--seconds",
        "0.3",
        "--end-to-end",
        "0.001",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let row: Vec<&str> = text
        .lines()
        .find(|l| l.starts_with("spotmicro "))
        .expect("a row for the robot")
        .split_whitespace()
        .collect();
    // physics, task 1 env, task 8 envs, scaling in rounds and in lockstep, machine ceiling with
    // 1 and with 4 envs per core, non-physics share, vs bench.
    assert_eq!(row.len(), 10, "{row:?}");
    let number = |s: &str| -> f64 { s.trim_end_matches(['x', '%']).parse().expect(s) };
    for col in &row[1..8] {
        assert!(number(col) > 0.0, "{row:?}");
    }
    let non_physics = number(row[8]);
    assert!((0.0..100.0).contains(&non_physics), "{row:?}");
    for needle in [
        "batch 128:",
        "batch 256:",
        "that floor",
        "policy inference",
        "replay buffer",
        "end to end (spotmicro, ksi+rsi, seed 0, 0.001 min budget, run 1 of 1, load ",
        "first stand: none; 90 % of 32 fixed falls: not reached; the last policy: -",
    ] {
        assert!(text.contains(needle), "no '{needle}' in\n{text}");
    }
}

#[test]
fn a_signal_stops_training_after_the_episode_with_its_checkpoint() {
    let (dir, cfg) = scratch_run("signal", &tiny_a1_config(1000));
    let d = dir.to_str().unwrap();
    let child = getup_command(&["train", "--config", cfg.to_str().unwrap(), "--out", d])
        .args(["--episodes", "100000"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("getup runs");
    let curve = dir.join("curve.csv");
    let rows =
        || std::fs::read_to_string(&curve).map_or(0, |t| t.lines().count().saturating_sub(1));
    let started = std::time::Instant::now();
    while rows() < 2 {
        assert!(started.elapsed().as_secs() < 300, "no episodes written");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // SAFETY: a plain kill(2) of our own child.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    // The shell's status for SIGTERM, after the checkpoint.
    assert_eq!(out.status.code(), Some(143), "{stderr}");
    assert!(stderr.contains("stopping after episode"), "{stderr}");
    // The checkpoint (otherwise only every 1000 episodes) holds every episode of the curve.
    let n = rows();
    let resumed = getup(&[
        "train",
        "--out",
        d,
        "--resume",
        "--episodes",
        &(n + 1).to_string(),
    ]);
    let text = String::from_utf8_lossy(&resumed.stderr);
    assert!(resumed.status.success(), "{text}");
    assert!(
        text.contains(&format!("at episode {n},")),
        "{n} rows; {text}"
    );
    assert_eq!(rows(), n + 1);
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&cfg).ok();
}

#[test]
fn a_resumed_run_goes_on_with_changed_task_settings_and_keeps_the_earlier_ones() {
    let (dir, cfg) = scratch_run("retask", &tiny_a1_config(1));
    let d = dir.to_str().unwrap();
    let train = |extra: &[&str]| {
        let mut args = vec!["train", "--out", d];
        args.extend_from_slice(extra);
        getup(&args)
    };
    train_one_episode(d, &cfg);
    let changes = dir.with_extension("changes.toml");
    let write_changes = |text: &str| std::fs::write(&changes, text).unwrap();
    let c = changes.to_str().unwrap();

    // The learner's state was built for its networks: those cannot change.
    write_changes("[sac]\nhidden = [32, 32]\n");
    let refused = train(&["--resume", "--config", c, "--episodes", "2"]);
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && err.contains("`sac` cannot change"),
        "{err}"
    );
    assert!(err.contains(c), "names the file: {err}");

    // The task can: from episode 2 on, with the earlier settings kept beside it.
    let checkpoint_at_1 = dir.with_extension("ckpt1");
    copy_dir(&dir.join("checkpoint"), &checkpoint_at_1);
    write_changes("[task]\nsuccess_bonus = 0.5\n");
    let changed = train(&["--resume", "--config", c, "--episodes", "2"]);
    let err = String::from_utf8_lossy(&changed.stderr);
    assert!(changed.status.success(), "{err}");
    assert!(
        err.contains("from episode 2: task.success_bonus: 0.0 -> 0.5"),
        "{err}"
    );
    let now = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    let before = std::fs::read_to_string(dir.join("config-to-episode-1.toml")).unwrap();
    assert!(now.contains("success_bonus = 0.5") && before.contains("success_bonus = 0.0"));
    // Its checkpoints carry the new task: a plain resume goes on.
    getup_ok(&["train", "--out", d, "--resume", "--episodes", "3"]);

    // Had the run stopped before its first checkpoint with the change, the checkpoint is the
    // earlier settings' and config.toml the new: the kept file vouches for it.
    std::fs::remove_dir_all(dir.join("checkpoint")).unwrap();
    copy_dir(&checkpoint_at_1, &dir.join("checkpoint"));
    let after_crash = train(&["--resume", "--episodes", "2"]);
    let err = String::from_utf8_lossy(&after_crash.stderr);
    assert!(after_crash.status.success(), "{err}");
    assert!(err.contains("at episode 1,"), "{err}");
    // A hand edit of config.toml is not a change the checkpoint knows of.
    std::fs::write(
        dir.join("config.toml"),
        now.replace("success_bonus = 0.5", "success_bonus = 0.7"),
    )
    .unwrap();
    let edited = train(&["--resume", "--episodes", "4"]);
    let err = String::from_utf8_lossy(&edited.stderr);
    assert!(
        !edited.status.success() && err.contains("--config"),
        "{err}"
    );
    for p in [&dir, &checkpoint_at_1] {
        std::fs::remove_dir_all(p).ok();
    }
    for f in [&cfg, &changes] {
        std::fs::remove_file(f).ok();
    }
}

#[test]
fn the_stance_stage_begins_by_the_curve_and_a_resume_keeps_it() {
    let stage = "\n[task.stance_stage]\nat_validation = 0.5\nwindow = 1\n";
    let (dir, cfg) = scratch_run("stage", &(tiny_a1_config(1) + stage));
    let d = dir.to_str().unwrap();
    train_one_episode(d, &cfg);
    let curve_path = dir.join("curve.csv");
    let column = |name: &str| -> Vec<String> {
        let text = std::fs::read_to_string(&curve_path).unwrap();
        let mut lines = text.lines();
        let at = lines
            .next()
            .unwrap()
            .split(',')
            .position(|h| h == name)
            .unwrap();
        lines
            .map(|l| l.split(',').nth(at).unwrap().to_string())
            .collect()
    };
    assert_eq!(column("stance_stage"), ["false"]);
    // The untrained policy stood up from none of the validation falls: written as all of them,
    // the one-episode window meets the criterion, and the next episode trains in the stage.
    let text = std::fs::read_to_string(&curve_path).unwrap();
    let header = text.lines().next().unwrap();
    let at = header
        .split(',')
        .position(|h| h == "validation_success")
        .unwrap();
    let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    let mut edited = row.clone();
    edited[at] = "1.0";
    std::fs::write(&curve_path, format!("{header}\n{}\n", edited.join(","))).unwrap();
    let resumed = getup(&["train", "--out", d, "--resume", "--episodes", "2"]);
    let err = String::from_utf8_lossy(&resumed.stderr);
    assert!(resumed.status.success(), "{err}");
    assert!(err.contains("the stance stage from episode 2"), "{err}");
    assert_eq!(column("stance_stage"), ["false", "true"]);
    assert!(column("reward/stance").len() == 2);
    // A resume stays in it, whatever the validation says since.
    let again = getup(&["train", "--out", d, "--resume", "--episodes", "3"]);
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(err.contains("the stance stage from episode 2"), "{err}");
    assert_eq!(column("stance_stage"), ["false", "true", "true"]);
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&cfg).ok();
}

/// A first episode of the run in `out` with the settings of `cfg`.
fn train_one_episode(out: &str, cfg: &Path) {
    getup_ok(&[
        "train",
        "--out",
        out,
        "--config",
        cfg.to_str().unwrap(),
        "--episodes",
        "1",
    ]);
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let target = to.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_dir(&path, &target);
        } else {
            std::fs::copy(&path, &target).unwrap();
        }
    }
}

#[test]
fn until_success_refuses_a_share_outside_0_1_and_a_run_without_validation_falls() {
    let out = getup(&[
        "train",
        "--robot",
        "a1",
        "--out",
        "/tmp/unused",
        "--until-success",
        "1.5",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("--until-success") && err.contains("(0, 1]"),
        "{err}"
    );
    let (dir, cfg) = scratch_run("until-success", "validation_falls = 0\n");
    let out = getup(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--episodes",
        "1",
        "--until-success",
        "0.9",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("validation_falls > 0"),
        "{err}"
    );
    assert!(
        !dir.join("curve.csv").exists(),
        "refused before any training"
    );
}

#[test]
fn a_run_started_from_a_saved_policy_stands_from_its_first_episode_and_keeps_its_actor() {
    // A1's committed policy fine-tuned in a tiny run: its first episode's test rollout and
    // validation falls are the policy's (a random actor stands from none), and within the
    // critics' hold the saved actor is the one it started from.
    let (dir, cfg) = scratch_run(
        "warm-start",
        r#"samples_per_episode = 200
validation_falls = 16
validation_confirm_falls = 0
[learner]
num_envs = 2
warmup_steps = 100
updates_per_step = 0.25
[sac]
batch_size = 32
replay_capacity = 5000
"#,
    );
    let d = dir.to_str().unwrap();
    let policy = concat!(env!("CARGO_MANIFEST_DIR"), "/../../results/a1/policy");
    let args = [
        "train",
        "--robot",
        "a1",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        d,
        "--episodes",
        "1",
        "--init-policy",
        policy,
    ];
    let out = getup(&args);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    assert!(
        log.contains("starting from the policy")
            && log.contains("10000 updates")
            && log.contains("(anchor 1)"),
        "{log}"
    );
    let curve = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    let (header, row) = curve.split_once('\n').unwrap();
    let value = |name: &str| {
        let at = header.split(',').position(|h| h == name).unwrap();
        row.trim().split(',').nth(at).unwrap().to_string()
    };
    assert!(value("updates").parse::<u64>().unwrap() > 0, "{curve}");
    assert_eq!(value("test_success"), "true", "{curve}");
    assert!(
        value("validation_success").parse::<f64>().unwrap() >= 0.75,
        "{curve}"
    );
    // The parameters, not the file's bytes (the order of its header's entries may differ).
    let saved = |dir: &Path| {
        getup_rl::Policy::load(dir, None)
            .unwrap()
            .actor_params()
            .to_vec()
    };
    assert!(
        saved(&dir.join("policy")) == saved(Path::new(policy)),
        "the held actor changed"
    );
    let config = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(
        config.contains("[warm_start]") && config.contains("results/a1/policy"),
        "{config}"
    );

    // config.toml names the policy by its absolute path. A resume with the same --init-policy
    // (a scheduler's retry of the same line) goes on; another policy is refused.
    let absolute = Path::new(policy).canonicalize().unwrap();
    assert!(config.contains(&*absolute.to_string_lossy()), "{config}");
    getup_ok(&[
        "train",
        "--out",
        d,
        "--resume",
        "--episodes",
        "2",
        "--init-policy",
        policy,
    ]);
    // So does a resume with a settings file that names the same policy another way (here
    // through `..`, as the run's own config file was written relative to its folder).
    let changes = dir.with_extension("same-start.toml");
    std::fs::write(
        &changes,
        format!("[warm_start]\npolicy = \"{policy}\"\n[task]\nsuccess_bonus = 0.5\n"),
    )
    .unwrap();
    getup_ok(&[
        "train",
        "--out",
        d,
        "--resume",
        "--episodes",
        "3",
        "--config",
        changes.to_str().unwrap(),
    ]);
    std::fs::remove_file(&changes).ok();
    let b1 = concat!(env!("CARGO_MANIFEST_DIR"), "/../../results/b1/policy");
    let other = getup(&[
        "train",
        "--out",
        d,
        "--resume",
        "--episodes",
        "4",
        "--init-policy",
        b1,
    ]);
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(
        !other.status.success() && err.contains("did not start from"),
        "{err}"
    );
    assert!(
        saved(&dir.join("policy")) == saved(Path::new(policy)),
        "still held at episode 3"
    );
    // A folder without a policy is named.
    let robot_folder = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/a1");
    let elsewhere = dir.with_extension("no-policy");
    let none = getup(&[
        "train",
        "--robot",
        "a1",
        "--out",
        elsewhere.to_str().unwrap(),
        "--episodes",
        "1",
        "--init-policy",
        robot_folder,
    ]);
    std::fs::remove_dir_all(&elsewhere).ok();
    let err = String::from_utf8_lossy(&none.stderr);
    assert!(
        !none.status.success() && err.contains("no policy there"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();

    // A run that observes its PD targets, where the policy did not: appended, weighted 0, so
    // the first episode still stands.
    let text = std::fs::read_to_string(&cfg).unwrap();
    std::fs::write(&cfg, format!("{text}[task]\nobserve_pd_targets = true\n")).unwrap();
    let out = getup(&args);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    assert!(log.contains("they are appended, weighted 0"), "{log}");
    let curve = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    let (header, row) = curve.split_once('\n').unwrap();
    let at = header.split(',').position(|h| h == "test_success").unwrap();
    assert_eq!(row.split(',').nth(at), Some("true"), "{curve}");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::write(&cfg, &text).unwrap();

    // A resume reads the anchor from the policy again: one changed since the start is refused.
    let copy = dir.with_extension("policy-copy");
    copy_dir(Path::new(policy), &copy);
    let copied = ["--init-policy", copy.to_str().unwrap()];
    getup_ok(&[&args[..args.len() - 2], &copied[..]].concat());
    let mut actor = std::fs::read(copy.join("actor.safetensors")).unwrap();
    let last = actor.len() - 1;
    actor[last] ^= 1;
    std::fs::write(copy.join("actor.safetensors"), actor).unwrap();
    let changed = getup(&["train", "--out", d, "--resume", "--episodes", "2"]);
    let err = String::from_utf8_lossy(&changed.stderr);
    assert!(
        !changed.status.success() && err.contains("has changed since"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&copy).ok();

    // A policy of another network is refused, naming its file and the field.
    std::fs::write(&cfg, text.replace("[sac]", "[sac]\nhidden = [32, 32]")).unwrap();
    let small = getup(&args);
    let err = String::from_utf8_lossy(&small.stderr);
    assert!(!small.status.success(), "{err}");
    assert!(
        err.contains("policy.json") && err.contains("sac.hidden is [256, 256]"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&cfg).ok();
}
