//! `getup eval`: success rate sr = n_s / n_t (IV.E) of one or more policies over a fixed,
//! seeded set of fallen starts that training never uses, judged at the end of a 10 s episode,
//! with the time to the first success. The same runs, under changed conditions (terrain,
//! friction, pushes), make the robustness sweeps.

use crate::load_robot;
use anyhow::{Result, bail};
use getup_rl::{Env, Policy};
use getup_sim::{Robot, Terrain, find_robot};
use getup_task::{FallRecovery, InitMode, Push, TaskConfig};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

// The protocol's constants live with the task (`getup_task::protocol`).
pub use getup_task::protocol::{
    EVAL_SEED_BASE, PUSH_AT_SECONDS, PUSH_SECONDS, SLOPE_WIDTH, TERRAIN_HALF_EXTENT, eval_task,
};

#[derive(Debug, Clone, Serialize)]
pub struct RunResult {
    pub policy: String,
    pub start_seed: u64,
    pub start: String,
    pub success: bool,
    /// The stance test (`getup_task::stance`): every foot down, near the standing posture and
    /// still at every step of the episode's last 2 s.
    pub on_all_feet: bool,
    /// No joint's |velocity| passed its velocity limit at any PD step from the policy's first
    /// step on (the motors' no-load speeds, which gravity and impacts can still exceed).
    pub within_limits: bool,
    /// The simulation blew up (MuJoCo's accelerations or a non-finite state): the run was
    /// ended there and counts as a failure.
    pub unstable: bool,
    /// What the stance test saw in the last state (joint offsets from standing, speeds).
    pub last_state: getup_task::stance::StanceInputs,
    /// Joint angles in the last state (rad, spec joint order).
    pub last_joints: Vec<f64>,
    /// The run's domain randomisation draw (`--randomize`).
    pub randomization: Option<getup_task::randomize::Draw>,
    /// Seconds until the success criterion first held (None if never).
    pub first_success_s: Option<f64>,
    pub final_height: f64,
    pub episode_return: f64,
    /// With a push: whether the robot stood when the push began, and whether it then fell
    /// (lost the success criterion) before the end.
    pub standing_at_push: Option<bool>,
    pub fell_after_push: Option<bool>,
}

#[derive(Debug, Clone, Serialize)]
pub struct EvalSummary {
    pub robot: String,
    pub init: String,
    pub conditions: Conditions,
    pub runs: usize,
    pub successes: usize,
    pub success_rate: f64,
    /// Runs that passed the stance test as well.
    pub on_all_feet: usize,
    /// Runs with no joint past its velocity limit, and those of them on all feet.
    pub within_limits: usize,
    pub on_all_feet_within_limits: usize,
    /// Runs whose simulation blew up (ended there, counted as failures).
    pub unstable: usize,
    pub mean_first_success_s: Option<f64>,
    /// Why the runs that stood by IV.E failed the stance test, from their last states.
    pub stance_misses: StanceMisses,
    /// With a push: the share of runs standing at the push that fell.
    pub fall_rate: Option<f64>,
    pub results: Vec<RunResult>,
}

/// What differs from training in an evaluation.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Conditions {
    /// Ground friction coefficient for every contact (training: 1.0).
    pub friction: Option<f64>,
    /// Ruggedness lambda = h / l of sloped ground; each run draws its own terrain.
    pub ruggedness: Option<f64>,
    /// Sideways push on the base, impulse per robot mass (N s / kg).
    pub push_impulse_per_kg: Option<f64>,
}

/// Successes and runs per start posture (a random fall counts as one start kind), in the order
/// the starts first appear: with `--init ksi`, how far up the graph the policies get up from.
pub fn by_start(results: &[RunResult]) -> Vec<(String, usize, usize)> {
    let mut rows: Vec<(String, usize, usize)> = Vec::new();
    for r in results {
        let i = match rows.iter().position(|row| row.0 == r.start) {
            Some(i) => i,
            None => {
                rows.push((r.start.clone(), 0, 0));
                rows.len() - 1
            }
        };
        rows[i].1 += r.success as usize;
        rows[i].2 += 1;
    }
    rows
}

