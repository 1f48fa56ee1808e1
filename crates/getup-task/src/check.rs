//! The checks a robot folder must pass before training on it: the same code serves
//! `getup check --robot DIR` and the bundled robots' tests. Each check reports what it measured,
//! the bound, and on failure the fix to try.

use crate::{FallRecovery, InitMode, TaskConfig, observation_size};
use getup_env::Env;
use getup_sim::Robot;
use std::sync::Arc;

/// Base height within this share of `nominal_height` while standing.
pub const STANDING_HEIGHT_TOLERANCE: f64 = 0.03;
/// Standing is held this long (s).
pub const STANDING_SECONDS: f64 = 5.0;
/// A key posture held for a second moves its base less than this share of `nominal_height`...
pub const POSTURE_DRIFT: f64 = 0.07;
/// ... and ends with no generalised speed above this (rad/s or m/s).
pub const POSTURE_SPEED: f64 = 0.1;
/// The model's mass within this share of `reference_mass`.
pub const MASS_TOLERANCE: f64 = 0.10;

#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    pub name: String,
    pub passed: bool,
    pub measured: String,
    pub bound: String,
    /// What to change when it fails (empty when it passed).
    pub fix: String,
}

fn check(
    name: impl Into<String>,
    passed: bool,
    measured: String,
    bound: String,
    fix: &str,
) -> Check {
    Check {
        name: name.into(),
        passed,
        measured,
        bound,
        fix: if passed { String::new() } else { fix.into() },
    }
}

/// Every check, in order; a posture that blows up ends the list there.
pub fn check_robot(robot: &Arc<Robot>) -> Vec<Check> {
    let mut out = Vec::new();
    let spec = &robot.spec;
    let rel = (robot.total_mass - spec.reference_mass).abs() / spec.reference_mass;
    out.push(check(
        "mass",
        rel < MASS_TOLERANCE,
        format!(
            "{:.2} kg ({:+.1} %)",
            robot.total_mass,
            100.0 * (robot.total_mass / spec.reference_mass - 1.0)
        ),
        format!(
            "within {:.0} % of reference_mass = {} kg",
            100.0 * MASS_TOLERANCE,
            spec.reference_mass
        ),
        "the model's link masses or robot.toml's reference_mass is wrong (the model's total is the \
         base body's subtree)",
    ));
    out.push(check(
        "observation size (Table I)",
        true,
        format!(
            "{} = 9 + 2 x {} joints + 3 x {} extremities",
            observation_size(robot),
            robot.dof(),
            robot.extremity_sites.len()
        ),
        "-".into(),
        "",
    ));
    let cfg = TaskConfig::default();
    if let Err(e) = crate::check_postures_settle(robot, &cfg) {
        out.push(check(
            "postures settle without a blow-up",
            false,
            e,
            "no blow-up".into(),
            "lower kp/kd or torque_limit, or check the model's masses and inertias",
        ));
        return out;
    }
    out.push(standing(robot, &cfg));
    for p in &spec.postures {
        out.extend(posture(robot, &cfg, &p.name));
    }
    out
}

fn hold_env(robot: &Arc<Robot>, cfg: &TaskConfig, posture: &str) -> (FallRecovery, Vec<f32>) {
    let mut e = FallRecovery::new(
        robot.clone(),
        cfg.clone(),
        InitMode::Posture(posture.into()),
    )
    .expect("a loaded robot makes an environment");
    let mut obs = vec![0.0f32; e.obs_dim()];
    e.reset(0, &mut obs);
    (e, obs)
}

/// The base height after the standing targets are held for [`STANDING_SECONDS`] (None: the
/// simulation blew up): what `getup import` writes as `nominal_height`.
pub fn settled_standing_height(robot: &Arc<Robot>) -> Option<f64> {
    let cfg = TaskConfig::default();
    let (mut e, mut obs) = hold_env(robot, &cfg, &robot.spec.base.standing_posture);
    let a = e.hold_action();
    for _ in 0..(STANDING_SECONDS * cfg.policy_hz) as usize {
        if e.step(&a, &mut obs).unstable {
            return None;
        }
    }
    Some(e.status().base_height)
}

