//! The off-policy loop: many environments collect transitions into the replay buffer while SAC
//! updates at a set update-to-data ratio. Generic over any [`Env`].

use crate::checkpoint::{
    CheckpointError, PolicyMeta, TrainerState, load_checkpoint, save_checkpoint,
};
use crate::env::Env;
use crate::normalizer::Normalizer;
use crate::replay::{Batch, Replay};
use crate::sac::{Sac, SacConfig, UpdateStats};
use crate::vec_env::{VecEnv, VecStep};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearnerConfig {
    /// Environments stepped in parallel.
    pub num_envs: usize,
    /// Transitions collected with uniform random actions before learning starts.
    pub warmup_steps: usize,
    /// Gradient updates per collected transition (update-to-data ratio).
    pub updates_per_step: f64,
    pub seed: u64,
}

impl Default for LearnerConfig {
    fn default() -> Self {
        LearnerConfig {
            num_envs: 8,
            warmup_steps: 10_000,
            updates_per_step: 0.25,
            seed: 0,
        }
    }
}

/// Statistics of one `run` call.
#[derive(Debug, Clone, Default)]
pub struct CollectStats {
    pub transitions: usize,
    pub updates: usize,
    pub episodes_done: usize,
    pub unstable: usize,
    pub last_update: Option<UpdateStats>,
    /// Sum of rewards and success flags of episodes that ended during the call.
    pub episode_returns: Vec<f64>,
    pub episode_successes: Vec<bool>,
}

pub struct Learner<E: Env> {
    pub cfg: LearnerConfig,
    pub sac: Sac,
    pub replay: Replay,
    pub normalizer: Normalizer,
    envs: VecEnv<E>,
    rng: ChaCha8Rng,
    batch: Batch,
    /// Fractional updates owed (keeps the ratio exact over time).
    update_credit: f64,
    pub transitions: u64,
    running_return: Vec<f64>,
}

impl<E: Env> Learner<E> {
    pub fn new(cfg: LearnerConfig, sac_cfg: SacConfig, envs: Vec<E>) -> Learner<E> {
        assert_eq!(envs.len(), cfg.num_envs, "one environment per num_envs");
        let envs = VecEnv::new(envs, cfg.seed.wrapping_mul(1_000_003));
        let (d, a) = (envs.obs_dim(), envs.act_dim());
        let n = envs.len();
        Learner {
            sac: Sac::new(sac_cfg.clone(), d, a, cfg.seed),
            replay: Replay::new(sac_cfg.replay_capacity, d, a),
            normalizer: Normalizer::new(d),
            rng: ChaCha8Rng::seed_from_u64(cfg.seed ^ 0xC011EC7),
            batch: Batch::default(),
            update_credit: 0.0,
            transitions: 0,
            running_return: vec![0.0; n],
            envs,
            cfg,
        }
    }

    pub fn envs(&self) -> &VecEnv<E> {
        &self.envs
    }

    pub fn envs_mut(&mut self) -> &mut VecEnv<E> {
        &mut self.envs
    }

    pub fn policy_meta(&self, task: serde_json::Value) -> PolicyMeta {
        PolicyMeta {
            getup_version: env!("CARGO_PKG_VERSION").to_string(),
            obs_dim: self.sac.obs_dim,
            act_dim: self.sac.act_dim,
            sac: self.sac.cfg.clone(),
            normalizer: self.normalizer.clone(),
            task,
        }
    }

    /// Saves a resumable checkpoint; `extra` carries the caller's counters.
    pub fn save(
        &self,
        dir: &Path,
        task: serde_json::Value,
        extra: serde_json::Value,
    ) -> Result<(), CheckpointError> {
        let state = TrainerState {
            sac_state: self.sac.state(),
            transitions: self.transitions,
            learner_rng: self.rng.clone(),
            update_credit: self.update_credit,
            extra,
        };
        save_checkpoint(
            dir,
            &self.sac,
            &self.policy_meta(task),
            &state,
            &self.replay,
        )
    }

