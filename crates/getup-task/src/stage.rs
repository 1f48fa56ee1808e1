//! A reward stage beyond the paper: once a run stands up reliably by IV.E's test (and its assist
//! force is gone), its stance rewards change, so that a policy standing on one foot or stepping
//! in place is paid to stand still on all feet. Set by hand on Sigmaban's run it took the
//! humanoid from 0/60 to 60/60 on the stance test (docs/humanoids.md run 22); here the same
//! switch is scheduled by the curve, so a resume continues it and nobody has to watch the run.

use crate::config::{SuccessTest, TaskConfig};
use crate::curve::CurveRow;
use serde::{Deserialize, Serialize};

/// `[task.stance_stage]`: when the stage begins and the reward settings it brings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StanceStage {
    /// The stage begins after `window` episodes in a row, none trained with an assist force,
    /// whose validation falls stood up (IV.E) this often on average. 0: off.
    pub at_validation: f64,
    pub window: usize,
    /// From then on: `[task]`'s settings of these names.
    pub success_bonus: f64,
    pub success_bonus_test: SuccessTest,
    pub stance_reward: f64,
    pub stance_bonus_ramp_end: f64,
}

impl Default for StanceStage {
    fn default() -> Self {
        // Sigmaban's stage (run 22): the bonus doubled and stance-shaped, the stance paid.
        StanceStage {
            at_validation: 0.0,
            window: 20,
            success_bonus: 2.0,
            success_bonus_test: SuccessTest::Stance,
            stance_reward: 1.0,
            stance_bonus_ramp_end: crate::stance::STANCE_BONUS_RAMP_END,
        }
    }
}

impl StanceStage {
    pub fn is_on(&self) -> bool {
        self.at_validation > 0.0
    }

    // `!(x > y)` on purpose: it rejects NaN too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn check(&self) -> Result<(), String> {
        if !(0.0..=1.0).contains(&self.at_validation) {
            return Err(format!(
                "stance_stage.at_validation ({}) must lie in [0, 1] (a share of the validation falls; 0: off)",
                self.at_validation
            ));
        }
        if !self.is_on() {
            return Ok(());
        }
        if self.window == 0 {
            return Err("stance_stage.window must be >= 1 (episodes)".into());
        }
        for (name, v) in [
            ("success_bonus", self.success_bonus),
            ("stance_reward", self.stance_reward),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(format!("stance_stage.{name} ({v}) must be >= 0"));
            }
        }
        if !(self.stance_bonus_ramp_end > crate::stance::STANCE_JOINT_TOLERANCE) {
            return Err(format!(
                "stance_stage.stance_bonus_ramp_end ({}) must be beyond the stance tolerance ({} rad)",
                self.stance_bonus_ramp_end,
                crate::stance::STANCE_JOINT_TOLERANCE
            ));
        }
        Ok(())
    }

    /// Whether the stage has begun by the end of the curve `rows`: once an episode trained in
    /// it, or once the last `window` episodes meet the criterion.
    pub fn begun(&self, rows: &[CurveRow]) -> bool {
        if !self.is_on() {
            return false;
        }
        if rows.iter().any(|r| r.stance_stage == Some(true)) {
            return true;
        }
        let Some(recent) = rows.len().checked_sub(self.window).map(|i| &rows[i..]) else {
            return false;
        };
        let unassisted = recent.iter().all(|r| r.assist.unwrap_or(0.0) <= 0.0);
        let stood: Option<Vec<f64>> = recent.iter().map(|r| r.validation_success).collect();
        unassisted
            && stood.is_some_and(|s| s.iter().sum::<f64>() / s.len() as f64 >= self.at_validation)
    }

    /// The task settings of the stage, over `cfg`'s.
    pub fn apply(&self, cfg: &mut TaskConfig) {
        cfg.success_bonus = self.success_bonus;
        cfg.success_bonus_test = self.success_bonus_test;
        cfg.stance_reward = self.stance_reward;
        cfg.stance_bonus_ramp_end = self.stance_bonus_ramp_end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(validation: f64, assist: Option<f64>, stage: Option<bool>) -> CurveRow {
        CurveRow {
            validation_success: Some(validation),
            assist,
            stance_stage: stage,
            ..CurveRow::default()
        }
    }

    fn stage() -> StanceStage {
        StanceStage {
            at_validation: 0.9,
            window: 3,
            ..StanceStage::default()
        }
    }

    #[test]
    fn it_begins_after_a_window_of_unassisted_reliable_episodes_and_stays() {
        let s = stage();
        let mut rows = vec![row(1.0, Some(0.0), Some(false)); 2];
        assert!(!s.begun(&rows), "two episodes are not a window of three");
        rows.push(row(0.5, Some(0.0), Some(false)));
        assert!(!s.begun(&rows), "mean 0.83 over three");
        rows.pop();
        rows.push(row(0.875, Some(0.0), Some(false)));
        assert!(s.begun(&rows), "mean 0.96 >= 0.9");
        // Still assisted in the window: not yet.
        let assisted = vec![
            row(1.0, Some(0.1), Some(false)),
            row(1.0, Some(0.0), Some(false)),
            row(1.0, Some(0.0), Some(false)),
        ];
        assert!(!s.begun(&assisted));
        // Once an episode trained in the stage, it stays, whatever followed (a resume).
        let mut later = vec![row(0.0, None, Some(true)), row(0.0, None, Some(true))];
        assert!(s.begun(&later));
        later.insert(0, row(0.0, None, Some(false)));
        assert!(s.begun(&later));
        // Off: never.
        assert!(!StanceStage::default().begun(&vec![row(1.0, None, None); 50]));
    }

    #[test]
    fn it_sets_the_stance_rewards_and_checks_its_numbers() {
        let mut cfg = TaskConfig::default();
        stage().apply(&mut cfg);
        assert_eq!(
            (cfg.success_bonus, cfg.success_bonus_test, cfg.stance_reward),
            (2.0, SuccessTest::Stance, 1.0)
        );
        assert!(stage().check().is_ok() && StanceStage::default().check().is_ok());
        for bad in [
            StanceStage {
                window: 0,
                ..stage()
            },
            StanceStage {
                at_validation: 1.5,
                ..stage()
            },
            StanceStage {
                stance_reward: -1.0,
                ..stage()
            },
            StanceStage {
                stance_bonus_ramp_end: 0.2,
                ..stage()
            },
        ] {
            assert!(bad.check().is_err(), "{bad:?}");
        }
    }
}
