//! The loop a robot runs: sensor readings in at the PD rate, joint targets out at the PD rate,
//! the policy in between at its own rate, exactly as getup trained it.

use crate::action_map::JointActionMap;
use crate::description::Description;
use crate::filter::Butterworth;
use crate::kinematics::{Mat3, Vec3, add, apply, apply_transposed, quat_to_mat, sub};
use crate::onnx::OnnxPolicy;
use std::path::Path;

/// One reading of the robot's sensors.
#[derive(Debug, Clone, Copy)]
pub struct Sensors<'a> {
    /// Base (IMU) orientation, base to world, unit quaternion (w, x, y, z).
    pub base_orientation: [f64; 4],
    /// Base angular velocity in the base frame (rad/s): the gyro.
    pub gyro: [f64; 3],
    /// Base linear velocity in the world frame (m/s), from the robot's state estimator.
    pub base_linear_velocity: [f64; 3],
    /// Joint angles (rad) and speeds (rad/s) in the description's joint order.
    pub joint_positions: &'a [f64],
    pub joint_velocities: &'a [f64],
    /// Whether one or more of the feet links (`balance.feet`) touch the ground and no other
    /// link does (foot switches, or the state estimator's contact estimate; one foot down
    /// counts). Only a policy trained over a balance reflex (`balance` in policy.yaml) reads it.
    pub feet_alone_on_ground: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    #[error(transparent)]
    Description(#[from] crate::description::DescriptionError),
    #[error(transparent)]
    Onnx(#[from] crate::onnx::OnnxError),
    #[error("{0}")]
    Mismatch(String),
}

pub struct Controller {
    desc: Description,
    policy: OnnxPolicy,
    maps: Vec<JointActionMap>,
    state_filter: Butterworth,
    action_filter: Butterworth,
    raw: Vec<f64>,
    filtered: Vec<f64>,
    obs: Vec<f32>,
    action: Vec<f32>,
    commanded: Vec<f64>,
    targets: Vec<f64>,
    /// PD periods since `reset`.
    tick: usize,
    /// Where each observation component starts, looked up once.
    starts: Starts,
    /// The kinematic tree's link frames, reused every PD period (and a second set for the
    /// centre of mass's velocity).
    frames: Vec<(Vec3, Mat3)>,
    moved: Vec<(Vec3, Mat3)>,
    shifted: Vec<f64>,
    /// The balance reflex's input from the last reading, which it acts on at once, as in
    /// training (getup-sim's PD step reads the kinematics of the state it steps from).
    balance_input: Option<BalanceInput>,
    /// The targets with the balance reflex's corrections.
    balanced: Vec<f64>,
}

/// The centre of mass's offset from the feet and its velocity, horizontal, (forward, left) in
/// the feet's heading (m, m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BalanceInput {
    pub offset: [f64; 2],
    pub velocity: [f64; 2],
}

/// Starts of the observation components in the vector.
#[derive(Debug, Clone, Copy)]
struct Starts {
    gravity: usize,
    angular_velocity: usize,
    linear_velocity: usize,
    joint_positions: usize,
    joint_velocities: usize,
    extremities: usize,
    /// Where the PD targets go (`pd_targets`, format 3), if observed.
    pd_targets: Option<usize>,
}

impl Controller {
    /// Loads `dir/policy.yaml` and the network it names.
    pub fn load(dir: &Path) -> Result<Controller, ControllerError> {
        let yaml = dir.join("policy.yaml");
        let desc = Description::load(&yaml)?;
        let onnx = dir.join(&desc.network.file);
        let policy = OnnxPolicy::load(&onnx)?;
        Controller::new(desc, policy).map_err(|e| match e {
            ControllerError::Mismatch(m) => ControllerError::Mismatch(format!(
                "{} against {}: {m}",
                onnx.display(),
                yaml.display()
            )),
            e => e,
        })
    }

