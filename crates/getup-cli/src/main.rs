//! `getup`: learn, watch and measure fall recovery for legged robots.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use getup_rl::Env;
use getup_sim::{Robot, find_robot, list_robots};
use getup_task::{FallRecovery, InitMode, TaskConfig, observation_size};
use std::sync::Arc;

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
}

fn load_robot(name: &str) -> Result<Arc<Robot>> {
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
