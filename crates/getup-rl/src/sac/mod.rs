//! Soft Actor-Critic (III.D, Table II) with the smoothing loss of III.E, eq. (2)-(3).
//!
//! The agent's parameters live here as flat vectors (actor, twin critics, target critics, the
//! averaged actor); the update on them is written out by hand ([`crate::kernel`]). burn's
//! autodiff version of the same update is the test oracle (`reference.rs`).

use crate::actor::{ActorSampler, actor_layout, critic_layout};
use crate::fused::{AdamW, polyak};
use crate::kernel::{self, MlpLayout, Tape};
use crate::replay::Batch;
use getup_env::Retired;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use update::Workspace;

mod update;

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

/// Files of the optimiser states in a checkpoint (moments of [`AdamW`]).
const ACTOR_OPTIM: &str = "actor_optim.bin";
const CRITIC_OPTIM: &str = "critic_optim.bin";

pub struct Sac {
    pub cfg: SacConfig,
    pub obs_dim: usize,
    pub act_dim: usize,
    pub(crate) actor_layout: MlpLayout,
    /// One twin's layout; `critic` and `target` hold both twins, q1 then q2.
    pub(crate) critic_layout: MlpLayout,
    pub(crate) actor: Vec<f32>,
    pub(crate) critic: Vec<f32>,
    pub(crate) target: Vec<f32>,
    /// The averaged actor's parameters (empty: none yet, the online actor stands in).
    averaged: Vec<f32>,
    work: Workspace,
    pub(crate) actor_opt: AdamW,
    pub(crate) critic_opt: AdamW,
    pub(crate) log_alpha: f64,
    alpha_opt: ScalarAdam,
    pub(crate) rng: ChaCha8Rng,
    pub updates: u64,
    /// Updates before which the actor takes no step (0: none): a run started from a saved
    /// policy lets its new critics learn that policy's values first ([`Sac::hold_actor_until`]).
    actor_held_until: u64,
    /// A run started from a saved policy may keep its actor's outputs near that policy's:
    /// (the policy's parameters, the weight of the loss) ([`Sac::anchor_to`]).
    pub(crate) anchor: Option<(Vec<f32>, f32)>,
    /// The anchor's weight falls linearly to `.2` over `.1` updates from update `.0` (none: it
    /// stays) ([`Sac::fade_anchor`]).
    anchor_fade: Option<(u64, u64, f32)>,
    /// Set when an update met a loss or gradient that is not finite: that update and every
    /// later one changes nothing, so no NaN reaches the parameters.
    fault: Option<String>,
}