    /// A controller from a description (checked here too, as [`Description::load`] does) and
    /// its network.
    pub fn new(desc: Description, policy: OnnxPolicy) -> Result<Controller, ControllerError> {
        desc.check()
            .map_err(|message| crate::description::DescriptionError::Invalid {
                path: "the description given to Controller::new".into(),
                message,
            })?;
        let n = desc.joints.len();
        let obs = desc.observation_size();
        if (policy.obs_dim(), policy.act_dim()) != (obs, n) {
            return Err(ControllerError::Mismatch(format!(
                "the network takes {} observations and gives {} actions; the description \
                 has {obs} observations and {n} joints",
                policy.obs_dim(),
                policy.act_dim()
            )));
        }
        let maps = desc
            .joints
            .iter()
            .map(|j| JointActionMap {
                lo: j.target_at_minus_one,
                center: j.target_at_zero,
                hi: j.target_at_plus_one,
                center_slope: j.center_slope,
            })
            .collect();
        let at = |name: &str| desc.component(name).expect("checked at load").start;
        let starts = Starts {
            gravity: at("gravity"),
            angular_velocity: at("angular_velocity"),
            linear_velocity: at("linear_velocity"),
            joint_positions: at("joint_positions"),
            joint_velocities: at("joint_velocities"),
            extremities: at("extremities"),
            pd_targets: desc
                .component(crate::description::PD_TARGETS)
                .map(|c| c.start),
        };
        // The state filter runs over Table I's parts alone; the PD targets go in as they are.
        let filtered_len = starts.pd_targets.unwrap_or(obs);
        let (s, a) = (&desc.state_filter, &desc.action_filter);
        Ok(Controller {
            starts,
            frames: Vec::with_capacity(desc.kinematics.links.len()),
            moved: Vec::with_capacity(desc.kinematics.links.len()),
            shifted: Vec::with_capacity(n),
            balance_input: None,
            balanced: vec![0.0; n],
            state_filter: Butterworth::new(s.order, s.cutoff_hz, s.rate_hz, filtered_len),
            action_filter: Butterworth::new(a.order, a.cutoff_hz, a.rate_hz, n),
            raw: vec![0.0; filtered_len],
            filtered: vec![0.0; filtered_len],
            obs: vec![0.0; obs],
            action: vec![0.0; n],
            commanded: vec![0.0; n],
            targets: vec![0.0; n],
            tick: 0,
            maps,
            policy,
            desc,
        })
    }

    pub fn description(&self) -> &Description {
        &self.desc
    }

    /// The observation the policy last acted on (raw, before the network's standardisation).
    pub fn observation(&self) -> &[f32] {
        &self.obs
    }

    /// The policy's last action, in (-1, 1) per joint.
    pub fn action(&self) -> &[f32] {
        &self.action
    }

    /// Writes the unfiltered observation of a reading into `self.raw`.
    fn observe(&mut self, s: &Sensors) {
        let d = &self.desc;
        let Starts {
            gravity: g,
            angular_velocity: w,
            linear_velocity: v,
            joint_positions: q,
            joint_velocities: dq,
            extremities: e,
            ..
        } = self.starts;
        let r = quat_to_mat(&s.base_orientation);
        let n = d.joints.len();
        for (field, len) in [
            ("joint_positions", s.joint_positions.len()),
            ("joint_velocities", s.joint_velocities.len()),
        ] {
            assert!(
                len >= n,
                "Sensors::{field} holds {len} values; the policy's robot has {n} joints"
            );
        }
        self.raw[g..g + 3].copy_from_slice(&apply_transposed(&r, &[0.0, 0.0, -1.0]));
        self.raw[w..w + 3].copy_from_slice(&s.gyro);
        self.raw[v..v + 3].copy_from_slice(&apply_transposed(&r, &s.base_linear_velocity));
        self.raw[q..q + n].copy_from_slice(&s.joint_positions[..n]);
        self.raw[dq..dq + n].copy_from_slice(&s.joint_velocities[..n]);
        let k = 3 * d.kinematics.extremities.len();
        d.kinematics
            .extremities_with(s.joint_positions, &mut self.frames, &mut self.raw[e..e + k]);
    }

