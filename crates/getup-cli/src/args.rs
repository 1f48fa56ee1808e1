//! The command line: every command and its arguments (`getup --help`).

#[cfg(feature = "render")]
use crate::render;
use crate::{experiment, numbers, robustness, soak};
use clap::{Parser, Subcommand};
use getup_task::InitMode;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "getup",
    version,
    about = "Learn fall-recovery policies for legged robots"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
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
        /// Also the end-to-end figures for each of --robots: train (the robot's recipe, seed 0)
        /// within this many minutes until a policy stands from 90 % of the fixed validation
        /// falls, and report the wall-clock, samples and updates to the first successful test
        /// rollout and to that, and that policy's success over 60 random falls.
        #[arg(long, value_name = "MINUTES", value_parser = numbers::positive)]
        end_to_end: Option<f64>,
        /// Train each robot this many times for --end-to-end and report the median minutes
        /// (the same seed: the same episodes; only the wall-clock differs).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
        repeats: u64,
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
        /// Standing joint angles (rad): `joint=angle,...`, or one angle per revolute joint in
        /// MuJoCo's depth-first order of the URDF's links (printed); unnamed joints stand at 0.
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
        /// Policy folders (one per seed); policies of several robots give one line per robot.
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
pub(crate) struct StartArgs {
    /// A bundled robot's name (`getup robots`) or a robot folder (its MJCF + robot.toml)
    /// [default: a1; train: the --config file's `robot` if it names one].
    #[arg(long)]
    pub(crate) robot: Option<String>,
    /// ksi, ksi-a, ksi-b, rsi, ksi+rsi (half random falls, beyond the paper) or posture:<name>.
    /// Default: the robot's recipe's (train: ksi+rsi for a quadruped, ksi for a humanoid;
    /// rollout: ksi).
    #[arg(long)]
    pub(crate) init: Option<InitMode>,
    /// [default: 0; train: the --config file's `seed` if it names one]
    #[arg(long)]
    pub(crate) seed: Option<u64>,
}

impl StartArgs {
    pub(crate) fn robot(&self) -> &str {
        self.robot.as_deref().unwrap_or(DEFAULT_ROBOT)
    }

    pub(crate) fn seed(&self) -> u64 {
        self.seed.unwrap_or(0)
    }

    /// The flags given that a resumed run does not take (it keeps its config.toml's).
    pub(crate) fn given(&self) -> Vec<&'static str> {
        [
            ("--robot", self.robot.is_some()),
            ("--init", self.init.is_some()),
            ("--seed", self.seed.is_some()),
        ]
        .into_iter()
        .filter_map(|(flag, given)| given.then_some(flag))
        .collect()
    }
}

/// The robot of a command not told which.
pub(crate) const DEFAULT_ROBOT: &str = "a1";

#[derive(clap::Args)]
pub(crate) struct TrainArgs {
    #[command(flatten)]
    pub(crate) start: StartArgs,
    /// Output folder: config, learning curve, policy, checkpoint.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Stop after this many training episodes.
    #[arg(long, conflicts_with = "minutes", value_parser = numbers::count)]
    pub(crate) episodes: Option<usize>,
    /// Stop after this many minutes (checked after each episode).
    #[arg(long, value_parser = numbers::positive)]
    pub(crate) minutes: Option<f64>,
    /// Continue the run in --out from its last checkpoint (its config.toml is used; with --config,
    /// that file's task, init and validation settings, and of [sac] entropy.target_per_dim and
    /// smoothing, from the next episode on).
    #[arg(long, conflicts_with = "restart")]
    pub(crate) resume: bool,
    /// Delete the run in --out (config, curve, policies, checkpoint) and start it again.
    #[arg(long)]
    pub(crate) restart: bool,
    /// Stop at the first successful deterministic test rollout (the end-to-end benchmark:
    /// wall-clock until the robot first stands), or at the budget if that comes first.
    #[arg(long)]
    pub(crate) until_stands: bool,
    /// Stop at the first episode whose policy stands from at least this share (0-1] of the
    /// run's fixed seeded validation falls (8 + 24 by default): the end-to-end benchmark's
    /// "wall-clock until it stands from 90 %" is `--until-success 0.9`. The last line says
    /// whether and when it was reached.
    #[arg(long, value_parser = numbers::share)]
    pub(crate) until_success: Option<f64>,
    /// A TOML file with any of the run's settings (see a run's config.toml), laid over the defaults
    /// of its robot's recipe; --robot, --init, --seed, --num-envs, --samples-per-episode and
    /// --updates-per-step, where given, win over it.
    #[arg(long)]
    pub(crate) config: Option<PathBuf>,
    /// Parallel environments.
    #[arg(long, value_parser = numbers::count)]
    pub(crate) num_envs: Option<usize>,
    /// Transitions per training episode.
    #[arg(long, value_parser = numbers::count)]
    pub(crate) samples_per_episode: Option<usize>,
    /// Gradient updates per transition.
    #[arg(long, value_parser = numbers::non_negative)]
    pub(crate) updates_per_step: Option<f64>,
    /// The paper authors' earlier set-up: entropy coefficient 0, log-std in [ln 0.2, ln 0.5].
    #[arg(long)]
    pub(crate) fixed_entropy: bool,
    /// Train on the code's defaults alone, without the robot kind's recipe (init ksi unless
    /// --init says otherwise): the task the Python package's environments have.
    #[arg(long)]
    pub(crate) no_recipe: bool,
    /// Start the new run from a saved policy folder (policy/, best/, results/<robot>/policy)
    /// instead of random weights: its actor and observation normaliser, to fine-tune it under
    /// this run's settings. The run's critics are new; the actor is held while they learn for
    /// the first [warm_start] critic_updates updates (10000). Written to config.toml as
    /// [warm_start] policy; with --resume it must be the run's own (a scheduler's retry).
    #[arg(long)]
    pub(crate) init_policy: Option<PathBuf>,
}
