//! A training run's settings (`<out>/config.toml`): what they hold, the header that ties a
//! checkpoint to them, and how a resumed run may change them.

use anyhow::{Context, Result, bail};
use getup_rl::{LearnerConfig, SacConfig};
use getup_task::{InitMode, TaskConfig};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Everything a training run depends on; written to `<out>/config.toml`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    pub robot: String,
    pub init: InitMode,
    pub seed: u64,
    /// Transitions collected per training episode (Table II's "data samples per episode").
    pub samples_per_episode: usize,
    /// Save a resumable checkpoint every this many episodes.
    pub checkpoint_every: usize,
    /// Deterministic rollouts from this many seeded random falls after every episode, to choose
    /// `best/` by (beyond the paper; 0: by the test rollout alone). One test start picked
    /// policies that stood from it but less often from random falls: B1's best test rollout
    /// stood up from 46 of 60 falls, the run's last policy from 53. The default is
    /// [`crate::settings::code_defaults`]'s; absent from a run folder's file, it is a run from
    /// before validation existed, so off.
    #[serde(default)]
    pub validation_falls: usize,
    /// This many more seeded random falls (seeds of their own) for a policy whose validation
    /// falls put it level with `best/` or above; `best/` then ranks by the share over all of
    /// them (beyond the paper; 0: off). Eight falls tie: 113 of B1's first 329 episodes stood up
    /// from all eight, and the test return that broke the tie picked a policy that stood from 51
    /// of `eval`'s 60 falls where the last one stood from 55.
    #[serde(default)]
    pub validation_confirm_falls: usize,
    /// Also a deterministic rollout from every key posture of the robot's graph after every
    /// episode (beyond the paper): how far up the graph the policy gets up from, which `best/`
    /// ranks by next. For humanoids, which stand from no random fall for a long time, it is the
    /// measure of progress that the falls are not.
    #[serde(default)]
    pub validation_postures: bool,
    pub task: TaskConfig,
    pub learner: LearnerConfig,
    pub sac: SacConfig,
    /// Beyond the paper: the saved policy a run fine-tunes (`train --init-policy`); absent, the
    /// actor starts from random weights.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_start: Option<WarmStart>,
}

/// A run that starts from a saved policy instead of random weights: to go on under other
/// settings (a stance bonus, randomisation, a motor model) from a policy that stands already,
/// where the policy's own run has no checkpoint left to resume.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WarmStart {
    /// The policy folder (`policy/`, `best/`, `results/<robot>/policy`): its actor and
    /// observation normaliser are the run's first. Read once, when the run starts.
    pub policy: PathBuf,
    /// Updates at the start in which the actor is held while the run's new critics (and the
    /// temperature) learn the policy's values: a random critic would steer the actor away from
    /// what it can do. 10 000 is 8 episodes of the recipes' 1 250 updates.
    #[serde(default = "WarmStart::default_critic_updates")]
    pub critic_updates: u64,
    /// Weight of a loss on the actor's outputs' distance from the saved policy's (squared, the
    /// pre-tanh mean and the raw log-std of each action, mean over the batch). Without it a
    /// fine-tuned policy follows its new critics' first guesses away from what it could do:
    /// Valkyrie's committed policy stood from 0 of 8 validation falls 2 500 updates after the
    /// hold (three runs), with 1 or 10 from 88-100 % for the 10 episodes after (docs/stance.md,
    /// session 33).
    #[serde(default = "WarmStart::default_anchor")]
    pub anchor: f64,
    /// Updates over which the anchor's weight falls linearly to 0 once the hold has ended
    /// (0: it stays). On Valkyrie the policy fell again at the fade's end (session 33).
    #[serde(default)]
    pub anchor_fade_updates: u64,
    /// The weight the fade ends at and keeps (0: none). On Valkyrie the policy still stood
    /// while the fade had 0.18 left (session 33), and fell once it had none.
    #[serde(default)]
    pub anchor_floor: f64,
    /// FNV-1a of the policy's actor file when the run started (getup writes it): a resume reads
    /// the anchor (and the inputs to append) from the policy again, so it refuses one that has
    /// changed since (a running run's `best/`, say).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actor_checksum: Option<String>,
}

