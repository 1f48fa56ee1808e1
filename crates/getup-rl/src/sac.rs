//! Soft Actor-Critic (III.D, Table II) with the smoothing loss of III.E, eq. (2)-(3).

use crate::fused::{AdamW, flatten, polyak, unflatten};
use crate::nets::{Actor, Critic};
use crate::replay::Batch;
use burn::module::{Module, ModuleMapper, Param};
use burn::prelude::*;
use burn::tensor::TensorData;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// How the entropy temperature alpha is set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Entropy {
    /// Automatic tuning toward a target entropy of `target_per_dim * act_dim` (SAC v2).
    Auto {
        initial_alpha: f64,
        target_per_dim: f64,
    },
    /// A fixed coefficient (0 in the paper authors' earlier runs, with bounded log-std).
    Fixed { alpha: f64 },
}

/// Table II and III.C-E. Every default is the paper's value unless said otherwise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SacConfig {
    pub hidden: Vec<usize>,
    pub discount: f64,
    /// Polyak coefficient tau: target <- tau * online + (1 - tau) * target ("target update 0.999").
    pub tau: f64,
    pub learning_rate: f64,
    pub weight_decay: f64,
    pub batch_size: usize,
    pub replay_capacity: usize,
    /// lambda of the smoothing loss lambda |mu(s) - q|^2 (mu: the Gaussian mean before tanh,
    /// q: the measured joint angles in action space, taken through atanh).
    pub smoothing: f64,
    pub entropy: Entropy,
    /// Bounds of the policy's log-std (a smooth squash keeps it inside).
    pub log_std_min: f64,
    pub log_std_max: f64,
    /// Rewards are multiplied by this before they reach the critic; returns are reported
    /// unscaled. 0.1 as in the paper authors' runs: with it (and warm-up from the actor) A1
    /// learned to right itself in 15 min where 1.0 stayed lying (README, "What made A1 stand").
    pub reward_scale: f64,
}

impl Default for SacConfig {
    fn default() -> Self {
        SacConfig {
            hidden: vec![256, 256],
            discount: 0.995,
            tau: 0.001,
            learning_rate: 3e-4,
            weight_decay: 1e-6,
            batch_size: 128,
            replay_capacity: 1_000_000,
            smoothing: 1e-3,
            entropy: Entropy::Auto {
                initial_alpha: 0.1,
                target_per_dim: -1.0,
            },
            log_std_min: -5.0,
            log_std_max: 2.0,
            reward_scale: 0.1,
        }
    }
}

impl SacConfig {
    /// The paper authors' earlier set-up: no entropy bonus, log-std bounded to [ln 0.2, ln 0.5].
    pub fn authors_fixed_entropy() -> SacConfig {
        SacConfig {
            entropy: Entropy::Fixed { alpha: 0.0 },
            log_std_min: 0.2f64.ln(),
            log_std_max: 0.5f64.ln(),
            ..SacConfig::default()
        }
    }
}

/// Losses and statistics of one update, for logging.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct UpdateStats {
    pub critic_loss: f64,
    pub actor_loss: f64,
    pub smoothing_loss: f64,
    pub alpha: f64,
    pub entropy: f64,
    pub q_mean: f64,
}

/// Squashes raw log-std into [min, max] smoothly.
pub fn bound_log_std(raw: Tensor<2>, min: f64, max: f64) -> Tensor<2> {
    raw.tanh()
        .add_scalar(1.0)
        .mul_scalar(0.5 * (max - min))
        .add_scalar(min)
}

/// Reparameterised sample of the tanh-Gaussian: a = tanh(mean + std * eps), with
/// log pi(a) = sum_i [log N(u_i; mean_i, std_i) - log(1 - tanh(u_i)^2)], the second term in the
/// stable form 2 (log 2 - u - softplus(-2u)). Returns (a, log pi) with log pi `batch x 1`.
pub fn tanh_gaussian_sample(
    mean: Tensor<2>,
    log_std: Tensor<2>,
    eps: Tensor<2>,
) -> (Tensor<2>, Tensor<2>) {
    let u = mean + log_std.clone().exp() * eps.clone();
    let log_normal =
        eps.square().mul_scalar(-0.5) - log_std - 0.5 * (2.0 * std::f64::consts::PI).ln();
    let neg2u = u.clone().mul_scalar(-2.0);
    let softplus = burn::tensor::activation::relu(neg2u.clone()) + neg2u.abs().neg().exp().log1p();
    let log_det = (u.clone().neg() - softplus)
        .add_scalar(std::f64::consts::LN_2)
        .mul_scalar(2.0);
    let logp = (log_normal - log_det).sum_dim(1);
    (u.tanh(), logp)
}

