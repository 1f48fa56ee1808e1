//! The MuJoCo world of getup: robots as data (an MJCF model plus a TOML spec), PD control at
//! the physics rate, ground contact bookkeeping, pushes and ground friction.

pub mod error;
pub mod import;
pub mod math;
pub mod motor;
#[cfg(feature = "renderer")]
pub mod render;
pub mod robot;
pub mod spec;
pub mod terrain;
pub mod world;

pub use error::{Result, SimError};
pub use motor::{Drive, MotorLimits, MotorModel};
pub use mujoco_rs;
pub use robot::{Robot, find_robot, find_robot_folder, list_robots, robots_dir};
pub use spec::RobotSpec;
pub use terrain::Terrain;
pub use world::{StepHealth, World};

/// Stops MuJoCo from writing `MUJOCO_LOG.TXT` into the working folder and from printing its
/// warnings: getup detects the instabilities they report on every step and reports them itself,
/// naming the run. Call once at start-up, before any model is loaded.
pub fn quiet_mujoco_log() {
    let config = mujoco_rs::wrappers::mj_logging::log_config()
        .with_logto_file(false)
        .with_logto_console(false);
    // SAFETY: called once at start-up, before any thread or MuJoCo object exists.
    unsafe { mujoco_rs::wrappers::mj_logging::set_log_config(config) };
}
