//! Reward of Tables III-V: a weighted sum of bounded RBF terms, eq. (4)
//! K(x, x_hat, c) = exp(c |x_hat - x|^2). Weights and widths come from the robot spec.

use getup_sim::math::{self, Vec3};
use getup_sim::spec::{RbfTerm, RewardSpec};

/// Eq. (4): the RBF kernel on the squared distance between a quantity and its target.
pub fn rbf(x: &[f64], target: &[f64], width: f64) -> f64 {
    let d2: f64 = x.iter().zip(target).map(|(a, b)| (b - a) * (b - a)).sum();
    (width * d2).exp()
}

/// Gravity points straight down the base's -z axis when upright.
pub const UPRIGHT_GRAVITY: Vec3 = [0.0, 0.0, -1.0];

/// The physical quantities the reward terms look at (Table III), read from the world.
#[derive(Debug, Clone, Default)]
pub struct RewardInputs {
    pub gravity_base: Vec3,
    pub base_height: f64,
    pub base_velocity_world: Vec3,
    pub base_xy: [f64; 2],
    pub torques: Vec<f64>,
    pub joint_velocities: Vec<f64>,
    pub upper_body_contact: bool,
    pub gravity_torso: Option<Vec3>,
    pub head_height: Option<f64>,
    pub left_foot_xy: Option<[f64; 2]>,
    pub right_foot_xy: Option<[f64; 2]>,
}

/// Targets that come from the spec: standing base and head heights.
#[derive(Debug, Clone, Copy)]
pub struct RewardTargets {
    pub base_height: f64,
    pub head_height: Option<f64>,
}

pub fn base_pose(i: &RewardInputs, c: f64) -> f64 {
    rbf(&i.gravity_base, &UPRIGHT_GRAVITY, c)
}

pub fn base_height(i: &RewardInputs, target: f64, c: f64) -> f64 {
    rbf(&[i.base_height], &[target], c)
}

pub fn base_velocity(i: &RewardInputs, c: f64) -> f64 {
    rbf(&i.base_velocity_world, &[0.0; 3], c)
}

pub fn joint_torque(i: &RewardInputs, c: f64) -> f64 {
    (c * math::norm_sq(&i.torques)).exp()
}

pub fn joint_velocity(i: &RewardInputs, c: f64) -> f64 {
    (c * math::norm_sq(&i.joint_velocities)).exp()
}

/// 1 while no upper-body segment touches the ground, else 0.
pub fn body_contact(i: &RewardInputs) -> f64 {
    if i.upper_body_contact { 0.0 } else { 1.0 }
}

pub fn torso_pose(i: &RewardInputs, c: f64) -> f64 {
    i.gravity_torso
        .map_or(0.0, |g| rbf(&g, &UPRIGHT_GRAVITY, c))
}

pub fn head_height(i: &RewardInputs, target: Option<f64>, c: f64) -> f64 {
    match (i.head_height, target) {
        (Some(h), Some(t)) => rbf(&[h], &[t], c),
        _ => 0.0,
    }
}

/// Foot near the base's ground projection.
pub fn foot_placement(foot_xy: Option<[f64; 2]>, base_xy: [f64; 2], c: f64) -> f64 {
    foot_xy.map_or(0.0, |f| rbf(&f, &base_xy, c))
}

/// Each term's weighted value, by name, and their sum.
#[derive(Debug, Clone, Default)]
pub struct RewardTerms {
    pub terms: Vec<(&'static str, f64)>,
    pub total: f64,
}

impl RewardTerms {
    /// A term beside Table IV's: named, and counted in the total.
    pub fn add(&mut self, name: &'static str, value: f64) {
        self.terms.push((name, value));
        self.total += value;
    }
}

pub fn evaluate(spec: &RewardSpec, targets: RewardTargets, i: &RewardInputs) -> RewardTerms {
    let mut terms = Vec::with_capacity(10);
    let mut add = |name: &'static str, term: Option<RbfTerm>, f: &dyn Fn(f64) -> f64| {
        if let Some(t) = term {
            terms.push((name, t.weight * f(t.width)));
        }
    };
    add("base_pose", spec.base_pose, &|c| base_pose(i, c));
    add("base_height", spec.base_height, &|c| {
        base_height(i, targets.base_height, c)
    });
    add("base_velocity", spec.base_velocity, &|c| {
        base_velocity(i, c)
    });
    add("joint_torque", spec.joint_torque, &|c| joint_torque(i, c));
    add("joint_velocity", spec.joint_velocity, &|c| {
        joint_velocity(i, c)
    });
    add("torso_pose", spec.torso_pose, &|c| torso_pose(i, c));
    add("head_height", spec.head_height, &|c| {
        head_height(i, targets.head_height, c)
    });
    add("left_foot_placement", spec.left_foot_placement, &|c| {
        foot_placement(i.left_foot_xy, i.base_xy, c)
    });
    add("right_foot_placement", spec.right_foot_placement, &|c| {
        foot_placement(i.right_foot_xy, i.base_xy, c)
    });
    if let Some(t) = spec.body_contact {
        terms.push(("body_contact", t.weight * body_contact(i)));
    }
    let total = terms.iter().map(|(_, v)| v).sum();
    RewardTerms { terms, total }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rbf_is_one_at_target_and_decays_with_width() {
        assert_eq!(rbf(&[1.0, 2.0], &[1.0, 2.0], -5.0), 1.0);
        let near = rbf(&[0.1], &[0.0], -2.0);
        assert!((near - (-2.0f64 * 0.01).exp()).abs() < 1e-12);
        assert!(rbf(&[0.1], &[0.0], -20.0) < near);
    }

    #[test]
    fn upside_down_base_pose_is_low() {
        let up = RewardInputs {
            gravity_base: UPRIGHT_GRAVITY,
            ..Default::default()
        };
        let down = RewardInputs {
            gravity_base: [0.0, 0.0, 1.0],
            ..Default::default()
        };
        assert_eq!(base_pose(&up, -1.02), 1.0);
        assert!((base_pose(&down, -1.02) - (-4.08f64).exp()).abs() < 1e-12);
    }
}
