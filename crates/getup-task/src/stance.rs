//! The stance test (beyond the paper): standing as a robot builder means it. IV.E's test
//! accepts a robot on three legs, or one still rocking; this one asks, at every policy step of
//! the episode's last `STANCE_SECONDS`, that
//! - IV.E's success holds,
//! - every foot touches the ground,
//! - every joint is within `STANCE_JOINT_TOLERANCE` of the robot's standing posture,
//! - the base is nearly still: speed below `STANCE_MAX_SPEED`, turn rate below
//!   `STANCE_MAX_TURN_RATE`.

/// How long the stance must hold at the end of the episode (s).
pub const STANCE_SECONDS: f64 = 2.0;
/// Largest joint offset from the standing posture (rad): 20 degrees.
pub const STANCE_JOINT_TOLERANCE: f64 = 0.35;
/// Where the stance bonus's worst-joint ramp reaches 0 unless a config says otherwise (rad;
/// `TaskConfig::stance_bonus_ramp_end`).
pub const STANCE_BONUS_RAMP_END: f64 = 1.2;
/// Largest base speed (m/s) and turn rate (rad/s) of a robot standing still.
pub const STANCE_MAX_SPEED: f64 = 0.2;
pub const STANCE_MAX_TURN_RATE: f64 = 0.5;
/// The RMS joint offset (rad) at which the stance bonus's pull towards the standing posture has
/// fallen to exp(-2): wide, so that a policy standing in another posture still feels it.
pub const POSTURE_BONUS_WIDTH: f64 = 0.7;

/// What the stance test looks at in one state.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StanceInputs {
    /// IV.E's success in this state.
    pub success: bool,
    pub all_feet_down: bool,
    /// Largest |q - q_standing| over the joints (rad).
    pub joint_offset: f64,
    /// Root mean square of q - q_standing over the joints (rad).
    pub joint_rms: f64,
    /// Root mean square of the commanded PD targets' offsets from q_standing (rad): what the
    /// action asks for, which the critic sees directly.
    pub target_rms: f64,
    /// Share of the feet on the ground.
    pub feet_down: f64,
    /// Base linear speed (m/s) and angular speed (rad/s).
    pub speed: f64,
    pub turn_rate: f64,
}

impl StanceInputs {
    /// How near the joints and their commanded targets are to the standing posture, in
    /// (0, 1]: the product of two RBFs of eq. (4), exp(-2 (rms / `POSTURE_BONUS_WIDTH`)^2) of
    /// the measured joints' rms offset and the same of the targets', 1 at the posture. It shapes
    /// the stance bonus (`TaskConfig::success_bonus_test`). Measured on A1 (docs/stance.md,
    /// runs 1-9): a bonus paid only when the whole stance test held was never earned; one shaped
    /// by the posture alone left a foot in the air; one gated on every foot down with an RBF as
    /// narrow as the stance tolerance gave no pull towards the posture; the measured joints
    /// alone left 0.43 rad rms, with the targets' RBF too 0.27. `ramp_end`: see
    /// [`Self::worst_joint_ramp`].
    pub fn posture_closeness(&self, ramp_end: f64) -> f64 {
        posture_rbf(self.joint_rms) * posture_rbf(self.target_rms) * self.worst_joint_ramp(ramp_end)
    }

    /// What the stance bonus and the posture reward pay per unit of weight: the closeness to
    /// the posture times the square of the share of feet down (a tripod earns 56 %).
    pub fn stance_shape(&self, ramp_end: f64) -> f64 {
        self.posture_closeness(ramp_end) * self.feet_factor()
    }

    /// The square of the share of feet down: a tripod 0.5625, a humanoid on one foot 0.25.
    pub fn feet_factor(&self) -> f64 {
        self.feet_down * self.feet_down
    }

    /// The measured joints' RBF alone times the square of the share of feet down: the stance
    /// shape without the targets' RBF and the worst-joint ramp (the bonus of docs/humanoids.md
    /// runs 12-18). A humanoid standing with an arm held 0.7-1.3 rad out (Sigmaban, runs 18-19)
    /// earns little or nothing from the ramp; this keeps paying its stands.
    pub fn posture_shape(&self) -> f64 {
        posture_rbf(self.joint_rms) * self.feet_factor()
    }

    /// 1 while the joint furthest from standing is within the stance test's tolerance, falling
    /// linearly to 0 at `ramp_end` (rad; `TaskConfig::stance_bonus_ramp_end`): the RMS lets
    /// one joint stay far off (A1 runs 6-8 stood with one calf or hip 0.6 rad out, 0.27 rad
    /// rms), an RBF on the worst joint gave no gradient so far out (run 9), a ramp keeps one
    /// all the way.
    pub fn worst_joint_ramp(&self, ramp_end: f64) -> f64 {
        ((ramp_end - self.joint_offset) / (ramp_end - STANCE_JOINT_TOLERANCE)).clamp(0.0, 1.0)
    }

