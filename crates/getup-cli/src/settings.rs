//! Settings files: a run's defaults, a `--config` file laid over them, a `[task]` or
//! `[randomize]` table read alone.

use crate::args::TrainArgs;
use crate::run_config;
use anyhow::{Context, Result, bail};
use getup_task::{InitMode, TaskConfig};
use std::path::Path;

/// What a robot trains with unless told otherwise: the recipe that made its kind stand (the
/// README's results), a shipped file of `configs/` laid over the code's defaults, and an init.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Recipe {
    /// Four or more feet: random falls beside the key postures, the failed-start replay and a
    /// success bonus (every quadruped's 60/60).
    Quadruped,
    /// Two feet: key postures, the replay, the bonus and the assist-force curriculum
    /// (Sigmaban's and Valkyrie's results).
    Humanoid,
}

impl Recipe {
    /// The recipe of the robot `name` (a bundled name or a folder): its kind as its `[reward]
    /// weights` names Table V's column, else by its number of feet (a biped whose feet are
    /// heel and toe bodies names its column).
    pub(crate) fn of(name: &str) -> Result<Recipe> {
        let robot = getup_sim::Robot::load(&getup_sim::find_robot(name)?)?;
        let named = [Recipe::Quadruped, Recipe::Humanoid]
            .into_iter()
            .find(|r| robot.spec.reward.column.as_deref() == Some(r.kind()));
        Ok(named.unwrap_or(if robot.spec.bodies.feet.len() <= 2 {
            Recipe::Humanoid
        } else {
            Recipe::Quadruped
        }))
    }

    /// The kind's name: its column of Table V (`robots/table-v.toml`).
    pub(crate) fn kind(self) -> &'static str {
        match self {
            Recipe::Quadruped => "quadruped",
            Recipe::Humanoid => "humanoid",
        }
    }

    pub(crate) fn init(self) -> InitMode {
        match self {
            Recipe::Quadruped => InitMode::KsiRsi,
            Recipe::Humanoid => InitMode::Ksi,
        }
    }

    /// The shipped file (built in, so an installed binary has it) and its name.
    pub(crate) fn file(self) -> (&'static str, &'static str) {
        match self {
            Recipe::Quadruped => (
                "configs/replay-bonus.toml",
                include_str!("../../../configs/replay-bonus.toml"),
            ),
            Recipe::Humanoid => (
                "configs/humanoid-assist.toml",
                include_str!("../../../configs/humanoid-assist.toml"),
            ),
        }
    }
}

/// The training settings `getup train --robot <robot>` uses without `--config`: the code's
/// defaults ([`code_defaults`]) with the robot's [`Recipe`] laid over them, then the robot
/// folder's [`ROBOT_TRAIN_FILE`] if it has one; `init` None takes the recipe's.
pub(crate) fn default_train_config(
    robot: &str,
    init: Option<InitMode>,
    seed: u64,
    fixed_entropy: bool,
) -> Result<run_config::TrainConfig> {
    let recipe = Recipe::of(robot)?;
    let init = init.unwrap_or(recipe.init());
    let (name, text) = recipe.file();
    let file: toml::Table = toml::from_str(text).with_context(|| format!("{name}: not TOML"))?;
    let mut merged = toml::Table::try_from(code_defaults(robot, init, seed, fixed_entropy))?;
    overlay(&mut merged, file);
    let kind: run_config::TrainConfig = toml::Value::Table(merged)
        .try_into()
        .with_context(|| format!("{name}: not a training config"))?;
    match robot_train_file(robot)? {
        Some(path) => robot_settings_over(kind, &path),
        None => Ok(kind),
    }
}

/// The file of a robot folder that holds what that robot trains with beyond its kind's recipe
/// (B1's stance needed more than A1's; a user's robot may ship one too).
pub(crate) use getup_task::policy_robot::ROBOT_TRAIN_FILE;

/// The [`ROBOT_TRAIN_FILE`] of the robot `name` (a bundled name or a folder), if it has one.
pub(crate) fn robot_train_file(name: &str) -> Result<Option<std::path::PathBuf>> {
    let file = getup_sim::find_robot_folder(name)?.join(ROBOT_TRAIN_FILE);
    Ok(file.is_file().then_some(file))
}