/// The parts of [`Sac`] that are not tensors, for checkpoints.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SacState {
    log_alpha: f64,
    alpha_opt: ScalarAdam,
    rng: ChaCha8Rng,
    updates: u64,
}

/// Adam on one scalar (the log-temperature).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct ScalarAdam {
    m: f64,
    v: f64,
    t: i32,
}

impl ScalarAdam {
    fn step(&mut self, lr: f64, grad: f64) -> f64 {
        self.t += 1;
        self.m = 0.9 * self.m + 0.1 * grad;
        self.v = 0.999 * self.v + 0.001 * grad * grad;
        let mh = self.m / (1.0 - 0.9f64.powi(self.t));
        let vh = self.v / (1.0 - 0.999f64.powi(self.t));
        lr * mh / (vh.sqrt() + 1e-8)
    }
}

pub use crate::fused::soft_update;

/// Re-draws every parameter as U(-1/sqrt(fan_in), 1/sqrt(fan_in)) (PyTorch's Linear default)
/// from `rng`. Visiting order is weight then bias of each layer; a bias uses its weight's fan-in.
struct UniformInit<'a> {
    rng: &'a mut ChaCha8Rng,
    fan_in: usize,
}
impl ModuleMapper for UniformInit<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let rng = &mut *self.rng;
        let fan_in = &mut self.fan_in;
        param.map(|t| {
            let dims = t.dims();
            if D == 2 {
                *fan_in = dims[0];
            }
            let bound = 1.0 / (*fan_in as f64).sqrt();
            let n = t.shape().num_elements();
            let values: Vec<f32> = (0..n)
                .map(|_| rand::Rng::random_range(rng, -bound..bound) as f32)
                .collect();
            let device = t.device();
            let fresh = Tensor::<1>::from_data(TensorData::new(values, [n]), &device).reshape(dims);
            if t.is_autodiff() {
                fresh.autodiff().require_grad()
            } else {
                fresh
            }
        })
    }
}

fn init_uniform<M: Module>(module: M, rng: &mut ChaCha8Rng) -> M {
    module.map(&mut UniformInit { rng, fan_in: 1 })
}

/// A frozen actor that samples actions (see [`Sac::sampler`]).
pub struct ActorSampler {
    actor: Actor,
    device: Device,
    log_std: (f64, f64),
    obs_dim: usize,
    act_dim: usize,
    rng: ChaCha8Rng,
}

impl ActorSampler {
    /// Actions for `rows` normalised observations: tanh(mean) when `deterministic`, else a sample.
    pub fn act(&mut self, obs: &[f32], rows: usize, deterministic: bool) -> Vec<f32> {
        let x = Tensor::from_data(
            TensorData::new(obs.to_vec(), [rows, self.obs_dim]),
            &self.device,
        );
        let (mean, raw) = self.actor.forward(x);
        let a = if deterministic {
            mean.tanh()
        } else {
            let n: Vec<f32> = (0..rows * self.act_dim)
                .map(|_| StandardNormal.sample(&mut self.rng))
                .collect();
            let eps = Tensor::from_data(TensorData::new(n, [rows, self.act_dim]), &self.device);
            tanh_gaussian_sample(
                mean,
                bound_log_std(raw, self.log_std.0, self.log_std.1),
                eps,
            )
            .0
        };
        a.into_data().try_to_vec::<f32>().expect("f32 actions")
    }
}

/// Files of the optimiser states in a checkpoint (moments of [`AdamW`]).
const ACTOR_OPTIM: &str = "actor_optim.bin";
const CRITIC_OPTIM: &str = "critic_optim.bin";

pub struct Sac {
    pub cfg: SacConfig,
    pub obs_dim: usize,
    pub act_dim: usize,
    device: Device,
    inner: Device,
    pub actor: Actor,
    pub critic: Critic,
    pub target: Critic,
    actor_opt: AdamW,
    critic_opt: AdamW,
    /// The target critic's parameters as one vector (empty: read them from `target`).
    target_params: Vec<f32>,
    log_alpha: f64,
    alpha_opt: ScalarAdam,
    rng: ChaCha8Rng,
    pub updates: u64,
}

