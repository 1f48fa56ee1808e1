//! The fall-recovery task of the paper: observations (Table I), filters, rewards (Tables IV-V),
//! initial states (KSI, RSI, KSI-A/B) and success (IV.E), as an environment for `getup-rl`.

pub mod analysis;
pub mod assist;
pub mod check;
pub mod comparison;
pub mod config;
pub mod curve;
pub mod env;
pub mod init;
pub mod policy_robot;
pub mod protocol;
pub mod randomize;
pub mod reward;
pub mod stage;
pub mod stance;
pub mod validation;

// The robot-side pieces live in getup-deploy, so a deployed policy runs the same code.
pub use config::{SuccessTest, TaskConfig};
pub use env::{
    FallRecovery, KeptStart, ObsLayout, Push, Status, check_postures_settle, observation_size,
};
pub use getup_deploy::{JointActionMap, action_map, filter};
pub use init::{InitMode, POSTURE_JITTER};
