//! Saving and loading: a *policy* (actor weights in safetensors + a JSON header) is all that
//! inference needs; a *checkpoint* adds critics, optimiser states, temperature, counters, random
//! generator states and the replay buffer, so a killed run resumes where it was saved.
//! Every write goes to a temporary folder first and is renamed into place.

use crate::normalizer::Normalizer;
use crate::replay::Replay;
use crate::sac::{Sac, SacConfig};
use burn::module::Module;
use burn::store::{ModuleSnapshot, SafetensorsStore};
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

fn save_module<M: Module>(m: &M, path: &Path) -> Result<(), CheckpointError> {
    m.save_into(&mut SafetensorsStore::from_file(path).overwrite(true))
        .map_err(|e| io(path, e))
}

fn load_module<M: Module>(mut m: M, path: &Path) -> Result<M, CheckpointError> {
    if !path.is_file() {
        return Err(io(path, "file is missing"));
    }
    let result = m
        .load_from(&mut SafetensorsStore::from_file(path))
        .map_err(|e| corrupt(path, e))?;
    if !result.errors.is_empty() || !result.missing.is_empty() {
        return Err(corrupt(
            path,
            format!(
                "tensors do not fit the network: {:?} {:?}",
                result.errors, result.missing
            ),
        ));
    }
    Ok(m)
}

/// Writes the actor and its header into `dir` (not atomic by itself; see `write_atomically`).
/// The actor saved is the deployed one ([`Sac::deployed_actor`]).
pub fn save_policy(dir: &Path, sac: &Sac, meta: &PolicyMeta) -> Result<(), CheckpointError> {
    if let Some(net) = sac.non_finite_network() {
        return Err(CheckpointError::Mismatch {
            path: dir.to_path_buf(),
            message: format!("not written: the {net}'s parameters are not all finite"),
        });
    }
    save_module(&sac.deployed_actor(), &dir.join(ACTOR_FILE))?;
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
    actor: crate::nets::Actor,
    sampler: crate::sac::ActorSampler,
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
        let device = burn::prelude::Device::flex();
        let actor = crate::nets::Actor::new(meta.obs_dim, meta.act_dim, &meta.sac.hidden, &device);
        let actor = load_module(actor, &dir.join(ACTOR_FILE))?;
        let sampler = crate::sac::ActorSampler::standalone(
            actor.clone(),
            &meta.sac,
            meta.obs_dim,
            meta.act_dim,
        );
        Ok(Policy {
            meta,
            actor,
            sampler,
        })
    }

    /// The deterministic action's network, layer by layer (see [`crate::nets::Actor::mean_layers`]).
    pub fn mean_layers(&self) -> Vec<(usize, usize, Vec<f32>, Vec<f32>)> {
        self.actor.mean_layers()
    }

    /// Deterministic action (tanh of the mean) for one raw observation.
    pub fn act(&mut self, obs: &[f32]) -> Vec<f32> {
        let mut x = obs.to_vec();
        self.meta.normalizer.apply(&mut x);
        self.sampler.act(&x, 1, true)
    }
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
        // Burnpack records keep parameter ids, which the optimiser states are keyed by.
        for (name, record) in [
            ("actor.bpk", sac.actor().into_record()),
            ("critic.bpk", sac.critic().into_record()),
            ("target.bpk", sac.target().into_record()),
        ] {
            record
                .save(tmp.join(name))
                .map_err(|e| io(&tmp.join(name), format!("{e:?}")))?;
        }
        sac.save_optimizers(tmp).map_err(|e| io(tmp, e))?;
        let json = serde_json::to_string(state).expect("serialisable");
        std::fs::write(tmp.join("trainer.json"), json).map_err(|e| io(tmp, e))?;
        replay
            .save(&tmp.join("replay.bin"))
            .map_err(|e| io(&tmp.join("replay.bin"), e))
    })
}

/// Loads a checkpoint saved by [`save_checkpoint`] into fresh objects of the same shape.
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
    let record = |name: &str| {
        burn::store::ModuleRecord::load(dir.join(name))
            .map_err(|e| corrupt(&dir.join(name), format!("{e:?}")))
    };
    let fit = |e: burn::store::RecordError, name: &str| corrupt(&dir.join(name), format!("{e:?}"));
    sac.actor = sac
        .actor
        .clone()
        .try_load_record(record("actor.bpk")?)
        .map_err(|e| fit(e, "actor.bpk"))?;
    sac.critic = sac
        .critic
        .clone()
        .try_load_record(record("critic.bpk")?)
        .map_err(|e| fit(e, "critic.bpk"))?;
    sac.target = sac
        .target
        .clone()
        .try_load_record(record("target.bpk")?)
        .map_err(|e| fit(e, "target.bpk"))?;
    sac.load_optimizers(dir).map_err(|e| corrupt(dir, e))?;
    if sac.cfg.policy_average > 0.0 {
        // The policy beside the records is the average (or, from a run without averaging,
        // the online actor: a fine start for one).
        let deployed = load_module(sac.actor.valid(), &dir.join(ACTOR_FILE))?;
        sac.set_averaged(crate::fused::flatten(&deployed));
    }
    let path = dir.join("trainer.json");
    let text = std::fs::read_to_string(&path).map_err(|e| io(&path, e))?;
    let state: TrainerState = serde_json::from_str(&text).map_err(|e| corrupt(&path, e))?;
    sac.restore_state(&state.sac_state);
    replay
        .load(&dir.join("replay.bin"))
        .map_err(|e| corrupt(&dir.join("replay.bin"), e))?;
    Ok((meta, state))
}
