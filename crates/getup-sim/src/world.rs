//! One simulated world: a robot on the ground, driven by joint PD control at the physics rate.

use crate::math::{self, Quat, Vec3};
use crate::motor::MotorModel;
use crate::robot::Robot;
use mujoco_rs::mujoco_c::mjtWarning;
use mujoco_rs::prelude::*;
use std::sync::Arc;

/// What a physics step reports about numerical health.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepHealth {
    Ok,
    /// MuJoCo flagged a bad acceleration, or the state is no longer finite.
    Unstable,
}

/// MuJoCo's warnings of a state it reset because it went bad.
const BAD_STATE_WARNINGS: [mjtWarning; 3] = [
    mjtWarning::mjWARN_BADQACC,
    mjtWarning::mjWARN_BADQPOS,
    mjtWarning::mjWARN_BADQVEL,
];

pub struct World {
    pub robot: Arc<Robot>,
    data: MjData<Box<MjModel>>,
    /// Last joint torques as the motors delivered them, in spec joint order.
    torques: Vec<f64>,
    /// How the PD torques are limited (the actuators' torque-speed lines by default).
    motor_model: MotorModel,
    /// Per joint: factors on the motor's torque, Kp and Kd (1 unless randomised).
    strength_scale: Vec<f64>,
    kp_scale: Vec<f64>,
    kd_scale: Vec<f64>,
    /// Per-body flag: touches the ground, refreshed by `refresh_contacts`.
    ground_contact: Vec<bool>,
    /// PD targets after the balance reflex (scratch, spec joint order).
    balanced: Vec<f64>,
    /// The spec's balance reflex is applied (when it has one).
    balance_on: bool,
    /// Wall-clock time spent inside MuJoCo's step, for `getup bench`'s task overhead.
    physics_time: std::time::Duration,
}

impl World {
    pub fn new(robot: Arc<Robot>, timestep: f64) -> World {
        let mut model = Box::new(robot.model.clone());
        model.opt_mut().timestep = timestep;
        let data = MjData::new(model);
        let nbody = robot.nbody();
        let dof = robot.dof();
        let mut w = World {
            robot,
            data,
            torques: vec![0.0; dof],
            motor_model: MotorModel::default(),
            strength_scale: vec![1.0; dof],
            kp_scale: vec![1.0; dof],
            kd_scale: vec![1.0; dof],
            ground_contact: vec![false; nbody],
            balanced: vec![0.0; dof],
            balance_on: true,
            physics_time: std::time::Duration::ZERO,
        };
        w.data.forward();
        w
    }

    /// Total wall-clock time spent in MuJoCo's physics step by this world.
    pub fn physics_time(&self) -> std::time::Duration {
        self.physics_time
    }

    pub fn timestep(&self) -> f64 {
        self.data.model_opt().timestep
    }

    pub fn time(&self) -> f64 {
        self.data.time()
    }

