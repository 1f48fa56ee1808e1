//! The evaluation protocol (IV.E), in one place for `getup eval`, the robustness sweeps,
//! render, analyze and any program of a user's: which seeds the fallen starts come from, how
//! they settle, the uneven ground and the pushes, and the task a policy is evaluated with (its
//! own training settings, read from its header).

use crate::{InitMode, POSTURE_JITTER, TaskConfig};
use serde::{Deserialize, Serialize};

/// Evaluation starts are seeded from here on; training seeds stay far below.
pub const EVAL_SEED_BASE: u64 = 1_000_000_000;

/// A training run's validation falls are seeded from here on, above the evaluation's starts.
pub const VALIDATION_SEED_BASE: u64 = 2_000_000_000;

/// Evaluation starts from RSI poses dropped and left to settle this long (s) before the episode,
/// so every start is a robot lying still on the ground.
pub const FALLEN_SETTLE_SECONDS: f64 = 2.0;

/// Uneven ground (IV.E.1): slopes of this width (m) over a square of this half side (m).
pub const SLOPE_WIDTH: f64 = 0.1;
pub const TERRAIN_HALF_EXTENT: f64 = 4.0;

/// Pushes (IV.E.3): sideways for this long (s), this far into the episode (s), when a
/// recovering robot is usually up.
pub const PUSH_SECONDS: f64 = 0.2;
pub const PUSH_AT_SECONDS: f64 = 5.0;

/// The task settings a policy carries in its header (`policy.json`'s `task`): the robot it
/// was trained on, its initial states and every `[task]` setting.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainedTask {
    /// The header's layout: 1 (headers written before the field existed read as 1 too).
    #[serde(default = "TrainedTask::format_one")]
    pub format: u32,
    /// The robot's name or folder as training was given it.
    pub robot: String,
    /// How training episodes started (`ksi`, `rsi`, `ksi+rsi`, ...).
    pub init: String,
    /// Absent in the oldest headers: the defaults of that time, which are today's.
    #[serde(default)]
    pub task: TaskConfig,
}

impl TrainedTask {
    pub const FORMAT: u32 = 1;

    fn format_one() -> u32 {
        1
    }

    pub fn new(robot: &str, init: &InitMode, task: &TaskConfig) -> Self {
        TrainedTask {
            format: Self::FORMAT,
            robot: robot.to_string(),
            init: init.to_string(),
            task: task.clone(),
        }
    }

    /// Reads a policy header's task value; an error says what is wrong with it.
    pub fn from_header(header: &serde_json::Value) -> Result<Self, String> {
        let t: TrainedTask = serde_json::from_value(header.clone())
            .map_err(|e| format!("the header's task settings are not readable: {e}"))?;
        if t.format > Self::FORMAT {
            return Err(format!(
                "the header has format {}; this getup reads format {} (a newer getup wrote it)",
                t.format,
                Self::FORMAT
            ));
        }
        Ok(t)
    }

    pub fn to_header(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("task settings serialise")
    }
}

/// The task a policy was trained on, set up for evaluation from `init`: RSI starts settle first,
/// key-posture starts are jittered, and nothing of training's start machinery or
/// randomisation is left.
pub fn eval_task(policy_task: &TaskConfig, init: &InitMode) -> TaskConfig {
    let mut task = policy_task.clone();
    // Evaluation starts are its own seeded falls and the postures asked for, never the
    // training's kept failures.
    task.failed_start_replay = 0.0;
    task.randomize = Default::default();
    // Judged at the end of the paper's 10 s whatever the training episodes lasted, never
    // ended early by training's success hold.
    task.episode_seconds = TaskConfig::default().episode_seconds;
    task.success_hold_seconds = 0.0;
    if *init == InitMode::Rsi {
        task.rsi_settle_seconds = FALLEN_SETTLE_SECONDS;
    } else {
        task.ksi_joint_jitter = POSTURE_JITTER;
    }
    task
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_round_trip_and_old_or_newer_ones_are_handled() {
        let task = TaskConfig {
            success_bonus: 0.5,
            ..TaskConfig::default()
        };
        let t = TrainedTask::new("a1", &InitMode::KsiRsi, &task);
        let back = TrainedTask::from_header(&t.to_header()).unwrap();
        assert_eq!(back, t);
        assert_eq!(back.init.parse::<InitMode>().unwrap(), InitMode::KsiRsi);
        // The oldest headers: robot and init only.
        let old = serde_json::json!({"robot": "b1", "init": "ksi"});
        let old = TrainedTask::from_header(&old).unwrap();
        assert_eq!((old.format, old.task), (1, TaskConfig::default()));
        let newer = serde_json::json!({"format": 9, "robot": "b1", "init": "ksi"});
        let err = TrainedTask::from_header(&newer).unwrap_err();
        assert!(err.contains("format 9"), "{err}");
        let broken = serde_json::json!({"robot": 3});
        assert!(
            TrainedTask::from_header(&broken)
                .unwrap_err()
                .contains("not readable")
        );
    }

    #[test]
    fn evaluation_drops_training_machinery_and_settles_or_jitters_starts() {
        let trained = TaskConfig {
            failed_start_replay: 0.25,
            episode_seconds: 5.0,
            success_hold_seconds: 2.0,
            ..TaskConfig::default()
        };
        let rsi = eval_task(&trained, &InitMode::Rsi);
        assert_eq!(rsi.failed_start_replay, 0.0);
        assert_eq!((rsi.episode_seconds, rsi.success_hold_seconds), (10.0, 0.0));
        assert_eq!(rsi.rsi_settle_seconds, FALLEN_SETTLE_SECONDS);
        let posture = eval_task(&trained, &InitMode::Posture("kneeling".into()));
        assert_eq!(posture.ksi_joint_jitter, POSTURE_JITTER);
    }
}