/// The FNV-1a hash of the actor file of the policy in `dir`, in hex.
pub fn actor_checksum(dir: &Path) -> Result<String> {
    let path = dir.join(getup_rl::checkpoint::ACTOR_FILE);
    let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    });
    Ok(format!("{hash:016x}"))
}

impl WarmStart {
    fn default_critic_updates() -> u64 {
        10_000
    }

    fn default_anchor() -> f64 {
        1.0
    }

    /// Starting from the policy in `policy`, with the default hold.
    pub fn from(policy: PathBuf) -> WarmStart {
        WarmStart {
            policy,
            critic_updates: WarmStart::default_critic_updates(),
            anchor: WarmStart::default_anchor(),
            anchor_fade_updates: 0,
            anchor_floor: 0.0,
            actor_checksum: None,
        }
    }
}

impl TrainConfig {
    /// The learner's settings with the run's seed (the one seed of a run).
    pub fn learner_config(&self) -> LearnerConfig {
        LearnerConfig {
            seed: self.seed,
            ..self.learner.clone()
        }
    }
}

pub fn task_header(cfg: &TrainConfig) -> serde_json::Value {
    getup_task::protocol::TrainedTask::new(&cfg.robot, &cfg.init, &cfg.task).to_header()
}

/// Whether a checkpoint's header (from [`task_header`]) names this run's robot, initial states and
/// task. The task is compared as settings, not as text, so a checkpoint written before a task
/// setting existed still matches when this run leaves that setting at its default.
pub fn same_task(saved: &serde_json::Value, cfg: &TrainConfig) -> bool {
    let task = serde_json::from_value::<getup_task::TaskConfig>(saved["task"].clone());
    saved["robot"] == cfg.robot.as_str()
        && saved["init"] == cfg.init.to_string().as_str()
        && task.is_ok_and(|t| t == cfg.task)
}

/// A run folder's `config.toml`.
pub fn read_run_config(path: &Path) -> Result<TrainConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    toml::from_str::<TrainConfig>(&text).with_context(|| format!("parsing {}", path.display()))
}

/// Settings a resumed run may not change: the learner's saved state was built for them.
const FIXED_ON_RESUME: [&str; 5] = ["robot", "seed", "learner", "sac", "warm_start"];

/// The `[sac]` settings a resumed run may change all the same: weights of the losses, read at
/// every update, that no saved state depends on (a second stage with more exploration, say).
const SAC_CHANGEABLE_ON_RESUME: [&[&str]; 2] = [&["entropy", "target_per_dim"], &["smoothing"]];

/// `table` without the keys of `SAC_CHANGEABLE_ON_RESUME` (under `sac`), to compare the rest.
fn without_changeable(mut table: toml::Table) -> toml::Table {
    if let Some(toml::Value::Table(sac)) = table.get_mut("sac") {
        for path in SAC_CHANGEABLE_ON_RESUME {
            let (last, parents) = path.split_last().expect("a key path");
            let mut at = Some(&mut *sac);
            for key in parents {
                at = at
                    .and_then(|t| t.get_mut(*key))
                    .and_then(|v| v.as_table_mut());
            }
            if let Some(t) = at {
                t.remove(*last);
            }
        }
    }
    table
}

/// The run's settings with `changes` (a TOML file, as `--config` takes) laid over them, for a
/// resumed run that goes on with other settings; refuses a change the checkpoint cannot follow.
pub fn changed_config(run: &TrainConfig, changes: &Path) -> Result<TrainConfig> {
    let mut changed = crate::config_over(run.clone(), changes)?;
    // The run's config names its starting policy by its absolute path (and that policy's
    // checksum); a file that names the same folder another way (relative, or through `..`)
    // names the same start.
    if let (Some(now), Some(then)) = (changed.warm_start.as_mut(), run.warm_start.as_ref()) {
        let dir = crate::eval::policy_dir(&now.policy);
        if dir.canonicalize().is_ok_and(|dir| dir == then.policy) {
            now.policy = then.policy.clone();
        }
    }
    let (before, after) = (
        without_changeable(toml::Table::try_from(run)?),
        without_changeable(toml::Table::try_from(&changed)?),
    );
    if run.task.observe_pd_targets != changed.task.observe_pd_targets {
        bail!(
            "{}: `task.observe_pd_targets` cannot change when a run resumes (it changes the \
             observation's size, which the checkpoint's networks were built for)",
            changes.display()
        );
    }
    for key in FIXED_ON_RESUME {
        if before.get(key) != after.get(key) {
            bail!(
                "{}: `{key}` cannot change when a run resumes (its checkpoint was made for it); \
                 only the task, init and validation settings can, and of [sac] \
                 entropy.target_per_dim and smoothing",
                changes.display()
            );
        }
    }
    Ok(changed)
}

