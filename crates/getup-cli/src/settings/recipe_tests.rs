//! The robot kinds' recipes and the files laid over them, as `getup train` reads them.

use super::*;

#[test]
fn the_recipe_follows_the_kind_the_spec_names_before_its_count_of_feet() {
    let a1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/a1");
    let dir = std::env::temp_dir().join(format!("getup-recipe-kind-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(a1.join("a1.xml"), dir.join("a1.xml")).unwrap();
    let spec = std::fs::read_to_string(a1.join("robot.toml")).unwrap();
    let folder = dir.to_str().unwrap();
    std::fs::write(dir.join("robot.toml"), &spec).unwrap();
    assert_eq!(Recipe::of(folder).unwrap(), Recipe::Quadruped);
    // Four feet, but the spec names the humanoid column of Table V (a biped with heel and
    // toe bodies would).
    let humanoid = spec.replace("weights = \"quadruped\"", "weights = \"humanoid\"");
    assert_ne!(humanoid, spec);
    std::fs::write(dir.join("robot.toml"), humanoid).unwrap();
    assert_eq!(Recipe::of(folder).unwrap(), Recipe::Humanoid);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn each_robot_kind_trains_with_its_recipe_unless_told_otherwise() {
    let a1 = default_train_config("a1", None, 3, false).unwrap();
    assert_eq!(a1.init, InitMode::KsiRsi);
    assert_eq!(
        (a1.task.failed_start_replay, a1.task.success_bonus),
        (0.25, 1.0)
    );
    assert!(!a1.task.assist.is_on());
    let sigmaban = default_train_config("sigmaban", None, 3, false).unwrap();
    assert_eq!(sigmaban.init, InitMode::Ksi);
    assert!(sigmaban.task.assist.is_on() && sigmaban.validation_postures);
    use getup_task::SuccessTest;
    assert_eq!(sigmaban.task.success_bonus_test, SuccessTest::Posture);
    assert_eq!(a1.task.success_bonus_test, SuccessTest::Stance);
    assert_eq!(
        (
            sigmaban.task.stand_still_reward,
            sigmaban.task.success_hold_seconds
        ),
        (0.5, 3.0)
    );
    assert_eq!(
        (a1.task.stand_still_reward, a1.task.success_hold_seconds),
        (0.0, 0.0)
    );
    assert_eq!(sigmaban.seed, 3);
    // An init given on the command line wins over the recipe's.
    let rsi = default_train_config("a1", Some(InitMode::Rsi), 0, false).unwrap();
    assert_eq!(rsi.init, InitMode::Rsi);
    // configs/paper.toml over any recipe is the paper's task: no replay, bonus or assist.
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/paper.toml");
    for robot in ["a1", "valkyrie"] {
        let cfg =
            config_over(default_train_config(robot, None, 0, false).unwrap(), &paper).unwrap();
        assert_eq!(cfg.task.failed_start_replay, 0.0, "{robot}");
        assert_eq!(cfg.task.success_bonus, 0.0, "{robot}");
        assert!(!cfg.task.assist.is_on(), "{robot}");
    }
}

/// The settings a committed policy was trained with, as today's code reads them.
fn committed_run_config(run: &str) -> toml::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../results")
        .join(run);
    let text = std::fs::read_to_string(path.join("config.toml")).unwrap();
    let cfg: run_config::TrainConfig = toml::from_str(&text).unwrap();
    toml::Value::try_from(cfg).unwrap()
}

#[test]
fn quadrupeds_train_without_a_config_as_their_committed_policies_did() {
    // Same seed and settings, same run: `getup train --robot b1 --seed 2` is the run that made
    // results/b1/policy, its robot folder's train.toml laid over the quadrupeds' recipe.
    let b1 = default_train_config("b1", None, 2, false).unwrap();
    assert_eq!(
        toml::Value::try_from(&b1).unwrap(),
        committed_run_config("b1/pd-targets-seed2")
    );
    assert!(b1.task.observe_pd_targets && b1.task.stance_stage.at_validation == 0.9);
    let a1 = default_train_config("a1", None, 0, false).unwrap();
    assert_eq!(
        toml::Value::try_from(&a1).unwrap(),
        committed_run_config("a1")
    );
    // A1's train.toml holds the hold exploration alone: B1's settings are not every
    // quadruped's, and the hold is not yet the others'.
    assert!(!a1.task.observe_pd_targets && a1.task.feet_down_reward == 0.0);
    assert_eq!(a1.learner.hold_exploration, 0.25);
    assert_eq!(b1.learner.hold_exploration, 0.0);
    let jueying = default_train_config("jueying_pro", None, 0, false).unwrap();
    assert_eq!(
        toml::Value::try_from(&jueying).unwrap(),
        committed_run_config("jueying_pro/stance-run")
    );
}

/// A copy of the bundled A1 folder with `train` as its train.toml.
fn robot_with_train_file(name: &str, train: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir()
        .join(format!("getup-robot-train-{}", std::process::id()))
        .join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let a1 = getup_sim::find_robot("a1").unwrap();
    for file in ["robot.toml", "a1.xml"] {
        std::fs::copy(a1.join(file), dir.join(file)).unwrap();
    }
    std::fs::write(dir.join(ROBOT_TRAIN_FILE), train).unwrap();
    dir
}

#[test]
fn a_robot_folders_train_file_is_laid_over_its_kinds_recipe_and_checked() {
    let dir = robot_with_train_file("good", "[task]\nfeet_down_reward = 0.25\n");
    let cfg = default_train_config(dir.to_str().unwrap(), None, 7, false).unwrap();
    assert_eq!(cfg.task.feet_down_reward, 0.25);
    // The rest is the quadrupeds' recipe, and the command line's seed and init stand.
    assert_eq!(
        (cfg.task.failed_start_replay, cfg.seed, cfg.init),
        (0.25, 7, InitMode::KsiRsi)
    );
    // --no-recipe trains on the code's defaults: no recipe, no robot file.
    let plain = train_with(&["--robot", dir.to_str().unwrap(), "--no-recipe"], "");
    assert_eq!(plain.task.feet_down_reward, 0.0);
    // A --config file wins over the robot's file.
    let over = train_with(
        &["--robot", dir.to_str().unwrap()],
        "[task]\nfeet_down_reward = 0.5\n",
    );
    assert_eq!(over.task.feet_down_reward, 0.5);
    for (name, text, says) in [
        ("typo", "[task]\nfeet_down_rewrd = 0.5\n", "feet_down_rewrd"),
        (
            "seed",
            "seed = 3\n",
            "`seed` is not a robot's training setting",
        ),
        (
            "bad",
            "[task]\nfeet_down_reward = -1.0\n",
            "feet_down_reward",
        ),
    ] {
        let dir = robot_with_train_file(name, text);
        let err = format!(
            "{:#}",
            default_train_config(dir.to_str().unwrap(), None, 0, false).unwrap_err()
        );
        assert!(
            err.contains(ROBOT_TRAIN_FILE) && err.contains(says),
            "{name}: {err}"
        );
    }
}

/// A `getup train` command line.
#[derive(clap::Parser)]
struct Line {
    #[command(flatten)]
    train: TrainArgs,
}

/// `getup train` with these arguments after `train`, and a --config file of `text`.
fn train_with(args: &[&str], text: &str) -> run_config::TrainConfig {
    try_train_with(args, text).unwrap()
}

fn try_train_with(args: &[&str], text: &str) -> Result<run_config::TrainConfig> {
    // A file of its own per call: tests of one binary run in parallel in one process.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!("getup-settings-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("config-{call}.toml"));
    std::fs::write(&file, text).unwrap();
    let mut line = vec![
        "train",
        "--out",
        "unused",
        "--config",
        file.to_str().unwrap(),
    ];
    line.extend_from_slice(args);
    let line = <Line as clap::Parser>::try_parse_from(line).unwrap();
    let cfg = train_config(&line.train);
    std::fs::remove_file(&file).unwrap();
    cfg
}

#[test]
fn a_warm_starts_anchor_floor_above_its_anchor_is_refused() {
    let warm = "[warm_start]\npolicy = \"results/a1/policy\"\nanchor = 0.5\n";
    let ok = train_with(
        &[],
        &format!("{warm}anchor_fade_updates = 100\nanchor_floor = 0.2\n"),
    );
    assert_eq!(ok.warm_start.unwrap().anchor_floor, 0.2);
    let err = try_train_with(&[], &format!("{warm}anchor_floor = 0.8\n")).unwrap_err();
    assert!(
        err.to_string()
            .contains("[warm_start] anchor_floor (0.8) must lie in [0, anchor (0.5)]"),
        "{err}"
    );
    // A floor no fade reaches would be ignored: refused.
    let err = try_train_with(&[], &format!("{warm}anchor_floor = 0.2\n")).unwrap_err();
    assert!(
        err.to_string().contains("set anchor_fade_updates too"),
        "{err}"
    );
}

#[test]
fn a_hold_exploration_share_outside_0_to_1_is_refused() {
    let ok = train_with(&[], "[learner]\nhold_exploration = 1.0\n");
    assert_eq!(ok.learner.hold_exploration, 1.0);
    let err = try_train_with(&[], "[learner]\nhold_exploration = 1.5\n").unwrap_err();
    assert!(
        err.to_string()
            .contains("[learner] hold_exploration (1.5) must lie in [0, 1]"),
        "{err}"
    );
}

#[test]
fn the_command_line_wins_over_the_config_file_and_the_file_over_the_recipe() {
    let run = "robot = \"b1\"\nseed = 0\ninit = \"rsi\"\n";
    // A run's config.toml reused with another seed trains that seed, its robot and init kept.
    let reused = train_with(&["--seed", "2"], run);
    assert_eq!((reused.robot.as_str(), reused.seed), ("b1", 2));
    assert_eq!(reused.init, InitMode::Rsi);
    let flags = train_with(&["--robot", "a1", "--init", "ksi", "--seed", "5"], run);
    assert_eq!((flags.robot.as_str(), flags.seed), ("a1", 5));
    assert_eq!(flags.init, InitMode::Ksi);
    // The file's robot picks the recipe: a file naming a humanoid trains as one.
    let humanoid = train_with(&[], "robot = \"sigmaban\"\nseed = 4\n");
    assert_eq!((humanoid.robot.as_str(), humanoid.seed), ("sigmaban", 4));
    assert!(humanoid.task.assist.is_on());
    assert_eq!(humanoid.init, InitMode::Ksi);
    // Named nowhere: A1, seed 0, its recipe.
    let plain = train_with(&[], "[task]\nsuccess_bonus = 2.0\n");
    assert_eq!((plain.robot.as_str(), plain.seed), ("a1", 0));
    assert_eq!(plain.init, InitMode::KsiRsi);
    assert_eq!(plain.task.success_bonus, 2.0);
}

#[test]
fn the_flags_a_resume_does_not_take_are_named() {
    let given = |args: &[&str]| {
        let mut line = vec!["train", "--out", "unused", "--resume"];
        line.extend_from_slice(args);
        <Line as clap::Parser>::try_parse_from(line)
            .unwrap()
            .train
            .start
            .given()
    };
    assert!(given(&[]).is_empty());
    assert_eq!(given(&["--seed", "2"]), ["--seed"]);
    assert_eq!(
        given(&["--init", "rsi", "--robot", "b1"]),
        ["--robot", "--init"]
    );
}
