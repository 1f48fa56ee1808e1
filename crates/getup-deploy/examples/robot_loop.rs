//! The loop a robot runs with an exported policy, as it would run on the robot's computer:
//! read the sensors, step the controller, send the targets to the motor drivers, every PD period.
//!
//!     getup export --policy results/a1-motor/policy --out exported
//!     cargo run --release -p getup-deploy --example robot_loop -- exported
//!
//! `Robot` stands in for the hardware interface; here it is a robot lying still, so the
//! program shows the timing and the targets without a simulator.

use getup_deploy::{Controller, Sensors};
use std::time::{Duration, Instant};

/// Joint angles and speeds, base quaternion, gyro, base velocity.
type Reading = (Vec<f64>, Vec<f64>, [f64; 4], [f64; 3], [f64; 3]);

/// What a robot's driver offers: a reading per PD period and a way to command targets.
struct Robot {
    joints: Vec<f64>,
}

impl Robot {
    fn read(&self) -> Reading {
        let n = self.joints.len();
        // Lying on its back: the base turned upside down about x.
        (
            self.joints.clone(),
            vec![0.0; n],
            [0.0, 1.0, 0.0, 0.0],
            [0.0; 3],
            [0.0; 3],
        )
    }

    fn command(&mut self, _targets: &[f64]) {
        // Here: write the targets (and the description's kp, kd) to the motor drivers.
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .ok_or("usage: robot_loop <folder with policy.yaml and policy.onnx>")?;
    let mut controller = Controller::load(std::path::Path::new(&dir))?;
    let desc = controller.description().clone();
    let period = Duration::from_secs_f64(1.0 / desc.pd_hz);
    let mut robot = Robot {
        joints: desc.joints.iter().map(|j| j.target_at_zero).collect(),
    };
    let (q, dq, orientation, gyro, velocity) = robot.read();
    let sensors = Sensors {
        base_orientation: orientation,
        gyro,
        base_linear_velocity: velocity,
        joint_positions: &q,
        joint_velocities: &dq,
        // Lying on its back: more than the feet touch the ground (read by a humanoid's
        // balance reflex only).
        feet_alone_on_ground: false,
    };
    // Start at rest, holding the joints where they are.
    controller.reset(&sensors, None);
    let started = Instant::now();
    let mut next = started;
    let mut slowest = Duration::ZERO;
    let ticks = (desc.pd_hz * 2.0) as usize;
    for tick in 0..ticks {
        let (q, dq, orientation, gyro, velocity) = robot.read();
        let t = Instant::now();
        let targets = controller
            .step(&Sensors {
                base_orientation: orientation,
                gyro,
                base_linear_velocity: velocity,
                joint_positions: &q,
                joint_velocities: &dq,
                feet_alone_on_ground: false,
            })
            .to_vec();
        slowest = slowest.max(t.elapsed());
        robot.command(&targets);
        if tick % desc.substeps() == 0 && tick % (desc.substeps() * 25) == 0 {
            println!(
                "t = {:.2} s: targets {}",
                tick as f64 / desc.pd_hz,
                targets
                    .iter()
                    .map(|x| format!("{x:+.2}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
        next += period;
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    println!(
        "{ticks} PD periods of {:.1} ms in {:.2} s; slowest controller step {:.3} ms",
        1e3 / desc.pd_hz,
        started.elapsed().as_secs_f64(),
        slowest.as_secs_f64() * 1e3
    );
    Ok(())
}
