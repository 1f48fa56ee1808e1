//! The actor on its own: a frozen copy of its flat parameters that turns observations into
//! actions, on the same kernels as the update ([`crate::kernel::forward`]). Exploration, test
//! rollouts and loaded policies all act through it.

use crate::kernel::{self, MlpLayout, Tape};
use crate::sac::SacConfig;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::sync::Arc;

/// A frozen actor that samples actions (see [`crate::Sac::sampler`]).
#[derive(Clone)]
pub struct ActorSampler {
    layout: MlpLayout,
    params: Arc<[f32]>,
    /// The policy's log-std bounds (a smooth squash keeps it inside).
    log_std: (f32, f32),
    obs_dim: usize,
    act_dim: usize,
    rng: ChaCha8Rng,
    tape: Tape,
}

impl ActorSampler {
    /// The actor of `cfg`'s shape with parameters `params` (flat, [`MlpLayout`]'s order).
    pub fn new(
        cfg: &SacConfig,
        obs_dim: usize,
        act_dim: usize,
        params: Vec<f32>,
        seed: u64,
    ) -> Self {
        let layout = actor_layout(cfg, obs_dim, act_dim);
        assert_eq!(
            params.len(),
            layout.len(),
            "actor parameters of another shape"
        );
        ActorSampler {
            layout,
            params: params.into(),
            log_std: (cfg.log_std_min as f32, cfg.log_std_max as f32),
            obs_dim,
            act_dim,
            rng: ChaCha8Rng::seed_from_u64(seed),
            tape: Tape::default(),
        }
    }

    /// The same frozen actor with its own noise stream (one per environment, so that each
    /// environment's actions do not depend on the order the environments ran in).
    pub fn reseeded(&self, seed: u64) -> ActorSampler {
        ActorSampler {
            rng: ChaCha8Rng::seed_from_u64(seed),
            ..self.clone()
        }
    }

    /// The parameters, flat.
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// The deterministic action's network, layer by layer (inputs, outputs, weight row-major
    /// inputs x outputs, bias): the output layer keeps its mean half (the action is tanh of it).
    pub fn mean_layers(&self) -> Vec<(usize, usize, Vec<f32>, Vec<f32>)> {
        self.layout.dense_layers(&self.params, self.act_dim)
    }

    /// Actions for `rows` normalised observations: tanh(mean) when `deterministic`, else a
    /// sample tanh(mean + std eps) of the tanh-Gaussian.
    pub fn act(&mut self, obs: &[f32], rows: usize, deterministic: bool) -> Vec<f32> {
        assert_eq!(
            obs.len(),
            rows * self.obs_dim,
            "observations of another size"
        );
        let tape = &mut self.tape;
        kernel::forward(&self.layout, &self.params, rows, tape, |x| {
            x.copy_from_slice(obs)
        });
        let a = self.act_dim;
        let (lo, hi) = self.log_std;
        let half_span = 0.5 * (hi - lo);
        let mut actions = Vec::with_capacity(rows * a);
        for row in self.tape.output.chunks_exact(2 * a) {
            let (mean, raw) = row.split_at(a);
            if deterministic {
                actions.extend(mean.iter().map(|m| m.tanh()));
            } else {
                for (m, r) in mean.iter().zip(raw) {
                    let log_std = (r.tanh() + 1.0) * half_span + lo;
                    let eps: f32 = StandardNormal.sample(&mut self.rng);
                    actions.push((m + log_std.exp() * eps).tanh());
                }
            }
        }
        actions
    }
}

/// The actor's layout: observations in, mean and raw log-std of every action out.
pub fn actor_layout(cfg: &SacConfig, obs_dim: usize, act_dim: usize) -> MlpLayout {
    MlpLayout::new(obs_dim, &cfg.hidden, 2 * act_dim)
}

/// The twin critics' layout (one twin; the flat vector holds both, q1 then q2).
pub fn critic_layout(cfg: &SacConfig, obs_dim: usize, act_dim: usize) -> MlpLayout {
    MlpLayout::new(obs_dim + act_dim, &cfg.hidden, 1)
}
