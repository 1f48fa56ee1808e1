//! Soft Actor-Critic (III.D, Table II) with the smoothing loss of III.E, eq. (2)-(3).

use crate::fused::{AdamW, flatten, polyak, unflatten};
use crate::kernel::{self, MlpLayout, Tape};
use crate::nets::{Actor, Critic};
use crate::replay::Batch;
use burn::module::{Module, ModuleMapper, Param};
use burn::prelude::*;
use burn::tensor::TensorData;
use getup_env::Retired;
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
    /// Beyond the paper: weight of the newest actor in an exponential moving average of the
    /// actor's parameters, taken after every update; test rollouts and saved policies use the
    /// average, exploration the online actor (so learning itself is unchanged). 0: off.
    /// 0.0005 (about 1.6 episodes of updates): on A1, one training run seen both ways, the
    /// online actor stood up from 15/60 random falls at the end, the average from 58/60
    /// (README, "Averaged policy").
    pub policy_average: f64,
    /// Removed: a starting policy N(action centre, exp(initial_log_std)^2), a delay of the actor's
    /// first updates, an actor learning rate of its own (Sigmaban runs, docs/humanoids.md, last in
    /// commit 7c98e46). Read from older files; refused there unless inert.
    #[serde(skip_serializing)]
    pub initial_log_std: Retired,
    #[serde(skip_serializing)]
    pub actor_delay_updates: Retired,
    #[serde(skip_serializing)]
    pub actor_learning_rate: Retired,
}

impl SacConfig {
    /// Settings that cannot work, named by field.
    // `!(x > 0.0)` on purpose: it rejects NaN too, where `x <= 0.0` would let it through.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn check(&self) -> Result<(), String> {
        let (lo, hi) = (self.log_std_min, self.log_std_max);
        if !(lo < hi) {
            return Err(format!("log_std_min {lo} must be below log_std_max {hi}"));
        }
        for (name, retired) in [
            ("initial_log_std", self.initial_log_std),
            ("actor_delay_updates", self.actor_delay_updates),
            ("actor_learning_rate", self.actor_learning_rate),
        ] {
            retired.check(name, "docs/humanoids.md, commit 7c98e46")?;
        }
        Ok(())
    }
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
            policy_average: 0.0005,
            initial_log_std: Retired::Inert,
            actor_delay_updates: Retired::Inert,
            actor_learning_rate: Retired::Inert,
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
    /// -inf for a fixed temperature of 0 (the paper authors' earlier set-up).
    #[serde(with = "maybe_infinite")]
    log_alpha: f64,
    alpha_opt: ScalarAdam,
    rng: ChaCha8Rng,
    updates: u64,
}

/// An f64 that may be infinite, in JSON (which has no infinities: serde_json writes them as
/// null, which then does not read back): infinities and NaN as the strings "inf", "-inf", "NaN".
mod maybe_infinite {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else {
            s.serialize_str(&x.to_string())
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Written {
        Number(f64),
        Text(String),
        /// What checkpoints of a zero temperature held before: its log, -inf, written as null.
        Null(()),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match Written::deserialize(d)? {
            Written::Number(x) => Ok(x),
            Written::Text(t) => t
                .parse()
                .map_err(|_| D::Error::custom(format!("`{t}` is not a number"))),
            Written::Null(()) => Ok(f64::NEG_INFINITY),
        }
    }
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
#[derive(Clone)]
pub struct ActorSampler {
    actor: Actor,
    device: Device,
    log_std: (f64, f64),
    obs_dim: usize,
    act_dim: usize,
    rng: ChaCha8Rng,
}

impl ActorSampler {
    /// An actor on its own (no learner): a loaded policy's (see [`crate::Policy`]).
    pub(crate) fn standalone(
        actor: Actor,
        cfg: &SacConfig,
        obs_dim: usize,
        act_dim: usize,
    ) -> Self {
        ActorSampler {
            actor,
            device: Device::flex(),
            log_std: (cfg.log_std_min, cfg.log_std_max),
            obs_dim,
            act_dim,
            rng: ChaCha8Rng::seed_from_u64(0),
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
    // The modules; after a hand-written update (`stale`) the flat vectors below are newer and
    // the accessors `actor()`, `critic()`, `target()` read those.
    pub(crate) actor: Actor,
    pub(crate) critic: Critic,
    pub(crate) target: Critic,
    stale: bool,
    actor_layout: MlpLayout,
    critic_layout: MlpLayout,
    work: Workspace,
    actor_opt: AdamW,
    critic_opt: AdamW,
    /// The target critic's parameters as one vector (empty: read them from `target`).
    target_params: Vec<f32>,
    /// The averaged actor's parameters (empty: none yet, the online actor stands in).
    averaged: Vec<f32>,
    /// The deployed actor, built once per update from `averaged` (None: build it).
    deployed: Option<Actor>,
    log_alpha: f64,
    alpha_opt: ScalarAdam,
    rng: ChaCha8Rng,
    pub updates: u64,
    /// Set when an update met a loss or gradient that is not finite: that update and every
    /// later one changes nothing, so no NaN reaches the parameters.
    fault: Option<String>,
}

impl Sac {
    pub fn new(cfg: SacConfig, obs_dim: usize, act_dim: usize, seed: u64) -> Sac {
        if let Err(e) = cfg.check() {
            panic!("SacConfig: {e}");
        }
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
            stale: false,
            actor_layout: MlpLayout::new(obs_dim, &cfg.hidden, 2 * act_dim),
            critic_layout: MlpLayout::new(obs_dim + act_dim, &cfg.hidden, 1),
            work: Workspace::default(),
            averaged: Vec::new(),
            deployed: None,
            actor,
            critic,
            target,
            device,
            inner,
            log_alpha,
            alpha_opt: ScalarAdam::default(),
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5AC),
            updates: 0,
            fault: None,
            cfg,
        }
    }

