//! A training aid beyond the paper: an upward force on the robot's base while it is roughly
//! upright, lowered step by step as training succeeds, to zero (HoST's assist-force
//! curriculum, OpenRobotLab/HoST). Humanoids topple under the exploration that teaches them to
//! rise (docs/humanoids.md); carried part of their weight, they rise and stand often enough
//! for the critic to learn what standing is worth, and the schedule then hands the weight back.
//!
//! The level lives in the training environments only (`FallRecovery::set_assist_level`): every
//! environment starts at 0, so eval, render, view, analyze and export never feel it.

use serde::{Deserialize, Serialize};

/// `[task.assist]`: the force and its schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Assist {
    /// Starting force, as a share of the robot's weight (HoST starts near 0.6). 0: off.
    pub start: f64,
    /// The force acts only while the base's up axis has at least this vertical component
    /// (cos of its tilt): it helps a robot that has sat or knelt up to rise, not one lying down
    /// to float. HoST's 0.8 is about 37 degrees of tilt.
    pub min_uprightness: f64,
    /// Each lowering takes this share of the weight off the force (the last one takes it to 0).
    pub step: f64,
    /// Lowered when the training rollouts of the last `window` episodes at the current level
    /// ended standing (IV.E's test, the force still on) at least this often on average.
    pub lower_at_success: f64,
    /// Episodes at a level before its success is judged.
    pub window: usize,
}

impl Default for Assist {
    fn default() -> Self {
        Assist {
            start: 0.0,
            min_uprightness: 0.5,
            step: 0.1,
            lower_at_success: 0.5,
            window: 10,
        }
    }
}

impl Assist {
    pub fn is_on(&self) -> bool {
        self.start > 0.0
    }

    // `!(x > 0.0)` on purpose: it rejects NaN too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn check(&self) -> Result<(), String> {
        if !(self.start >= 0.0 && self.start.is_finite()) {
            return Err(format!(
                "assist.start ({}) must be >= 0 (a share of the robot's weight)",
                self.start
            ));
        }
        if !self.is_on() {
            return Ok(());
        }
        if !(self.step > 0.0 && self.step.is_finite()) {
            return Err(format!("assist.step ({}) must be > 0", self.step));
        }
        if !(-1.0..=1.0).contains(&self.min_uprightness) {
            return Err(format!(
                "assist.min_uprightness ({}) must lie in [-1, 1] (cos of the base's tilt)",
                self.min_uprightness
            ));
        }
        if !(self.lower_at_success > 0.0 && self.lower_at_success <= 1.0) {
            return Err(format!(
                "assist.lower_at_success ({}) must lie in (0, 1] (a share of rollouts)",
                self.lower_at_success
            ));
        }
        if self.window == 0 {
            return Err("assist.window must be >= 1 (episodes)".into());
        }
        Ok(())
    }

    /// The level for the next episode, from the curve so far: each past episode's level and
    /// the share of its training rollouts that ended standing. A function of the curve alone,
    /// so a resumed run picks up the schedule where it was.
    pub fn next_level(&self, history: &[(f64, f64)]) -> f64 {
        let Some(&(level, _)) = history.last() else {
            return self.start;
        };
        if level <= 0.0 {
            return 0.0;
        }
        let at_level: Vec<f64> = history
            .iter()
            .rev()
            .take_while(|(l, _)| *l == level)
            .map(|(_, success)| *success)
            .collect();
        if at_level.len() < self.window {
            return level;
        }
        let recent = &at_level[..self.window];
        let mean = recent.iter().sum::<f64>() / self.window as f64;
        if mean >= self.lower_at_success {
            // Rounded to 1e-9 of the weight, so that 0.6 less three steps of 0.1 is 0.3.
            let lowered = ((level - self.step) * 1e9).round() / 1e9;
            if lowered < 0.5 * self.step {
                0.0
            } else {
                lowered
            }
        } else {
            level
        }
    }

    /// The upward force (N) on a base whose up axis has vertical component `uprightness`.
    pub fn force(&self, level: f64, weight: f64, uprightness: f64) -> f64 {
        if level > 0.0 && uprightness >= self.min_uprightness {
            level * weight
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assist() -> Assist {
        Assist {
            start: 0.3,
            step: 0.1,
            lower_at_success: 0.5,
            window: 3,
            ..Assist::default()
        }
    }

    #[test]
    fn the_level_falls_a_step_after_a_window_of_success_and_stays_at_zero() {
        let a = assist();
        assert_eq!(a.next_level(&[]), 0.3);
        // Two episodes at 0.3: the window is not full.
        assert_eq!(a.next_level(&[(0.3, 0.9), (0.3, 0.9)]), 0.3);
        // Three, mean 0.4 < 0.5: held.
        assert_eq!(a.next_level(&[(0.3, 0.3), (0.3, 0.4), (0.3, 0.5)]), 0.3);
        // The last three average 0.6: lowered (the earlier, weaker episode is outside the window).
        let lowered = a.next_level(&[(0.3, 0.0), (0.3, 0.6), (0.3, 0.6), (0.3, 0.6)]);
        assert_eq!(lowered, 0.2);
        let from_six = Assist {
            start: 0.6,
            ..a.clone()
        };
        assert_eq!(
            from_six.next_level(&[(0.4, 1.0), (0.4, 1.0), (0.4, 1.0)]),
            0.3
        );
        // Success at the old level does not count towards the new one.
        let h = [
            (0.3, 1.0),
            (0.3, 1.0),
            (0.3, 1.0),
            (lowered, 1.0),
            (lowered, 1.0),
        ];
        assert_eq!(a.next_level(&h), lowered);
        let last = a.next_level(&[(0.1, 0.5), (0.1, 0.5), (0.1, 0.5)]);
        assert_eq!(last, 0.0);
        assert_eq!(a.next_level(&[(0.0, 0.0)]), 0.0);
    }

    #[test]
    fn the_force_acts_only_on_an_upright_base_and_only_with_a_level() {
        let a = assist();
        assert_eq!(a.force(0.5, 100.0, 0.9), 50.0);
        assert_eq!(a.force(0.5, 100.0, 0.2), 0.0);
        assert_eq!(a.force(0.0, 100.0, 1.0), 0.0);
    }

    #[test]
    fn bad_settings_are_refused_by_name() {
        for bad in [
            Assist {
                start: -0.1,
                ..assist()
            },
            Assist {
                step: 0.0,
                ..assist()
            },
            Assist {
                window: 0,
                ..assist()
            },
            Assist {
                lower_at_success: 1.5,
                ..assist()
            },
            Assist {
                min_uprightness: 2.0,
                ..assist()
            },
        ] {
            let e = bad.check().unwrap_err();
            assert!(e.contains("assist."), "{e}");
        }
        assert!(Assist::default().check().is_ok());
    }
}
