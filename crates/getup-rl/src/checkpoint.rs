//! Saving and loading: a *policy* (actor weights in safetensors + a JSON header) is all that
//! inference needs; a *checkpoint* adds critics, optimiser states, temperature, counters, random
//! generator states and the replay buffer, so a killed run resumes where it was saved. A
//! checkpoint without its replay buffer ([`REPLAY_FILE`], most of its size) still resumes: the
//! networks, optimisers and counters come back and the buffer starts empty, so a run carried
//! to another machine or session needs only a few megabytes.
//! Every write goes to a temporary folder first and is renamed into place.

use crate::actor::{ActorSampler, actor_layout};
use crate::normalizer::Normalizer;
use crate::replay::Replay;
use crate::sac::{Sac, SacConfig};
use crate::weights::{self, ACTOR, CRITICS};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error("{path}: not a getup policy/checkpoint: {message}")]
    Corrupt { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Mismatch { path: PathBuf, message: String },
}

fn io(path: &Path, e: impl std::fmt::Display) -> CheckpointError {
    CheckpointError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn corrupt(path: &Path, e: impl std::fmt::Display) -> CheckpointError {
    CheckpointError::Corrupt {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The header written beside the actor weights.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct PolicyMeta {
    pub getup_version: String,
    pub obs_dim: usize,
    pub act_dim: usize,
    pub sac: SacConfig,
    pub normalizer: Normalizer,
    /// What the task side wants to know to rebuild the environment (robot, task config, ...).
    pub task: serde_json::Value,
}

pub const ACTOR_FILE: &str = "actor.safetensors";
/// The replay buffer's file in a checkpoint: the one file a resume can do without.
pub const REPLAY_FILE: &str = "replay.bin";
pub const META_FILE: &str = "policy.json";

/// Writes files into `dir` atomically: into `dir.tmp`, then swaps it in.
pub fn write_atomically(
    dir: &Path,
    fill: impl FnOnce(&Path) -> Result<(), CheckpointError>,
) -> Result<(), CheckpointError> {
    let tmp = dir.with_extension("tmp");
    let old = dir.with_extension("old");
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| io(&tmp, e))?;
    }
    std::fs::create_dir_all(&tmp).map_err(|e| io(&tmp, e))?;
    if let Err(e) = fill(&tmp) {
        // A failed write (a full disk) leaves the previous copy and no half-written one.
        std::fs::remove_dir_all(&tmp).ok();
        return Err(e);
    }
    if !dir.exists() && old.exists() {
        // A kill between the two renames below left only the old copy: it is the latest.
        std::fs::rename(&old, dir).map_err(|e| io(dir, e))?;
    }
    if dir.exists() {
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(|e| io(&old, e))?;
        }
        std::fs::rename(dir, &old).map_err(|e| io(dir, e))?;
    }
    std::fs::rename(&tmp, dir).map_err(|e| io(dir, e))?;
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(|e| io(&old, e))?;
    }
    Ok(())
}

/// The checkpoint's networks besides the deployed actor (the policy file).
const ONLINE_ACTOR_FILE: &str = "online_actor.safetensors";
const CRITIC_FILE: &str = "critic.safetensors";
const TARGET_FILE: &str = "target.safetensors";

/// Writes the actor and its header into `dir` (not atomic by itself; see `write_atomically`).
/// The actor saved is the deployed one ([`Sac::deployed_params`]).
pub fn save_policy(dir: &Path, sac: &Sac, meta: &PolicyMeta) -> Result<(), CheckpointError> {
    if let Some(net) = sac.non_finite_network() {
        return Err(CheckpointError::Mismatch {
            path: dir.to_path_buf(),
            message: format!("not written: the {net}'s parameters are not all finite"),
        });
    }
    let path = dir.join(ACTOR_FILE);
    weights::save(&path, &[(ACTOR, sac.actor_layout(), sac.deployed_params())])
        .map_err(|e| io(&path, e))?;
    let json = serde_json::to_string_pretty(meta).expect("serialisable");
    std::fs::write(dir.join(META_FILE), json).map_err(|e| io(&dir.join(META_FILE), e))
}

