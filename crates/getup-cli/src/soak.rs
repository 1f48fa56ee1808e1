//! `getup soak`: many random-fall episodes across robots with random actions, terrain, friction
//! and pushes, to show that every blow-up is caught and nothing non-finite escapes the task.

use crate::eval::{SLOPE_WIDTH, TERRAIN_HALF_EXTENT};
use anyhow::{Result, bail};
use getup_rl::Env;
use getup_sim::{Robot, Terrain, find_robot};
use getup_task::{FallRecovery, InitMode, Push, TaskConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

#[derive(clap::Args)]
pub struct SoakArgs {
    /// Episodes in all, spread evenly over the robots.
    #[arg(long, default_value_t = 10_000, value_parser = crate::numbers::count)]
    pub episodes: usize,
    /// Robots (default: every bundled robot).
    #[arg(long, num_args = 1..)]
    pub robots: Vec<String>,
    /// Seconds per episode (the task's 10 s by default).
    #[arg(long, default_value_t = 10.0, value_parser = crate::numbers::positive)]
    pub seconds: f64,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// What a soak saw.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct SoakReport {
    pub episodes: usize,
    /// Episodes the task reported unstable (and ended).
    pub unstable: usize,
    pub panics: usize,
    /// Steps that wrote a non-finite observation or reward.
    pub nans_escaped: usize,
}

/// Terrains drawn per robot (each compiles a model; episodes pick among them).
const TERRAINS: usize = 4;

pub fn soak(args: &SoakArgs) -> Result<SoakReport> {
    let names = if args.robots.is_empty() {
        getup_sim::list_robots()
    } else {
        args.robots.clone()
    };
    if names.is_empty() {
        bail!("no robots to soak");
    }
    // Per robot: flat ground and a few rough terrains.
    let mut worlds: Vec<Vec<Arc<Robot>>> = Vec::new();
    for (r, name) in names.iter().enumerate() {
        let path = find_robot(name)?;
        let mut robots = vec![Arc::new(Robot::load(&path)?)];
        for k in 0..TERRAINS {
            let lambda = 0.1 * (k + 1) as f64;
            let seed = args.seed ^ ((r * TERRAINS + k) as u64);
            let terrain = Terrain::slopes(lambda, SLOPE_WIDTH, TERRAIN_HALF_EXTENT, seed);
            robots.push(Arc::new(Robot::load_on(&path, Some(&terrain))?));
        }
        worlds.push(robots);
    }
    let task = TaskConfig {
        episode_seconds: args.seconds,
        ..TaskConfig::default()
    };
    let next = AtomicUsize::new(0);
    let bar = indicatif::ProgressBar::new(args.episodes as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "soak [{bar:30}] {pos}/{len} episodes, {elapsed}, eta {eta}",
        )
        .expect("template"),
    );
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let reports: Vec<SoakReport> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut report = SoakReport::default();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= args.episodes {
                            return report;
                        }
                        let robots = &worlds[i % worlds.len()];
                        let seed = args.seed.wrapping_mul(1_000_003) + i as u64;
                        let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                            episode(robots, &task, seed)
                        }));
                        report.episodes += 1;
                        match run {
                            Ok(Ok((unstable, nans))) => {
                                report.unstable += unstable as usize;
                                report.nans_escaped += nans;
                            }
                            // An episode that could not be built is a failure of the soak too.
                            Ok(Err(_)) | Err(_) => report.panics += 1,
                        }
                        bar.inc(1);
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("soak thread"))
            .collect()
    });
    bar.finish_and_clear();
    Ok(reports
        .iter()
        .fold(SoakReport::default(), |a, r| SoakReport {
            episodes: a.episodes + r.episodes,
            unstable: a.unstable + r.unstable,
            panics: a.panics + r.panics,
            nans_escaped: a.nans_escaped + r.nans_escaped,
        }))
}

/// One episode with random conditions and random actions held for random spans: whether it
/// went unstable, and how many steps let something non-finite through.
fn episode(robots: &[Arc<Robot>], task: &TaskConfig, seed: u64) -> Result<(bool, usize)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let robot = &robots[rng.random_range(0..robots.len())];
    let init = if rng.random_bool(0.75) {
        InitMode::Rsi
    } else {
        InitMode::Ksi
    };
    let mut env =
        FallRecovery::new(robot.clone(), task.clone(), init).map_err(anyhow::Error::msg)?;
    env.world_mut().set_friction(rng.random_range(0.05..1.5));
    if rng.random_bool(0.5) {
        let push = Push::sideways(
            rng.random_range(0.0..4.0),
            robot.total_mass,
            rng.random_range(0.0..task.episode_seconds),
            rng.random_range(0.02..0.5),
        );
        env.set_push(Some(push));
    }
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.reset(rng.random(), &mut obs);
    let mut action = vec![0.0f32; env.act_dim()];
    let mut nans = 0;
    loop {
        if rng.random_bool(0.2) {
            action
                .iter_mut()
                .for_each(|a| *a = rng.random_range(-1.0..1.0));
        }
        let s = env.step(&action, &mut obs);
        // Even a step that blew up must hand back a finite observation (zeros).
        if !s.reward.is_finite() || obs.iter().any(|o| !o.is_finite()) {
            nans += 1;
        }
        if s.done() {
            return Ok((s.unstable, nans));
        }
    }
}
