//! A policy carries its robot: training copies the robot folder into every policy folder, a
//! later edit of the robot is named and the policy keeps its own, and a policy evaluates with
//! its robot folder gone.

mod common;
use common::{getup, getup_ok};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn a_policy_evaluates_with_its_own_robot_after_the_robot_changed_or_went() {
    let root = std::env::temp_dir().join(format!("getup-policy-robot-{}", std::process::id()));
    std::fs::remove_dir_all(&root).ok();
    let robot = root.join("my_a1");
    std::fs::create_dir_all(&robot).unwrap();
    for f in ["a1.xml", "robot.toml"] {
        std::fs::copy(repo().join("robots/a1").join(f), robot.join(f)).unwrap();
    }
    let config = root.join("tiny.toml");
    std::fs::write(
        &config,
        format!(
            r#"robot = "{}"
init = "ksi"
seed = 0
samples_per_episode = 64
validation_falls = 0
validation_confirm_falls = 0
[learner]
num_envs = 2
warmup_steps = 32
updates_per_step = 0.05
[sac]
hidden = [16, 16]
batch_size = 16
replay_capacity = 2000
"#,
            robot.display()
        ),
    )
    .unwrap();
    let run = root.join("run");
    let (c, r) = (config.to_str().unwrap(), run.to_str().unwrap());
    getup_ok(&["train", "--config", c, "--out", r, "--episodes", "1"]);
    for folder in ["policy", "best"] {
        for f in ["a1.xml", "robot.toml"] {
            let copy = run.join(folder).join("robot").join(f);
            assert_eq!(
                std::fs::read(&copy).unwrap(),
                std::fs::read(robot.join(f)).unwrap(),
                "{}",
                copy.display()
            );
        }
    }
    let policy = run.join("policy");
    let p = policy.to_str().unwrap();
    let eval = |args: &[&str]| {
        let mut all = vec!["eval", "--policy", p, "--runs", "1"];
        all.extend_from_slice(args);
        getup(&all)
    };
    let unchanged = eval(&[]);
    assert!(unchanged.status.success());
    assert!(!String::from_utf8_lossy(&unchanged.stderr).contains("has changed"));

    // An edit after training: named, and the policy's own copy is used.
    let spec = std::fs::read_to_string(robot.join("robot.toml")).unwrap();
    std::fs::write(
        robot.join("robot.toml"),
        spec.replace("kp = 100.0", "kp = 60.0"),
    )
    .unwrap();
    std::fs::write(robot.join("notes.txt"), "added").unwrap();
    let changed = eval(&[]);
    let err = String::from_utf8_lossy(&changed.stderr);
    assert!(changed.status.success(), "{err}");
    assert!(
        err.contains("has changed since")
            && err.contains("robot.toml changed")
            && err.contains("notes.txt was added"),
        "{err}"
    );
    assert_eq!(
        String::from_utf8_lossy(&changed.stdout).lines().last(),
        String::from_utf8_lossy(&unchanged.stdout).lines().last(),
        "the same robot, the same result"
    );

    // The robot folder gone: the policy still evaluates, and exports.
    std::fs::remove_dir_all(&robot).unwrap();
    let gone = eval(&[]);
    assert!(
        gone.status.success(),
        "{}",
        String::from_utf8_lossy(&gone.stderr)
    );
    let out = root.join("exported");
    getup_ok(&["export", "--policy", p, "--out", out.to_str().unwrap()]);
    assert!(out.join("policy.onnx").is_file());
    std::fs::remove_dir_all(&root).ok();
}