pub fn read_meta(dir: &Path) -> Result<PolicyMeta, CheckpointError> {
    let path = dir.join(META_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| io(&path, e))?;
    serde_json::from_str(&text).map_err(|e| corrupt(&path, e))
}

/// A loaded policy for inference: the deployed actor alone (no critics, optimisers or
/// replay) and the observation normaliser it was trained with.
pub struct Policy {
    pub meta: PolicyMeta,
    sampler: ActorSampler,
}

impl Policy {
    /// Loads `dir` (a policy or checkpoint folder), checking its dimensions against the
    /// environment's when given.
    pub fn load(dir: &Path, expect: Option<(usize, usize)>) -> Result<Policy, CheckpointError> {
        let meta = read_meta(dir)?;
        if let Some((d, a)) = expect
            && (meta.obs_dim, meta.act_dim) != (d, a)
        {
            return Err(CheckpointError::Mismatch {
                path: dir.to_path_buf(),
                message: format!(
                    "policy has {} observations and {} actions, the environment {d} and {a}",
                    meta.obs_dim, meta.act_dim
                ),
            });
        }
        if meta.normalizer.dim() != meta.obs_dim {
            return Err(corrupt(
                &dir.join(META_FILE),
                "normaliser size differs from obs_dim",
            ));
        }
        meta.sac
            .check()
            .map_err(|e| corrupt(&dir.join(META_FILE), format!("sac: {e}")))?;
        let layout = actor_layout(&meta.sac, meta.obs_dim, meta.act_dim);
        let path = dir.join(ACTOR_FILE);
        let mut nets = load_file(&path, &[(ACTOR, &layout)])?;
        let sampler = ActorSampler::new(&meta.sac, meta.obs_dim, meta.act_dim, nets.remove(0), 0);
        Ok(Policy { meta, sampler })
    }

    /// The actor's parameters (flat, [`crate::kernel::MlpLayout`]'s order).
    pub fn actor_params(&self) -> &[f32] {
        self.sampler.params()
    }

    /// The deterministic action's network, layer by layer (see [`ActorSampler::mean_layers`]).
    pub fn mean_layers(&self) -> Vec<(usize, usize, Vec<f32>, Vec<f32>)> {
        self.sampler.mean_layers()
    }

    /// Deterministic action (tanh of the mean) for one raw observation.
    pub fn act(&mut self, obs: &[f32]) -> Vec<f32> {
        let mut x = obs.to_vec();
        self.meta.normalizer.apply(&mut x);
        self.sampler.act(&x, 1, true)
    }
}

/// [`weights::load`] with the file's path in its errors.
fn load_file(
    path: &Path,
    nets: &[(&str, &crate::kernel::MlpLayout)],
) -> Result<Vec<Vec<f32>>, CheckpointError> {
    if !path.is_file() {
        return Err(io(path, "file is missing"));
    }
    let nets = weights::load(path, nets).map_err(|e| corrupt(path, e))?;
    if nets.iter().flatten().any(|x| !x.is_finite()) {
        return Err(corrupt(
            path,
            "the parameters are not all finite (NaN or infinite)",
        ));
    }
    Ok(nets)
}

/// Learner state besides the networks.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainerState {
    pub sac_state: crate::sac::SacState,
    pub transitions: u64,
    pub learner_rng: rand_chacha::ChaCha8Rng,
    pub update_credit: f64,
    /// Free-form counters of the caller (episode number, wall time, ...).
    pub extra: serde_json::Value,
}

