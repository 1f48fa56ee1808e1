//! The imported robot's `robot.toml`: the URDF's limits, placeholder gains and postures marked
//! `REVIEW`, and Table IV's widths scaled to the robot.

use super::text::{num, round_to};
use super::urdf::UrdfJoint;
use std::collections::HashMap;
use std::fmt::Write as _;

/// Torque at which a placeholder PD gain saturates (rad of error): kp = torque_limit / this.
const PLACEHOLDER_SATURATION_ERROR: f64 = 0.3;
/// Placeholder kd as a share of kp (A1: 100 and 2).
const PLACEHOLDER_KD_SHARE: f64 = 0.02;

/// What the spec is written from.
pub(super) struct SpecFacts<'a> {
    pub name: &'a str,
    pub file_name: &'a str,
    pub model_file: &'a str,
    /// The URDF's total mass (kg).
    pub mass: f64,
    pub base: String,
    pub nominal_height: f64,
    /// Whether `nominal_height` was measured after settling (else the kinematic estimate).
    pub height_measured: bool,
    pub feet: &'a [String],
    pub upper_body: &'a [String],
    /// Hinge joints in action order, and their standing angles.
    pub joints: &'a [String],
    pub stand: &'a [f64],
    pub urdf_joints: &'a HashMap<String, UrdfJoint>,
}

