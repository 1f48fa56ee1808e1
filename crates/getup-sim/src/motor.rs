//! What a joint's motor can give: the torque the PD law asks for, limited by the actuator.
//!
//! The default is an electric motor's torque-speed line (a DC motor's, as Isaac Lab's `DCMotor`
//! models Unitree's actuators): in the direction the joint already turns, the full torque up to
//! `full_torque_speed`, then falling linearly to zero at the no-load speed (`velocity_limit`);
//! against the motion (braking), the full torque at any speed. So no policy can drive a joint
//! past its no-load speed, the same in both directions. `Clip` is the plain +/- torque clipping
//! getup used before (any speed), kept for comparison and for replaying older policies.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MotorModel {
    /// Torque falls with speed along the actuator's torque-speed line.
    #[default]
    TorqueSpeed,
    /// Torque clipped to +/- the limit at any speed.
    Clip,
    /// The torque-speed line carried on past the no-load speed: a joint that gravity or
    /// momentum drives faster than its motor's no-load speed feels the back-EMF brake it
    /// (a DC motor at full voltage gives stall torque x (1 - speed / no-load speed), negative
    /// beyond it), capped at the peak torque, whatever the PD asks.
    DcBrake,
}

/// One joint's actuator limits, from the robot spec.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorLimits {
    /// Peak (stall) torque (N m).
    pub torque: f64,
    /// Speed up to which the full torque is available (rad/s); 0 for a plain DC line.
    pub full_torque_speed: f64,
    /// No-load speed (rad/s): no torque is left to drive the joint faster.
    pub no_load_speed: f64,
}

impl MotorLimits {
    /// The largest torque the motor can give in the direction of `wanted` while the joint turns
    /// at `speed` (rad/s, signed).
    pub fn available(&self, wanted: f64, speed: f64) -> f64 {
        let driving = wanted * speed > 0.0;
        if !driving {
            return self.torque;
        }
        let (w, w0, w1) = (speed.abs(), self.full_torque_speed, self.no_load_speed);
        if w <= w0 {
            self.torque
        } else {
            self.torque * ((w1 - w) / (w1 - w0)).clamp(0.0, 1.0)
        }
    }

    /// `wanted` (N m) as the motor delivers it at `speed` under `model`.
    pub fn deliver(&self, model: MotorModel, wanted: f64, speed: f64) -> f64 {
        let cap = match model {
            MotorModel::Clip => self.torque,
            MotorModel::TorqueSpeed => self.available(wanted, speed),
            MotorModel::DcBrake => return self.deliver_dc(wanted, speed),
        };
        wanted.clamp(-cap, cap)
    }

    /// The torque range at `speed` on the full line (both quadrants), then `wanted` within it.
    fn deliver_dc(&self, wanted: f64, speed: f64) -> f64 {
        let (w0, w1) = (self.full_torque_speed, self.no_load_speed);
        // The share of the peak torque available in the positive direction at signed speed v.
        let forward = |v: f64| {
            if v <= w0 {
                1.0
            } else {
                ((w1 - v) / (w1 - w0)).clamp(-1.0, 1.0)
            }
        };
        let hi = self.torque * forward(speed);
        let lo = -self.torque * forward(-speed);
        wanted.clamp(lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A1: MotorLimits = MotorLimits {
        torque: 33.5,
        full_torque_speed: 0.0,
        no_load_speed: 21.0,
    };

    #[test]
    fn a_dc_line_gives_full_torque_at_rest_half_at_half_speed_none_at_no_load() {
        let m = MotorModel::TorqueSpeed;
        assert_eq!(A1.deliver(m, 100.0, 0.0), 33.5);
        assert!((A1.deliver(m, 100.0, 10.5) - 16.75).abs() < 1e-12);
        assert_eq!(A1.deliver(m, 100.0, 21.0), 0.0);
        assert_eq!(A1.deliver(m, 100.0, 30.0), 0.0);
        // A small request below the line is delivered as asked.
        assert_eq!(A1.deliver(m, 5.0, 10.5), 5.0);
    }

    #[test]
    fn the_line_is_the_same_in_both_directions_and_braking_is_never_limited() {
        let m = MotorModel::TorqueSpeed;
        assert!((A1.deliver(m, -100.0, -10.5) + 16.75).abs() < 1e-12);
        assert_eq!(A1.deliver(m, -100.0, -21.0), 0.0);
        // Against the motion: the full torque, whatever the speed.
        assert_eq!(A1.deliver(m, -100.0, 10.5), -33.5);
        assert_eq!(A1.deliver(m, 100.0, -40.0), 33.5);
    }

    #[test]
    fn a_knee_keeps_the_full_torque_up_to_its_speed() {
        let knee = MotorLimits {
            full_torque_speed: 10.0,
            ..A1
        };
        let m = MotorModel::TorqueSpeed;
        assert_eq!(knee.deliver(m, 100.0, 10.0), 33.5);
        assert!((knee.deliver(m, 100.0, 15.5) - 16.75).abs() < 1e-12);
        assert_eq!(knee.deliver(m, 100.0, 21.0), 0.0);
    }

    #[test]
    fn past_its_no_load_speed_a_dc_motor_brakes_whatever_is_asked() {
        let m = MotorModel::DcBrake;
        // Below the no-load speed the same line as `TorqueSpeed`.
        assert!((A1.deliver(m, 100.0, 10.5) - 16.75).abs() < 1e-12);
        assert_eq!(A1.deliver(m, -100.0, 10.5), -33.5);
        assert_eq!(A1.deliver(m, 5.0, 10.5), 5.0);
        // Past it: braking, half the peak at 1.5 x the no-load speed, capped at the peak.
        assert!((A1.deliver(m, 100.0, 31.5) + 16.75).abs() < 1e-12);
        assert!((A1.deliver(m, 0.0, 31.5) + 16.75).abs() < 1e-12);
        assert_eq!(A1.deliver(m, 100.0, 80.0), -33.5);
        // The same the other way round.
        assert!((A1.deliver(m, -100.0, -31.5) - 16.75).abs() < 1e-12);
        assert_eq!(A1.deliver(m, -100.0, -21.0), 0.0);
    }

    #[test]
    fn clipping_ignores_speed() {
        assert_eq!(A1.deliver(MotorModel::Clip, 100.0, 30.0), 33.5);
        assert_eq!(A1.deliver(MotorModel::Clip, -100.0, -30.0), -33.5);
    }
}