#[derive(Debug, Clone)]
pub struct EvalSetup {
    pub init: InitMode,
    pub conditions: Conditions,
    /// Domain randomisation of every run (`--randomize`); None: the nominal robot, whatever
    /// the policy was trained with.
    pub randomize: Option<getup_task::randomize::Randomize>,
}

/// A policy folder with the robot and task settings its header records.
#[derive(Debug, Clone)]
pub struct PolicyInfo {
    pub path: PathBuf,
    /// The robot the header names (a bundled name or a path).
    pub robot: String,
    /// Where to load it from: the policy's own copy, or `robot` for policies without one.
    pub robot_source: String,
    pub task: TaskConfig,
}

/// A policy folder, or a training run's folder: then its `best/` (else its `policy/`).
pub fn policy_dir(path: &Path) -> PathBuf {
    let holds_policy = |d: &Path| d.join("policy.json").is_file();
    if holds_policy(path) {
        return path.to_path_buf();
    }
    ["best", "policy"]
        .iter()
        .map(|sub| path.join(sub))
        .find(|d| holds_policy(d))
        .unwrap_or_else(|| path.to_path_buf())
}

pub fn policy_info(path: &Path) -> Result<PolicyInfo> {
    let dir = &policy_dir(path);
    let meta = getup_rl::checkpoint::read_meta(dir).map_err(anyhow::Error::msg)?;
    let trained = getup_task::protocol::TrainedTask::from_header(&meta.task)
        .map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    let (robot, task) = (trained.robot, trained.task);
    Ok(PolicyInfo {
        path: dir.to_path_buf(),
        robot_source: robot_source(dir, &robot)?,
        robot,
        task,
    })
}

/// A policy with the environment it acts in, as trained, on flat ground.
pub struct PolicyEnv {
    pub robot: Arc<Robot>,
    pub task: TaskConfig,
    pub env: FallRecovery,
    pub policy: Policy,
}

/// Where a policy's robot loads from (its own copy, if it carries one), saying so on stderr when
/// the robot it names has changed since the policy was trained.
fn robot_source(policy: &Path, named: &str) -> Result<String> {
    let source =
        getup_task::policy_robot::robot_source(policy, named).map_err(anyhow::Error::msg)?;
    if let Some(note) = &source.note {
        eprintln!("note: {note}");
    }
    Ok(source.path)
}

/// Loads a policy folder and builds its robot's environment, starting from `init`.
pub fn policy_env(policy: &Path, init: &InitMode) -> Result<PolicyEnv> {
    let info = policy_info(policy)?;
    let robot = load_robot(&info.robot_source)?;
    let task = eval_task(&info.task, init);
    let env =
        FallRecovery::new(robot.clone(), task.clone(), init.clone()).map_err(anyhow::Error::msg)?;
    let policy = Policy::load(&info.path, Some((env.obs_dim(), env.act_dim())))
        .map_err(anyhow::Error::msg)?;
    Ok(PolicyEnv {
        robot,
        task,
        env,
        policy,
    })
}

