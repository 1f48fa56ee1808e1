//! Domain randomisation (beyond the paper): per episode, the robot's model is perturbed the way
//! a simulator differs from a robot, so that a policy trained on many of them runs on the one.
//! Off by default (every range 0). Each episode's draw comes from the episode's seed (its own
//! stream, so the start drawn from the seed is the same with and without randomisation) and is
//! kept by the environment ([`crate::FallRecovery::randomization`]) for logs.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The `[task.randomize]` table: how far each quantity is drawn from its nominal value.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Randomize {
    /// Every link's mass (and inertia) times U(1 - s, 1 + s).
    pub link_mass: f64,
    /// The base's centre of mass moved by U(-d, d) m along each of its axes.
    pub base_com: f64,
    /// Ground friction for every contact drawn from [lo, hi] (None: the model's).
    pub friction: Option<[f64; 2]>,
    /// Each motor's torque (its torque-speed line) times U(1 - s, 1 + s).
    pub motor_strength: f64,
    /// Each joint's Kp and Kd times U(1 - s, 1 + s), drawn apart.
    pub pd_gains: f64,
    /// The PD loop acts on targets this many physics steps old, drawn from {0, ..., n}.
    pub physics_latency_steps: usize,
    /// The policy's action takes effect this many policy steps late, drawn from {0, ..., n}.
    pub policy_latency_steps: usize,
    /// Gaussian noise on the observation the policy sees, standard deviation per component.
    pub observation_noise: ObservationNoise,
    /// With this probability per episode, a push on the base in a random horizontal direction
    /// at a random time, of impulse U(0, `push_impulse`) N s per kg, 0.1-0.3 s long.
    pub push_probability: f64,
    pub push_impulse: f64,
}

/// Noise standard deviations per observation component (Table I's units).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObservationNoise {
    pub gravity: f64,
    /// rad/s
    pub angular_velocity: f64,
    /// m/s
    pub linear_velocity: f64,
    /// rad
    pub joint_positions: f64,
    /// rad/s
    pub joint_velocities: f64,
    /// m
    pub extremities: f64,
}

impl ObservationNoise {
    fn is_off(&self) -> bool {
        *self == ObservationNoise::default()
    }
}

/// One episode's draw: what this episode's robot is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Draw {
    /// Per body (MuJoCo body id, 0 = world): mass factor.
    pub mass_scale: Vec<f64>,
    pub base_com_offset: [f64; 3],
    pub friction: Option<f64>,
    /// Per joint (spec order).
    pub strength_scale: Vec<f64>,
    pub kp_scale: Vec<f64>,
    pub kd_scale: Vec<f64>,
    pub physics_latency_steps: usize,
    pub policy_latency_steps: usize,
    /// (start s, duration s, world force N) of the episode's push, if any.
    pub push: Option<(f64, f64, [f64; 3])>,
}

impl Randomize {
    pub fn is_off(&self) -> bool {
        *self == Randomize::default()
    }

