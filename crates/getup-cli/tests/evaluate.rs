//! `getup eval`, `robustness` and `analyze` on the committed A1 policy: deterministic results and
//! the files each command promises.

mod common;
use common::{getup, getup_ok};
use std::path::PathBuf;

const POLICY: &str = "results/a1-ksi/policy";

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("getup-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

#[test]
fn eval_is_deterministic_for_its_seeded_starts() {
    let dir = temp("eval");
    std::fs::create_dir_all(&dir).unwrap();
    let run = |name: &str| {
        let json = dir.join(name);
        getup_ok(&[
            "eval",
            "--policy",
            POLICY,
            "--runs",
            "2",
            "--ruggedness",
            "0.3",
            "--json",
            json.to_str().unwrap(),
        ]);
        std::fs::read_to_string(json).unwrap()
    };
    let (a, b) = (run("a.json"), run("b.json"));
    assert_eq!(a, b);
    let v: serde_json::Value = serde_json::from_str(&a).unwrap();
    assert_eq!(v["runs"], 2);
    assert_eq!(v["conditions"]["ruggedness"], 0.3);
}

#[test]
fn robustness_sweep_writes_csv_json_and_plot() {
    let dir = temp("robustness");
    let text = getup_ok(&[
        "robustness",
        "--policy",
        POLICY,
        "--sweep",
        "friction",
        "--values",
        "0.3",
        "1.0",
        "--runs",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(text.contains("Friction"), "{text}");
    let csv = std::fs::read_to_string(dir.join("friction.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(csv.lines().nth(1).unwrap().starts_with("a1,0.3,"), "{csv}");
    assert!(dir.join("friction.png").is_file() && dir.join("friction.json").is_file());
    // A push sweep also reports how often a standing robot fell.
    let text = getup_ok(&[
        "robustness",
        "--policy",
        POLICY,
        "--sweep",
        "push",
        "--values",
        "1.0",
        "--runs",
        "1",
        "--init",
        "posture:standing",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(text.contains("fell after the push"), "{text}");
}

/// Fig. 10 draws a line per robot: policies of two robots give each its own rows and line.
#[test]
fn robustness_sweep_of_two_robots_keeps_them_apart() {
    let dir = temp("robustness-robots");
    let text = getup_ok(&[
        "robustness",
        "--policy",
        POLICY,
        "results/spotmicro/policy",
        "--sweep",
        "friction",
        "--values",
        "0.5",
        "--runs",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        text.contains("a1 Friction") && text.contains("spotmicro Friction"),
        "{text}"
    );
    let csv = std::fs::read_to_string(dir.join("friction.csv")).unwrap();
    let robots: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(robots, ["a1", "spotmicro"], "{csv}");
    assert!(dir.join("friction.png").is_file());
}

#[test]
fn analyze_writes_contacts_phases_and_feasibility() {
    let dir = temp("analyze");
    let text = getup_ok(&[
        "analyze",
        "--policy",
        POLICY,
        "--runs",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    for f in [
        "contacts.png",
        "phases.png",
        "feasibility.png",
        "feasibility.md",
        "feasibility.csv",
        "trace.csv",
        "analysis.json",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    // 10 s at 25 Hz, one row per policy step.
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    assert_eq!(trace.lines().count(), 251);
    for kind in ["hip_joint", "thigh_joint", "calf_joint"] {
        assert!(text.contains(&format!("| {kind} |")), "{text}");
    }
    // Limits come from the robot spec: 33.5 N m, 21 rad/s, 703.5 W.
    let md = std::fs::read_to_string(dir.join("feasibility.md")).unwrap();
    assert!(
        md.contains("| 33.5 |") && md.contains("| 21.0 |") && md.contains("| 704 |"),
        "{md}"
    );
    // Each run's per-joint peaks are in analysis.json, and the table's thigh mean is their mean.
    let analysis: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("analysis.json")).unwrap()).unwrap();
    // The feasibility table leaves out runs that went unstable; so does this.
    let runs: Vec<&serde_json::Value> = analysis["runs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["unstable"] == false)
        .collect();
    assert!(!runs.is_empty());
    let thigh_peaks: Vec<f64> = runs
        .iter()
        .map(|r| {
            let v: Vec<f64> = r["peak_velocity"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            assert_eq!(v.len(), 12);
            // Each peak came within the 10 s episode.
            let times = r["peak_velocity_time"].as_array().unwrap();
            assert_eq!(times.len(), 12);
            assert!(
                times
                    .iter()
                    .all(|t| (0.0..=10.0).contains(&t.as_f64().unwrap())),
                "{times:?}"
            );
            assert_eq!(r["peak_velocity_load_driven"].as_array().unwrap().len(), 12);
            // FR, FL, RR, RL: the thigh is the second joint of each leg.
            [1, 4, 7, 10].iter().map(|&k| v[k]).fold(0.0, f64::max)
        })
        .collect();
    let thigh_row = |table: &str| {
        analysis[table]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["joint"] == "thigh_joint")
            .unwrap()
            .clone()
    };
    let thigh = thigh_row("feasibility");
    let mean = thigh_peaks.iter().sum::<f64>() / thigh_peaks.len() as f64;
    assert!(mean > 1.0, "a get-up moves its thighs: {thigh_peaks:?}");
    assert!(
        (thigh["velocity_mean"].as_f64().unwrap() - mean).abs() < 1e-9,
        "{thigh} against {thigh_peaks:?}"
    );
    // The phase table's thigh row counts the runs whose fastest thigh passed 21 rad/s, and of
    // those the load-driven ones, from the same per-run flags.
    let (mut past, mut past_load) = (0, 0);
    for r in &runs {
        let v = &r["peak_velocity"];
        let fastest = [1, 4, 7, 10]
            .into_iter()
            .max_by(|&a, &b| v[a].as_f64().unwrap().total_cmp(&v[b].as_f64().unwrap()))
            .unwrap();
        if v[fastest].as_f64().unwrap() > 21.0 {
            past += 1;
            past_load += usize::from(r["peak_velocity_load_driven"][fastest] == true);
        }
    }
    let row = thigh_row("velocity_peak_phases");
    assert_eq!(row["past_limit"], past, "{row}");
    assert_eq!(row["past_limit_load_driven"], past_load, "{row}");
    assert!(md.contains("| past the limit (load-driven) |"), "{md}");
}

#[test]
fn plot_draws_validation_success_and_names_curves_without_it() {
    let dir = temp("plot");
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("v.png");
    // A committed curve with validation falls, and one from before them.
    let with = "results/a1-e2e/curve-validation-25min.csv";
    let without = "results/a1-e2e/curve-fused-30min.csv";
    let args = |curve: &str| {
        vec![
            "plot".to_string(),
            "--curves".into(),
            curve.into(),
            "--y".into(),
            "validation_success".into(),
            "--x".into(),
            "episodes".into(),
            "--out".into(),
            png.to_str().unwrap().into(),
        ]
    };
    let run = |a: Vec<String>| getup(&a.iter().map(String::as_str).collect::<Vec<_>>());
    getup_ok(&args(with).iter().map(String::as_str).collect::<Vec<_>>());
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    let out = run(args(without));
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("curve-fused-30min.csv") && err.contains("validation_success"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn eval_from_key_postures_sums_up_each_start() {
    let text = getup_ok(&["eval", "--policy", POLICY, "--init", "ksi", "--runs", "8"]);
    let by_start = text
        .lines()
        .find_map(|l| l.strip_prefix("by start: "))
        .unwrap_or_else(|| panic!("no `by start` line:\n{text}"));
    let mut runs = 0;
    for cell in by_start.split(", ") {
        let (start, count) = cell.rsplit_once(' ').unwrap();
        let (stood, n) = count.split_once('/').unwrap();
        let (stood, n): (usize, usize) = (stood.parse().unwrap(), n.parse().unwrap());
        // The per-run lines of that start say the same.
        let lines: Vec<&str> = text
            .lines()
            .filter(|l| l.split_whitespace().nth(3) == Some(start))
            .collect();
        assert_eq!(lines.len(), n, "{start}:\n{text}");
        let stands = lines
            .iter()
            .filter(|l| l.contains("STANDS") || l.contains("stands*"))
            .count();
        assert_eq!(stands, stood, "{start}:\n{text}");
        runs += n;
    }
    assert_eq!(runs, 8, "{text}");
}

/// The policies the README reports, evaluated as a user would: a change of task defaults (the
/// motor model, say) must not silently change what they do. Their headers record every task
/// setting they were trained with.
#[test]
fn committed_policies_still_stand_from_seeded_falls() {
    for (policy, runs, at_least) in [
        ("results/a1-replay-bonus/policy", 6, 5),
        ("results/b1/policy", 4, 3),
        // The first humanoid that stands (60/60 over eval's 60 falls), and Sigmaban with its
        // voltage-driven servos (59/60).
        ("results/sigmaban/assist-policy", 6, 5),
        ("results/sigmaban/voltage-policy", 6, 5),
        // A robot nobody bundled (docs/robots.md's worked example), from its policy's own copy.
        ("results/go1/policy", 4, 3),
        // Valkyrie's first standing policy, 60/60 over eval's 60 falls (not on both feet).
        ("results/valkyrie/still-hold-seed1/policy", 4, 2),
    ] {
        let text = getup_ok(&["eval", "--policy", policy, "--runs", &runs.to_string()]);
        assert!(
            summary_count(&text, "success rate") >= at_least,
            "{policy}\n{text}"
        );
    }
}

/// The policies the README reports as standing on all feet: the stance test (every foot down,
/// near the standing posture, still) must keep passing on a few seeded falls.
#[test]
fn committed_stance_policies_still_stand_on_all_feet() {
    for (policy, runs, at_least) in [
        ("results/a1/policy", 6, 5),
        ("results/spotmicro/voltage-run/best", 6, 5),
        ("results/jueying_pro/policy", 4, 3),
        ("results/b1/policy", 4, 3),
        // The first humanoid on the stance test (60/60 over eval's 60 falls).
        ("results/sigmaban/policy", 6, 5),
        // Valkyrie after the hold exploration (60/60 and 60/60 on both feet).
        ("results/valkyrie/policy", 4, 3),
    ] {
        let text = getup_ok(&["eval", "--policy", policy, "--runs", &runs.to_string()]);
        assert!(
            summary_count(&text, "success rate") >= at_least,
            "{policy}\n{text}"
        );
        assert!(
            summary_count(&text, "on all feet") >= at_least,
            "{policy}\n{text}"
        );
        // A1's policy peaks 4 rad/s under its thighs' 21 (`getup analyze`): every run stays
        // inside the velocity limits, and the count can never pass the runs on all feet.
        let within = summary_count(&text, "on all feet and within them");
        assert!(within <= summary_count(&text, "on all feet"), "{text}");
        if policy == "results/a1/policy" {
            assert_eq!(summary_count(&text, "velocity limits"), runs, "{text}");
            assert!(within >= at_least, "{text}");
        }
    }
}

/// N of eval's `<label> N/M` summary line.
fn summary_count(text: &str, label: &str) -> usize {
    let line = text
        .lines()
        .find(|l| l.contains(label))
        .unwrap_or_else(|| panic!("no `{label}` line\n{text}"));
    line.split(label)
        .nth(1)
        .and_then(|r| r.trim_start().split('/').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{line}"))
}