/// The spec's text; what it guessed is added to `review`.
pub(super) fn write(f: &SpecFacts, review: &mut Vec<String>) -> String {
    let (name, file_name, model_file) = (f.name, f.file_name, f.model_file);
    let quoted = |v: &[String]| {
        v.iter()
            .map(|s| format!("\"{s}\""))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut limits = Vec::new();
    let mut placeholder_limits = Vec::new();
    for jname in f.joints {
        let u = f.urdf_joints.get(jname);
        let effort = u.and_then(|u| u.effort).filter(|&e| e > 0.0);
        let velocity = u.and_then(|u| u.velocity).filter(|&v| v > 0.0);
        // Common placeholders in public URDFs: effort 1000 and velocity below 1 rad/s.
        let suspicious = effort.is_some_and(|e| e >= 500.0) || velocity.is_some_and(|v| v < 1.0);
        if effort.is_none() || velocity.is_none() || suspicious {
            placeholder_limits.push(jname.clone());
        }
        let continuous = u.is_some_and(|u| u.kind == "continuous");
        limits.push((effort.unwrap_or(10.0), velocity.unwrap_or(10.0), continuous));
    }
    if !placeholder_limits.is_empty() {
        review.push(format!(
            "torque/velocity limits missing or placeholders in the URDF for {}: set them from \
             the actuator's datasheet",
            placeholder_limits.join(", ")
        ));
    }
    review.push(
        "PD gains: placeholders (kp = torque_limit / 0.3 rad, kd = kp / 50); start from the \
         maker's controller"
            .into(),
    );
    review.push(format!(
        "reference_mass: the URDF's total ({:.2} kg); use the real robot's",
        f.mass
    ));
    review.push(
        "postures: only standing and the three lying postures with the standing angles; add \
         the robot's own (prone, sitting, kneeling) for KSI"
            .into(),
    );
    let humanoid = f.feet.len() == 2;
    if humanoid {
        review.push(
            "two feet: a humanoid; add [bodies] torso, head, left_foot, right_foot and their \
             reward terms (see robots/sigmaban/robot.toml)"
                .into(),
        );
    }
    let mean = |f: &dyn Fn(&(f64, f64, bool)) -> f64| {
        limits.iter().map(f).sum::<f64>() / limits.len() as f64
    };
    let (torque, speed) = (mean(&|l| l.0), mean(&|l| l.1));

    let mut t = String::new();
    let _ = writeln!(
        t,
        "# {name}: imported by `getup import` from {file_name}. Values marked REVIEW are guesses;\n\
         # `getup check --robot <this folder>` says what still fails. Fields: docs/robots.md."
    );
    let _ = writeln!(t, "name = \"{name}\"");
    let _ = writeln!(t, "description = \"{name}, imported from {file_name}\"");
    let _ = writeln!(t, "model = \"{model_file}\"");
    let _ = writeln!(
        t,
        "# REVIEW: the URDF's total; use the real robot's mass.\nreference_mass = {}\n",
        num(round_to(f.mass, 3))
    );
    let _ = writeln!(t, "[base]\nbody = \"{}\"", f.base);
    let nominal = f.nominal_height;
    let _ = writeln!(
        t,
        "# Base height standing (m): {}.\nnominal_height = {}",
        if f.height_measured {
            "measured after holding the standing targets 5 s"
        } else {
            "kinematic (lowest point on the ground), before settling"
        },
        num(round_to(nominal, 4))
    );
    let _ = writeln!(
        t,
        "# REVIEW: a stand counts above this (paper IV.E): below standing, above every other posture.\n\
         success_height = {}\n",
        num(round_to(0.85 * nominal, 4))
    );
    let _ = writeln!(t, "[bodies]");
    let _ = writeln!(t, "extremity_sites = [{}]", quoted(f.feet));
    let _ = writeln!(t, "feet = [{}]", quoted(f.feet));
    let _ = writeln!(t, "upper_body = [{}]\n", quoted(f.upper_body));
    let _ = writeln!(
        t,
        "# Limits from the URDF's <limit effort velocity>; REVIEW gains (placeholders)."
    );
    for (jname, (effort, velocity, continuous)) in f.joints.iter().zip(&limits) {
        let kp = round_to(effort / PLACEHOLDER_SATURATION_ERROR, 2);
        let _ = writeln!(t, "[[joints]]\nname = \"{jname}\"");
        let _ = writeln!(
            t,
            "kp = {}\nkd = {}",
            num(kp),
            num(round_to(kp * PLACEHOLDER_KD_SHARE, 2))
        );
        let _ = writeln!(
            t,
            "torque_limit = {}\nvelocity_limit = {}",
            num(*effort),
            num(*velocity)
        );
        if *continuous {
            let _ = writeln!(
                t,
                "# REVIEW: a continuous joint; the action maps onto this range.\naction_range = [-3.1416, 3.1416]"
            );
        }
    }
    let height_width = -2.0 / (nominal * nominal);
    let _ = writeln!(
        t,
        "\n# Table IV terms; widths c = -2 / x^2 with x this robot's own scale (docs/robots.md):\n\
         # the standing height, the mean torque limit, the mean velocity limit. Weights: Table V's\n\
         # quadruped column (robots/table-v.toml; a humanoid takes \"humanoid\" and its four terms).\n\
         [reward]\n\
         weights = \"quadruped\"\n\
         base_pose = {{ width = -1.02 }}\n\
         base_height = {{ width = {} }}\n\
         base_velocity = {{ width = -2.0 }}\n\
         joint_torque = {{ width = {} }}\n\
         joint_velocity = {{ width = {} }}\n\
         body_contact = {{}}\n",
        num(round_to(height_width, 3)),
        num(round_to(-2.0 / (torque * torque), 3)),
        num(round_to(-2.0 / (speed * speed), 3)),
    );
    let angles = f
        .stand
        .iter()
        .map(|a| num(round_to(*a, 4)))
        .collect::<Vec<_>>()
        .join(", ");
    let _ = writeln!(
        t,
        "# Key postures (Fig. 2). REVIEW: the lying ones use the standing angles; add the robot's own."
    );
    for (pname, roll, transitions) in [
        ("standing", 0.0, "[]"),
        (
            "left_side",
            std::f64::consts::FRAC_PI_2,
            "[\"standing\", \"supine\"]",
        ),
        (
            "right_side",
            -std::f64::consts::FRAC_PI_2,
            "[\"standing\", \"supine\"]",
        ),
        (
            "supine",
            std::f64::consts::PI,
            "[\"left_side\", \"right_side\"]",
        ),
    ] {
        let _ = writeln!(
            t,
            "[[postures]]\nname = \"{pname}\"\nroll = {}\npitch = 0.0\njoints = [{angles}]\ntransitions = {transitions}\n",
            num(round_to(roll, 4))
        );
    }
    let _ = writeln!(
        t,
        "[initial_states]\nksi_a = [\"standing\"]\nrsi_max_roll = {}\ntest_posture = \"supine\"",
        if humanoid { "1.5708" } else { "3.1416" }
    );

    t
}
