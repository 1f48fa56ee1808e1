//! Simulation throughput for `getup bench`: raw MuJoCo steps, the task's steps one environment
//! at a time and batched, and independent environments one per thread (the machine's ceiling).

use getup_rl::{Env, VecEnv};
use getup_task::{FallRecovery, InitMode, TaskConfig};
use rand::{Rng, SeedableRng};
use std::time::Instant;

fn per_second(count: usize, start: Instant) -> f64 {
    count as f64 / start.elapsed().as_secs_f64()
}

/// Raw MuJoCo steps/s with random PD targets held for 20 steps (no task code at all).
pub(crate) fn physics_rate(robot: &std::sync::Arc<getup_sim::Robot>, seconds: f64) -> f64 {
    let cfg = TaskConfig::default();
    let mut env =
        FallRecovery::new(robot.clone(), cfg.clone(), InitMode::Ksi).expect("robot checked");
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.reset(0, &mut obs);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let n = robot.dof();
    let mut targets = vec![0.0; n];
    let (start, mut steps) = (Instant::now(), 0usize);
    while start.elapsed().as_secs_f64() < seconds {
        for (i, t) in targets.iter_mut().enumerate() {
            let [lo, hi] = robot.joints[i].action_range;
            *t = rng.random_range(lo..hi);
        }
        for _ in 0..cfg.substeps() {
            env.world_mut().pd_step(&targets);
        }
        steps += cfg.substeps();
        if steps % 5000 == 0 {
            env.reset(steps as u64, &mut obs);
        }
    }
    per_second(steps, start)
}

/// How a batch of environments is stepped.
#[derive(Clone, Copy)]
pub(crate) enum Stepping {
    /// All environments one step at a time ([`VecEnv::step`]): each step waits for the slowest.
    Lockstep,
    /// Each environment this many steps on its own ([`VecEnv::run_each`]), as training collects.
    Rounds(usize),
}

/// Task policy steps/s (physics + filters + observation + reward) with `n_envs` environments, and
/// the share of the wall-clock time spent outside MuJoCo's step (the task's own overhead, measured
/// in the same run, so on the same states and contacts).
pub(crate) fn task_rate(
    robot: &std::sync::Arc<getup_sim::Robot>,
    n_envs: usize,
    stepping: Stepping,
    seconds: f64,
) -> (f64, f64) {
    let envs: Vec<_> = (0..n_envs)
        .map(|_| {
            FallRecovery::new(robot.clone(), TaskConfig::default(), InitMode::Ksi)
                .expect("robot checked")
        })
        .collect();
    let mut v = VecEnv::new(envs, 0);
    let (d, a) = (v.obs_dim(), v.act_dim());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut env_rngs: Vec<_> = (0..n_envs as u64)
        .map(rand_chacha::ChaCha8Rng::seed_from_u64)
        .collect();
    let mut next = vec![0.0f32; n_envs * d];
    let mut out = vec![Default::default(); n_envs];
    // The first resets' settling ran before the clock started: count only what follows.
    let physics_time = |v: &VecEnv<FallRecovery>| -> f64 {
        v.envs()
            .iter()
            .map(|e| e.world().physics_time().as_secs_f64())
            .sum()
    };
    let physics_before = physics_time(&v);
    let (start, mut steps) = (Instant::now(), 0usize);
    while start.elapsed().as_secs_f64() < seconds {
        match stepping {
            Stepping::Lockstep => {
                let actions: Vec<f32> = (0..n_envs * a)
                    .map(|_| rng.random_range(-1.0..1.0))
                    .collect();
                v.step(&actions, &mut next, &mut out);
                steps += n_envs;
            }
            Stepping::Rounds(round) => {
                v.run_each(&mut env_rngs, |mut slot, rng| {
                    let (mut action, mut next) = (vec![0.0f32; a], vec![0.0f32; d]);
                    for _ in 0..round {
                        action
                            .iter_mut()
                            .for_each(|x| *x = rng.random_range(-1.0..1.0));
                        slot.step_into(&action, &mut next);
                    }
                });
                steps += n_envs * round;
            }
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let physics = physics_time(&v) - physics_before;
    let threads = n_envs.min(std::thread::available_parallelism().map_or(1, |n| n.get()));
    (steps as f64 / wall, 1.0 - physics / (wall * threads as f64))
}

/// Task steps/s of `threads` threads that each step their own `envs_per_thread` environments in
/// turn with no synchronisation at all: the most this machine gives for this workload (shared
/// caches, memory bandwidth and clock limit it, not our code), against which the batched scaling
/// is judged. With as many environments in all as the batched run, it also carries their
/// larger working set, so that what is left between the two is the cost of stepping in lockstep.
pub(crate) fn independent_task_rate(
    robot: &std::sync::Arc<getup_sim::Robot>,
    threads: usize,
    envs_per_thread: usize,
    seconds: f64,
) -> f64 {
    let steps: usize = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|t| {
                scope.spawn(move || {
                    let mut envs: Vec<_> = (0..envs_per_thread)
                        .map(|_| {
                            FallRecovery::new(robot.clone(), TaskConfig::default(), InitMode::Ksi)
                                .expect("robot checked")
                        })
                        .collect();
                    let mut obs = vec![0.0f32; envs[0].obs_dim()];
                    for (i, env) in envs.iter_mut().enumerate() {
                        env.reset((t * envs_per_thread + i) as u64, &mut obs);
                    }
                    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(t as u64);
                    let mut action = vec![0.0f32; envs[0].act_dim()];
                    let (start, mut steps) = (Instant::now(), 0usize);
                    while start.elapsed().as_secs_f64() < seconds {
                        let env = &mut envs[steps % envs_per_thread];
                        action
                            .iter_mut()
                            .for_each(|x| *x = rng.random_range(-1.0..1.0));
                        if env.step(&action, &mut obs).done() {
                            env.reset((steps + t) as u64, &mut obs);
                        }
                        steps += 1;
                    }
                    steps
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|w| w.join().expect("bench thread"))
            .sum()
    });
    steps as f64 / seconds
}
