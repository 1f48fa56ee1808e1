//! The MuJoCo world: PD control, contacts, self-collision, pushes, friction.

use getup_sim::math::quat_from_rpy;
use getup_sim::{MotorModel, Robot, StepHealth, World};
use std::path::Path;
use std::sync::Arc;

fn a1() -> Arc<Robot> {
    Arc::new(Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/a1")).unwrap())
}

fn standing(robot: &Robot) -> Vec<f64> {
    robot.spec.posture("standing").unwrap().joints.clone()
}

#[test]
fn self_collision_is_detected_between_legs() {
    let r = a1();
    let mut w = World::new(r.clone(), 0.002);
    let mut q = standing(&r);
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &q);
    assert!(!w.self_collides(), "standing is free of self-collision");
    // Front-right leg swung back so its foot lands on the rear-right thigh.
    q[0..3].copy_from_slice(&[0.0, 1.87, -0.916]);
    q[6..9].copy_from_slice(&[0.0, 0.0, -1.6]);
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &q);
    assert!(w.self_collides());
}

/// Peak speed (rad/s) of A1's front-right calf while it is driven from one end of its range to
/// the other by a huge target, the robot lying on its back, under `model`.
fn calf_peak_speed(model: MotorModel) -> f64 {
    let r = a1();
    let mut w = World::new(r.clone(), 0.002);
    w.set_motor_model(model);
    let mut q = standing(&r);
    let calf = 2;
    q[calf] = r.joints[calf].range[1];
    w.set_pose(
        [0.0, 0.0, 1.0],
        quat_from_rpy(std::f64::consts::PI, 0.0, 0.0),
        &q,
    );
    w.lift_to_clearance(0.0);
    let mut t = q.clone();
    // Far past the range's other end: Kp x error asks for hundreds of N m all the way.
    t[calf] = r.joints[calf].range[0] - 100.0;
    let mut v = vec![0.0; r.dof()];
    let mut peak = 0.0f64;
    for _ in 0..250 {
        assert_eq!(w.pd_step(&t), StepHealth::Ok);
        w.joint_velocities(&mut v);
        peak = peak.max(v[calf].abs());
    }
    peak
}

#[test]
fn a_joint_driven_by_a_huge_target_cannot_pass_its_no_load_speed() {
    let no_load = a1().spec.joints[2].velocity_limit;
    let line = calf_peak_speed(MotorModel::TorqueSpeed);
    assert!(
        line <= no_load * 1.01,
        "peak {line} rad/s, no-load {no_load}"
    );
    assert!(line > 0.6 * no_load, "it still gets near it: {line}");
    // Plain clipping, which the default replaced, lets it spin far faster.
    let clipped = calf_peak_speed(MotorModel::Clip);
    assert!(clipped > 1.3 * no_load, "clipped peak {clipped} rad/s");
}

#[test]
fn the_motor_gives_less_torque_the_faster_the_joint_turns() {
    let r = a1();
    let mut w = World::new(r.clone(), 0.002);
    let q = standing(&r);
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &q);
    // Drive the thigh hard until it turns, then compare the delivered torque with the line.
    let mut t = q.clone();
    t[1] = q[1] + 50.0;
    let mut v = vec![0.0; r.dof()];
    let js = &r.spec.joints[1];
    for _ in 0..20 {
        w.pd_step(&t);
        w.joint_velocities(&mut v);
    }
    // The torque of the last step was set from the speed before it.
    let before = v[1];
    w.pd_step(&t);
    let expected = js.torque_limit * (1.0 - before / js.velocity_limit);
    assert!(before > 1.0, "the thigh turns: {before}");
    assert!(
        (w.joint_torques()[1] - expected).abs() < 1e-9,
        "{} vs {expected}",
        w.joint_torques()[1]
    );
}