/// Standing, its targets held: on the feet alone, every foot down, at the nominal height.
fn standing(robot: &Arc<Robot>, cfg: &TaskConfig) -> Check {
    let name = &robot.spec.base.standing_posture;
    let (mut e, mut obs) = hold_env(robot, cfg, name);
    let nominal = robot.spec.base.nominal_height;
    let a = e.hold_action();
    let steps = (STANDING_SECONDS * cfg.policy_hz) as usize;
    let mut worst: f64 = 0.0;
    let mut trouble = None;
    for step in 0..steps {
        let s = e.step(&a, &mut obs);
        let st = e.status();
        worst = worst.max((st.base_height - nominal).abs());
        let contacts = e.world().ground_contacts();
        let lifted: Vec<usize> = robot
            .feet
            .iter()
            .copied()
            .filter(|&b| !contacts[b])
            .collect();
        let why = if s.unstable {
            Some("the simulation blew up".to_string())
        } else if !st.only_feet_touch {
            Some(format!(
                "{} touches the ground and is not listed in [bodies] feet",
                grounded_non_feet(robot, contacts).join(", ")
            ))
        } else if !lifted.is_empty() {
            Some(format!(
                "{} of {} feet in the air",
                lifted.len(),
                robot.feet.len()
            ))
        } else if !s.success {
            Some(format!(
                "IV.E's success test fails (base height {:.3} m, roll {:.2}, pitch {:.2})",
                st.base_height, st.roll, st.pitch
            ))
        } else {
            None
        };
        if trouble.is_none()
            && let Some(w) = why
        {
            trouble = Some(format!(
                "at {:.2} s: {w}",
                (step + 1) as f64 / cfg.policy_hz
            ));
        }
    }
    let collides = e.world_mut().self_collides();
    let height_ok = worst < STANDING_HEIGHT_TOLERANCE * nominal;
    let measured = format!(
        "base height off nominal by at most {worst:.3} m{}{}",
        trouble.as_ref().map_or(String::new(), |t| format!("; {t}")),
        if collides { "; self-collides" } else { "" }
    );
    let fix = if trouble
        .as_deref()
        .is_some_and(|t| t.contains("not listed in [bodies] feet"))
    {
        "the posture puts a knee, shin or the trunk on the ground: raise the legs' angles, or list \
         that body under [bodies] feet if it is a foot"
    } else if trouble
        .as_deref()
        .is_some_and(|t| t.contains("feet in the air"))
    {
        "a listed foot does not reach the ground: check [bodies] feet names the bodies at the \
         ends of the legs, and the standing joint angles"
    } else if collides {
        "limbs cut into the trunk while standing: change the standing joint angles or the \
         collision shapes"
    } else if !height_ok {
        "standing sinks or rises: raise kp of the knees (or the hips), or set [base] \
         nominal_height to the measured height"
    } else {
        "the robot does not stand still on its feet: check the standing posture and PD gains"
    };
    check(
        format!("`{name}` holds {STANDING_SECONDS} s on its feet"),
        height_ok && trouble.is_none() && !collides,
        measured,
        format!(
            "within {:.0} % ({:.3} m) of nominal_height = {nominal} m, only and all feet on the \
             ground, IV.E's test every step, no self-collision",
            100.0 * STANDING_HEIGHT_TOLERANCE,
            STANDING_HEIGHT_TOLERANCE * nominal
        ),
        fix,
    )
}

/// A key posture held for a second: it rests, and only the standing one passes IV.E's test.
fn posture(robot: &Arc<Robot>, cfg: &TaskConfig, name: &str) -> Vec<Check> {
    let (mut e, mut obs) = hold_env(robot, cfg, name);
    let start = e.world().base_position();
    let a = e.hold_action();
    let mut last = getup_env::Step::default();
    for _ in 0..cfg.policy_hz as usize {
        last = e.step(&a, &mut obs);
    }
    let end = e.world().base_position();
    let moved = (0..3)
        .map(|k| (end[k] - start[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    let speed = e.world().max_speed();
    let scale = robot.spec.base.nominal_height;
    let standing = name == robot.spec.base.standing_posture;
    vec![
        check(
            format!("`{name}` rests"),
            moved < POSTURE_DRIFT * scale && speed < POSTURE_SPEED && !last.unstable,
            format!("base moved {moved:.3} m in 1 s, speed {speed:.3} at its end"),
            format!(
                "< {:.3} m ({:.0} % of nominal_height), speed < {POSTURE_SPEED}",
                POSTURE_DRIFT * scale,
                100.0 * POSTURE_DRIFT
            ),
            "the posture is not a resting pose: change its joint angles, roll or pitch so the \
             robot lies or sits still (check it in `getup postures`)",
        ),
        check(
            format!(
                "`{name}` {} IV.E's success test",
                if standing { "passes" } else { "fails" }
            ),
            last.success == standing,
            {
                let st = e.status();
                format!(
                    "base height {:.3} m, roll {:.2}, pitch {:.2} rad, only feet touch: {}",
                    st.base_height, st.roll, st.pitch, st.only_feet_touch
                )
            },
            if standing {
                "success".into()
            } else {
                "no success".into()
            },
            if standing && !e.status().only_feet_touch {
                "standing must pass the success test, which needs the feet alone on the ground: \
                 see the standing check above"
            } else if standing {
                "standing must pass the success test: set [base] success_height below the \
                 standing base height"
            } else {
                "a posture other than standing passes the success test: raise [base] \
                 success_height above this posture's base height, or check [bodies] feet"
            },
        ),
    ]
}

/// Names of the bodies on the ground that are not feet.
fn grounded_non_feet(robot: &Robot, contacts: &[bool]) -> Vec<String> {
    use getup_sim::mujoco_rs::prelude::*;
    contacts
        .iter()
        .enumerate()
        .filter(|&(b, &c)| c && !robot.feet.contains(&b))
        .map(|(b, _)| {
            robot
                .model
                .id_to_name(MjtObjBase::mjOBJ_BODY, b)
                .unwrap_or("?")
                .to_string()
        })
        .collect()
}
