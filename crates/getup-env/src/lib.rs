//! The environment interface the learner drives. It names no simulator.

/// What one environment step reports besides the next observation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Step {
    pub reward: f32,
    /// The episode ended in a terminal state (no bootstrapping from the next state).
    pub terminated: bool,
    /// The episode hit its time limit (bootstrapping continues from the next state).
    pub truncated: bool,
    /// The simulation went numerically wrong: the transition must not be learned from and
    /// the episode must be reset. The observation written is all zeros, never NaN.
    pub unstable: bool,
    /// The task's own success criterion holds in the new state.
    pub success: bool,
}

impl Step {
    pub fn done(&self) -> bool {
        self.terminated || self.truncated || self.unstable
    }
}

/// A continuous-control environment with actions in (-1, 1)^act_dim.
pub trait Env: Send {
    fn obs_dim(&self) -> usize;
    fn act_dim(&self) -> usize;
    /// Starts an episode; the same seed gives the same initial state. Writes the observation.
    fn reset(&mut self, seed: u64, obs: &mut [f32]);
    /// Applies `action` for one control period; writes the next observation.
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Step;
    /// The measured configuration expressed in action space (for the smoothing loss
    /// lambda |mu(s) - q|^2). Returns false when the environment has no such reference.
    fn action_reference(&self, _out: &mut [f32]) -> bool {
        false
    }
    /// Named per-step metrics of the last step (e.g. each reward term), for logging.
    fn metrics(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
}