/// Sigmaban's knee (a Dynamixel MX-106, `drive = "voltage"`): the torque it delivers is the PD
/// law's, clipped to the stall torque, less the back-EMF (stall / no-load speed) x speed, and a
/// huge target cannot drive it past its no-load speed.
#[test]
fn a_voltage_driven_servo_is_damped_by_its_back_emf_at_every_speed() {
    let r = Arc::new(
        Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/sigmaban")).unwrap(),
    );
    let knee = r
        .spec
        .joints
        .iter()
        .position(|j| j.name == "right_knee")
        .unwrap();
    let js = &r.spec.joints[knee];
    assert_eq!(js.drive, getup_sim::Drive::Voltage);
    let mut w = World::new(r.clone(), 0.002);
    let q0 = standing(&r);
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &q0);
    let mut t = q0.clone();
    t[knee] += 0.05;
    let (mut q, mut v) = (vec![0.0; r.dof()], vec![0.0; r.dof()]);
    let mut checked = 0;
    for _ in 0..40 {
        w.joint_positions(&mut q);
        w.joint_velocities(&mut v);
        w.pd_step(&t);
        let pd = js.kp * (t[knee] - q[knee]) - js.kd * v[knee];
        let expected = pd.clamp(-js.torque_limit, js.torque_limit)
            - js.torque_limit / js.velocity_limit * v[knee];
        assert!((w.joint_torques()[knee] - expected).abs() < 1e-9);
        checked += usize::from(v[knee].abs() > 0.05);
    }
    assert!(checked > 10, "the knee moved while checked");
    // Driven from one end of its range toward far past the other.
    let mut q = q0.clone();
    q[knee] = r.joints[knee].range[0];
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &q);
    let mut t = q.clone();
    t[knee] = r.joints[knee].range[1] + 100.0;
    let mut peak = 0.0f64;
    // 0.3 s: the knee swings through 1.3 rad (later the shank meets the other leg, an impact
    // no motor limits).
    for _ in 0..150 {
        assert_eq!(w.pd_step(&t), StepHealth::Ok);
        w.joint_velocities(&mut v);
        peak = peak.max(v[knee].abs());
    }
    assert!(
        peak <= js.velocity_limit * 1.01 && peak > 0.8 * js.velocity_limit,
        "peak {peak} rad/s, no-load {}",
        js.velocity_limit
    );
}

#[test]
fn pd_torques_follow_the_law_and_are_clipped() {
    let r = a1();
    let mut w = World::new(r.clone(), 0.002);
    w.set_motor_model(MotorModel::Clip);
    let q = standing(&r);
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &q);
    // Small error: tau = Kp * error (velocity is zero at the first step).
    let mut t = q.clone();
    t[1] += 0.01;
    w.pd_step(&t);
    let kp = r.spec.joints[1].kp;
    assert!((w.joint_torques()[1] - kp * 0.01).abs() < 1e-9);
    // Large error: clipped to the limit.
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &q);
    t[1] = q[1] + 2.0;
    t[2] = q[2] - 2.0;
    w.pd_step(&t);
    assert_eq!(w.joint_torques()[1], r.spec.joints[1].torque_limit);
    assert_eq!(w.joint_torques()[2], -r.spec.joints[2].torque_limit);
}

#[test]
fn ground_is_stiff_under_saturated_torques() {
    // Lying on its back while every joint swings between its limits at full torque: bodies
    // must not sink into the floor (solref 0.005 keeps the mean near 2 mm; MuJoCo's default
    // 0.02 lets them reach centimetres). Peaks come from feet striking at high speed.
    let r = a1();
    let mut w = World::new(r.clone(), 0.002);
    let q = standing(&r);
    w.set_pose(
        [0.0, 0.0, 1.0],
        quat_from_rpy(std::f64::consts::PI, 0.0, 0.0),
        &q,
    );
    w.lift_to_clearance(0.0);
    let floor = r.floor_geom as i32;
    let (mut sum, mut n) = (0.0, 0usize);
    for i in 0..1500 {
        let up = (i / 100) % 2 == 0;
        let t: Vec<f64> = r
            .joints
            .iter()
            .map(|j| if up { j.range[1] } else { j.range[0] })
            .collect();
        assert_eq!(w.pd_step(&t), StepHealth::Ok);
        for c in w
            .data()
            .contact()
            .iter()
            .filter(|c| c.geom1 == floor || c.geom2 == floor)
        {
            sum += (-c.dist).max(0.0);
            n += 1;
        }
    }
    let mean = sum / n as f64;
    assert!(
        n > 300 && mean < 0.003,
        "mean penetration {mean} m over {n} contacts"
    );
}