/// Saves everything needed to resume.
pub fn save_checkpoint(
    dir: &Path,
    sac: &Sac,
    meta: &PolicyMeta,
    state: &TrainerState,
    replay: &Replay,
) -> Result<(), CheckpointError> {
    write_atomically(dir, |tmp| {
        save_policy(tmp, sac, meta)?;
        let (a, c) = (sac.actor_layout(), sac.critic_layout());
        let (critic, target) = (sac.critic_params(), sac.target_params());
        let files = [
            (ONLINE_ACTOR_FILE, vec![(ACTOR, a, sac.actor_params())]),
            (CRITIC_FILE, twins(c, critic)),
            (TARGET_FILE, twins(c, target)),
        ];
        for (name, nets) in files {
            weights::save(&tmp.join(name), &nets).map_err(|e| io(&tmp.join(name), e))?;
        }
        sac.save_optimizers(tmp).map_err(|e| io(tmp, e))?;
        let json = serde_json::to_string(state).expect("serialisable");
        std::fs::write(tmp.join("trainer.json"), json).map_err(|e| io(tmp, e))?;
        replay
            .save(&tmp.join(REPLAY_FILE))
            .map_err(|e| io(&tmp.join(REPLAY_FILE), e))
    })
}

/// The twin critics of one flat vector (q1 then q2), as [`weights::save`] takes them.
fn twins<'a>(
    layout: &'a crate::kernel::MlpLayout,
    params: &'a [f32],
) -> Vec<(&'static str, &'a crate::kernel::MlpLayout, &'a [f32])> {
    let (q1, q2) = params.split_at(layout.len());
    vec![(CRITICS[0], layout, q1), (CRITICS[1], layout, q2)]
}

/// Loads a checkpoint saved by [`save_checkpoint`] into fresh objects of the same shape; without
/// its [`REPLAY_FILE`], `replay` is left as it was (empty for a fresh learner).
pub fn load_checkpoint(
    dir: &Path,
    sac: &mut Sac,
    replay: &mut Replay,
) -> Result<(PolicyMeta, TrainerState), CheckpointError> {
    let meta = read_meta(dir)?;
    if (meta.obs_dim, meta.act_dim) != (sac.obs_dim, sac.act_dim) {
        return Err(CheckpointError::Mismatch {
            path: dir.to_path_buf(),
            message: format!(
                "checkpoint has {} observations and {} actions, this run {} and {}",
                meta.obs_dim, meta.act_dim, sac.obs_dim, sac.act_dim
            ),
        });
    }
    if !dir.join(CRITIC_FILE).exists() && dir.join("critic.bpk").exists() {
        return Err(CheckpointError::Mismatch {
            path: dir.to_path_buf(),
            message: "a checkpoint of an older getup (networks as burn records); resume it \
                      with that version, or start a new run"
                .into(),
        });
    }
    let (a, c) = (sac.actor_layout().clone(), sac.critic_layout().clone());
    let twin_names = [(CRITICS[0], &c), (CRITICS[1], &c)];
    let actor = load_file(&dir.join(ONLINE_ACTOR_FILE), &[(ACTOR, &a)])?.remove(0);
    let critic = load_file(&dir.join(CRITIC_FILE), &twin_names)?.concat();
    let target = load_file(&dir.join(TARGET_FILE), &twin_names)?.concat();
    sac.set_networks(actor, critic, target)
        .map_err(|e| corrupt(dir, e))?;
    sac.load_optimizers(dir).map_err(|e| corrupt(dir, e))?;
    if sac.cfg.policy_average > 0.0 {
        // The policy beside the networks is the average (or, from a run without averaging,
        // the online actor: a fine start for one).
        let deployed = load_file(&dir.join(ACTOR_FILE), &[(ACTOR, &a)])?.remove(0);
        sac.set_averaged(deployed);
    }
    let path = dir.join("trainer.json");
    let text = std::fs::read_to_string(&path).map_err(|e| io(&path, e))?;
    let state: TrainerState = serde_json::from_str(&text).map_err(|e| corrupt(&path, e))?;
    sac.restore_state(&state.sac_state);
    let replay_file = dir.join(REPLAY_FILE);
    if replay_file.exists() {
        replay
            .load(&replay_file)
            .map_err(|e| corrupt(&replay_file, e))?;
    }
    Ok((meta, state))
}
