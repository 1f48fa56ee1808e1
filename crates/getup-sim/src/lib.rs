//! The MuJoCo world of getup: robots as data (an MJCF model plus a TOML spec), PD control at
//! the physics rate, ground contact bookkeeping, pushes and ground friction.

pub mod error;
pub mod math;
#[cfg(feature = "renderer")]
pub mod render;
pub mod robot;
pub mod spec;
pub mod terrain;
pub mod world;

pub use error::{Result, SimError};
pub use mujoco_rs;
pub use robot::{Robot, find_robot, list_robots, robots_dir};
pub use spec::RobotSpec;
pub use terrain::Terrain;
pub use world::{StepHealth, World};
