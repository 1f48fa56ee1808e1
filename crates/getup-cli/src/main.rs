//! `getup`: learn, watch and measure fall recovery for legged robots.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use getup_rl::Env;
use getup_sim::{Robot, find_robot, list_robots};
use getup_task::{FallRecovery, InitMode, TaskConfig, observation_size};
use std::path::{Path, PathBuf};
use std::sync::Arc;

// See the workspace Cargo.toml: burn's per-operation buffers page-fault under glibc's malloc.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod analyze;
mod bench;
mod eval;
mod experiment;
mod export;
mod import;
mod numbers;
mod plot;
mod policy_robot;
#[cfg(feature = "render")]
mod render;
mod robustness;
mod run_folder;
mod soak;
mod train;
#[cfg(feature = "viewer")]
mod view;

#[derive(Parser)]
#[command(
    name = "getup",
    version,
    about = "Learn fall-recovery policies for legged robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the bundled robots with DoF, mass and observation size.
    Robots,
    /// Run episodes of the task with a zero-action policy (holds the start posture) and report
    /// reward and success: a quick check that a robot and its key postures work.
    Rollout {
        #[command(flatten)]
        start: StartArgs,
        #[arg(long, default_value_t = 3, value_parser = numbers::count_u64)]
        episodes: u64,
        /// Hold this key posture's joint angles instead of the start posture.
        #[arg(long)]
        hold: Option<String>,
        /// Add Gaussian noise of this standard deviation to the held action before the tanh
        /// squash, as SAC explores: how robust a posture is to exploration.
        #[arg(long, default_value_t = 0.0, value_parser = numbers::non_negative)]
        noise: f64,
        /// Task settings as TOML (the [task] table of a run's config.toml).
        #[arg(long)]
        task: Option<PathBuf>,
        /// Write the base position, roll, pitch and fastest body speed per policy step as CSV.
        #[arg(long)]
        trace: Option<PathBuf>,
    },
    /// Train a fall-recovery policy with SAC.
    Train(TrainArgs),
    /// KSI vs RSI (and KSI-A / KSI-B): several seeds per initialisation, curves with a band.
    Experiment(experiment::ExperimentArgs),
    /// Render a rollout to a GIF or MP4 (and a strip of snapshots as PNG).
    #[cfg(feature = "render")]
    Render(render::RenderArgs),
    /// Plot learning curves (curve.csv files of runs) against each other.
    Plot {
        /// curve.csv files, or run folders holding one.
        #[arg(long, required = true, num_args = 1..)]
        curves: Vec<PathBuf>,
        /// One label per curve (default: the folder or file name).
        #[arg(long, num_args = 1..)]
        labels: Vec<String>,
        /// x axis: minutes, episodes, samples, or any column of curve.csv.
        #[arg(long, default_value = "minutes")]
        x: String,
        /// y: any column of curve.csv (test_return, train_success, validation_success,
        /// alpha, reward/base_height, ...; true/false as 1/0); or stood_from: which key
        /// postures one run's policy stood up from.
        #[arg(long, default_value = "test_return")]
        y: String,
        /// Plot each point as the mean of it and the N - 1 before it.
        #[arg(long, default_value_t = 1)]
        smooth: usize,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value = "learning curves")]
        title: String,
    },
    /// Measure physics, task, learner and inference speed on this machine.
    Bench {
        #[arg(long, default_values_t = vec!["a1".to_string()], num_args = 1..)]
        robots: Vec<String>,
        /// Seconds per measurement.
        #[arg(long, default_value_t = 3.0, value_parser = numbers::positive)]
        seconds: f64,
        /// Also the end-to-end figures for each of --robots: train (KSI, seed 0, the defaults)
        /// within this many minutes until a policy stands from 90 % of the fixed validation
        /// falls, and report the wall-clock, samples and updates to the first successful test
        /// rollout and to that.
        #[arg(long, value_name = "MINUTES", value_parser = numbers::positive)]
        end_to_end: Option<f64>,
    },
    /// Check a robot folder before training on it: mass, standing, every key posture (a table
    /// of measured values and bounds, the fix for each failure; exits non-zero on a failure).
    Check {
        /// A robot folder (or its robot.toml), or a bundled robot's name.
        #[arg(long)]
        robot: String,
        /// Also render every key posture, settled, into this PNG.
        #[arg(long)]
        postures: Option<PathBuf>,
    },
    /// Write a starting robot folder from a URDF (MuJoCo's URDF loader; primitive collision
    /// shapes; feet found; robot.toml with the URDF's limits and REVIEW marks), measure its
    /// standing height, and run every check on it.
    Import {
        /// The URDF file.
        #[arg(long)]
        urdf: PathBuf,
        /// The robot folder to write (must not hold a robot.toml yet).
        #[arg(long)]
        out: PathBuf,
        /// The robot's name (default: the URDF's).
        #[arg(long)]
        name: Option<String>,
        /// Standing joint angles (rad): `joint=angle,...`, or one angle per revolute joint in the
        /// URDF's order; unnamed joints stand at 0.
        #[arg(long, num_args = 1.., allow_hyphen_values = true)]
        stand: Vec<String>,
    },
    /// Render every key posture of a robot, settled, side by side in one PNG.
    #[cfg(feature = "render")]
    Postures {
        #[arg(long, default_value = "a1")]
        robot: String,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 320)]
        width: usize,
        #[arg(long, default_value_t = 240)]
        height: usize,
    },
    /// Success rate of policies over seeded fallen starts never used in training (IV.E).
    Eval {
        /// Policy folders (a run's `policy/` or `best/`); give several for several seeds.
        #[arg(long, required = true, num_args = 1..)]
        policy: Vec<PathBuf>,
        /// Runs per policy, each from a different start (the same starts for every policy).
        #[arg(long, default_value_t = 10, value_parser = numbers::count)]
        runs: usize,
        /// rsi (random fallen starts, settled 2 s before the episode), ksi or posture:<name>
        #[arg(long, default_value = "rsi")]
        init: InitMode,
        /// Ground friction coefficient for every contact (training uses 1.0).
        #[arg(long, value_parser = numbers::positive)]
        friction: Option<f64>,
        /// Uneven ground: ruggedness h/l of 0.1 m wide slopes (each run its own terrain).
        #[arg(long, value_parser = numbers::non_negative)]
        ruggedness: Option<f64>,
        /// A sideways push 5 s into each run, 0.2 s long, of this impulse per mass (N s/kg).
        #[arg(long, value_parser = numbers::non_negative)]
        push: Option<f64>,
        /// Write per-run results and the summary as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Domain randomisation of every run: a TOML file with a `[randomize]` (or
        /// `[task.randomize]`) table, drawn per run from the run's seed.
        #[arg(long)]
        randomize: Option<PathBuf>,
    },
    /// Watch a policy live in the interactive MuJoCo viewer, with new falls and pushes on demand
    /// (build with `--features viewer`).
    #[cfg(feature = "viewer")]
    View {
        #[arg(long)]
        policy: PathBuf,
        #[arg(long, default_value = "rsi")]
        init: InitMode,
        /// Impulse of the Push button (or key P) per robot mass (N s/kg).
        #[arg(long, default_value_t = 1.0, value_parser = numbers::non_negative)]
        push: f64,
        /// Close the viewer after this many seconds (for scripted checks and screen recordings).
        #[arg(long)]
        seconds: Option<f64>,
    },
    /// Contact sequence, recovery phases and joint torque/velocity/power of a policy's runs
    /// (IV.C-D, IV.F): PNG plots, CSV, JSON and a markdown table.
    Analyze {
        #[arg(long)]
        policy: PathBuf,
        #[arg(long, default_value_t = 10, value_parser = numbers::count)]
        runs: usize,
        #[arg(long, default_value = "rsi")]
        init: InitMode,
        /// Output folder (default: `analysis/` beside the policy folder).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Many random-fall episodes across robots with random actions, terrain, friction and
    /// pushes: counts the blow-ups caught, panics and non-finite values escaped (both must be 0).
    Soak(soak::SoakArgs),
    /// Write a policy as ONNX plus a description a robot programmer implements from
    /// (`policy.onnx`, `policy.yaml`); the getup-deploy crate runs the pair on a robot.
    Export {
        /// A policy folder, or a training run's folder (its best/, else its policy/).
        #[arg(long)]
        policy: PathBuf,
        /// Folder to write policy.onnx and policy.yaml into (made if missing).
        #[arg(long)]
        out: PathBuf,
    },
    /// Success rate against uneven terrain, friction or pushes (IV.E, Fig. 10): CSV, JSON, PNG.
    Robustness {
        /// Policy folders (one per seed).
        #[arg(long, required = true, num_args = 1..)]
        policy: Vec<PathBuf>,
        #[arg(long, value_enum)]
        sweep: robustness::Sweep,
        /// Values to evaluate (default: the paper's range for the sweep).
        #[arg(long, num_args = 1..)]
        values: Vec<f64>,
        /// Runs per policy and value.
        #[arg(long, default_value_t = 10, value_parser = numbers::count)]
        runs: usize,
        #[arg(long, default_value = "rsi")]
        init: InitMode,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Which robot, how its episodes start, and the seed: shared by `rollout` and `train`.
#[derive(clap::Args)]
struct StartArgs {
    /// A bundled robot's name (`getup robots`) or a robot folder (its MJCF + robot.toml).
    #[arg(long, default_value = "a1")]
    robot: String,
    /// ksi, ksi-a, ksi-b, rsi, ksi+rsi (half random falls, beyond the paper) or posture:<name>
    #[arg(long, default_value = "ksi")]
    init: InitMode,
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

#[derive(clap::Args)]
struct TrainArgs {
    #[command(flatten)]
    start: StartArgs,
    /// Output folder: config, learning curve, policy, checkpoint.
    #[arg(long)]
    out: PathBuf,
    /// Stop after this many training episodes.
    #[arg(long, conflicts_with = "minutes", value_parser = numbers::count)]
    episodes: Option<usize>,
    /// Stop after this many minutes (checked after each episode).
    #[arg(long, value_parser = numbers::positive)]
    minutes: Option<f64>,
    /// Continue the run in --out from its last checkpoint (its config.toml is used; with --config,
    /// that file's task, init and validation settings from the next episode on).
    #[arg(long, conflicts_with = "restart")]
    resume: bool,
    /// Delete the run in --out (config, curve, policies, checkpoint) and start it again.
    #[arg(long)]
    restart: bool,
    /// Stop at the first successful deterministic test rollout (the end-to-end benchmark:
    /// wall-clock until the robot first stands), or at the budget if that comes first.
    #[arg(long)]
    until_stands: bool,
    /// Stop at the first episode whose policy stands from at least this share (0-1] of the
    /// run's fixed seeded validation falls (8 + 24 by default): the end-to-end benchmark's
    /// "wall-clock until it stands from 90 %" is `--until-success 0.9`. The last line says
    /// whether and when it was reached.
    #[arg(long, value_parser = numbers::share)]
    until_success: Option<f64>,
    /// A TOML file with any of the run's settings (see a run's config.toml), laid over the defaults
    /// that --robot, --init, --seed and --fixed-entropy pick; --num-envs, --samples-per-episode and
    /// --updates-per-step override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Parallel environments.
    #[arg(long, value_parser = numbers::count)]
    num_envs: Option<usize>,
    /// Transitions per training episode.
    #[arg(long, value_parser = numbers::count)]
    samples_per_episode: Option<usize>,
    /// Gradient updates per transition.
    #[arg(long, value_parser = numbers::non_negative)]
    updates_per_step: Option<f64>,
    /// The paper authors' earlier set-up: entropy coefficient 0, log-std in [ln 0.2, ln 0.5].
    #[arg(long)]
    fixed_entropy: bool,
}

/// The training settings `getup train` uses without `--config`.
pub(crate) fn default_train_config(
    robot: &str,
    init: InitMode,
    seed: u64,
    fixed_entropy: bool,
) -> train::TrainConfig {
    train::TrainConfig {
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
    }
}

fn train_config(args: &TrainArgs) -> Result<train::TrainConfig> {
    let defaults = default_train_config(
        &args.start.robot,
        args.start.init.clone(),
        args.start.seed,
        args.fixed_entropy,
    );
    let mut cfg = match &args.config {
        Some(path) => config_over(defaults, path)?,
        None => defaults,
    };
    cfg.learner.seed = cfg.seed;
    if let Some(n) = args.num_envs {
        cfg.learner.num_envs = n;
    }
    if let Some(n) = args.samples_per_episode {
        cfg.samples_per_episode = n;
    }
    if let Some(u) = args.updates_per_step {
        cfg.learner.updates_per_step = u;
    }
    cfg.sac.check().map_err(|e| {
        let from = args
            .config
            .as_ref()
            .map_or("the defaults".into(), |p| p.display().to_string());
        anyhow::anyhow!("{from}: [sac] {e}")
    })?;
    Ok(cfg)
}

/// The settings of the TOML file at `path` laid over `defaults`: a file needs to name only what
/// it changes (`train --config` and `experiment --config` both read files this way).
pub(crate) fn config_over(defaults: train::TrainConfig, path: &Path) -> Result<train::TrainConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let file: toml::Table =
        toml::from_str(&text).with_context(|| format!("{}: not TOML", path.display()))?;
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
fn read_randomize(path: &Path) -> Result<getup_task::randomize::Randomize> {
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

/// Loads a robot by name or folder and checks that its key postures settle.
pub(crate) fn load_robot(name: &str) -> Result<Arc<Robot>> {
    let path = find_robot(name)?;
    let robot = Arc::new(Robot::load(&path)?);
    getup_task::check_postures_settle(&robot, &TaskConfig::default())
        .map_err(anyhow::Error::msg)?;
    Ok(robot)
}

fn print_check_table(checks: &[getup_task::check::Check]) {
    let width = checks.iter().map(|c| c.name.len()).max().unwrap_or(0);
    for c in checks {
        println!(
            "{}  {:width$}  {}  [{}]",
            if c.passed { "pass" } else { "FAIL" },
            c.name,
            c.measured,
            c.bound
        );
    }
}

/// Every check as a table, with the fix under each failure; returns how many failed.
pub(crate) fn print_checks(robot: &Arc<Robot>) -> usize {
    let checks = getup_task::check::check_robot(robot);
    print_check_table(&checks);
    let failed: Vec<_> = checks.iter().filter(|c| !c.passed).collect();
    for c in &failed {
        println!("{}: {}", c.name, c.fix);
    }
    failed.len()
}

/// `getup check`: every check of `getup_task::check`, as a table.
fn check(name: &str, postures: Option<&Path>) -> Result<()> {
    let path = find_robot(name)?;
    let robot = Arc::new(Robot::load(&path)?);
    println!("{} ({})", robot.name(), robot.spec_path.display());
    let checks = getup_task::check::check_robot(&robot);
    print_check_table(&checks);
    if let Some(out) = postures {
        #[cfg(feature = "render")]
        {
            let n = render::postures(&robot.spec_path.display().to_string(), out, 320, 240)?;
            println!("wrote {} ({n} postures)", out.display());
        }
        #[cfg(not(feature = "render"))]
        anyhow::bail!("--postures {}: this build has no renderer", out.display());
    }
    let failed: Vec<_> = checks.iter().filter(|c| !c.passed).collect();
    if failed.is_empty() {
        println!("all {} checks passed", checks.len());
        return Ok(());
    }
    for c in &failed {
        eprintln!("{}: {}", c.name, c.fix);
    }
    anyhow::bail!(
        "{} of {} checks failed ({})",
        failed.len(),
        checks.len(),
        robot.spec_path.display()
    )
}

fn main() -> std::process::ExitCode {
    // A closed pipe (`getup robots | head -1`) ends the process quietly, as for any Unix tool.
    // SAFETY: restoring a default signal disposition before any thread exists.
    unsafe { libc::signal(libc::SIGPIPE, libc::SIG_DFL) };
    // User errors print as one message whatever RUST_BACKTRACE says; GETUP_BACKTRACE=1 adds the
    // backtrace of where the error arose.
    let debug = std::env::var_os("GETUP_BACKTRACE").is_some_and(|v| v != "0");
    // SAFETY: single-threaded here; anyhow reads the variable when an error is made.
    unsafe { std::env::set_var("RUST_LIB_BACKTRACE", if debug { "1" } else { "0" }) };
    getup_sim::quiet_mujoco_log();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            if let Some(stopped) = e.downcast_ref::<train::Stopped>() {
                eprintln!("{stopped}");
                return std::process::ExitCode::from((128 + stopped.signal) as u8);
            }
            if debug {
                eprintln!("error: {e:?}");
            } else {
                eprintln!("error: {e:#}");
            }
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Robots => robots(),
        Command::Rollout {
            start,
            episodes,
            hold,
            noise,
            task,
            trace,
        } => {
            let task = match task {
                None => TaskConfig::default(),
                Some(path) => read_task_config(&path)?,
            };
            rollout(
                &start,
                &task,
                episodes,
                hold.as_deref(),
                noise,
                trace.as_deref(),
            )
        }
        #[cfg(feature = "render")]
        Command::Render(args) => {
            let n = render::render(&args)?;
            println!(
                "wrote {} ({n} frames){}",
                args.out.display(),
                args.strip
                    .as_ref()
                    .map_or(String::new(), |s| format!(" and {}", s.display()))
            );
            Ok(())
        }
        #[cfg(feature = "render")]
        Command::Check { robot, postures } => check(&robot, postures.as_deref()),
        Command::Import {
            urdf,
            out,
            name,
            stand,
        } => import::import(&urdf, &out, name, &stand),
        Command::Postures {
            robot,
            out,
            width,
            height,
        } => {
            let n = render::postures(&robot, &out, width, height)?;
            println!("wrote {} ({n} postures)", out.display());
            Ok(())
        }
        Command::Plot {
            curves,
            labels,
            x,
            y,
            smooth,
            out,
            title,
        } => train::plot_runs(&curves, &labels, &x, &y, smooth, &out, &title),
        Command::Bench {
            robots,
            seconds,
            end_to_end,
        } => {
            bench::bench(&robots, seconds)?;
            end_to_end.map_or(Ok(()), |m| bench::end_to_end(&robots, m))
        }
        #[cfg(feature = "viewer")]
        Command::View {
            policy,
            init,
            push,
            seconds,
        } => view::view(&policy, &init, push, seconds),
        Command::Analyze {
            policy,
            runs,
            init,
            out,
        } => {
            let out = out.unwrap_or_else(|| analyze::default_out(&policy));
            analyze::analyze(&policy, &init, runs.max(1), &out)
        }
        Command::Robustness {
            policy,
            sweep,
            values,
            runs,
            init,
            out,
        } => {
            let values = if values.is_empty() {
                sweep.default_values()
            } else {
                values
            };
            let points = robustness::sweep(&policy, runs, &init, sweep, &values, &out)?;
            for p in &points {
                println!(
                    "{sweep:?} {:>5}: success {:5.1} %{}",
                    p.value,
                    100.0 * p.success_rate,
                    p.fall_rate.map_or(String::new(), |f| format!(
                        ", fell after the push {:5.1} %",
                        100.0 * f
                    ))
                );
            }
            println!("wrote {}", out.display());
            Ok(())
        }
        Command::Eval {
            policy,
            runs,
            init,
            friction,
            ruggedness,
            push,
            json,
            randomize,
        } => {
            let setup = eval::EvalSetup {
                init,
                conditions: eval::Conditions {
                    friction,
                    ruggedness,
                    push_impulse_per_kg: push,
                },
                randomize: randomize.as_deref().map(read_randomize).transpose()?,
            };
            let summary = eval::evaluate_policies(&policy, runs, &setup)?;
            for r in &summary.results {
                println!(
                    "{:<40} start {:>10} {:<12} {} first success {}",
                    r.policy,
                    r.start_seed,
                    r.start,
                    match (r.success, r.on_all_feet, r.unstable) {
                        (_, _, true) => "UNSTABLE",
                        (true, true, _) => "STANDS ",
                        (true, false, _) => "stands*",
                        _ => "fails  ",
                    },
                    r.first_success_s
                        .map_or("-".into(), |t| format!("{t:.2} s"))
                );
            }
            println!(
                "{}: success rate {}/{} = {:.1} % ({} starts); mean time to first success {}",
                summary.robot,
                summary.successes,
                summary.runs,
                100.0 * summary.success_rate,
                summary.init,
                summary
                    .mean_first_success_s
                    .map_or("-".into(), |t| format!("{t:.2} s"))
            );
            println!(
                "{}: on all feet {}/{} = {:.1} % (stance test: every foot down, joints within \
                 {:.2} rad of standing, base still, over the last {} s)",
                summary.robot,
                summary.on_all_feet,
                summary.runs,
                100.0 * summary.on_all_feet as f64 / summary.runs.max(1) as f64,
                getup_task::stance::STANCE_JOINT_TOLERANCE,
                getup_task::stance::STANCE_SECONDS,
            );
            if summary.unstable > 0 {
                let seeds: Vec<String> = summary
                    .results
                    .iter()
                    .filter(|r| r.unstable)
                    .map(|r| format!("{} start {}", r.policy, r.start_seed))
                    .collect();
                println!(
                    "{}: {} of {} runs went unstable in simulation (ended there, counted as \
                     failures): {}",
                    summary.robot,
                    summary.unstable,
                    summary.runs,
                    seeds.join(", ")
                );
            }
            let starts = eval::by_start(&summary.results);
            if starts.len() > 1 {
                let cells: Vec<String> = starts
                    .iter()
                    .map(|(start, stood, runs)| format!("{start} {stood}/{runs}"))
                    .collect();
                println!("by start: {}", cells.join(", "));
            }
            if let Some(path) = json {
                std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            Ok(())
        }
        Command::Experiment(args) => experiment::experiment(&args),
        Command::Export { policy, out } => {
            export::export(&policy, &out)?;
            println!(
                "wrote {} and {}",
                out.join(export::ONNX_FILE).display(),
                out.join(export::YAML_FILE).display()
            );
            Ok(())
        }
        Command::Soak(args) => {
            let started = std::time::Instant::now();
            let r = soak::soak(&args)?;
            println!(
                "soak: {} episodes in {:.1} min, {} unstable episodes detected and ended, {} \
                 panics, {} non-finite values escaped",
                r.episodes,
                started.elapsed().as_secs_f64() / 60.0,
                r.unstable,
                r.panics,
                r.nans_escaped
            );
            if r.panics > 0 || r.nans_escaped > 0 {
                anyhow::bail!("the soak found faults");
            }
            Ok(())
        }
        Command::Train(args) => {
            let cfg = train_config(&args)?;
            let budget = match (args.episodes, args.minutes) {
                (Some(n), _) => train::Budget::Episodes(n),
                (None, Some(m)) => train::Budget::Minutes(m),
                (None, None) => train::Budget::Minutes(30.0),
            };
            let changes = args.config.as_deref().filter(|_| args.resume);
            train::train(
                cfg,
                &args.out,
                budget,
                args.resume,
                changes,
                train::StopWhen {
                    stands: args.until_stands,
                    success: args.until_success,
                },
                args.restart,
            )
        }
    }
}

fn robots() -> Result<()> {
    println!(
        "{:<12} {:>4} {:>9} {:>5}  description",
        "robot", "DoF", "mass/kg", "obs"
    );
    for name in list_robots() {
        let robot = load_robot(&name).with_context(|| format!("loading robot `{name}`"))?;
        println!(
            "{:<12} {:>4} {:>9.2} {:>5}  {}",
            name,
            robot.dof(),
            robot.total_mass,
            observation_size(&robot),
            robot.spec.description
        );
    }
    Ok(())
}

/// A task config from a TOML file: a whole run config (its [task] table is used) or the table alone.
fn read_task_config(path: &std::path::Path) -> Result<TaskConfig> {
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

fn rollout(
    start: &StartArgs,
    task: &TaskConfig,
    episodes: u64,
    hold_posture: Option<&str>,
    noise: f64,
    trace: Option<&std::path::Path>,
) -> Result<()> {
    let mut trace_rows = String::from("episode,time,x,y,z,roll,pitch,max_speed,success\n");
    use rand::SeedableRng;
    use rand_distr::Distribution;
    let robot = load_robot(&start.robot)?;
    let held = match hold_posture {
        None => None,
        Some(name) => Some(
            robot
                .spec
                .posture(name)
                .with_context(|| {
                    format!("--hold: robot `{}` has no posture `{name}`", start.robot)
                })?
                .joints
                .clone(),
        ),
    };
    let mut env = FallRecovery::new(robot.clone(), task.clone(), start.init.clone())
        .map_err(anyhow::Error::msg)?;
    let mut obs = vec![0.0; env.obs_dim()];
    let start_seed = start.seed;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(start.seed);
    let normal = rand_distr::Normal::new(0.0, noise.max(0.0)).context("--noise")?;
    let mut unstable = Vec::new();
    for ep in 0..episodes {
        env.reset(start.seed + ep, &mut obs);
        let start = env.start_posture().unwrap_or("random").to_string();
        let hold = match &held {
            None => env.hold_action(),
            Some(q) => (0..q.len())
                .map(|i| env.target_to_action(i, q[i]) as f32)
                .collect(),
        };
        let start_position = env.world().base_position();
        let mut moved_first_second = 0.0;
        let policy_hz = env.config().policy_hz;
        let episode = getup_rl::run_episode(
            &mut env,
            &mut obs,
            |_| {
                hold.iter()
                    .map(|&a| {
                        let u = (a as f64).clamp(-0.999, 0.999).atanh() + normal.sample(&mut rng);
                        u.tanh() as f32
                    })
                    .collect()
            },
            |env, steps, s| {
                if trace.is_some() {
                    let p = env.world().base_position();
                    let st = env.status();
                    trace_rows += &format!(
                        "{ep},{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{}\n",
                        steps as f64 / policy_hz,
                        p[0],
                        p[1],
                        p[2],
                        st.roll,
                        st.pitch,
                        env.world().max_speed(),
                        s.success
                    );
                }
                if steps == policy_hz.round() as usize {
                    let p = env.world().base_position();
                    moved_first_second = (0..3)
                        .map(|k| (p[k] - start_position[k]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                }
                true
            },
        );
        if episode.last.unstable {
            println!("  episode {ep} went UNSTABLE in simulation and was ended");
            unstable.push(start_seed + ep);
        }
        let (success, steps, ret) = (episode.succeeded(), episode.steps, episode.episode_return);
        let st = env.status();
        println!(
            "episode {ep}: start {start:<12} steps {steps} return {ret:7.2} base moved {moved_first_second:.3} m in the first second, final height {:.3} m success {success}",
            st.base_height
        );
    }
    if let Some(path) = trace {
        std::fs::write(path, trace_rows).with_context(|| format!("writing {}", path.display()))?;
    }
    if !unstable.is_empty() {
        let seeds: Vec<String> = unstable.iter().map(u64::to_string).collect();
        println!(
            "{} of {episodes} episodes went unstable (seeds {})",
            unstable.len(),
            seeds.join(", ")
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_configs_are_valid_training_settings() {
        let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        for entry in std::fs::read_dir(&configs).unwrap() {
            let file = entry.unwrap().path();
            let defaults = default_train_config("b1", InitMode::KsiRsi, 0, false);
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