/// A robot's own training file laid over its kind's recipe. It holds task, learner and SAC
/// settings only: the robot, init and seed are the command line's, and a file that named them
/// would silently change what `--init` or `--seed` mean for that robot.
fn robot_settings_over(
    kind: run_config::TrainConfig,
    path: &Path,
) -> Result<run_config::TrainConfig> {
    let table = read_table(path)?;
    if let Some(key) = ["robot", "init", "seed"]
        .into_iter()
        .find(|key| table.contains_key(*key))
    {
        bail!(
            "{}: `{key}` is not a robot's training setting (it comes from the command line); \
             remove it",
            path.display()
        );
    }
    let cfg = table_over(kind, table, path)?;
    checked(cfg, &path.display().to_string())
}

/// `cfg` if its SAC and task settings pass their checks, else the error, naming `from`.
fn checked(cfg: run_config::TrainConfig, from: &str) -> Result<run_config::TrainConfig> {
    cfg.sac
        .check()
        .map_err(|e| anyhow::anyhow!("{from}: [sac] {e}"))?;
    cfg.task
        .check()
        .map_err(|e| anyhow::anyhow!("{from}: [task] {e}"))?;
    let hold = cfg.learner.hold_exploration;
    if !(0.0..=1.0).contains(&hold) {
        bail!("{from}: [learner] hold_exploration ({hold}) must lie in [0, 1]");
    }
    if let Some(warm) = &cfg.warm_start {
        let (anchor, floor) = (warm.anchor, warm.anchor_floor);
        if !(anchor >= 0.0 && anchor.is_finite()) {
            bail!("{from}: [warm_start] anchor ({anchor}) must be >= 0");
        }
        if !(0.0..=anchor).contains(&floor) {
            bail!("{from}: [warm_start] anchor_floor ({floor}) must lie in [0, anchor ({anchor})]");
        }
        if floor > 0.0 && warm.anchor_fade_updates == 0 {
            bail!(
                "{from}: [warm_start] anchor_floor ({floor}) is where a fade ends: set \
                 anchor_fade_updates too (0: the anchor stays at {anchor})"
            );
        }
    }
    Ok(cfg)
}

/// The settings as the code's `Default`s give them (no recipe): Table II and the paper's task,
/// with what getup adds that changes no result alone (validation falls, the motor model).
pub(crate) fn code_defaults(
    robot: &str,
    init: InitMode,
    seed: u64,
    fixed_entropy: bool,
) -> run_config::TrainConfig {
    run_config::TrainConfig {
        robot: robot.to_string(),
        init,
        seed,
        samples_per_episode: 5000,
        checkpoint_every: 5,
        validation_falls: 8,
        validation_confirm_falls: 24,
        validation_postures: false,
        task: TaskConfig::default(),
        learner: getup_rl::LearnerConfig::default(),
        sac: if fixed_entropy {
            getup_rl::SacConfig::authors_fixed_entropy()
        } else {
            getup_rl::SacConfig::default()
        },
        warm_start: None,
    }
}

pub(crate) fn train_config(args: &TrainArgs) -> Result<run_config::TrainConfig> {
    // What the command line names wins over the file, and the file over the defaults, which
    // are the recipe of the robot in effect (a file naming a humanoid trains as one).
    let file = args.config.as_deref().map(read_table).transpose()?;
    let robot = match (
        &args.start.robot,
        file.as_ref().and_then(|t| t.get("robot")),
    ) {
        (Some(robot), _) => robot.clone(),
        (None, Some(toml::Value::String(robot))) => robot.clone(),
        _ => crate::args::DEFAULT_ROBOT.to_string(),
    };
    let (init, seed) = (args.start.init.clone(), args.start.seed());
    let defaults = if args.no_recipe {
        code_defaults(
            &robot,
            init.clone().unwrap_or(InitMode::Ksi),
            seed,
            args.fixed_entropy,
        )
    } else {
        default_train_config(&robot, init.clone(), seed, args.fixed_entropy)?
    };
    let mut cfg = match (&args.config, file) {
        (Some(path), Some(file)) => table_over(defaults, file, path)?,
        _ => defaults,
    };
    cfg.robot = robot;
    if let Some(init) = init {
        cfg.init = init;
    }
    if let Some(seed) = args.start.seed {
        cfg.seed = seed;
    }
    if let Some(n) = args.num_envs {
        cfg.learner.num_envs = n;
    }
    if let Some(n) = args.samples_per_episode {
        cfg.samples_per_episode = n;
    }
    if let Some(u) = args.updates_per_step {
        cfg.learner.updates_per_step = u;
    }
    if let Some(policy) = &args.init_policy {
        // What else the file set stays; the policy is the command line's.
        let warm = match cfg.warm_start.take() {
            Some(file) => run_config::WarmStart {
                policy: policy.clone(),
                ..file
            },
            None => run_config::WarmStart::from(policy.clone()),
        };
        cfg.warm_start = Some(warm);
    }
    // Checked before the run folder's config.toml is written: a refused (removed) setting is
    // not written, so a later --resume would otherwise run without it, unwarned.
    let from = args
        .config
        .as_ref()
        .map_or("the defaults".into(), |p| p.display().to_string());
    checked(cfg, &from)
}