impl Sac {
    pub fn new(cfg: SacConfig, obs_dim: usize, act_dim: usize, seed: u64) -> Sac {
        let inner = Device::flex();
        let device = inner.clone().autodiff();
        // Parameters are drawn from this run's own generator, so the seed alone fixes them.
        let mut init_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x1417);
        let actor = init_uniform(
            Actor::new(obs_dim, act_dim, &cfg.hidden, &device),
            &mut init_rng,
        );
        let critic = init_uniform(
            Critic::new(obs_dim, act_dim, &cfg.hidden, &device),
            &mut init_rng,
        );
        let target = critic.valid();
        let opt = || AdamW::new(1e-8, cfg.weight_decay as f32);
        let log_alpha = match cfg.entropy {
            Entropy::Auto { initial_alpha, .. } => initial_alpha.ln(),
            Entropy::Fixed { alpha } => alpha.ln(),
        };
        Sac {
            obs_dim,
            act_dim,
            actor_opt: opt(),
            critic_opt: opt(),
            target_params: Vec::new(),
            actor,
            critic,
            target,
            device,
            inner,
            log_alpha,
            alpha_opt: ScalarAdam::default(),
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5AC),
            updates: 0,
            cfg,
        }
    }

    pub fn alpha(&self) -> f64 {
        self.log_alpha.exp()
    }

    pub fn state(&self) -> SacState {
        SacState {
            log_alpha: self.log_alpha,
            alpha_opt: self.alpha_opt.clone(),
            rng: self.rng.clone(),
            updates: self.updates,
        }
    }

    pub fn restore_state(&mut self, s: &SacState) {
        self.log_alpha = s.log_alpha;
        self.alpha_opt = s.alpha_opt.clone();
        self.rng = s.rng.clone();
        self.updates = s.updates;
    }

    /// Adam moments of actor and critics (resuming keeps them).
    pub fn save_optimizers(&self, dir: &std::path::Path) -> Result<(), String> {
        for (file, opt) in [
            (ACTOR_OPTIM, &self.actor_opt),
            (CRITIC_OPTIM, &self.critic_opt),
        ] {
            opt.save(&dir.join(file))
                .map_err(|e| format!("{}: {e}", dir.join(file).display()))?;
        }
        Ok(())
    }

    /// Loads the optimiser states; call it after the networks were loaded (it also drops the
    /// flat copies of their parameters, so the next update reads the loaded ones).
    pub fn load_optimizers(&mut self, dir: &std::path::Path) -> Result<(), String> {
        if !dir.join(ACTOR_OPTIM).exists() && dir.join("actor_optim.bpk").exists() {
            return Err(format!(
                "{}: optimiser states of an older getup (burn records, before the fused AdamW); \
                 resume it with that version, or start a new run",
                dir.display()
            ));
        }
        self.target_params.clear();
        self.actor_opt.forget_params();
        self.critic_opt.forget_params();
        let sizes = [flatten(&self.actor).len(), flatten(&self.critic).len()];
        for ((file, opt), n) in [
            (ACTOR_OPTIM, &mut self.actor_opt),
            (CRITIC_OPTIM, &mut self.critic_opt),
        ]
        .into_iter()
        .zip(sizes)
        {
            opt.load(&dir.join(file), n)
                .map_err(|e| format!("{}: {e}", dir.join(file).display()))?;
        }
        Ok(())
    }

    fn tensor(&self, data: &[f32], rows: usize, cols: usize, device: &Device) -> Tensor<2> {
        Tensor::from_data(TensorData::new(data.to_vec(), [rows, cols]), device)
    }

    fn noise(&mut self, rows: usize, device: &Device) -> Tensor<2> {
        let n: Vec<f32> = (0..rows * self.act_dim)
            .map(|_| StandardNormal.sample(&mut self.rng))
            .collect();
        self.tensor(&n, rows, self.act_dim, device)
    }

    /// Actions for `rows` (already normalised) observations: the mean action tanh(mu) when
    /// `deterministic`, else a sample. Uses a copy of the actor without autodiff.
    pub fn act(&mut self, obs: &[f32], rows: usize, deterministic: bool) -> Vec<f32> {
        let seed = rand::Rng::random(&mut self.rng);
        self.sampler(seed).act(obs, rows, deterministic)
    }

    /// A copy of the current actor (without autodiff) that acts on its own, e.g. on another
    /// thread while this agent keeps learning; `seed` drives its exploration noise.
    pub fn sampler(&self, seed: u64) -> ActorSampler {
        ActorSampler {
            actor: self.actor.valid(),
            device: self.inner.clone(),
            log_std: (self.cfg.log_std_min, self.cfg.log_std_max),
            obs_dim: self.obs_dim,
            act_dim: self.act_dim,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// One gradient step of critics, actor and temperature on a batch whose observations are
    /// already normalised, then the target update.
    pub fn update(&mut self, b: &Batch) -> UpdateStats {
        let (n, d, a) = (b.size, self.obs_dim, self.act_dim);
        let (dev, inner) = (self.device.clone(), self.inner.clone());
        let alpha = self.alpha();

        // Critic target: y = r + gamma (1 - terminal) (min Q'(s', a') - alpha log pi(a'|s')).
        let next_obs = self.tensor(&b.next_obs, n, d, &inner);
        let (m, raw) = self.actor.valid().forward(next_obs.clone());
        let eps = self.noise(n, &inner);
        let (next_a, next_logp) = tanh_gaussian_sample(
            m,
            bound_log_std(raw, self.cfg.log_std_min, self.cfg.log_std_max),
            eps,
        );
        let next_q = self.target.min_q(next_obs, next_a) - next_logp.mul_scalar(alpha);
        let reward = self
            .tensor(&b.reward, n, 1, &inner)
            .mul_scalar(self.cfg.reward_scale);
        let not_done = self.tensor(&b.terminal, n, 1, &inner).neg().add_scalar(1.0);
        let y = reward + not_done * next_q.mul_scalar(self.cfg.discount);

        let obs = self.tensor(&b.obs, n, d, &dev);
        let act = self.tensor(&b.act, n, a, &dev);
        let (q1, q2) = self.critic.forward(obs.clone(), act);
        let q_mean = q1.clone().mean().into_scalar::<f32>() as f64;
        let critic_loss = (q1 - y.clone()).square().mean() + (q2 - y).square().mean();
        let critic_loss_value = critic_loss.clone().into_scalar::<f32>() as f64;
        let mut grads = critic_loss.backward();
        self.critic = self
            .critic_opt
            .step(self.cfg.learning_rate, self.critic.clone(), &mut grads);

        // Actor: alpha log pi - min Q(s, a~pi) + lambda |mu - atanh(q_measured)|^2.
        let (mean, raw) = self.actor.forward(obs.clone());
        let eps = self.noise(n, &dev);
        let log_std = bound_log_std(raw, self.cfg.log_std_min, self.cfg.log_std_max);
        let (pi_a, logp) = tanh_gaussian_sample(mean.clone(), log_std, eps);
        let q_pi = self.critic.clone().no_grad().min_q(obs, pi_a);
        let pre_squash: Vec<f32> = b
            .reference
            .iter()
            .map(|q| q.clamp(-0.995, 0.995).atanh())
            .collect();
        let reference = self.tensor(&pre_squash, n, a, &dev);
        // Compared before the squash: mu against atanh(q). On tanh(mu) the gradient vanishes once
        // the mean saturates, and a saturated policy (joints pinned at their limits) never returns.
        let smoothing = (mean - reference).square().sum_dim(1).mean();
        let actor_loss = (logp.clone().mul_scalar(alpha) - q_pi).mean()
            + smoothing.clone().mul_scalar(self.cfg.smoothing);
        let actor_loss_value = actor_loss.clone().into_scalar::<f32>() as f64;
        let mut grads = actor_loss.backward();
        self.actor = self
            .actor_opt
            .step(self.cfg.learning_rate, self.actor.clone(), &mut grads);

        // Temperature: minimise -log_alpha (log pi + target entropy); gradient is -(mean log pi + H).
        let mean_logp = logp.mean().into_scalar::<f32>() as f64;
        if let Entropy::Auto { target_per_dim, .. } = self.cfg.entropy {
            let target_entropy = target_per_dim * a as f64;
            let grad = -(mean_logp + target_entropy);
            self.log_alpha -= self.alpha_opt.step(self.cfg.learning_rate, grad);
        }

        if self.target_params.is_empty() {
            self.target_params = flatten(&self.target);
        }
        polyak(
            &mut self.target_params,
            self.critic_opt.params(),
            self.cfg.tau,
        );
        self.target = unflatten(self.target.clone(), &self.target_params);
        self.updates += 1;
        UpdateStats {
            critic_loss: critic_loss_value,
            actor_loss: actor_loss_value,
            smoothing_loss: smoothing.into_scalar::<f32>() as f64,
            alpha,
            entropy: -mean_logp,
            q_mean,
        }
    }
}