    /// The balance reflex's input from a reading (after [`Self::observe`] of it, whose link
    /// frames it uses): None when the feet are not alone on the ground or the description has
    /// no reflex.
    fn balance_input_of(&mut self, s: &Sensors) -> Option<BalanceInput> {
        let b = self.desc.balance.as_ref()?;
        if !s.feet_alone_on_ground {
            return None;
        }
        let kin = &self.desc.kinematics;
        let r = quat_to_mat(&s.base_orientation);
        let com = kin.center_of_mass(&self.frames);
        let n = b.feet.len() as f64;
        let (mut mid, mut heading) = ([0.0; 3], [0.0; 2]);
        for &f in &b.feet {
            let (p, fr) = &self.frames[f];
            for k in 0..3 {
                mid[k] += p[k] / n;
            }
            // The foot's x axis in the world.
            let x = apply(&r, &[fr[0], fr[3], fr[6]]);
            heading[0] += x[0];
            heading[1] += x[1];
        }
        let norm = heading[0].hypot(heading[1]);
        if norm < 1e-9 {
            return None;
        }
        let fwd = [heading[0] / norm, heading[1] / norm];
        let offset = apply(&r, &sub(&com, &mid));
        // The centre of mass's velocity in the world: the base's, the base's turn about it, and
        // its motion in the base frame with the joints (a central difference along qdot).
        let h = 1e-6;
        let q = s.joint_positions;
        let (moved, shifted) = (&mut self.moved, &mut self.shifted);
        let mut at = |sign: f64| {
            shifted.clear();
            shifted.extend(
                q.iter()
                    .zip(s.joint_velocities)
                    .map(|(q, dq)| q + sign * h * dq),
            );
            kin.link_frames(shifted, moved);
            kin.center_of_mass(moved)
        };
        let (ahead, behind) = (at(1.0), at(-1.0));
        let in_base = sub(&ahead, &behind).map(|x| x / (2.0 * h));
        let w = s.gyro;
        let turn = [
            w[1] * com[2] - w[2] * com[1],
            w[2] * com[0] - w[0] * com[2],
            w[0] * com[1] - w[1] * com[0],
        ];
        let velocity = add(&s.base_linear_velocity, &apply(&r, &add(&turn, &in_base)));
        let frame = |x: &[f64]| [x[0] * fwd[0] + x[1] * fwd[1], x[1] * fwd[0] - x[0] * fwd[1]];
        Some(BalanceInput {
            offset: frame(&offset),
            velocity: frame(&velocity),
        })
    }

    /// The balance reflex's input from the last reading, which the last [`Self::step`] acted on
    /// (None: it did not act).
    pub fn balance_input(&self) -> Option<BalanceInput> {
        self.balance_input
    }

    /// Starts at rest: the state filter at this reading, the action filter at `targets` (None:
    /// the measured joint angles, so the first targets hold the robot where it is).
    pub fn reset(&mut self, s: &Sensors, targets: Option<&[f64]>) {
        self.observe(s);
        self.state_filter.reset(&self.raw);
        self.filtered.copy_from_slice(&self.raw);
        let n = self.commanded.len();
        let hold = targets.unwrap_or(s.joint_positions);
        assert!(
            hold.len() >= n,
            "reset's targets hold {} values; the policy's robot has {n} joints",
            hold.len()
        );
        self.commanded.copy_from_slice(&hold[..n]);
        self.action_filter.reset(&self.commanded);
        self.targets.copy_from_slice(&self.commanded);
        self.balance_input = self.balance_input_of(s);
        self.tick = 0;
    }

    /// One PD period: takes the reading made since the last targets were applied (at the first
    /// call after [`Self::reset`], the reset's own) and returns the joint targets (rad) for the
    /// next PD period. Every `pd_hz / policy_hz`-th call runs the policy. A balance reflex
    /// (`balance` in policy.yaml) moves the targets by this reading's input.
    pub fn step(&mut self, s: &Sensors) -> &[f64] {
        if self.tick > 0 {
            self.observe(s);
            self.state_filter.apply(&self.raw, &mut self.filtered);
            self.balance_input = self.balance_input_of(s);
        }
        if self.tick.is_multiple_of(self.desc.substeps()) {
            for (o, &v) in self.obs.iter_mut().zip(&self.filtered) {
                *o = v as f32;
            }
            if let Some(at) = self.starts.pd_targets {
                // The targets the joints track now: the last period's filter output.
                for (o, &t) in self.obs[at..].iter_mut().zip(&self.targets) {
                    *o = t as f32;
                }
            }
            self.action = self.policy.act(&self.obs);
            for ((c, m), &a) in self.commanded.iter_mut().zip(&self.maps).zip(&self.action) {
                *c = m.to_target(a as f64);
            }
        }
        self.action_filter.apply(&self.commanded, &mut self.targets);
        self.tick += 1;
        let (Some(b), Some(input)) = (&self.desc.balance, self.balance_input) else {
            return &self.targets;
        };
        self.balanced.copy_from_slice(&self.targets);
        let ([x, y], [vx, vy]) = (input.offset, input.velocity);
        for j in &b.joints {
            let c = j.forward * x + j.forward_rate * vx + j.left * y + j.left_rate * vy;
            self.balanced[j.joint] += c.clamp(-b.max_correction, b.max_correction);
        }
        &self.balanced
    }
}