    pub fn alpha(&self) -> f64 {
        self.log_alpha.exp()
    }

    /// The actor as it is now (with autodiff; `.valid()` for inference).
    pub fn actor(&self) -> Actor {
        if self.stale {
            unflatten(self.actor.clone(), self.actor_opt.params())
        } else {
            self.actor.clone()
        }
    }

    /// The twin critics as they are now.
    pub fn critic(&self) -> Critic {
        if self.stale {
            unflatten(self.critic.clone(), self.critic_opt.params())
        } else {
            self.critic.clone()
        }
    }

    /// The target critics as they are now.
    pub fn target(&self) -> Critic {
        if self.stale {
            unflatten(self.target.clone(), &self.target_params)
        } else {
            self.target.clone()
        }
    }

    /// Writes the flat parameters back into the modules (before an autodiff update).
    fn sync_modules(&mut self) {
        if self.stale {
            (self.actor, self.critic, self.target) = (self.actor(), self.critic(), self.target());
            self.stale = false;
        }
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
        self.stale = false;
        self.deployed = None;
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
    /// The actor is the deployed one (the average, when on).
    pub fn act(&mut self, obs: &[f32], rows: usize, deterministic: bool) -> Vec<f32> {
        let seed = rand::Rng::random(&mut self.rng);
        let actor = self.cached_deployed();
        self.sampler_of(actor, seed).act(obs, rows, deterministic)
    }

    fn cached_deployed(&mut self) -> Actor {
        match &self.deployed {
            Some(a) => a.clone(),
            None => {
                let a = self.deployed_actor();
                self.deployed = Some(a.clone());
                a
            }
        }
    }

    /// A frozen copy of the deployed actor for deterministic rollouts on other threads
    /// (see [`crate::learner::evaluate_many`]); the learner's random stream is left as it is.
    pub fn deployed_sampler(&mut self) -> ActorSampler {
        let actor = self.cached_deployed();
        self.sampler_of(actor, 0)
    }

    /// The actor that test rollouts use and policies save: the parameter average when
    /// `policy_average` is on and an update has been made, else the online actor.
    pub fn deployed_actor(&self) -> Actor {
        if self.averaged.is_empty() {
            self.actor().valid()
        } else {
            unflatten(self.actor.valid(), &self.averaged)
        }
    }

    /// Sets the averaged actor's parameters (resuming a run); ignored with averaging off.
    pub fn set_averaged(&mut self, params: Vec<f32>) {
        if self.cfg.policy_average > 0.0 {
            assert_eq!(params.len(), self.actor_layout.len(), "actor-shaped");
            self.averaged = params;
            self.deployed = None;
        }
    }

    /// A copy of the current actor (without autodiff) that acts on its own, e.g. on another
    /// thread while this agent keeps learning; `seed` drives its exploration noise.
    pub fn sampler(&self, seed: u64) -> ActorSampler {
        self.sampler_of(self.actor().valid(), seed)
    }

    fn sampler_of(&self, actor: Actor, seed: u64) -> ActorSampler {
        ActorSampler {
            actor,
            device: self.inner.clone(),
            log_std: (self.cfg.log_std_min, self.cfg.log_std_max),
            obs_dim: self.obs_dim,
            act_dim: self.act_dim,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// One gradient step of critics, actor and temperature on a batch whose observations are
    /// already normalised, then the target update: [`Sac::update_autodiff`]'s arithmetic by
    /// hand ([`crate::kernel`]), about half its time on a CPU.
    pub fn update(&mut self, b: &Batch) -> UpdateStats {
        if self.fault.is_some() {
            return UpdateStats::default();
        }
        let _flush = kernel::FlushDenormals::new();
        self.hand_written_update(b)
    }

    /// What stopped the updates, if one met a loss or gradient that is not finite.
    pub fn fault(&self) -> Option<&str> {
        self.fault.as_deref()
    }

    /// The first network (actor, critics, target critics) holding a parameter that is not
    /// finite, if any: checked after loading a checkpoint and before saving one.
    pub fn non_finite_network(&self) -> Option<&'static str> {
        let finite = |p: &[f32]| p.iter().all(|x| x.is_finite());
        if !finite(&flatten(&self.actor())) {
            Some("actor")
        } else if !finite(&flatten(&self.critic())) {
            Some("critic")
        } else if !finite(&flatten(&self.target())) {
            Some("target")
        } else if self.log_alpha.is_nan() || !self.alpha().is_finite() {
            // A fixed temperature of 0 has a log of -inf, which is fine.
            Some("temperature")
        } else {
            None
        }
    }

    /// The update through burn's autodiff: the reference the hand-written one is checked
    /// against (and the way to other backends).
    pub fn update_autodiff(&mut self, b: &Batch) -> UpdateStats {
        let _flush = kernel::FlushDenormals::new();
        self.sync_modules();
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
        let next_q = self.target.min_q(next_obs, next_a) - next_logp.clone().mul_scalar(alpha);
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
        let pre_squash: Vec<f32> = b.reference.iter().map(|&q| pre_squash(q)).collect();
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
        let mean_logp = logp.mean().into_scalar::<f32>() as f64;
        self.finish_update(mean_logp, Followed::NotYet);
        self.target = unflatten(self.target.clone(), &self.target_params);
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

/// Whether an update's optimiser steps moved the target critics and the averaged actor.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Followed {
    NotYet,
    InTheStep,
}

/// Buffers of the hand-written update, kept between updates so that none allocates.
#[derive(Debug, Default, Clone)]
struct Workspace {
    actor: Tape,
    q1: Tape,
    q2: Tape,
    eps: Vec<f32>,
    logp: Vec<f32>,
    y: Vec<f32>,
    q_min: Vec<f32>,
    pi_a: Vec<f32>,
    std: Vec<f32>,
    tanh_raw: Vec<f32>,
    grad_q1: Vec<f32>,
    grad_q2: Vec<f32>,
    grad_in1: Vec<f32>,
    grad_in2: Vec<f32>,
    grad_out: Vec<f32>,
    scratch: Vec<f32>,
    actor_grads: Vec<f32>,
    critic_grads: Vec<f32>,
}

/// The smoothing loss's reference, a measured joint angle in action space, taken before the
/// squash like the mean it is compared with (clamped off +-1, where atanh is infinite).
fn pre_squash(q: f32) -> f32 {
    q.clamp(-0.995, 0.995).atanh()
}

/// Both critics (parameters `params`, the twins one after the other) on rows of (obs, act),
/// into `q1` and `q2`.
#[allow(clippy::too_many_arguments)]
fn forward_twins(
    layout: &MlpLayout,
    params: &[f32],
    q1: &mut Tape,
    q2: &mut Tape,
    obs: &[f32],
    act: &[f32],
    d: usize,
    a: usize,
) {
    let half = layout.len();
    let rows = obs.len() / d;
    for (tape, p) in [(q1, &params[..half]), (q2, &params[half..])] {
        kernel::forward(layout, p, rows, tape, |x| {
            for ((row, o), ac) in x
                .chunks_exact_mut(d + a)
                .zip(obs.chunks_exact(d))
                .zip(act.chunks_exact(a))
            {
                row[..d].copy_from_slice(o);
                row[d..].copy_from_slice(ac);
            }
        });
    }
}

impl Sac {
    /// Temperature, target critics, the averaged actor and the counter: the end of an update.
    /// The target critics and the averaged actor follow the new parameters here unless the
    /// optimiser steps did so already.
    fn finish_update(&mut self, mean_logp: f64, followed: Followed) {
        self.deployed = None;
        let follow_here = followed == Followed::NotYet;
        if self.cfg.policy_average > 0.0 {
            let online = self.actor_opt.params();
            if self.averaged.is_empty() {
                self.averaged = online.to_vec();
            } else if follow_here {
                polyak(&mut self.averaged, online, self.cfg.policy_average);
            }
        }
        // Temperature: minimise -log_alpha (log pi + target entropy); gradient is -(mean log pi + H).
        if let Entropy::Auto { target_per_dim, .. } = &self.cfg.entropy {
            let target_entropy = target_per_dim * self.act_dim as f64;
            let grad = -(mean_logp + target_entropy);
            self.log_alpha -= self.alpha_opt.step(self.cfg.learning_rate, grad);
        }
        if self.target_params.is_empty() {
            self.target_params = flatten(&self.target);
        }
        if follow_here {
            polyak(
                &mut self.target_params,
                self.critic_opt.params(),
                self.cfg.tau,
            );
        }
        self.updates += 1;
    }

    /// Standard normal draws in the order [`Sac::noise`] makes them.
    fn noise_into(rng: &mut ChaCha8Rng, out: &mut Vec<f32>, len: usize) {
        out.clear();
        out.extend((0..len).map(|_| -> f32 { StandardNormal.sample(rng) }));
    }

    fn hand_written_update(&mut self, b: &Batch) -> UpdateStats {
        let (n, d, a) = (b.size, self.obs_dim, self.act_dim);
        let (actor, critic) = (&self.actor, &self.critic);
        self.actor_opt.hold_params(|| flatten(actor));
        self.critic_opt.hold_params(|| flatten(critic));
        if self.target_params.is_empty() {
            self.target_params = flatten(&self.target);
        }
        self.stale = true;
        let alpha = self.alpha() as f32;
        let bounds = (self.cfg.log_std_min as f32, self.cfg.log_std_max as f32);
        let (al, cl) = (&self.actor_layout, &self.critic_layout);
        let half = cl.len();
        let w = &mut self.work;
        let nf = n as f32;

        // Critic target: y = r + gamma (1 - terminal) (min Q'(s', a') - alpha log pi(a'|s')).
        Self::noise_into(&mut self.rng, &mut w.eps, n * a);
        kernel::forward(al, self.actor_opt.params(), n, &mut w.actor, |x| {
            x.copy_from_slice(&b.next_obs)
        });
        w.pi_a.resize(n * a, 0.0);
        w.logp.resize(n, 0.0);
        let out = &w.actor.output;
        kernel::squash_batch(out, &w.eps, bounds, &mut w.pi_a, &mut w.logp, None);
        let (q1, q2) = (&mut w.q1, &mut w.q2);
        forward_twins(cl, &self.target_params, q1, q2, &b.next_obs, &w.pi_a, d, a);
        let (scale, discount) = (self.cfg.reward_scale as f32, self.cfg.discount as f32);
        w.y.clear();
        w.y.extend((0..n).map(|r| {
            let next_q = w.q1.output[r].min(w.q2.output[r]) - w.logp[r] * alpha;
            b.reward[r] * scale + (1.0 - b.terminal[r]) * (next_q * discount)
        }));

        // Critics: mean (Q1 - y)^2 + mean (Q2 - y)^2.
        let params = self.critic_opt.params();
        forward_twins(cl, params, &mut w.q1, &mut w.q2, &b.obs, &b.act, d, a);
        let q_mean = w.q1.output.iter().map(|&q| q as f64).sum::<f64>() / n as f64;
        let mut critic_loss = 0.0f64;
        for (tape, grad) in [(&w.q1, &mut w.grad_q1), (&w.q2, &mut w.grad_q2)] {
            grad.clear();
            grad.extend(
                tape.output
                    .iter()
                    .zip(&w.y)
                    .map(|(q, y)| 2.0 * (q - y) / nf),
            );
            critic_loss += tape
                .output
                .iter()
                .zip(&w.y)
                .map(|(q, y)| ((q - y) as f64).powi(2))
                .sum::<f64>()
                / n as f64;
        }
        w.critic_grads.resize(2 * half, 0.0);
        let (g1, g2) = w.critic_grads.split_at_mut(half);
        let twins = [
            (&params[..half], &w.q1, &mut w.grad_q1, g1),
            (&params[half..], &w.q2, &mut w.grad_q2, g2),
        ];
        for (p, tape, grad_q, grads) in twins {
            kernel::backward(cl, p, tape, grad_q, Some(grads), None, &mut w.scratch);
        }
        if !critic_loss.is_finite() || !w.critic_grads.iter().all(|g| g.is_finite()) {
            self.fault = Some(format!(
                "update {}: the critic loss or its gradient is not finite (loss {critic_loss})",
                self.updates + 1
            ));
            return UpdateStats::default();
        }
        let target = Some((&mut self.target_params[..], self.cfg.tau));
        self.critic_opt
            .step_flat(self.cfg.learning_rate, &w.critic_grads, target);

        // Actor: alpha log pi - min Q(s, a~pi) + lambda |mu - atanh(q_measured)|^2.
        Self::noise_into(&mut self.rng, &mut w.eps, n * a);
        kernel::forward(al, self.actor_opt.params(), n, &mut w.actor, |x| {
            x.copy_from_slice(&b.obs)
        });
        for v in [&mut w.std, &mut w.tanh_raw] {
            v.resize(n * a, 0.0);
        }
        let keep = Some((&mut w.std[..], &mut w.tanh_raw[..]));
        let out = &w.actor.output;
        kernel::squash_batch(out, &w.eps, bounds, &mut w.pi_a, &mut w.logp, keep);
        let params = self.critic_opt.params();
        forward_twins(cl, params, &mut w.q1, &mut w.q2, &b.obs, &w.pi_a, d, a);
        // d(-mean min Q)/dQ: -1/n into the smaller twin of each row.
        w.q_min.clear();
        w.grad_q1.clear();
        w.grad_q2.clear();
        for (&q1, &q2) in w.q1.output.iter().zip(&w.q2.output) {
            let first = q1 <= q2;
            w.q_min.push(if first { q1 } else { q2 });
            w.grad_q1.push(if first { -1.0 / nf } else { 0.0 });
            w.grad_q2.push(if first { 0.0 } else { -1.0 / nf });
        }
        let twins = [
            (&params[..half], &w.q1, &mut w.grad_q1, &mut w.grad_in1),
            (&params[half..], &w.q2, &mut w.grad_q2, &mut w.grad_in2),
        ];
        for (p, tape, grad_q, grad_in) in twins {
            kernel::backward(cl, p, tape, grad_q, None, Some(grad_in), &mut w.scratch);
        }
        let lambda = self.cfg.smoothing as f32;
        let (lo, hi) = bounds;
        w.grad_out.resize(n * 2 * a, 0.0);
        let (mut policy_term, mut smoothing) = (0.0f64, 0.0f64);
        for r in 0..n {
            policy_term += (alpha * w.logp[r] - w.q_min[r]) as f64;
            for j in 0..a {
                let k = r * a + j;
                let mean = w.actor.output[r * 2 * a + j];
                let diff = mean - pre_squash(b.reference[k]);
                smoothing += (diff * diff) as f64;
                let action = w.pi_a[k];
                let grad_action = w.grad_in1[r * (d + a) + d + j] + w.grad_in2[r * (d + a) + d + j];
                // d log pi / du = 2 tanh(u); d tanh(u) / du = 1 - tanh(u)^2.
                let grad_u = alpha / nf * 2.0 * action + grad_action * (1.0 - action * action);
                let grad_log_std = grad_u * w.std[k] * w.eps[k] - alpha / nf;
                let t = w.tanh_raw[k];
                w.grad_out[r * 2 * a + j] = grad_u + lambda * 2.0 * diff / nf;
                w.grad_out[r * 2 * a + a + j] = grad_log_std * 0.5 * (hi - lo) * (1.0 - t * t);
            }
        }
        let (policy_term, smoothing) = (policy_term / n as f64, smoothing / n as f64);
        w.actor_grads.resize(al.len(), 0.0);
        kernel::backward(
            al,
            self.actor_opt.params(),
            &w.actor,
            &mut w.grad_out,
            Some(&mut w.actor_grads),
            None,
            &mut w.scratch,
        );
        if !policy_term.is_finite() || !w.actor_grads.iter().all(|g| g.is_finite()) {
            // The critics took this update's step already; the actor and the rest do not.
            self.fault = Some(format!(
                "update {}: the actor loss or its gradient is not finite (loss {policy_term})",
                self.updates + 1
            ));
            return UpdateStats::default();
        }
        let average = self.cfg.policy_average;
        let averaged =
            (average > 0.0 && !self.averaged.is_empty()).then(|| (&mut self.averaged[..], average));
        self.actor_opt
            .step_flat(self.cfg.learning_rate, &w.actor_grads, averaged);
        let mean_logp = w.logp.iter().map(|&l| l as f64).sum::<f64>() / n as f64;
        self.finish_update(mean_logp, Followed::InTheStep);
        UpdateStats {
            critic_loss,
            actor_loss: policy_term + self.cfg.smoothing * smoothing,
            smoothing_loss: smoothing,
            alpha: alpha as f64,
            entropy: -mean_logp,
            q_mean,
        }
    }
}
