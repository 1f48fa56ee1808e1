//! The fall-recovery task of the paper: observations (Table I), filters, rewards (Tables IV-V),
//! initial states (KSI, RSI, KSI-A/B) and success (IV.E), as an environment for `getup-rl`.

pub mod action_map;
pub mod analysis;
pub mod assist;
pub mod config;
pub mod env;
pub mod filter;
pub mod init;
pub mod randomize;
pub mod reward;
pub mod stance;

pub use action_map::JointActionMap;
pub use config::{SuccessTest, TaskConfig};
pub use env::{
    FallRecovery, KeptStart, ObsLayout, Push, Status, check_postures_settle, observation_size,
};
pub use init::{InitMode, POSTURE_JITTER};
