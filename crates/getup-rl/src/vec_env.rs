//! Many environments stepped together, one rayon task each, deterministic in result.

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

    /// The environments, to change what their later episodes do (the observations of the
    /// episodes under way are not read again).
    pub fn envs_mut(&mut self) -> &mut [E] {
        &mut self.envs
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
    ///
    /// One rayon task per environment, reset included: work-stealing evens out environments
    /// whose steps cost more (more contacts, a settling reset), where fixed chunks wait for
    /// the slowest. Each environment's seeds are its own, so the result does not depend on
    /// which thread ran it. Every call still waits for its slowest environment: to step many
    /// times without that, see [`VecEnv::run_each`].
    pub fn step(&mut self, actions: &[f32], next_obs: &mut [f32], out: &mut [VecStep]) {
        let (a, d) = (self.act_dim, self.obs_dim);
        let mut jobs: Vec<_> = actions
            .chunks(a)
            .zip(next_obs.chunks_mut(d))
            .zip(out.iter_mut())
            .collect();
        self.run_each(&mut jobs, |mut slot, ((act, next), o)| {
            **o = slot.step_into(act, next);
        });
    }

    /// Hands each environment, with its own state from `states` (one per environment), to `f`
    /// in a rayon task of its own, and returns what each gave back, in environment order.
    /// Inside, `f` may step its environment as often as it likes: environments do not wait for
    /// each other between steps, only at the end (sampling in lockstep with [`VecEnv::step`]
    /// waits for the slowest environment at every step). Results do not depend on the threads
    /// as long as `f` draws its randomness from its own state.
    pub fn run_each<S: Send, R: Send>(
        &mut self,
        states: &mut [S],
        f: impl Fn(EnvSlot<'_, E>, &mut S) -> R + Sync,
    ) -> Vec<R> {
        use rayon::prelude::*;
        assert_eq!(states.len(), self.envs.len(), "one state per environment");
        let slots = self.slots();
        if rayon::current_num_threads() == 1 || slots.len() == 1 {
            // Nothing to share: run here, without handing work to another thread.
            slots
                .into_iter()
                .zip(states.iter_mut())
                .map(|(slot, st)| f(slot, st))
                .collect()
        } else {
            slots
                .into_par_iter()
                .zip(states.par_iter_mut())
                .map(|(slot, st)| f(slot, st))
                .collect()
        }
    }

    fn slots(&mut self) -> Vec<EnvSlot<'_, E>> {
        let (d, stride) = (self.obs_dim, self.seed_stride);
        self.envs
            .iter_mut()
            .zip(self.obs.chunks_mut(d))
            .zip(self.next_seed.iter_mut())
            .enumerate()
            .map(|(index, ((env, obs), next_seed))| EnvSlot {
                index,
                env,
                obs,
                next_seed,
                seed_stride: stride,
            })
            .collect()
    }
}

/// One environment of a [`VecEnv`], lent out with its current observation and its seeds.
pub struct EnvSlot<'a, E: Env> {
    /// The environment's place in the batch.
    pub index: usize,
    env: &'a mut E,
    obs: &'a mut [f32],
    next_seed: &'a mut u64,
    seed_stride: u64,
}