/// Runs `runs` episodes of each policy from the same seeded starts, in parallel.
pub fn evaluate_policies(
    policies: &[PathBuf],
    runs: usize,
    setup: &EvalSetup,
) -> Result<EvalSummary> {
    if policies.is_empty() {
        bail!("no policy given");
    }
    let infos: Vec<PolicyInfo> = policies
        .iter()
        .map(|p| policy_info(p))
        .collect::<Result<_>>()?;
    let robot_name = infos[0].robot.clone();
    for info in &infos {
        if info.robot != robot_name {
            bail!(
                "{}: policy is for robot `{}`, the first policy for `{robot_name}`",
                info.path.display(),
                info.robot
            );
        }
    }
    let flat = load_robot(&infos[0].robot_source)?;
    let jobs: Vec<(usize, u64)> = (0..infos.len())
        .flat_map(|p| (0..runs as u64).map(move |i| (p, EVAL_SEED_BASE + i)))
        .collect();
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(jobs.len().max(1));
    let chunk = jobs.len().div_ceil(threads).max(1);
    let results: Vec<Result<Vec<RunResult>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .chunks(chunk)
            .map(|part| {
                let (infos, flat) = (&infos, flat.clone());
                scope.spawn(move || -> Result<Vec<RunResult>> {
                    let mut out = Vec::new();
                    for &(p, seed) in part {
                        out.push(run_episode(&infos[p], &flat, seed, setup)?);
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
    let on_all_feet = all.iter().filter(|r| r.on_all_feet).count();
    let within_limits = all.iter().filter(|r| r.within_limits).count();
    let on_all_feet_within_limits = all
        .iter()
        .filter(|r| r.on_all_feet && r.within_limits)
        .count();
    let unstable = all.iter().filter(|r| r.unstable).count();
    let firsts: Vec<f64> = all.iter().filter_map(|r| r.first_success_s).collect();
    let up: Vec<&RunResult> = all
        .iter()
        .filter(|r| r.standing_at_push == Some(true))
        .collect();
    let fall_rate = setup.conditions.push_impulse_per_kg.map(|_| {
        up.iter()
            .filter(|r| r.fell_after_push == Some(true))
            .count() as f64
            / up.len().max(1) as f64
    });
    Ok(EvalSummary {
        robot: robot_name,
        init: setup.init.to_string(),
        conditions: setup.conditions,
        runs: all.len(),
        successes,
        success_rate: successes as f64 / all.len().max(1) as f64,
        on_all_feet,
        within_limits,
        on_all_feet_within_limits,
        unstable,
        mean_first_success_s: (!firsts.is_empty())
            .then(|| firsts.iter().sum::<f64>() / firsts.len() as f64),
        fall_rate,
        stance_misses: {
            let names: Vec<String> = flat.spec.joints.iter().map(|j| j.name.clone()).collect();
            let standing = flat
                .spec
                .standing()
                .map(|p| p.joints.clone())
                .unwrap_or_default();
            StanceMisses::of(&all, &names, &standing)
        },
        results: all,
    })
}

/// What kept IV.E's stands off the stance test, judged in each one's last state: a reader's
/// first question when `on all feet` lags the success rate.
#[derive(Debug, Clone, Default, Serialize)]
pub struct StanceMisses {
    /// Runs that stood by IV.E but failed the stance test.
    pub runs: usize,
    /// Of those, ending with a foot off the ground.
    pub foot_up: usize,
    /// Ending with some joint beyond the tolerance of the standing posture.
    pub joint_off: usize,
    /// Ending with the base moving or turning faster than standing still allows.
    pub moving: usize,
    /// Ending inside every condition, having left them earlier in the last `STANCE_SECONDS`
    /// (a late step or sway).
    pub broke_earlier: usize,
    /// The joint most often furthest from standing in those runs, how often, and its mean
    /// offset there (rad).
    pub worst_joint: Option<(String, usize, f64)>,
    /// Mean over those runs of the joints beyond the tolerance: one arm held out, or a
    /// whole other posture (which the stance-shaped bonus, an RBF of the rms offsets, pays
    /// next to nothing).
    pub joints_beyond: f64,
    /// The joints beyond the tolerance in most of those runs (up to `MOST_OFTEN_BEYOND`), each
    /// with its count: the arms, or the legs, say where a fine-tuning has to go.
    pub most_often_beyond: Vec<(String, usize)>,
    /// Mean rms offsets from standing of the joints and of their PD targets (rad).
    pub joint_rms: f64,
    pub target_rms: f64,
}

/// How many of the joints most often off the posture `getup eval` names.
const MOST_OFTEN_BEYOND: usize = 5;

impl StanceMisses {
    fn of(results: &[RunResult], joint_names: &[String], standing: &[f64]) -> StanceMisses {
        use getup_task::stance::{STANCE_JOINT_TOLERANCE, STANCE_MAX_SPEED, STANCE_MAX_TURN_RATE};
        let missed: Vec<&RunResult> = results
            .iter()
            .filter(|r| r.success && !r.on_all_feet)
            .collect();
        let mut worst = vec![(0usize, 0.0f64); joint_names.len()];
        for r in &missed {
            let far = r
                .last_joints
                .iter()
                .zip(standing)
                .map(|(q, s)| (q - s).abs())
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((j, d)) = far
                && j < worst.len()
            {
                worst[j].0 += 1;
                worst[j].1 += d;
            }
        }
        let worst_joint = worst
            .iter()
            .enumerate()
            .filter(|(_, w)| w.0 > 0)
            .max_by_key(|(_, w)| w.0)
            .map(|(j, w)| (joint_names[j].clone(), w.0, w.1 / w.0 as f64));
        let s = |r: &&&RunResult| r.last_state;
        let mean = |value: &dyn Fn(&RunResult) -> f64| {
            missed.iter().map(|r| value(r)).sum::<f64>() / missed.len().max(1) as f64
        };
        // Per joint, the misses that ended with it beyond the tolerance.
        let mut beyond = vec![0usize; joint_names.len()];
        for r in &missed {
            for (j, (q, s)) in r.last_joints.iter().zip(standing).enumerate() {
                if (q - s).abs() > STANCE_JOINT_TOLERANCE && j < beyond.len() {
                    beyond[j] += 1;
                }
            }
        }
        let joints_beyond = beyond.iter().sum::<usize>() as f64 / missed.len().max(1) as f64;
        let mut beyond_counts: Vec<(String, usize)> = joint_names
            .iter()
            .cloned()
            .zip(beyond)
            .filter(|(_, n)| *n > 0)
            .collect();
        // Most often first; a stable sort keeps ties in joint order.
        beyond_counts.sort_by_key(|b| std::cmp::Reverse(b.1));
        beyond_counts.truncate(MOST_OFTEN_BEYOND);
        StanceMisses {
            most_often_beyond: beyond_counts,
            joints_beyond,
            joint_rms: mean(&|r| r.last_state.joint_rms),
            target_rms: mean(&|r| r.last_state.target_rms),
            runs: missed.len(),
            foot_up: missed.iter().filter(|r| !s(r).all_feet_down).count(),
            joint_off: missed
                .iter()
                .filter(|r| s(r).joint_offset > STANCE_JOINT_TOLERANCE)
                .count(),
            moving: missed
                .iter()
                .filter(|r| s(r).speed > STANCE_MAX_SPEED || s(r).turn_rate > STANCE_MAX_TURN_RATE)
                .count(),
            broke_earlier: missed.iter().filter(|r| s(r).holds()).count(),
            worst_joint,
        }
    }
}

/// The robot for one run: on flat ground, or on this run's own terrain.
fn robot_for_run(flat: &Arc<Robot>, conditions: &Conditions, seed: u64) -> Result<Arc<Robot>> {
    match conditions.ruggedness {
        Some(lambda) if lambda > 0.0 => {
            let terrain = Terrain::slopes(lambda, SLOPE_WIDTH, TERRAIN_HALF_EXTENT, seed);
            let path = find_robot(flat.name())?;
            Ok(Arc::new(Robot::load_on(&path, Some(&terrain))?))
        }
        _ => Ok(flat.clone()),
    }
}

fn run_episode(
    info: &PolicyInfo,
    flat: &Arc<Robot>,
    seed: u64,
    setup: &EvalSetup,
) -> Result<RunResult> {
    let robot = robot_for_run(flat, &setup.conditions, seed)?;
    let mut task = eval_task(&info.task, &setup.init);
    if let Some(r) = &setup.randomize {
        task.randomize = r.clone();
    }
    let mut env = FallRecovery::new(robot.clone(), task.clone(), setup.init.clone())
        .map_err(anyhow::Error::msg)?;
    let mut policy = Policy::load(&info.path, Some((env.obs_dim(), env.act_dim())))
        .map_err(anyhow::Error::msg)?;
    if let Some(mu) = setup.conditions.friction {
        env.world_mut().set_friction(mu);
    }
    let push = setup
        .conditions
        .push_impulse_per_kg
        .map(|j| Push::sideways(j, robot.total_mass, PUSH_AT_SECONDS, PUSH_SECONDS));
    env.set_push(push);
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.reset(seed, &mut obs);
    env.record_motor_peaks();
    let start = env.start_posture().unwrap_or("random fall").to_string();
    let dt = 1.0 / task.policy_hz;
    let push_step = push.map(|p| (p.start_seconds / dt).round() as usize);
    let mut first = None;
    // Whether it stood when the push began (before the push step acts), then fell.
    let (mut standing_at_push, mut fell) = ((push_step == Some(0)).then_some(false), false);
    let episode = getup_rl::run_episode(
        &mut env,
        &mut obs,
        |o| policy.act(o),
        |_, k, s| {
            if s.success && first.is_none() {
                first = Some(k as f64 * dt);
            }
            if standing_at_push == Some(true) && !s.success {
                fell = true;
            }
            if Some(k) == push_step {
                standing_at_push = Some(s.success);
            }
            true
        },
    );
    let (ret, last) = (episode.episode_return, episode.last);
    let limits = robot.spec.velocity_limits();
    let within_limits = env
        .take_motor_peaks()
        .is_some_and(|p| p.within_velocity_limits(&limits));
    Ok(RunResult {
        policy: info.path.display().to_string(),
        start_seed: seed,
        start,
        success: last.success && !last.unstable,
        on_all_feet: last.success && !last.unstable && env.stance_held(),
        within_limits: within_limits && !last.unstable,
        unstable: last.unstable,
        last_state: env.stance_inputs(),
        randomization: env.randomization().cloned(),
        last_joints: {
            let mut q = vec![0.0; env.robot().dof()];
            env.world().joint_positions(&mut q);
            q
        },
        first_success_s: first,
        final_height: env.status().base_height,
        episode_return: ret,
        standing_at_push,
        fell_after_push: standing_at_push.map(|up| up && fell),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use getup_task::stance::StanceInputs;

    fn run(success: bool, on_all_feet: bool, feet: bool, joints: [f64; 2]) -> RunResult {
        let standing = [0.0, 1.0];
        let offset = (joints[0] - standing[0])
            .abs()
            .max((joints[1] - standing[1]).abs());
        RunResult {
            policy: "p".into(),
            start_seed: 0,
            start: "random fall".into(),
            success,
            on_all_feet,
            within_limits: true,
            unstable: false,
            last_state: StanceInputs {
                success,
                all_feet_down: feet,
                joint_offset: offset,
                joint_rms: offset,
                target_rms: 0.0,
                feet_down: if feet { 1.0 } else { 0.5 },
                speed: 0.0,
                turn_rate: 0.0,
            },
            last_joints: joints.to_vec(),
            randomization: None,
            first_success_s: Some(1.0),
            final_height: 0.3,
            episode_return: 0.0,
            standing_at_push: None,
            fell_after_push: None,
        }
    }

    #[test]
    fn stance_misses_name_the_cause_and_the_furthest_joint() {
        let names = ["hip".to_string(), "knee".to_string()];
        let results = [
            run(true, true, true, [0.0, 1.0]),   // on all feet: not a miss
            run(false, false, true, [2.0, 1.0]), // fell: not a stand
            run(true, false, true, [0.1, 1.6]),  // knee 0.6 off
            run(true, false, true, [0.0, 1.8]),  // knee 0.8 off
            run(true, false, false, [0.5, 1.1]), // foot up, hip 0.5 off
            run(true, false, true, [0.1, 1.2]),  // in the stance at the end, not throughout
        ];
        let m = StanceMisses::of(&results, &names, &[0.0, 1.0]);
        assert_eq!((m.runs, m.foot_up, m.joint_off, m.moving), (4, 1, 3, 0));
        assert_eq!(m.broke_earlier, 1);
        let (joint, n, mean) = m.worst_joint.unwrap();
        assert_eq!((joint.as_str(), n), ("knee", 3));
        assert!((mean - 1.6 / 3.0).abs() < 1e-9, "{mean}");
        // One joint beyond 0.35 rad in three of the four misses, none in the fourth.
        assert!((m.joints_beyond - 0.75).abs() < 1e-9, "{}", m.joints_beyond);
        assert_eq!(
            m.most_often_beyond,
            [("knee".to_string(), 2), ("hip".to_string(), 1)]
        );
        assert!((m.joint_rms - (0.6 + 0.8 + 0.5 + 0.2) / 4.0).abs() < 1e-9);
    }
}
