//! `getup`: learn, watch and measure fall recovery for legged robots.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use getup_rl::Env;
use getup_sim::{Robot, find_robot, list_robots};
use getup_task::{FallRecovery, InitMode, TaskConfig, observation_size};
use std::path::PathBuf;
use std::sync::Arc;

mod plot;
mod train;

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
        #[arg(long, default_value = "a1")]
        robot: String,
        /// ksi, ksi-a, ksi-b, rsi or posture:<name>
        #[arg(long, default_value = "ksi")]
        init: InitMode,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long, default_value_t = 3)]
        episodes: u64,
    },
    /// Train a fall-recovery policy with SAC.
    Train(TrainArgs),
}

#[derive(clap::Args)]
struct TrainArgs {
    #[arg(long, default_value = "a1")]
    robot: String,
    /// ksi, ksi-a, ksi-b, rsi or posture:<name>
    #[arg(long, default_value = "ksi")]
    init: InitMode,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder: config, learning curve, policy, checkpoint.
    #[arg(long)]
    out: PathBuf,
    /// Stop after this many training episodes.
    #[arg(long, conflicts_with = "minutes")]
    episodes: Option<usize>,
    /// Stop after this many minutes (checked after each episode).
    #[arg(long)]
    minutes: Option<f64>,
    /// Continue the run in --out from its last checkpoint (its config.toml is used).
    #[arg(long)]
    resume: bool,
    /// A TOML file with any of the run's settings (see a run's config.toml); flags override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Parallel environments.
    #[arg(long)]
    num_envs: Option<usize>,
    /// Transitions per training episode.
    #[arg(long)]
    samples_per_episode: Option<usize>,
    /// Gradient updates per transition.
    #[arg(long)]
    updates_per_step: Option<f64>,
    /// The paper authors' earlier set-up: entropy coefficient 0, log-std in [ln 0.2, ln 0.5].
    #[arg(long)]
    fixed_entropy: bool,
}

fn train_config(args: &TrainArgs) -> Result<train::TrainConfig> {
    let mut cfg = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            toml::from_str(&text)
                .with_context(|| format!("{}: not a training config", path.display()))?
        }
        None => train::TrainConfig {
            robot: args.robot.clone(),
            init: args.init.clone(),
            seed: args.seed,
            samples_per_episode: 5000,
            checkpoint_every: 5,
            task: TaskConfig::default(),
            learner: getup_rl::LearnerConfig::default(),
            sac: if args.fixed_entropy {
                getup_rl::SacConfig::authors_fixed_entropy()
            } else {
                getup_rl::SacConfig::default()
            },
        },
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
    Ok(cfg)
}

pub(crate) fn load_robot(name: &str) -> Result<Arc<Robot>> {
    let path = find_robot(name)?;
    Ok(Arc::new(Robot::load(&path)?))
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Robots => robots(),
        Command::Rollout {
            robot,
            init,
            seed,
            episodes,
        } => rollout(&robot, init, seed, episodes),
        Command::Train(args) => {
            let cfg = train_config(&args)?;
            let budget = match (args.episodes, args.minutes) {
                (Some(n), _) => train::Budget::Episodes(n),
                (None, Some(m)) => train::Budget::Minutes(m),
                (None, None) => train::Budget::Minutes(30.0),
            };
            train::train(cfg, &args.out, budget, args.resume)
        }
    }
}

fn robots() -> Result<()> {
    println!(
        "{:<12} {:>4} {:>9} {:>5}  {}",
        "robot", "DoF", "mass/kg", "obs", "description"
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

fn rollout(robot: &str, init: InitMode, seed: u64, episodes: u64) -> Result<()> {
    let robot = load_robot(robot)?;
    let mut env = FallRecovery::new(robot.clone(), TaskConfig::default(), init)
        .map_err(anyhow::Error::msg)?;
    let mut obs = vec![0.0; env.obs_dim()];
    for ep in 0..episodes {
        env.reset(seed + ep, &mut obs);
        let start = env.start_posture().unwrap_or("random").to_string();
        let hold = env.hold_action();
        let (mut ret, mut steps) = (0.0, 0);
        let success = loop {
            let s = env.step(&hold, &mut obs);
            ret += s.reward as f64;
            steps += 1;
            if s.done() {
                if s.unstable {
                    println!("  (episode went unstable and was ended)");
                }
                break s.success;
            }
        };
        let st = env.status();
        println!(
            "episode {ep}: start {start:<12} steps {steps} return {ret:7.2} final height {:.3} m success {success}",
            st.base_height
        );
    }
    Ok(())
}
