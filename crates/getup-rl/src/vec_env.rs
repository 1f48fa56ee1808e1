//! Many environments stepped together, one thread per chunk, deterministic in result.

use crate::env::{Env, Step};

/// A batch of environments that resets each one when its episode ends.
pub struct VecEnv<E: Env> {
    envs: Vec<E>,
    obs: Vec<f32>,
    obs_dim: usize,
    act_dim: usize,
    /// Seed of the next episode of each environment.
    next_seed: Vec<u64>,
    seed_stride: u64,
}

/// The outcome of one batched step for one environment.
#[derive(Debug, Clone, Copy, Default)]
pub struct VecStep {
    pub step: Step,
    /// The observation the step produced (before any automatic reset) is in `final_obs`.
    pub reset: bool,
}

impl<E: Env> VecEnv<E> {
    /// Environment `i` runs episodes seeded `base_seed + i`, `base_seed + i + n`, ...
    pub fn new(envs: Vec<E>, base_seed: u64) -> Self {
        assert!(!envs.is_empty());
        let obs_dim = envs[0].obs_dim();
        let act_dim = envs[0].act_dim();
        let n = envs.len();
        let mut v = VecEnv {
            obs: vec![0.0; n * obs_dim],
            envs,
            obs_dim,
            act_dim,
            next_seed: (0..n as u64).map(|i| base_seed + i).collect(),
            seed_stride: n as u64,
        };
        for i in 0..n {
            v.reset_one(i);
        }
        v
    }

    pub fn len(&self) -> usize {
        self.envs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// Current observations, `len() x obs_dim`, row-major.
    pub fn observations(&self) -> &[f32] {
        &self.obs
    }

    pub fn envs(&self) -> &[E] {
        &self.envs
    }

    fn reset_one(&mut self, i: usize) {
        let seed = self.next_seed[i];
        self.next_seed[i] += self.seed_stride;
        let d = self.obs_dim;
        self.envs[i].reset(seed, &mut self.obs[i * d..(i + 1) * d]);
    }

    /// Steps every environment with its row of `actions` (`len() x act_dim`). The next
    /// observation of each is written to `next_obs` (`len() x obs_dim`); environments whose
    /// episode ended are reset, and `observations()` then holds their new first observation.
    pub fn step(&mut self, actions: &[f32], next_obs: &mut [f32], out: &mut [VecStep]) {
        let (d, a) = (self.obs_dim, self.act_dim);
        let n = self.envs.len();
        let threads = std::thread::available_parallelism()
            .map_or(1, |t| t.get())
            .min(n);
        let chunk = n.div_ceil(threads);
        let step_chunk = |envs: &mut [E], acts: &[f32], obs: &mut [f32], outs: &mut [VecStep]| {
            for (k, env) in envs.iter_mut().enumerate() {
                let s = env.step(&acts[k * a..(k + 1) * a], &mut obs[k * d..(k + 1) * d]);
                outs[k] = VecStep {
                    step: s,
                    reset: s.done(),
                };
            }
        };
        if threads == 1 {
            // One chunk: step here, without handing work to another thread.
            step_chunk(&mut self.envs, actions, next_obs, out);
        } else {
            // A rayon pool measured no faster here than scoped threads (noisy machine); kept simple.
            std::thread::scope(|scope| {
                let work = self
                    .envs
                    .chunks_mut(chunk)
                    .zip(actions.chunks(chunk * a))
                    .zip(next_obs.chunks_mut(chunk * d))
                    .zip(out.chunks_mut(chunk));
                for (((envs, acts), obs), outs) in work {
                    scope.spawn(move || step_chunk(envs, acts, obs, outs));
                }
            });
        }
        for i in 0..n {
            if out[i].reset {
                self.reset_one(i);
            } else {
                self.obs[i * d..(i + 1) * d].copy_from_slice(&next_obs[i * d..(i + 1) * d]);
            }
        }
    }
}