    pub fn data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }

    /// Mutable MuJoCo data, for the renderer's scene update. A caller that changes the state
    /// through it calls `forward()` after: the next [`Self::pd_step`] starts from the
    /// kinematics it finds.
    pub fn data_mut(&mut self) -> &mut MjData<Box<MjModel>> {
        &mut self.data
    }

    /// Puts the robot at a pose with zero velocity (and computes kinematics).
    pub fn set_pose(&mut self, base_pos: Vec3, base_quat: Quat, joints: &[f64]) {
        self.data.reset();
        let r = &self.robot;
        let qpos = self.data.qpos_mut();
        qpos[r.base_qpos..r.base_qpos + 3].copy_from_slice(&base_pos);
        qpos[r.base_qpos + 3..r.base_qpos + 7].copy_from_slice(&base_quat);
        for (j, &q) in r.joints.iter().zip(joints) {
            qpos[j.qpos] = q;
        }
        self.torques.iter_mut().for_each(|t| *t = 0.0);
        self.clear_bad_state_warnings();
        self.data.forward();
        self.refresh_contacts();
    }

    /// Signed distance from the robot's lowest point to the ground (m), by MuJoCo's geom distance
    /// to the floor plane; on uneven ground less the highest terrain point near the robot
    /// (MuJoCo has no geom distance to a heightfield), so a robot lifted to a clearance drops at
    /// most the terrain's relief onto it.
    pub fn ground_clearance(&mut self) -> f64 {
        let plane = self.plane_clearance();
        match &self.robot.terrain {
            None => plane,
            Some(t) => {
                let xpos = self.data.geom_xpos();
                let ngeom = self.robot.model.ngeom() as usize;
                let body_of = self.robot.model.geom_bodyid();
                let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
                for g in (0..ngeom).filter(|&g| body_of[g] != 0) {
                    for k in 0..2 {
                        lo[k] = lo[k].min(xpos[g][k]);
                        hi[k] = hi[k].max(xpos[g][k]);
                    }
                }
                // Geom centres bound the robot to within a link's size: pad by 0.2 m.
                let margin = 0.2;
                plane
                    - t.max_height_within(
                        [lo[0] - margin, lo[1] - margin],
                        [hi[0] + margin, hi[1] + margin],
                    )
            }
        }
    }

    fn plane_clearance(&mut self) -> f64 {
        let floor = self.robot.floor_geom;
        let ngeom = self.robot.model.ngeom() as usize;
        let mut lowest = f64::INFINITY;
        for g in 0..ngeom {
            if g == floor || self.robot.model.geom_bodyid()[g] == 0 {
                continue;
            }
            if self.robot.model.geom_contype()[g] == 0
                && self.robot.model.geom_conaffinity()[g] == 0
            {
                continue;
            }
            lowest = lowest.min(self.data.geom_distance(g, floor, 10.0, None));
        }
        lowest
    }

    /// Moves the base vertically so the lowest point is `clearance` above the ground.
    pub fn lift_to_clearance(&mut self, clearance: f64) {
        let dz = clearance - self.ground_clearance();
        let z = self.robot.base_qpos + 2;
        self.data.qpos_mut()[z] += dz;
        self.data.forward();
        self.refresh_contacts();
    }

    /// True when two robot geoms touch at the current pose (adjacent bodies excluded by MuJoCo).
    pub fn self_collides(&mut self) -> bool {
        self.data.kinematics();
        self.data.collision();
        let body_of = self.robot.model.geom_bodyid();
        let collides = self.data.contact().iter().any(|c| {
            body_of[c.geom1 as usize] != 0 && body_of[c.geom2 as usize] != 0 && c.dist < 0.0
        });
        // The next step starts from a whole `mj_step1` of this state (see `pd_step`).
        self.data.forward();
        collides
    }

    /// How PD torques are limited from now on (see [`MotorModel`]).
    pub fn set_motor_model(&mut self, model: MotorModel) {
        self.motor_model = model;
    }

    pub fn motor_model(&self) -> MotorModel {
        self.motor_model
    }

    /// One physics step with PD torques toward `targets` (spec joint order):
    /// tau = Kp (q_target - q) - Kd qdot, as the joint's motor can deliver it at its speed.
    /// With the balance reflex on, the targets are first moved by the spec's `[balance]` gains.
    pub fn pd_step(&mut self, targets: &[f64]) -> StepHealth {
        let reflex = self.balance_reflex();
        if reflex {
            let mut balanced = std::mem::take(&mut self.balanced);
            balanced.copy_from_slice(targets);
            self.add_balance_corrections(&mut balanced);
            self.balanced = balanced;
        }
        let targets = if reflex { &self.balanced[..] } else { targets };
        let r = &self.robot;
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        for (i, (j, js)) in r.joints.iter().zip(&r.spec.joints).enumerate() {
            let (kp, kd) = (js.kp * self.kp_scale[i], js.kd * self.kd_scale[i]);
            let tau = kp * (targets[i] - qpos[j.qpos]) - kd * qvel[j.dof];
            let mut motor = js.motor();
            motor.torque *= self.strength_scale[i];
            self.torques[i] = motor.deliver(self.motor_model, tau, qvel[j.dof]);
        }
        let applied = self.data.qfrc_applied_mut();
        for (j, &t) in r.joints.iter().zip(&self.torques) {
            applied[j.dof] = t;
        }
        let t = std::time::Instant::now();
        if self.data.model_opt().integrator == mujoco_rs::mujoco_c::mjtIntegrator::mjINT_RK4 as i32
        {
            // RK4 integrates only in a whole mj_step; the kinematics then recomputed for the
            // state it reached, at twice the cost.
            self.data.step();
            self.data.forward();
        } else {
            // mj_step is mj_step1 (positions, velocities: kinematics, contacts) then mj_step2
            // (forces, integration), so after it MuJoCo's bodies, sites and contacts are those
            // of the state before the step while qpos and qvel are of the one after. Run as
            // step2 then step1 (step1 of this state done by the last step or by a `forward`),
            // the physics is the same and everything read after a step is of one instant, as a
            // robot's sensors read it.
            self.data.step2();
            self.data.step1();
        }
        self.physics_time += t.elapsed();
        self.health()
    }

    /// Per-joint factors on each motor's torque and on Kp and Kd (domain randomisation; all 1
    /// for the nominal robot).
    pub fn set_motor_scales(&mut self, strength: &[f64], kp: &[f64], kd: &[f64]) {
        self.strength_scale.copy_from_slice(strength);
        self.kp_scale.copy_from_slice(kp);
        self.kd_scale.copy_from_slice(kd);
    }

    /// Every body's mass and inertia times its factor (`scale[b]`, MuJoCo body order), and the
    /// base's centre of mass moved by `base_com_offset` (m, base frame), from the model as
    /// loaded: a fresh robot each time it is called. MuJoCo's derived constants follow.
    pub fn set_mass_properties(&mut self, scale: &[f64], base_com_offset: [f64; 3]) {
        let nominal = &self.robot.model;
        let (mass0, inertia0, ipos0) = (
            nominal.body_mass().to_vec(),
            nominal.body_inertia().to_vec(),
            nominal.body_ipos().to_vec(),
        );
        let base = self.robot.base_body;
        // SAFETY: plain per-body parameters; derived ones are recomputed by set_const below.
        let model = unsafe { self.data.model_mut() };
        for (b, &s) in scale.iter().enumerate().take(mass0.len()) {
            model.body_mass_mut()[b] = mass0[b] * s;
            model.body_inertia_mut()[b] = inertia0[b].map(|i| i * s);
        }
        let mut ipos = ipos0[base];
        for (k, d) in base_com_offset.iter().enumerate() {
            ipos[k] += d;
        }
        model.body_ipos_mut()[base] = ipos;
        self.data.set_const();
        self.data.forward();
    }

    /// Mass of the robot in this world's model (kg): the nominal one unless randomised.
    pub fn mass(&self) -> f64 {
        self.data.model().body_subtreemass()[self.robot.base_body]
    }

    /// Turns the spec's balance reflex off (or back on); it is on when the spec has one.
    pub fn set_balance_reflex(&mut self, on: bool) {
        self.balance_on = on;
    }

    /// Whether PD steps apply a balance reflex.
    pub fn balance_reflex(&self) -> bool {
        self.balance_on && !self.robot.balance_joints.is_empty()
    }

    /// The centre of mass's offset from the feet's midpoint and its velocity, (forward, left)
    /// in the feet's mean heading (m, m/s), from the current state's kinematics; None unless the feet
    /// are the only bodies on the ground.
    pub fn com_over_feet(&mut self) -> Option<([f64; 2], [f64; 2])> {
        if !self.feet_alone_on_ground() {
            return None;
        }
        let r = &self.robot;
        let (xpos, xmat) = (self.data.xpos(), self.data.xmat());
        let n = r.feet.len() as f64;
        let (mut mid, mut heading) = ([0.0; 2], [0.0; 2]);
        for &f in &r.feet {
            mid[0] += xpos[f][0] / n;
            mid[1] += xpos[f][1] / n;
            // The foot's x axis in the world (row-major body-to-world rotation).
            heading[0] += xmat[f][0];
            heading[1] += xmat[f][3];
        }
        let norm = heading[0].hypot(heading[1]);
        if norm < 1e-9 {
            return None;
        }
        let fwd = [heading[0] / norm, heading[1] / norm];
        let com = self.data.subtree_com()[r.base_body];
        self.data.subtree_vel();
        let v = self.data.subtree_linvel()[r.base_body];
        let d = [com[0] - mid[0], com[1] - mid[1]];
        let frame = |x: [f64; 2]| [x[0] * fwd[0] + x[1] * fwd[1], x[1] * fwd[0] - x[0] * fwd[1]];
        Some((frame(d), frame([v[0], v[1]])))
    }

    /// Whether MuJoCo's current contact list has the feet on the ground and no other robot
    /// body: when the balance reflex acts.
    pub fn feet_alone_on_ground(&self) -> bool {
        let r = &self.robot;
        let mut on_feet = false;
        for b in bodies_on_ground(&self.data, r) {
            if !r.feet.contains(&b) {
                return false;
            }
            on_feet = true;
        }
        on_feet
    }

    /// Adds the balance reflex's corrections (`[balance]` in the spec) to `targets`.
    fn add_balance_corrections(&mut self, targets: &mut [f64]) {
        let Some((offset, rate)) = self.com_over_feet() else {
            return;
        };
        let limit = self
            .robot
            .spec
            .balance
            .as_ref()
            .map_or(0.0, |b| b.max_correction);
        for (i, g) in &self.robot.balance_joints {
            let c = g.forward * offset[0]
                + g.forward_rate * rate[0]
                + g.left * offset[1]
                + g.left_rate * rate[1];
            targets[*i] += c.clamp(-limit, limit);
        }
    }

    /// Whether the step just taken went numerically wrong: MuJoCo flagged a bad acceleration,
    /// position or velocity (and, by its auto-reset, put the robot back at the model's pose; the
    /// position and velocity checks run in `mj_step1`, at the end of a step here), or the state
    /// is no longer finite. Judged afresh on every step: the flags are cleared each time they
    /// are read, since MuJoCo's auto-reset leaves a count at 1 and a comparison with the last
    /// count would miss every blow-up after the first.
    fn health(&mut self) -> StepHealth {
        let warnings = self.data.warning();
        let bad = BAD_STATE_WARNINGS
            .iter()
            .any(|&w| warnings[w as usize].number > 0);
        let finite = self
            .data
            .qpos()
            .iter()
            .chain(self.data.qvel())
            .all(|x| x.is_finite());
        if bad {
            self.clear_bad_state_warnings();
        }
        if bad || !finite {
            StepHealth::Unstable
        } else {
            StepHealth::Ok
        }
    }

    fn clear_bad_state_warnings(&mut self) {
        let warnings = self.data.warning_mut();
        for w in BAD_STATE_WARNINGS {
            warnings[w as usize].number = 0;
        }
    }

    /// Recomputes which bodies touch the ground from MuJoCo's contact list.
    pub fn refresh_contacts(&mut self) {
        self.ground_contact.iter_mut().for_each(|c| *c = false);
        for b in bodies_on_ground(&self.data, &self.robot) {
            self.ground_contact[b] = true;
        }
    }

    /// Per body (MuJoCo body id): touches the ground. Valid after a step or `refresh_contacts`.
    pub fn ground_contacts(&self) -> &[bool] {
        &self.ground_contact
    }

    /// Applies a constant world-frame force (N) at the base's centre of mass until changed.
    pub fn set_base_force(&mut self, force: Vec3) {
        let b = self.robot.base_body;
        self.data.xfrc_applied_mut()[b] = [force[0], force[1], force[2], 0.0, 0.0, 0.0];
    }

    /// Sets the sliding friction of every geom, so every contact uses `mu`
    /// (MuJoCo takes the larger coefficient of the two geoms in a contact).
    pub fn set_friction(&mut self, mu: f64) {
        // SAFETY: friction is a plain per-geom parameter that MuJoCo reads each step.
        let model = unsafe { self.data.model_mut() };
        for f in model.geom_friction_mut() {
            f[0] = mu;
        }
        self.data.forward();
    }

    /// Puts back every geom's friction as the model was loaded.
    pub fn restore_friction(&mut self) {
        let nominal = self.robot.model.geom_friction().to_vec();
        // SAFETY: as in `set_friction`.
        let model = unsafe { self.data.model_mut() };
        model.geom_friction_mut().copy_from_slice(&nominal);
        self.data.forward();
    }

    /// The robot's weight (N) under the model's gravity.
    pub fn weight(&self) -> f64 {
        let g = self.data.model_opt().gravity;
        self.robot.total_mass * (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt()
    }

    /// Sets gravity (m/s^2), for experiments and tests.
    pub fn set_gravity(&mut self, g: Vec3) {
        self.data.model_opt_mut().gravity = g;
        // Gravity enters the bias forces `mj_step1` computed for this state.
        self.data.forward();
    }

    /// Total linear momentum of the robot (kg m/s), from the base subtree's centre-of-mass velocity.
    pub fn linear_momentum(&mut self) -> Vec3 {
        self.data.subtree_vel();
        let v = self.data.subtree_linvel()[self.robot.base_body];
        let m = self.robot.total_mass;
        [m * v[0], m * v[1], m * v[2]]
    }

    pub fn joint_positions(&self, out: &mut [f64]) {
        let qpos = self.data.qpos();
        for (o, j) in out.iter_mut().zip(&self.robot.joints) {
            *o = qpos[j.qpos];
        }
    }

    pub fn joint_velocities(&self, out: &mut [f64]) {
        let qvel = self.data.qvel();
        for (o, j) in out.iter_mut().zip(&self.robot.joints) {
            *o = qvel[j.dof];
        }
    }

    /// The torques of the last PD step as the motors delivered them, spec joint order.
    pub fn joint_torques(&self) -> &[f64] {
        &self.torques
    }

    pub fn base_position(&self) -> Vec3 {
        self.data.xpos()[self.robot.base_body]
    }

    /// Base rotation, body to world, row-major.
    pub fn base_xmat(&self) -> [f64; 9] {
        self.data.xmat()[self.robot.base_body]
    }

    pub fn body_position(&self, body: usize) -> Vec3 {
        self.data.xpos()[body]
    }

    pub fn body_xmat(&self, body: usize) -> [f64; 9] {
        self.data.xmat()[body]
    }

    pub fn site_position(&self, site: usize) -> Vec3 {
        self.data.site_xpos()[site]
    }

    /// Linear velocity of the base origin in the world frame (MuJoCo's free-joint qvel[0..3]).
    pub fn base_linear_velocity_world(&self) -> Vec3 {
        let d = self.robot.base_dof;
        let v = self.data.qvel();
        [v[d], v[d + 1], v[d + 2]]
    }

    /// Angular velocity of the base in its own frame (MuJoCo's free-joint qvel[3..6]).
    pub fn base_angular_velocity_body(&self) -> Vec3 {
        let d = self.robot.base_dof + 3;
        let v = self.data.qvel();
        [v[d], v[d + 1], v[d + 2]]
    }

    /// Gravity direction (unit) in the base frame.
    pub fn gravity_in_base(&self) -> Vec3 {
        math::world_to_body(&self.base_xmat(), &[0.0, 0.0, -1.0])
    }

    /// Base roll and pitch (rad).
    pub fn base_roll_pitch(&self) -> (f64, f64) {
        math::roll_pitch(&self.base_xmat())
    }

    /// Largest absolute generalized velocity: a cheap "has it settled" measure.
    pub fn max_speed(&self) -> f64 {
        self.data.qvel().iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// Full integration state, for bit-exact replays and determinism checks.
    pub fn integration_state(&self) -> Box<[f64]> {
        self.data
            .state(mujoco_rs::mujoco_c::mjtState::mjSTATE_INTEGRATION as u32)
    }

    /// Puts the world back into a state [`Self::integration_state`] returned: the robot where it
    /// was and moving as it was, with kinematics and contacts recomputed. The next step continues
    /// as the original did.
    pub fn restore_integration_state(&mut self, state: &[f64]) -> Result<(), String> {
        self.data.reset();
        self.data
            .set_state(
                state,
                mujoco_rs::mujoco_c::mjtState::mjSTATE_INTEGRATION as u32,
            )
            .map_err(|e| format!("restoring a simulation state: {e}"))?;
        self.torques.iter_mut().for_each(|t| *t = 0.0);
        self.clear_bad_state_warnings();
        self.data.forward();
        self.refresh_contacts();
        Ok(())
    }
}

/// The robot bodies in touch with the ground in MuJoCo's current contact list (a body once per
/// contact). Ground = the world body's geoms: the floor plane and any terrain.
fn bodies_on_ground<'a>(
    data: &'a MjData<Box<MjModel>>,
    robot: &'a Robot,
) -> impl Iterator<Item = usize> + 'a {
    let body_of = robot.model.geom_bodyid();
    data.contact().iter().filter_map(move |c| {
        if c.dist > 0.0 {
            return None;
        }
        match (body_of[c.geom1 as usize], body_of[c.geom2 as usize]) {
            (0, 0) => None,
            (0, b) | (b, 0) => Some(b as usize),
            _ => None,
        }
    })
}