impl<E: Env> EnvSlot<'_, E> {
    pub fn env(&self) -> &E {
        self.env
    }

    /// The observation the next action answers.
    pub fn observation(&self) -> &[f32] {
        self.obs
    }

    /// Steps with `action`, writes the observation the step produced to `next` and, when the
    /// episode ended, resets into the environment's next seed (`observation()` then holds the
    /// new episode's first observation), as [`VecEnv::step`] does.
    pub fn step_into(&mut self, action: &[f32], next: &mut [f32]) -> VecStep {
        self.step_into_observed(action, next, |_| {})
    }

    /// As [`EnvSlot::step_into`], with `observe` shown the environment right after its step,
    /// before an ended episode resets it (its metrics are the step's).
    pub fn step_into_observed(
        &mut self,
        action: &[f32],
        next: &mut [f32],
        observe: impl FnOnce(&E),
    ) -> VecStep {
        let s = self.env.step(action, next);
        observe(self.env);
        if s.done() {
            self.env.reset(*self.next_seed, self.obs);
            *self.next_seed += self.seed_stride;
        } else {
            self.obs.copy_from_slice(next);
        }
        VecStep {
            step: s,
            reset: s.done(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::toy::PointMass;

    /// Steps `n` point masses through several episodes (resets included) with actions that
    /// depend on the observations; returns every step's observations and outcomes.
    fn run(n: usize, steps: usize) -> (Vec<f32>, Vec<Step>) {
        let mut v = VecEnv::new((0..n).map(|_| PointMass::new()).collect(), 7);
        let (mut obs_log, mut steps_log) = (vec![], vec![]);
        let mut next = vec![0.0; n * 4];
        let mut out = vec![VecStep::default(); n];
        for _ in 0..steps {
            let actions: Vec<f32> = v
                .observations()
                .chunks(4)
                .flat_map(|o| [-o[0] - o[2], 0.5 - o[1]])
                .collect();
            v.step(&actions, &mut next, &mut out);
            obs_log.extend_from_slice(&next);
            obs_log.extend_from_slice(v.observations());
            steps_log.extend(out.iter().map(|o| o.step));
        }
        (obs_log, steps_log)
    }

    #[test]
    fn batched_steps_and_resets_match_one_env_at_a_time() {
        let (n, steps) = (6, 3 * PointMass::HORIZON + 5);
        let (obs, outcomes) = run(n, steps);
        // The same, serially: environment i's k-th episode is seeded 7 + i + k n.
        let mut envs: Vec<_> = (0..n).map(|_| PointMass::new()).collect();
        let mut cur = vec![vec![0.0f32; 4]; n];
        let mut episode = vec![0u64; n];
        for (i, e) in envs.iter_mut().enumerate() {
            e.reset(7 + i as u64, &mut cur[i]);
        }
        let (mut want_obs, mut want_steps) = (vec![], vec![]);
        let mut resets = 0;
        for _ in 0..steps {
            let mut next = vec![vec![0.0f32; 4]; n];
            for i in 0..n {
                let a = [-cur[i][0] - cur[i][2], 0.5 - cur[i][1]];
                let s = envs[i].step(&a, &mut next[i]);
                want_steps.push(s);
                cur[i] = next[i].clone();
                if s.done() {
                    episode[i] += 1;
                    resets += 1;
                    envs[i].reset(7 + i as u64 + episode[i] * n as u64, &mut cur[i]);
                }
            }
            want_obs.extend(next.concat());
            want_obs.extend(cur.concat());
        }
        assert_eq!(
            resets,
            3 * n,
            "the run spans several episodes of each environment"
        );
        assert_eq!(outcomes, want_steps);
        assert_eq!(obs, want_obs);
    }

    #[test]
    fn environments_running_on_their_own_match_lockstep_steps() {
        let (n, steps) = (5, 2 * PointMass::HORIZON + 7);
        let (lockstep_obs, lockstep_steps) = run(n, steps);
        let on = |threads: usize| {
            let mut v = VecEnv::new((0..n).map(|_| PointMass::new()).collect(), 7);
            let mut counts = vec![0usize; n];
            let logs = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    v.run_each(&mut counts, |mut slot, count| {
                        let mut log = vec![];
                        let mut next = [0.0f32; 4];
                        for _ in 0..steps {
                            let o = slot.observation();
                            let a = [-o[0] - o[2], 0.5 - o[1]];
                            let s = slot.step_into(&a, &mut next);
                            log.push((s.step, next.to_vec(), slot.observation().to_vec()));
                            *count += 1;
                        }
                        log
                    })
                });
            assert_eq!(counts, vec![steps; n]);
            logs
        };
        for threads in [1, 3] {
            let logs = on(threads);
            for (k, outcomes) in lockstep_steps.chunks(n).enumerate() {
                for i in 0..n {
                    let (step, next, obs) = &logs[i][k];
                    assert_eq!(*step, outcomes[i], "env {i}, step {k}");
                    let at = |half: usize| (2 * k + half) * n * 4 + i * 4;
                    assert_eq!(next[..], lockstep_obs[at(0)..at(0) + 4]);
                    assert_eq!(obs[..], lockstep_obs[at(1)..at(1) + 4]);
                }
            }
        }
    }

    #[test]
    fn results_do_not_depend_on_the_number_of_threads() {
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| run(5, 2 * PointMass::HORIZON + 3))
        };
        let one = on(1);
        assert_eq!(one, on(3));
        assert_eq!(one, on(4));
    }
}
