//! What the task reads of the world each step: the raw observation (Table I), the status and
//! stance tests (IV.E, getup's stance test), and the reward's inputs (Table IV).

use super::*;

impl FallRecovery {
    /// Writes the unfiltered observation of the current state into `self.raw`.
    pub(super) fn observe_raw(&mut self) {
        let w = &self.world;
        let l = self.layout;
        let xmat = w.base_xmat();
        let base = w.base_position();
        self.raw[l.gravity..l.gravity + 3].copy_from_slice(&w.gravity_in_base());
        self.raw[l.angular_velocity..l.angular_velocity + 3]
            .copy_from_slice(&w.base_angular_velocity_body());
        let v = math::world_to_body(&xmat, &w.base_linear_velocity_world());
        self.raw[l.linear_velocity..l.linear_velocity + 3].copy_from_slice(&v);
        let n = w.robot.dof();
        w.joint_positions(&mut self.raw[l.joint_positions..l.joint_positions + n]);
        w.joint_velocities(&mut self.raw[l.joint_velocities..l.joint_velocities + n]);
        for (k, &site) in w.robot.extremity_sites.iter().enumerate() {
            let p = math::world_to_body(&xmat, &math::sub(&w.site_position(site), &base));
            self.raw[l.extremities + 3 * k..l.extremities + 3 * k + 3].copy_from_slice(&p);
        }
    }

    /// Writes the policy's observation: the filtered Table I parts with their noise, then the
    /// PD targets where observed, as they are (the controller knows them exactly).
    pub(super) fn write_observation(&mut self, obs: &mut [f32]) {
        for (o, &v) in obs.iter_mut().zip(&self.filtered) {
            *o = v as f32;
        }
        if let Some(at) = self.layout.pd_targets {
            for (o, &t) in obs[at..].iter_mut().zip(&self.targets) {
                *o = t as f32;
            }
        }
        self.cfg
            .randomize
            .add_noise(&self.layout, &mut self.noise_rng, obs);
    }

    /// Success of IV.E, on the true state: only feet touch the ground (and at least one does),
    /// |roll| and |pitch| below the tilt limit, base above the robot's success height.
    pub fn status(&self) -> Status {
        let w = &self.world;
        let r = &w.robot;
        let contacts = w.ground_contacts();
        let foot_down = r.feet.iter().any(|&b| contacts[b]);
        let other_down = contacts
            .iter()
            .enumerate()
            .any(|(b, &c)| c && !r.feet.contains(&b));
        let (roll, pitch) = w.base_roll_pitch();
        let base_height = w.base_position()[2];
        let only_feet_touch = foot_down && !other_down;
        let tilt = self.cfg.success_max_tilt;
        Status {
            success: only_feet_touch
                && roll.abs() < tilt
                && pitch.abs() < tilt
                && base_height > r.spec.base.success_height,
            only_feet_touch,
            roll,
            pitch,
            base_height,
        }
    }

    /// What the stance test looks at in the current state (true state, as `status`).
    pub fn stance_inputs(&self) -> StanceInputs {
        self.stance_inputs_given(self.status().success)
    }

    /// [`Self::stance_inputs`] with IV.E's success already judged (the step has it).
    pub(super) fn stance_inputs_given(&self, success: bool) -> StanceInputs {
        let w = &self.world;
        let r = &w.robot;
        let contacts = w.ground_contacts();
        // The unfiltered observation holds the joint angles of this state (no copy per step).
        let l = self.layout;
        let q = &self.raw[l.joint_positions..l.joint_velocities];
        let offsets = q
            .iter()
            .zip(&self.standing_joints)
            .map(|(a, b)| (a - b).abs());
        let joint_offset = offsets.clone().fold(0.0f64, f64::max);
        let joint_rms = (offsets.map(|d| d * d).sum::<f64>() / q.len().max(1) as f64).sqrt();
        let target_rms = (self
            .commanded
            .iter()
            .zip(&self.standing_joints)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            / q.len().max(1) as f64)
            .sqrt();
        let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        StanceInputs {
            success,
            all_feet_down: r.feet.iter().all(|&b| contacts[b]),
            feet_down: r.feet.iter().filter(|&&b| contacts[b]).count() as f64
                / r.feet.len().max(1) as f64,
            joint_offset,
            joint_rms,
            target_rms,
            speed: norm(w.base_linear_velocity_world()),
            turn_rate: norm(w.base_angular_velocity_body()),
        }
    }

    /// Whether the stance test has held at every policy step of the last `STANCE_SECONDS` (at
    /// the end of an episode: whether it ended standing on all feet, still).
    pub fn stance_held(&self) -> bool {
        self.stance_streak >= stance_steps(self.cfg.policy_hz)
    }

    pub(super) fn reward_inputs(&self) -> RewardInputs {
        let w = &self.world;
        let r = &w.robot;
        let contacts = w.ground_contacts();
        let base = w.base_position();
        let xy = |b: usize| {
            let p = w.body_position(b);
            [p[0], p[1]]
        };
        let mut qd = vec![0.0; r.dof()];
        w.joint_velocities(&mut qd);
        RewardInputs {
            gravity_base: w.gravity_in_base(),
            base_height: base[2],
            base_velocity_world: w.base_linear_velocity_world(),
            base_xy: [base[0], base[1]],
            torques: w.joint_torques().to_vec(),
            joint_velocities: qd,
            upper_body_contact: r.upper_body.iter().any(|&b| contacts[b]),
            gravity_torso: r
                .torso_body
                .map(|b| math::world_to_body(&w.body_xmat(b), &[0.0, 0.0, -1.0])),
            head_height: r.head_body.map(|b| w.body_position(b)[2]),
            left_foot_xy: r.left_foot_body.map(xy),
            right_foot_xy: r.right_foot_body.map(xy),
        }
    }

    pub(super) fn reward_targets(&self) -> RewardTargets {
        let spec = &self.world.robot.spec;
        RewardTargets {
            base_height: spec.base.nominal_height,
            head_height: spec.bodies.head_nominal_height,
        }
    }
}
