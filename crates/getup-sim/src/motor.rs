//! What a joint's motor can give: the torque the PD law asks for, limited by the actuator.
//!
//! The default is an electric motor's torque-speed line (a DC motor's, as Isaac Lab's `DCMotor`
//! models Unitree's actuators): in the direction the joint already turns, the full torque up to
//! `full_torque_speed`, then falling linearly to zero at the no-load speed (`velocity_limit`);
//! against the motion (braking), the full torque at any speed. So no policy can drive a joint
//! past its no-load speed, the same in both directions. `Clip` is the plain +/- torque clipping
//! getup used before (any speed), kept for comparison and for replaying older policies.
//!
//! How the line is reached depends on the actuator's drive ([`Drive`], from the robot spec): a
//! torque-controlled actuator (Unitree's, Jueying's, Valkyrie's) holds the asked torque until
//! the line; a voltage-driven servo (Dynamixel, hobby servos: the PWM duty follows the position
//! error) delivers duty x stall torque minus its back-EMF, (stall / no-load speed) x speed, at
//! every speed: the same line at full duty, and a damping below it that a torque-controlled
//! drive cancels.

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

/// How an actuator's driver turns the PD law's torque into current (robot spec, per joint).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Drive {
    /// The driver controls current, so the torque asked is delivered up to the torque-speed
    /// line (field-oriented control of a brushless motor).
    #[default]
    Current,
    /// The driver sets the voltage (a PWM duty in proportion to the PD law's torque / stall
    /// torque): the motor's back-EMF takes (stall torque / no-load speed) x speed off it at
    /// every speed. A Dynamixel MX-106: 8.4 N m / 4.7 rad/s = 1.8 N m s/rad, where Rhoban's
    /// identified model of the servo has a joint damping of 1.7.
    Voltage,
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
    pub drive: Drive,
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
        if self.drive == Drive::Voltage && model != MotorModel::Clip {
            return self.deliver_voltage(wanted, speed);
        }
        let cap = match model {
            MotorModel::Clip => self.torque,
            MotorModel::TorqueSpeed => self.available(wanted, speed),
            MotorModel::DcBrake => return self.deliver_dc(wanted, speed),
        };
        wanted.clamp(-cap, cap)
    }

    /// A voltage-driven servo: the duty saturates at +/-1 (`wanted` clipped to the stall
    /// torque), the back-EMF subtracts (stall / no-load speed) x speed, and the current stays
    /// within the stall current (so braking, too, is capped at the stall torque). At full duty
    /// this is the torque-speed line; past the no-load speed it brakes, as `DcBrake` does.
    fn deliver_voltage(&self, wanted: f64, speed: f64) -> f64 {
        let back_emf = self.torque / self.no_load_speed * speed;
        (wanted.clamp(-self.torque, self.torque) - back_emf).clamp(-self.torque, self.torque)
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
        drive: Drive::Current,
    };

    /// Sigmaban's MX-106 (8.4 N m stall, 4.7 rad/s no-load), driven by voltage.
    const MX106: MotorLimits = MotorLimits {
        torque: 8.4,
        full_torque_speed: 0.0,
        no_load_speed: 4.7,
        drive: Drive::Voltage,
    };

    #[test]
    fn a_voltage_driven_servo_gives_its_line_at_full_duty_and_damps_below_it() {
        let m = MotorModel::TorqueSpeed;
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        // Full duty: the stall torque at rest, half at half speed, none at the no-load speed.
        assert_eq!(MX106.deliver(m, 100.0, 0.0), 8.4);
        assert!(close(MX106.deliver(m, 100.0, 2.35), 4.2));
        assert!(close(MX106.deliver(m, 100.0, 4.7), 0.0));
        // Past it the motor brakes even at full duty: a huge target cannot drive it faster.
        assert!(MX106.deliver(m, 100.0, 5.0) < 0.0);
        // Below saturation the asked torque minus the back-EMF (8.4 / 4.7 N m s/rad), either
        // direction; a current-controlled drive delivers the asked torque.
        assert!(close(MX106.deliver(m, 2.0, 1.0), 2.0 - 8.4 / 4.7));
        assert!(close(MX106.deliver(m, -2.0, -1.0), -2.0 + 8.4 / 4.7));
        assert_eq!(A1.deliver(m, 2.0, 1.0), 2.0);
        // Holding still asks nothing of the back-EMF.
        assert_eq!(MX106.deliver(m, 3.0, 0.0), 3.0);
        // Braking stays within the stall torque.
        assert_eq!(MX106.deliver(m, -100.0, 3.0), -8.4);
        assert_eq!(MX106.deliver(m, 0.0, -20.0), 8.4);
        // `DcBrake` (the line carried past no-load) changes nothing for it; `Clip` ignores speed.
        assert_eq!(
            MX106.deliver(MotorModel::DcBrake, 2.0, 1.0),
            MX106.deliver(m, 2.0, 1.0)
        );
        assert_eq!(MX106.deliver(MotorModel::Clip, 100.0, 4.0), 8.4);
    }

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