    /// The stance holds in this state.
    pub fn holds(&self) -> bool {
        self.success
            && self.all_feet_down
            && self.joint_offset <= STANCE_JOINT_TOLERANCE
            && self.speed <= STANCE_MAX_SPEED
            && self.turn_rate <= STANCE_MAX_TURN_RATE
    }
}

/// Eq. (4)'s RBF of an rms offset from standing (rad), of width `POSTURE_BONUS_WIDTH`.
fn posture_rbf(rms: f64) -> f64 {
    (-2.0 * (rms / POSTURE_BONUS_WIDTH).powi(2)).exp()
}

/// Policy steps in a row the stance must hold to pass, at `policy_hz`.
pub fn stance_steps(policy_hz: f64) -> usize {
    (STANCE_SECONDS * policy_hz).round() as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    const RAMP_END: f64 = 1.2;

    fn standing() -> StanceInputs {
        StanceInputs {
            success: true,
            all_feet_down: true,
            joint_offset: 0.1,
            joint_rms: 0.05,
            target_rms: 0.0,
            feet_down: 1.0,
            speed: 0.01,
            turn_rate: 0.01,
        }
    }

    #[test]
    fn each_condition_alone_fails_the_stance() {
        assert!(standing().holds());
        let cases = [
            StanceInputs {
                success: false,
                ..standing()
            },
            StanceInputs {
                all_feet_down: false,
                ..standing()
            },
            StanceInputs {
                joint_offset: 0.5,
                ..standing()
            },
            StanceInputs {
                speed: 0.5,
                ..standing()
            },
            StanceInputs {
                turn_rate: 1.0,
                ..standing()
            },
        ];
        for c in cases {
            assert!(!c.holds(), "{c:?}");
        }
        assert_eq!(stance_steps(25.0), 50);
        let at = |rms: f64| StanceInputs {
            joint_rms: rms,
            ..standing()
        };
        assert_eq!(at(0.0).posture_closeness(RAMP_END), 1.0);
        assert!(
            (at(POSTURE_BONUS_WIDTH).posture_closeness(RAMP_END) - (-2.0f64).exp()).abs() < 1e-12
        );
        assert!(at(0.1).posture_closeness(RAMP_END) > at(0.2).posture_closeness(RAMP_END));
        let aimed = |rms: f64| StanceInputs {
            joint_rms: 0.0,
            target_rms: rms,
            ..standing()
        };
        assert!(aimed(0.1).posture_closeness(RAMP_END) > aimed(0.2).posture_closeness(RAMP_END));
        assert!(
            (aimed(POSTURE_BONUS_WIDTH).posture_closeness(RAMP_END) - (-2.0f64).exp()).abs()
                < 1e-12
        );
        let worst = |d: f64| StanceInputs {
            joint_offset: d,
            ..standing()
        };
        assert_eq!(worst(0.1).worst_joint_ramp(RAMP_END), 1.0);
        assert_eq!(
            worst(STANCE_JOINT_TOLERANCE).worst_joint_ramp(RAMP_END),
            1.0
        );
        assert!(
            (worst(0.5 * (STANCE_JOINT_TOLERANCE + RAMP_END)).worst_joint_ramp(RAMP_END) - 0.5)
                .abs()
                < 1e-12
        );
        assert_eq!(worst(RAMP_END + 0.1).worst_joint_ramp(RAMP_END), 0.0);
        assert!(worst(0.6).posture_closeness(RAMP_END) < worst(0.4).posture_closeness(RAMP_END));
        // The posture shape ignores the worst joint and the targets, and keeps the feet.
        let arm_out = StanceInputs {
            joint_offset: 1.3,
            joint_rms: 0.35,
            target_rms: 0.7,
            ..standing()
        };
        assert_eq!(arm_out.stance_shape(RAMP_END), 0.0);
        assert!((arm_out.posture_shape() - (-0.5f64).exp()).abs() < 1e-12);
        let on_one_foot = StanceInputs {
            feet_down: 0.5,
            ..arm_out
        };
        assert!((on_one_foot.posture_shape() - 0.25 * arm_out.posture_shape()).abs() < 1e-12);
        // A wider ramp still pays a leg lifted 1.3 rad off, and pays less than nearer in.
        assert_eq!(worst(1.3).worst_joint_ramp(RAMP_END), 0.0);
        let wide = worst(1.3).worst_joint_ramp(2.5);
        assert!(
            wide > 0.0 && wide < worst(1.0).worst_joint_ramp(2.5),
            "{wide}"
        );
    }
}
