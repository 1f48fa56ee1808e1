//! Soft Actor-Critic for getup, generic over [`Env`]: it never names MuJoCo, so it is tested
//! on small environments written here.

pub mod actor;
pub mod checkpoint;
/// The environment interface, from its own crate (the task implements it without the learner).
pub use getup_env as env;
pub mod floor;
pub mod fused;
pub mod kernel;
pub mod learner;
pub mod normalizer;
/// burn's autodiff version of the update: the test oracle of [`kernel`].
#[cfg(any(test, feature = "burn-reference"))]
pub mod reference;
pub mod replay;
pub mod runner;
pub mod sac;
pub mod toy;
pub mod vec_env;
pub mod weights;

pub use actor::ActorSampler;
pub use checkpoint::{CheckpointError, Policy, PolicyMeta};
pub use env::{Env, Episode, Step, run_episode, run_episodes};
pub use learner::{AppendedInputs, CollectStats, Learner, LearnerConfig};
pub use normalizer::Normalizer;
pub use replay::{Batch, Replay};
pub use runner::{Budget, RunEnd, RunHooks, RunPlan, RunStart, Trained, Verdict};
pub use sac::{Entropy, Sac, SacConfig, UpdateStats};
pub use vec_env::{EnvSlot, VecEnv};