#[test]
fn a_push_of_force_f_for_0_2_s_gives_impulse_f_times_0_2() {
    // A free-floating robot without gravity: momentum change = impulse.
    let r = a1();
    let mut w = World::new(r.clone(), 0.002);
    let q = standing(&r);
    w.set_pose([0.0, 0.0, 5.0], [1.0, 0.0, 0.0, 0.0], &q);
    // SAFETY-free way: turn off gravity through the options.
    let force = 60.0;
    let hold: Vec<f64> = q.clone();
    let mut w2 = w;
    w2.set_gravity([0.0, 0.0, 0.0]);
    w2.set_base_force([0.0, force, 0.0]);
    for _ in 0..100 {
        w2.pd_step(&hold);
    }
    w2.set_base_force([0.0, 0.0, 0.0]);
    w2.pd_step(&hold);
    let momentum = w2.linear_momentum();
    let impulse = force * 0.2;
    assert!(
        (momentum[1] - impulse).abs() < 0.01 * impulse,
        "momentum {} vs impulse {impulse}",
        momentum[1]
    );
}

#[test]
fn friction_is_set_on_every_contact() {
    let r = a1();
    let mut w = World::new(r.clone(), 0.002);
    w.set_friction(0.3);
    let q = standing(&r);
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &q);
    w.lift_to_clearance(-0.001);
    let mut n = 0;
    for c in w.data().contact() {
        assert!(
            (c.friction[0] - 0.3).abs() < 1e-12,
            "contact friction {}",
            c.friction[0]
        );
        n += 1;
    }
    assert!(n >= 4, "all four feet touch");
}

#[cfg(feature = "renderer")]
#[test]
fn rendered_standing_robot_differs_from_the_empty_scene() {
    use getup_sim::render::Camera;
    let r = a1();
    let mut w = World::new(r.clone(), 0.002);
    let q = standing(&r);
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &q);
    w.lift_to_clearance(0.0);
    let mut cam = Camera::new(&w, 160, 120, 1.2).unwrap();
    let with_robot = cam.render(&mut w).unwrap();
    // Same camera target, robot moved far away below the floor's view: the empty scene.
    let mut cam2 = Camera::new(&w, 160, 120, 1.2).unwrap();
    let mut fixed = cam2.render(&mut w).unwrap();
    assert_eq!(fixed.rgb, with_robot.rgb, "rendering is repeatable");
    w.set_pose([50.0, 50.0, -5.0], [1.0, 0.0, 0.0, 0.0], &q);
    let mut cam3 = Camera::new(&w, 160, 120, 1.2).unwrap();
    cam3.look_at([0.0, 0.0, 0.29]);
    fixed = cam3.render(&mut w).unwrap();
    let differing = with_robot
        .rgb
        .chunks(3)
        .zip(fixed.rgb.chunks(3))
        .filter(|(a, b)| a != b)
        .count();
    assert!(differing > 160 * 120 / 20, "only {differing} pixels differ");
    let distinct: std::collections::BTreeSet<&[u8]> = with_robot.rgb.chunks(3).collect();
    assert!(distinct.len() > 20, "frame is not blank");
}

fn sigmaban() -> Arc<Robot> {
    Arc::new(
        Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/sigmaban")).unwrap(),
    )
}

