//! `getup eval`: success rate sr = n_s / n_t (IV.E) of one or more policies over a fixed,
//! seeded set of fallen starts that training never uses, judged at the end of a 10 s episode,
//! with the time to the first success.

use crate::load_robot;
use anyhow::{Context, Result, bail};
use getup_rl::{Env, Policy};
use getup_task::{FallRecovery, InitMode, TaskConfig};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Evaluation starts are seeded from here on; training seeds stay far below.
pub const EVAL_SEED_BASE: u64 = 1_000_000_000;

#[derive(Debug, Clone, Serialize)]
pub struct RunResult {
    pub policy: String,
    pub start_seed: u64,
    pub start: String,
    pub success: bool,
    /// Seconds until the success criterion first held (None if never).
    pub first_success_s: Option<f64>,
    pub final_height: f64,
    pub episode_return: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct EvalSummary {
    pub robot: String,
    pub init: String,
    pub runs: usize,
    pub successes: usize,
    pub success_rate: f64,
    pub mean_first_success_s: Option<f64>,
    pub results: Vec<RunResult>,
}

/// Settings of an evaluation episode; `task` may carry robustness changes.
#[derive(Debug, Clone)]
pub struct EvalSetup {
    pub init: InitMode,
    pub task: TaskConfig,
    /// Applied to the world after each reset (terrain, friction, pushes, ...).
    pub friction: Option<f64>,
}

/// The robot named in a policy's header.
pub fn policy_robot(dir: &Path) -> Result<String> {
    let meta = getup_rl::checkpoint::read_meta(dir).map_err(anyhow::Error::msg)?;
    meta.task["robot"]
        .as_str()
        .map(String::from)
        .with_context(|| format!("{}: header names no robot", dir.display()))
}

/// Runs `runs` episodes of each policy from the same seeded starts, in parallel.
pub fn evaluate_policies(
    policies: &[PathBuf],
    runs: usize,
    setup: &EvalSetup,
) -> Result<EvalSummary> {
    let robot_name = policy_robot(&policies[0])?;
    for p in policies {
        let r = policy_robot(p)?;
        if r != robot_name {
            bail!(
                "{}: policy is for robot `{r}`, the first policy for `{robot_name}`",
                p.display()
            );
        }
    }
    let robot = load_robot(&robot_name)?;
    let jobs: Vec<(PathBuf, u64)> = policies
        .iter()
        .flat_map(|p| (0..runs as u64).map(move |i| (p.clone(), EVAL_SEED_BASE + i)))
        .collect();
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(jobs.len().max(1));
    let chunk = jobs.len().div_ceil(threads);
    let results: Vec<Result<Vec<RunResult>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .chunks(chunk.max(1))
            .map(|part| {
                let robot = robot.clone();
                scope.spawn(move || -> Result<Vec<RunResult>> {
                    let mut env = FallRecovery::new(robot, setup.task.clone(), setup.init.clone())
                        .map_err(anyhow::Error::msg)?;
                    let mut out = Vec::new();
                    let mut loaded: Option<(PathBuf, Policy)> = None;
                    for (path, seed) in part {
                        if loaded.as_ref().map(|(p, _)| p != path).unwrap_or(true) {
                            let pol = Policy::load(path, Some((env.obs_dim(), env.act_dim())))
                                .map_err(anyhow::Error::msg)?;
                            loaded = Some((path.clone(), pol));
                        }
                        let policy = &mut loaded.as_mut().unwrap().1;
                        out.push(run_episode(&mut env, policy, path, *seed, setup));
                    }
                    Ok(out)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("evaluation thread"))
            .collect()
    });
    let mut all = Vec::new();
    for r in results {
        all.extend(r?);
    }
    let successes = all.iter().filter(|r| r.success).count();
    let firsts: Vec<f64> = all.iter().filter_map(|r| r.first_success_s).collect();
    Ok(EvalSummary {
        robot: robot_name,
        init: setup.init.to_string(),
        runs: all.len(),
        successes,
        success_rate: successes as f64 / all.len().max(1) as f64,
        mean_first_success_s: (!firsts.is_empty())
            .then(|| firsts.iter().sum::<f64>() / firsts.len() as f64),
        results: all,
    })
}

fn run_episode(
    env: &mut FallRecovery,
    policy: &mut Policy,
    path: &Path,
    seed: u64,
    setup: &EvalSetup,
) -> RunResult {
    if let Some(mu) = setup.friction {
        env.world_mut().set_friction(mu);
    }
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.reset(seed, &mut obs);
    let start = env.start_posture().unwrap_or("random fall").to_string();
    let dt = 1.0 / setup.task.policy_hz;
    let (mut ret, mut first, mut last) = (0.0, None, Default::default());
    for k in 0.. {
        let a = policy.act(&obs);
        let s: getup_rl::Step = env.step(&a, &mut obs);
        ret += s.reward as f64;
        if s.success && first.is_none() {
            first = Some((k + 1) as f64 * dt);
        }
        last = s;
        if s.done() {
            break;
        }
    }
    RunResult {
        policy: path.display().to_string(),
        start_seed: seed,
        start,
        success: last.success && !last.unstable,
        first_success_s: first,
        final_height: env.status().base_height,
        episode_return: ret,
    }
}

/// The task config for evaluating from fallen starts: RSI poses are dropped and left to
/// settle before the episode, so every start is a robot lying still on the ground.
pub fn fallen_task() -> TaskConfig {
    TaskConfig {
        rsi_settle_seconds: 2.0,
        ..TaskConfig::default()
    }
}
