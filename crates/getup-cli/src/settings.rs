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

/// `cfg` if its SAC, task and learner settings pass their checks, else the error, naming `from`.
fn checked(cfg: run_config::TrainConfig, from: &str) -> Result<run_config::TrainConfig> {
    cfg.sac
        .check()
        .map_err(|e| anyhow::anyhow!("{from}: [sac] {e}"))?;
    cfg.task
        .check()
        .map_err(|e| anyhow::anyhow!("{from}: [task] {e}"))?;
    cfg.learner
        .check()
        .map_err(|e| anyhow::anyhow!("{from}: [learner] {e}"))?;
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
mod recipe_tests;
