//! Small environments for testing the learner without a physics engine.

use crate::env::{Env, Step};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A 2-D point mass that must reach the origin and stay: position and velocity observed,
/// force in (-1, 1)^2 applied. Reward exp(-|p|^2 / 0.1) per step, 50 steps an episode.
pub struct PointMass {
    p: [f64; 2],
    v: [f64; 2],
    t: usize,
}

impl PointMass {
    pub const HORIZON: usize = 50;

    pub fn new() -> PointMass {
        PointMass {
            p: [0.0; 2],
            v: [0.0; 2],
            t: 0,
        }
    }

    fn observe(&self, obs: &mut [f32]) {
        obs.copy_from_slice(&[
            self.p[0] as f32,
            self.p[1] as f32,
            self.v[0] as f32,
            self.v[1] as f32,
        ]);
    }
}

impl Default for PointMass {
    fn default() -> Self {
        Self::new()
    }
}

impl Env for PointMass {
    fn obs_dim(&self) -> usize {
        4
    }

    fn act_dim(&self) -> usize {
        2
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32]) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.p = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        self.v = [0.0; 2];
        self.t = 0;
        self.observe(obs);
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Step {
        let dt = 0.1;
        for ((v, p), a) in self.v.iter_mut().zip(&mut self.p).zip(action) {
            *v = 0.9 * *v + dt * 2.0 * a.clamp(-1.0, 1.0) as f64;
            *p += dt * *v;
        }
        self.t += 1;
        self.observe(obs);
        let d2 = self.p[0] * self.p[0] + self.p[1] * self.p[1];
        Step {
            reward: (-d2 / 0.1).exp() as f32,
            truncated: self.t >= Self::HORIZON,
            success: d2 < 0.01,
            ..Default::default()
        }
    }

    /// Smoothing target: zero force.
    fn action_reference(&self, out: &mut [f32]) -> bool {
        out.iter_mut().for_each(|o| *o = 0.0);
        true
    }

    /// Its goal's hold, zero force, offered once within 0.5 of the origin.
    fn goal_action(&self, out: &mut [f32]) -> bool {
        out.iter_mut().for_each(|o| *o = 0.0);
        self.p[0].hypot(self.p[1]) < 0.5
    }

    /// The reward of the last step (as the task reports its terms) and the step count.
    fn metrics(&self) -> Vec<(&'static str, f64)> {
        let d2 = self.p[0] * self.p[0] + self.p[1] * self.p[1];
        vec![
            ("reward", (-d2 / 0.1).exp() as f32 as f64),
            ("step", self.t as f64),
        ]
    }
}