/// Sigmaban settled standing, pushed forward at the torso for 0.1 s, then left 3 s holding the
/// standing targets: the base height at the end (m).
fn height_after_a_push(robot: Arc<Robot>, force: f64, reflex: bool) -> f64 {
    let mut w = World::new(robot.clone(), 0.002);
    w.set_balance_reflex(reflex);
    assert_eq!(w.balance_reflex(), reflex);
    let q = standing(&robot);
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &q);
    w.lift_to_clearance(0.005);
    for _ in 0..250 {
        w.pd_step(&q);
    }
    w.set_base_force([force, 0.0, 0.0]);
    for _ in 0..50 {
        w.pd_step(&q);
    }
    w.set_base_force([0.0; 3]);
    for _ in 0..1500 {
        w.pd_step(&q);
    }
    w.base_position()[2]
}

#[test]
fn the_balance_reflex_keeps_a_pushed_humanoid_standing() {
    // With torque-controlled joints, as the reflex was made for: with Sigmaban's voltage-driven
    // servos the back-EMF damping decides these pushes, with or without it (30 N: both stand,
    // 40 N: both fall).
    let mut r =
        Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/sigmaban")).unwrap();
    for j in &mut r.spec.joints {
        j.drive = getup_sim::Drive::Current;
    }
    let r = Arc::new(r);
    assert!(!r.balance_joints.is_empty(), "Sigmaban's spec has a reflex");
    let success = r.spec.base.success_height;
    // Forward and backward pushes that topple it without the reflex (it takes 20 N and -10 N).
    for force in [30.0, -20.0] {
        let (h_with, h_without) = (
            height_after_a_push(r.clone(), force, true),
            height_after_a_push(r.clone(), force, false),
        );
        assert!(
            h_with > success && h_without < success,
            "after a {force} N push: {h_with:.3} m with the reflex, {h_without:.3} m without"
        );
    }
}

#[test]
fn the_balance_reflex_acts_only_on_the_feet() {
    let r = sigmaban();
    let mut w = World::new(r.clone(), 0.002);
    let q = standing(&r);
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &q);
    w.lift_to_clearance(0.005);
    for _ in 0..100 {
        w.pd_step(&q);
    }
    let (offset, _) = w.com_over_feet().expect("standing on its feet");
    assert!(
        offset[0].abs() < 0.05 && offset[1].abs() < 0.05,
        "{offset:?}"
    );
    // Lying on its back: the torso touches the ground, so no reflex.
    w.set_pose(
        [0.0, 0.0, 1.0],
        quat_from_rpy(0.0, -std::f64::consts::FRAC_PI_2, 0.0),
        &q,
    );
    w.lift_to_clearance(0.005);
    for _ in 0..100 {
        w.pd_step(&q);
    }
    assert!(w.com_over_feet().is_none());
}

#[test]
fn every_blow_up_is_reported_not_only_the_first() {
    // A1 with absurd gains: MuJoCo's accelerations blow up at once, and its auto-reset puts the
    // robot back at the model's pose, where they blow up again.
    let dir = std::env::temp_dir().join(format!("getup-world-stiff-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/a1");
    std::fs::copy(a1.join("a1.xml"), dir.join("a1.xml")).unwrap();
    let spec = std::fs::read_to_string(a1.join("robot.toml"))
        .unwrap()
        .replace("kp = 100.0", "kp = 1e9")
        .replace("torque_limit = 33.5", "torque_limit = 1e9");
    std::fs::write(dir.join("robot.toml"), spec).unwrap();
    let r = Arc::new(Robot::load(&dir).unwrap());
    std::fs::remove_dir_all(&dir).ok();
    let mut w = World::new(r.clone(), 0.002);
    let mut q = standing(&r);
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &q);
    q[2] += 1.0;
    let health: Vec<StepHealth> = (0..20).map(|_| w.pd_step(&q)).collect();
    let unstable = health
        .iter()
        .filter(|h| **h == StepHealth::Unstable)
        .count();
    assert!(unstable >= 2, "blow-ups reported: {health:?}");
    // After a fresh pose, the next blow-up is reported too.
    w.set_pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0], &standing(&r));
    let again = (0..20).any(|_| w.pd_step(&q) == StepHealth::Unstable);
    assert!(again);
}