/// The settings of the TOML file at `path` laid over `defaults`: a file needs to name only what
/// it changes (`train --config` and `experiment --config` both read files this way).
pub(crate) fn config_over(
    defaults: run_config::TrainConfig,
    path: &Path,
) -> Result<run_config::TrainConfig> {
    table_over(defaults, read_table(path)?, path)
}

fn read_table(path: &Path) -> Result<toml::Table> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("{}: not TOML", path.display()))
}

/// `file` (read from `path`) laid over `defaults`.
fn table_over(
    defaults: run_config::TrainConfig,
    file: toml::Table,
    path: &Path,
) -> Result<run_config::TrainConfig> {
    let mut merged = toml::Table::try_from(&defaults)?;
    overlay(&mut merged, file);
    toml::Value::Table(merged)
        .try_into()
        .with_context(|| format!("{}: not a training config", path.display()))
}

/// Writes `over` onto `base`, table by table. A table with a `mode` key (a tagged choice such as
/// `[sac.entropy]`) replaces the default whole, so no field of the other mode is left behind.
fn overlay(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) if !o.contains_key("mode") => {
                overlay(b, o)
            }
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}

/// The `[randomize]` (or `[task.randomize]`) table of a TOML file.
pub(crate) fn read_randomize(path: &Path) -> Result<getup_task::randomize::Randomize> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let table: toml::Table =
        toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let value = table
        .get("randomize")
        .or_else(|| table.get("task").and_then(|t| t.get("randomize")))
        .with_context(|| format!("{}: no [randomize] table", path.display()))?;
    let r: getup_task::randomize::Randomize = value
        .clone()
        .try_into()
        .with_context(|| format!("{}: [randomize]", path.display()))?;
    r.check()
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(r)
}

/// A task config from a TOML file: a whole run config (its [task] table is used) or the table alone.
pub(crate) fn read_task_config(path: &std::path::Path) -> Result<TaskConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let value: toml::Table =
        toml::from_str(&text).with_context(|| format!("{}: not TOML", path.display()))?;
    let table = match value.get("task") {
        Some(toml::Value::Table(t)) => t.clone(),
        _ => value,
    };
    table
        .try_into()
        .with_context(|| format!("{}: not a task config", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_configs_are_valid_training_settings() {
        let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        for entry in std::fs::read_dir(&configs).unwrap() {
            let file = entry.unwrap().path();
            let defaults = code_defaults("b1", InitMode::KsiRsi, 0, false);
            let cfg = config_over(defaults, &file).unwrap();
            cfg.sac.check().unwrap();
            cfg.task.check().unwrap();
            // The run's settings hold the file's.
            fn holds(run: &toml::Value, given: &toml::Value, at: &str) {
                match given.as_table() {
                    Some(table) => {
                        for (key, value) in table {
                            holds(&run[key.as_str()], value, &format!("{at}.{key}"));
                        }
                    }
                    None => assert_eq!(run, given, "{at}"),
                }
            }
            let run: toml::Value = toml::from_str(&toml::to_string(&cfg).unwrap()).unwrap();
            let given: toml::Value =
                toml::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
            holds(&run, &given, &file.display().to_string());
        }
    }
}

#[cfg(test)]
mod recipe_tests {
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
}