impl Sac {
    pub fn new(cfg: SacConfig, obs_dim: usize, act_dim: usize, seed: u64) -> Sac {
        if let Err(e) = cfg.check() {
            panic!("SacConfig: {e}");
        }
        let actor_layout = actor_layout(&cfg, obs_dim, act_dim);
        let critic_layout = critic_layout(&cfg, obs_dim, act_dim);
        // Parameters are drawn from this run's own generator, so the seed alone fixes them:
        // the actor, then the twins.
        let mut init_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x1417);
        let actor = actor_layout.init_uniform(&mut init_rng);
        let mut critic = critic_layout.init_uniform(&mut init_rng);
        critic.extend(critic_layout.init_uniform(&mut init_rng));
        let opt = || AdamW::new(1e-8, cfg.weight_decay as f32);
        let log_alpha = match cfg.entropy {
            Entropy::Auto { initial_alpha, .. } => initial_alpha.ln(),
            Entropy::Fixed { alpha } => alpha.ln(),
        };
        Sac {
            obs_dim,
            act_dim,
            actor_layout,
            critic_layout,
            target: critic.clone(),
            actor,
            critic,
            averaged: Vec::new(),
            work: Workspace::default(),
            actor_opt: opt(),
            critic_opt: opt(),
            log_alpha,
            alpha_opt: ScalarAdam::default(),
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5AC),
            updates: 0,
            actor_held_until: 0,
            anchor: None,
            anchor_fade: None,
            fault: None,
            cfg,
        }
    }

    pub fn alpha(&self) -> f64 {
        self.log_alpha.exp()
    }

    /// The online actor's parameters (flat, [`MlpLayout`]'s order).
    pub fn actor_params(&self) -> &[f32] {
        &self.actor
    }

    /// The twin critics' parameters, q1 then q2.
    pub fn critic_params(&self) -> &[f32] {
        &self.critic
    }

    /// The target critics' parameters, q1 then q2.
    pub fn target_params(&self) -> &[f32] {
        &self.target
    }

    /// The actor that test rollouts use and policies save: the parameter average when
    /// `policy_average` is on and an update has been made, else the online actor.
    pub fn deployed_params(&self) -> &[f32] {
        if self.averaged.is_empty() {
            &self.actor
        } else {
            &self.averaged
        }
    }

    pub fn actor_layout(&self) -> &MlpLayout {
        &self.actor_layout
    }

    pub fn critic_layout(&self) -> &MlpLayout {
        &self.critic_layout
    }

    /// Replaces the networks (resuming a run); each must fit its layout.
    pub fn set_networks(
        &mut self,
        actor: Vec<f32>,
        critic: Vec<f32>,
        target: Vec<f32>,
    ) -> Result<(), String> {
        let (a, c) = (self.actor_layout.len(), 2 * self.critic_layout.len());
        for (name, got, want) in [
            ("actor", actor.len(), a),
            ("critic", critic.len(), c),
            ("target", target.len(), c),
        ] {
            if got != want {
                return Err(format!("{name}: {got} parameters, the network has {want}"));
            }
        }
        (self.actor, self.critic, self.target) = (actor, critic, target);
        Ok(())
    }

    /// Starts the actor (online and averaged) from `params`, a saved policy's, for a run that
    /// fine-tunes it; must fit the actor's layout.
    pub fn set_actor(&mut self, params: Vec<f32>) -> Result<(), String> {
        self.fits_actor("actor", &params)?;
        self.actor = params;
        // The next update starts the average from this actor (finish_update).
        self.averaged.clear();
        Ok(())
    }

    /// Whether `params` fit the actor's layout; the error names them `what`.
    fn fits_actor(&self, what: &str, params: &[f32]) -> Result<(), String> {
        let want = self.actor_layout.len();
        if params.len() == want {
            Ok(())
        } else {
            Err(format!(
                "{what}: {} parameters, the network has {want}",
                params.len()
            ))
        }
    }

    /// Holds the actor as it is until `updates` updates have been made in all (the counter of
    /// [`SacState`], so a resumed run holds it just as long): the critics and the temperature
    /// learn, the actor and its average do not. A critic fresh from its random start would
    /// otherwise pull a saved policy that stands toward whatever it guesses.
    pub fn hold_actor_until(&mut self, updates: u64) {
        self.actor_held_until = updates;
    }

    /// Adds `weight` x the mean squared distance of the actor's outputs (the pre-tanh mean and
    /// the raw log-std of every action) from those of the actor with `params` (a saved
    /// policy's, the run's start) to the actor's loss: a fine-tuning learns from its new critics
    /// without leaving the policy it began from faster than they learn (TD3+BC's behaviour term,
    /// with the saved policy in place of a data set). 0: none.
    pub fn anchor_to(&mut self, params: Vec<f32>, weight: f64) -> Result<(), String> {
        self.fits_actor("anchor", &params)?;
        self.anchor = (weight > 0.0).then_some((params, weight as f32));
        Ok(())
    }

    /// Lets the anchor's weight fall linearly from its full value at update `from` to `floor`
    /// at `from + over`, where it stays (counted like the hold, so a resume fades it the same):
    /// a fine-tuning that must go far from the saved policy (a whole other posture) is held
    /// firmly only while its critics are new.
    pub fn fade_anchor(&mut self, from: u64, over: u64, floor: f64) {
        self.anchor_fade = (over > 0).then_some((from, over, floor as f32));
    }

    /// The anchor's weight in the next update (0: no anchor).
    pub fn anchor_weight(&self) -> f32 {
        let Some((_, weight)) = &self.anchor else {
            return 0.0;
        };
        match self.anchor_fade {
            Some((from, over, floor)) => {
                let gone = self.updates.saturating_sub(from) as f64 / over as f64;
                floor + (weight - floor) * (1.0 - gone).clamp(0.0, 1.0) as f32
            }
            None => *weight,
        }
    }

    /// The anchor's weight in force in the next update: none while the actor is held (it
    /// would move nothing).
    pub fn active_anchor_weight(&self) -> f32 {
        if self.actor_held() {
            0.0
        } else {
            self.anchor_weight()
        }
    }

    /// Whether the next update leaves the actor as it is.
    pub fn actor_held(&self) -> bool {
        self.updates < self.actor_held_until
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

    /// Loads the optimiser states saved by [`Sac::save_optimizers`].
    pub fn load_optimizers(&mut self, dir: &std::path::Path) -> Result<(), String> {
        let sizes = [self.actor.len(), self.critic.len()];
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

    /// Actions for `rows` (already normalised) observations from the deployed actor (the
    /// average, when on): the mean action tanh(mu) when `deterministic`, else a sample.
    pub fn act(&mut self, obs: &[f32], rows: usize, deterministic: bool) -> Vec<f32> {
        let seed = rand::Rng::random(&mut self.rng);
        self.sampler_of(self.deployed_params().to_vec(), seed)
            .act(obs, rows, deterministic)
    }

    /// A frozen copy of the deployed actor for deterministic rollouts on other threads
    /// (validation, [`crate::run_episodes`]); the learner's random stream is left as it is.
    pub fn deployed_sampler(&self) -> ActorSampler {
        self.sampler_of(self.deployed_params().to_vec(), 0)
    }

    /// Sets the averaged actor's parameters (resuming a run); ignored with averaging off.
    pub fn set_averaged(&mut self, params: Vec<f32>) {
        if self.cfg.policy_average > 0.0 {
            assert_eq!(params.len(), self.actor_layout.len(), "actor-shaped");
            self.averaged = params;
        }
    }

    /// A copy of the current online actor that acts on its own, e.g. on another thread while
    /// this agent keeps learning; `seed` drives its exploration noise.
    pub fn sampler(&self, seed: u64) -> ActorSampler {
        self.sampler_of(self.actor.clone(), seed)
    }

    fn sampler_of(&self, params: Vec<f32>, seed: u64) -> ActorSampler {
        ActorSampler::new(&self.cfg, self.obs_dim, self.act_dim, params, seed)
    }

    /// One gradient step of critics, actor and temperature on a batch whose observations are
    /// already normalised, then the target update, by hand ([`crate::kernel`]).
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
        if !finite(&self.actor) || !finite(&self.averaged) {
            Some("actor")
        } else if !finite(&self.critic) {
            Some("critic")
        } else if !finite(&self.target) {
            Some("target")
        } else if self.log_alpha.is_nan() || !self.alpha().is_finite() {
            // A fixed temperature of 0 has a log of -inf, which is fine.
            Some("temperature")
        } else {
            None
        }
    }
}

/// Whether an update's optimiser steps moved the target critics and the averaged actor.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Followed {
    NotYet,
    InTheStep,
}
