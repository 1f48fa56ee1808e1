//! Soft Actor-Critic for getup, generic over [`Env`]: it never names MuJoCo, so it is tested
//! on small environments written here.

pub mod env;
pub mod vec_env;

pub use env::{Env, Step};
pub use vec_env::VecEnv;