/// What differs between two configs, as `key: old -> new` lines (nested keys dotted).
pub fn config_changes(before: &TrainConfig, after: &TrainConfig) -> Result<Vec<String>> {
    fn walk(prefix: &str, a: &toml::Table, b: &toml::Table, out: &mut Vec<String>) {
        for (key, new) in b {
            let name = format!("{prefix}{key}");
            match (a.get(key), new) {
                (Some(toml::Value::Table(x)), toml::Value::Table(y)) => {
                    walk(&format!("{name}."), x, y, out)
                }
                (old, new) if old != Some(new) => out.push(format!(
                    "{name}: {} -> {new}",
                    old.map_or("(unset)".to_string(), |v| v.to_string())
                )),
                _ => {}
            }
        }
    }
    let mut out = Vec::new();
    walk(
        "",
        &toml::Table::try_from(before)?,
        &toml::Table::try_from(after)?,
        &mut out,
    );
    Ok(out)
}

/// Writes `bytes` to `path` through a temporary file beside it, renamed into place: a kill
/// leaves the old file or the new one. A failed write names the file and leaves no `.tmp`.
pub fn write_file_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let written = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if let Err(e) = written {
        std::fs::remove_file(&tmp).ok();
        return Err(e).with_context(|| format!("writing {}", path.display()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_checkpoint_from_before_a_task_setting_existed_still_resumes() {
        let cfg = crate::settings::code_defaults("sigmaban", InitMode::Ksi, 0, false);
        let mut old = task_header(&cfg);
        // Written by a build that did not know `balance_reflex` yet.
        old["task"]
            .as_object_mut()
            .unwrap()
            .remove("balance_reflex");
        assert!(same_task(&old, &cfg));
        let mut other = cfg.clone();
        other.task.balance_reflex = false;
        assert!(!same_task(&old, &other), "the default was on");
        other.task.balance_reflex = true;
        other.task.success_bonus = 1.0;
        assert!(!same_task(&old, &other));
        let mut a1 = cfg.clone();
        a1.robot = "a1".into();
        assert!(!same_task(&old, &a1));
    }

    #[test]
    fn a_resume_may_change_the_entropy_target_and_smoothing_but_no_other_sac_setting() {
        let run = crate::settings::code_defaults("a1", InitMode::Ksi, 0, false);
        let file =
            std::env::temp_dir().join(format!("getup-resume-sac-{}.toml", std::process::id()));
        let changed = |text: &str| {
            std::fs::write(&file, text).unwrap();
            changed_config(&run, &file)
        };
        let more =
            changed("[sac]\nsmoothing = 0.01\n[sac.entropy]\ntarget_per_dim = 0.0\n").unwrap();
        assert_eq!(more.sac.smoothing, 0.01);
        assert!(matches!(
            more.sac.entropy,
            getup_rl::Entropy::Auto { target_per_dim, .. } if target_per_dim == 0.0
        ));
        let err = changed("[task]\nobserve_pd_targets = true\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("`task.observe_pd_targets` cannot change"),
            "{err}"
        );
        for fixed in [
            "[sac]\nhidden = [32, 32]\n",
            "[sac.entropy]\ninitial_alpha = 0.5\n",
            "[learner]\nnum_envs = 3\n",
        ] {
            let err = changed(fixed).unwrap_err().to_string();
            assert!(err.contains("cannot change"), "{fixed}: {err}");
        }
        std::fs::remove_file(&file).ok();
    }
}