    // `!(x >= 0.0)` on purpose: it rejects NaN too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn check(&self) -> Result<(), String> {
        for (name, v) in [
            ("link_mass", self.link_mass),
            ("motor_strength", self.motor_strength),
            ("pd_gains", self.pd_gains),
        ] {
            if !(0.0..1.0).contains(&v) {
                return Err(format!(
                    "randomize.{name} ({v}) must lie in [0, 1) (a share)"
                ));
            }
        }
        if !(self.base_com >= 0.0 && self.base_com.is_finite()) {
            return Err(format!(
                "randomize.base_com ({}) must be >= 0 (m)",
                self.base_com
            ));
        }
        if let Some([lo, hi]) = self.friction
            && !(lo > 0.0 && lo <= hi && hi.is_finite())
        {
            return Err(format!(
                "randomize.friction [{lo}, {hi}] must be a range 0 < lo <= hi"
            ));
        }
        if !(0.0..=1.0).contains(&self.push_probability) {
            return Err(format!(
                "randomize.push_probability ({}) must lie in [0, 1]",
                self.push_probability
            ));
        }
        if !(self.push_impulse >= 0.0 && self.push_impulse.is_finite()) {
            return Err(format!(
                "randomize.push_impulse ({}) must be >= 0 (N s/kg)",
                self.push_impulse
            ));
        }
        let n = &self.observation_noise;
        for v in [
            n.gravity,
            n.angular_velocity,
            n.linear_velocity,
            n.joint_positions,
            n.joint_velocities,
            n.extremities,
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(format!("randomize.observation_noise: {v} must be >= 0"));
            }
        }
        Ok(())
    }

    /// The draw for the episode started from `seed`, for a robot with `bodies` bodies and
    /// `joints` joints, episodes of `episode_seconds`, and `mass` kg.
    pub fn draw(
        &self,
        seed: u64,
        bodies: usize,
        joints: usize,
        episode_seconds: f64,
        mass: f64,
    ) -> Draw {
        // Its own stream: the start drawn from the same seed does not move.
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xD0A1_5EED);
        let mut around = |s: f64| {
            if s > 0.0 {
                rng.random_range(1.0 - s..=1.0 + s)
            } else {
                1.0
            }
        };
        let mass_scale = (0..bodies)
            .map(|b| if b == 0 { 1.0 } else { around(self.link_mass) })
            .collect();
        let strength_scale = (0..joints).map(|_| around(self.motor_strength)).collect();
        let kp_scale = (0..joints).map(|_| around(self.pd_gains)).collect();
        let kd_scale = (0..joints).map(|_| around(self.pd_gains)).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0BAD_5EED);
        let d = self.base_com;
        let base_com_offset = if d > 0.0 {
            [(); 3].map(|_| rng.random_range(-d..=d))
        } else {
            [0.0; 3]
        };
        let friction = self.friction.map(|[lo, hi]| rng.random_range(lo..=hi));
        let physics_latency_steps = rng.random_range(0..=self.physics_latency_steps);
        let policy_latency_steps = rng.random_range(0..=self.policy_latency_steps);
        let push =
            (self.push_probability > 0.0 && rng.random_bool(self.push_probability)).then(|| {
                let duration = rng.random_range(0.1..=0.3);
                let start = rng.random_range(0.0..episode_seconds);
                let impulse = rng.random_range(0.0..=self.push_impulse) * mass;
                let heading = rng.random_range(0.0..std::f64::consts::TAU);
                let f = impulse / duration;
                (start, duration, [f * heading.cos(), f * heading.sin(), 0.0])
            });
        Draw {
            mass_scale,
            base_com_offset,
            friction,
            strength_scale,
            kp_scale,
            kd_scale,
            physics_latency_steps,
            policy_latency_steps,
            push,
        }
    }

    /// Adds the observation noise to `obs` (laid out as `layout`), from `rng`.
    pub fn add_noise(&self, layout: &crate::ObsLayout, rng: &mut ChaCha8Rng, obs: &mut [f32]) {
        let n = &self.observation_noise;
        if n.is_off() {
            return;
        }
        let parts = [
            (layout.gravity, layout.angular_velocity, n.gravity),
            (
                layout.angular_velocity,
                layout.linear_velocity,
                n.angular_velocity,
            ),
            (
                layout.linear_velocity,
                layout.joint_positions,
                n.linear_velocity,
            ),
            (
                layout.joint_positions,
                layout.joint_velocities,
                n.joint_positions,
            ),
            (
                layout.joint_velocities,
                layout.extremities,
                n.joint_velocities,
            ),
            (layout.extremities, layout.table_one_end(), n.extremities),
        ];
        for (from, to, std) in parts {
            if std > 0.0 {
                let normal = rand_distr::Normal::new(0.0, std).expect("std >= 0");
                for o in &mut obs[from..to] {
                    *o += rand_distr::Distribution::sample(&normal, rng) as f32;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn off_draws_the_nominal_robot_and_the_same_seed_the_same_robot() {
        let off = Randomize::default().draw(7, 5, 3, 10.0, 12.0);
        assert!(
            off.mass_scale
                .iter()
                .chain(&off.kp_scale)
                .all(|&s| s == 1.0)
        );
        assert_eq!(
            (off.friction, off.push, off.physics_latency_steps),
            (None, None, 0)
        );
        let on = Randomize {
            link_mass: 0.15,
            pd_gains: 0.15,
            push_probability: 1.0,
            push_impulse: 1.0,
            physics_latency_steps: 2,
            ..Default::default()
        };
        assert_eq!(on.draw(7, 5, 3, 10.0, 12.0), on.draw(7, 5, 3, 10.0, 12.0));
        assert_ne!(on.draw(7, 5, 3, 10.0, 12.0), on.draw(8, 5, 3, 10.0, 12.0));
        let d = on.draw(7, 5, 3, 10.0, 12.0);
        assert!(d.mass_scale[1..].iter().all(|s| (0.85..=1.15).contains(s)));
        assert_eq!(d.mass_scale[0], 1.0, "the world body keeps its mass");
        assert!(d.push.is_some() && d.physics_latency_steps <= 2);
        assert!(
            Randomize {
                link_mass: 1.0,
                ..Default::default()
            }
            .check()
            .is_err()
        );
        assert!(
            Randomize {
                friction: Some([0.0, 1.0]),
                ..Default::default()
            }
            .check()
            .is_err()
        );
    }
}