    /// Restores a checkpoint written by [`Learner::save`]; returns the task header and the
    /// caller's counters. Environments start fresh episodes.
    pub fn resume(
        &mut self,
        dir: &Path,
    ) -> Result<(serde_json::Value, serde_json::Value), CheckpointError> {
        let (meta, state) = load_checkpoint(dir, &mut self.sac, &mut self.replay)?;
        self.normalizer = meta.normalizer;
        self.transitions = state.transitions;
        self.rng = state.learner_rng;
        self.update_credit = state.update_credit;
        Ok((meta.task, state.extra))
    }

    /// Collects at least `transitions` transitions (whole batches of all environments),
    /// updating as it goes.
    pub fn run(&mut self, transitions: usize) -> CollectStats {
        let mut stats = CollectStats::default();
        let (n, d, a) = (self.envs.len(), self.envs.obs_dim(), self.envs.act_dim());
        let mut next = vec![0.0f32; n * d];
        let mut out = vec![VecStep::default(); n];
        let mut reference = vec![0.0f32; n * a];
        while stats.transitions < transitions {
            let obs = self.envs.observations().to_vec();
            for (i, env) in self.envs.envs().iter().enumerate() {
                if !env.action_reference(&mut reference[i * a..(i + 1) * a]) {
                    reference[i * a..(i + 1) * a]
                        .iter_mut()
                        .for_each(|r| *r = 0.0);
                }
            }
            let actions: Vec<f32> = if (self.transitions as usize) < self.cfg.warmup_steps {
                (0..n * a)
                    .map(|_| self.rng.random_range(-1.0..1.0))
                    .collect()
            } else {
                let mut x = obs.clone();
                self.normalizer.apply(&mut x);
                self.sac.act(&x, n, false)
            };
            self.envs.step(&actions, &mut next, &mut out);
            for i in 0..n {
                let s = out[i].step;
                if s.unstable {
                    stats.unstable += 1;
                } else {
                    let row = |v: &[f32], k: usize| v[i * k..(i + 1) * k].to_vec();
                    self.replay.push(
                        &row(&obs, d),
                        &row(&actions, a),
                        s.reward,
                        &row(&next, d),
                        s.terminated,
                        &row(&reference, a),
                    );
                    self.normalizer.update(&next[i * d..(i + 1) * d]);
                    self.running_return[i] += s.reward as f64;
                }
                if s.done() {
                    stats.episodes_done += 1;
                    stats.episode_returns.push(self.running_return[i]);
                    stats.episode_successes.push(s.success);
                    self.running_return[i] = 0.0;
                }
            }
            stats.transitions += n;
            self.transitions += n as u64;
            if (self.transitions as usize) >= self.cfg.warmup_steps
                && self.replay.len() >= self.sac.cfg.batch_size
            {
                self.update_credit += n as f64 * self.cfg.updates_per_step;
                while self.update_credit >= 1.0 {
                    self.update_credit -= 1.0;
                    stats.last_update = Some(self.update_once());
                    stats.updates += 1;
                }
            }
        }
        stats
    }

    fn update_once(&mut self) -> UpdateStats {
        self.replay
            .sample(self.sac.cfg.batch_size, &mut self.rng, &mut self.batch);
        self.normalizer.apply(&mut self.batch.obs);
        self.normalizer.apply(&mut self.batch.next_obs);
        self.sac.update(&self.batch)
    }
}

/// Runs one episode with the deterministic mean action; returns (return, success at the end,
/// steps). `start` resets the environment.
pub fn evaluate<E: Env>(
    env: &mut E,
    sac: &mut Sac,
    normalizer: &Normalizer,
    start: impl FnOnce(&mut E, &mut [f32]),
) -> (f64, bool, usize) {
    let mut obs = vec![0.0f32; env.obs_dim()];
    start(env, &mut obs);
    let (mut ret, mut steps) = (0.0, 0);
    loop {
        let mut x = obs.clone();
        normalizer.apply(&mut x);
        let a = sac.act(&x, 1, true);
        let s = env.step(&a, &mut obs);
        ret += s.reward as f64;
        steps += 1;
        if s.done() {
            return (ret, s.success && !s.unstable, steps);
        }
    }
}
