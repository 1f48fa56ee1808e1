//! Runs an exported getup policy where there is no simulator and no learner: on a robot's
//! computer, or driven by another simulator. [`Controller`] takes the robot's sensor readings at
//! the PD rate and returns joint targets; `policy.yaml` ([`Description`]) says everything else.
//! getup's own training environment uses this crate's filters and action map, so a deployed
//! policy sees what it was trained on.

pub mod action_map;
#[cfg(feature = "onnx")]
pub mod controller;
pub mod description;
pub mod filter;
pub mod kinematics;
#[cfg(feature = "onnx")]
pub mod onnx;

pub use action_map::JointActionMap;
#[cfg(feature = "onnx")]
pub use controller::{BalanceInput, Controller, Sensors};
pub use description::Description;
#[cfg(feature = "onnx")]
pub use onnx::{ActorNetwork, Dense, OnnxPolicy};
