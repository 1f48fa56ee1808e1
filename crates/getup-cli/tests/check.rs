//! `getup check`: a bundled robot passes; broken copies fail with the check named and a fix.

mod common;
use common::getup;
use std::path::{Path, PathBuf};

/// A copy of the A1 folder.
fn copy_a1(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("getup-check-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    let a1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/a1");
    for f in ["a1.xml", "robot.toml"] {
        std::fs::copy(a1.join(f), dir.join(f)).unwrap();
    }
    dir
}

/// A copy of the A1 folder with `edit` applied to its robot.toml.
fn broken_a1(name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let dir = copy_a1(name);
    let spec = std::fs::read_to_string(dir.join("robot.toml")).unwrap();
    let edited = edit(spec.clone());
    assert_ne!(edited, spec, "the edit changed nothing");
    std::fs::write(dir.join("robot.toml"), edited).unwrap();
    dir
}

/// (exit success, stdout, stderr)
fn check(robot: &str) -> (bool, String, String) {
    let out = getup(&["check", "--robot", robot]);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_bundled_robot_passes() {
    let (ok, out, err) = check("a1");
    assert!(ok, "{out}{err}");
    assert!(out.contains("all 15 checks passed"), "{out}");
    assert!(
        out.contains("trains as a quadruped without --config: --init ksi+rsi"),
        "{out}"
    );
    assert!(!out.contains("FAIL"));
}

/// (name, the edit of robot.toml, the failing line, a word of its fix)
type BrokenCase = (
    &'static str,
    fn(String) -> String,
    &'static str,
    &'static str,
);

#[test]
fn broken_robots_fail_with_the_check_named_and_a_fix() {
    let cases: [BrokenCase; 3] = [
        (
            "mass",
            |s| s.replace("reference_mass = 12.0", "reference_mass = 30.0"),
            "FAIL  mass",
            "reference_mass",
        ),
        (
            "falls",
            |s| {
                s.replace(
                    "name = \"sitting\"\nroll = 0.0",
                    "name = \"sitting\"\nroll = 0.8",
                )
            },
            "FAIL  `sitting` rests",
            "not a resting pose",
        ),
        (
            "foot",
            // The calf as a foot, so no longer an upper-body segment (a foot there is refused
            // at load).
            |s| {
                s.replace("feet = [\"FR_foot\",", "feet = [\"FR_calf\",")
                    .replace("\"FR_calf\", \"FL_calf\"", "\"FL_calf\"")
            },
            "FR_foot touches the ground and is not listed in [bodies] feet",
            "list that body under [bodies] feet",
        ),
    ];
    for (name, edit, failure, fix) in cases {
        let dir = broken_a1(name, edit);
        let (ok, out, err) = check(dir.to_str().unwrap());
        assert!(!ok, "{name}: passed\n{out}");
        assert!(out.contains(failure), "{name}: {out}");
        assert!(
            err.contains(fix) && err.contains("checks failed"),
            "{name}: {err}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}

/// `getup import`: a URDF becomes a folder whose standing height is measured and which every
/// check passes; a second import into it is refused; bad `--stand` values are named.
#[test]
fn import_writes_a_folder_that_check_passes() {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../getup-sim/tests/fixtures/quad.urdf");
    let dir = std::env::temp_dir().join(format!("getup-import-cli-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let (urdf, out) = (urdf.to_str().unwrap(), dir.to_str().unwrap());
    // One angle per joint, in the URDF's order (hip, thigh, calf per leg).
    let stand = "0,0.8,-1.6,0,0.8,-1.6,0,0.8,-1.6,0,0.8,-1.6";
    let run = getup(&["import", "--urdf", urdf, "--out", out, "--stand", stand]);
    let text = String::from_utf8_lossy(&run.stdout).into_owned();
    assert!(
        run.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(
        text.contains("feet FR_foot, FL_foot, RR_foot, RL_foot"),
        "{text}"
    );
    assert!(text.contains("settled after 5 s"), "{text}");
    assert!(text.contains("PD gains: placeholders"), "{text}");
    let spec = std::fs::read_to_string(dir.join("robot.toml")).unwrap();
    assert!(
        spec.contains("measured after holding the standing targets"),
        "{spec}"
    );
    assert!(spec.contains("REVIEW"), "{spec}");
    let (ok, report, err) = check(out);
    assert!(ok, "{report}{err}");

    let again = getup(&["import", "--urdf", urdf, "--out", out]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("already exists"));
    let bad = getup(&[
        "import",
        "--urdf",
        urdf,
        "--out",
        "/tmp/unused",
        "--stand",
        "0,1",
    ]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        !bad.status.success() && err.contains("2 angles") && err.contains("12 revolute"),
        "{err}"
    );
}

/// docs/robots.md's worked example, a robot nobody bundled, passes every check.
#[test]
fn the_worked_example_go1_passes() {
    let go1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/robots/go1");
    let (ok, out, err) = check(go1.to_str().unwrap());
    assert!(ok, "{out}{err}");
    assert!(out.contains("all 15 checks passed"), "{out}");
}

#[test]
fn a_robots_training_settings_are_checked_with_it() {
    let dir = copy_a1("train");
    std::fs::write(dir.join("train.toml"), "[task]\nfeet_down_reward = 0.25\n").unwrap();
    let (ok, out, err) = check(dir.to_str().unwrap());
    assert!(ok, "{out}{err}");
    assert!(out.contains("train.toml: valid training settings"), "{out}");
    std::fs::write(dir.join("train.toml"), "[task]\nfeet_down_rewad = 0.25\n").unwrap();
    let (ok, out, err) = check(dir.to_str().unwrap());
    assert!(!ok, "a misspelt setting passed\n{out}");
    assert!(
        err.contains("train.toml") && err.contains("feet_down_rewad"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
