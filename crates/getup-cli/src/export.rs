//! `getup export`: a policy as `policy.onnx` + `policy.yaml`, everything a robot needs to run
//! it without getup (see the getup-deploy crate, which reads the same two files).

use anyhow::{Context, Result, bail};
use getup_deploy::description::{
    Balance, BalanceJoint, Component, DRIVE_FORMAT, Description, Extremity, Filter, Hinge, Joint,
    Kinematics, Link, Network, PD_TARGETS_FORMAT, VOLTAGE_DRIVE,
};
use getup_deploy::{ActorNetwork, Dense};
use getup_rl::Policy;
use getup_sim::Robot;
use getup_sim::mujoco_rs::prelude::*;
use getup_task::{FallRecovery, TaskConfig};
use std::path::Path;

pub const ONNX_FILE: &str = "policy.onnx";
pub const YAML_FILE: &str = "policy.yaml";

/// The policy's deterministic path as plain matrices.
pub fn actor_network(policy: &Policy) -> ActorNetwork {
    let n = &policy.meta.normalizer;
    ActorNetwork {
        obs_mean: n.mean.iter().map(|&m| m as f32).collect(),
        obs_inv_std: (0..n.dim()).map(|i| (1.0 / n.std(i)) as f32).collect(),
        clip: n.clip as f32,
        layers: policy
            .mean_layers()
            .into_iter()
            .map(|(inputs, outputs, weight, bias)| Dense {
                inputs,
                outputs,
                weight,
                bias,
            })
            .collect(),
    }
}

/// The robot's kinematic tree: every body below its base, with masses, read from the model.
pub fn kinematics(robot: &Robot) -> Result<Kinematics> {
    let m = &robot.model;
    let name = |kind, id: usize| m.id_to_name(kind, id).unwrap_or("").to_string();
    // The base's subtree, parents before children (MuJoCo numbers bodies so).
    let mut order: Vec<usize> = Vec::new();
    for b in robot.base_body + 1..m.body_parentid().len() {
        let parent = m.body_parentid()[b] as usize;
        if parent == robot.base_body || order.contains(&parent) {
            order.push(b);
        }
    }
    let link_of = |b: usize| order.iter().position(|&o| o == b);
    let mut links = Vec::new();
    for &b in &order {
        let parent = m.body_parentid()[b] as usize;
        let mut joints = Vec::new();
        let first = m.body_jntadr()[b];
        for j in (0..m.body_jntnum()[b]).map(|k| (first + k) as usize) {
            let qpos = m.jnt_qposadr()[j] as usize;
            if m.jnt_type()[j] != MjtJoint::mjJNT_HINGE {
                bail!(
                    "joint `{}` of body `{}` is not a hinge: policy.yaml's kinematics has hinges only",
                    name(MjtObjBase::mjOBJ_JOINT, j),
                    name(MjtObjBase::mjOBJ_BODY, b)
                );
            }
            // MuJoCo turns a hinge by q - ref; policy.yaml's hinges turn by q.
            let reference = m.qpos0()[qpos];
            if reference != 0.0 {
                bail!(
                    "joint `{}` of body `{}` has ref=\"{reference}\": policy.yaml's kinematics \
                     turn a hinge by its angle, so the exported extremities would be off by it; \
                     give the joint no ref in the MJCF (its range and the spec's postures in \
                     the angles that gives)",
                    name(MjtObjBase::mjOBJ_JOINT, j),
                    name(MjtObjBase::mjOBJ_BODY, b)
                );
            }
            let Some(index) = robot.joints.iter().position(|ji| ji.qpos == qpos) else {
                bail!(
                    "joint `{}` of body `{}` is not one of the spec's joints",
                    name(MjtObjBase::mjOBJ_JOINT, j),
                    name(MjtObjBase::mjOBJ_BODY, b)
                );
            };
            joints.push(Hinge {
                joint: index,
                axis: m.jnt_axis()[j],
                anchor: m.jnt_pos()[j],
            });
        }
        links.push(Link {
            name: name(MjtObjBase::mjOBJ_BODY, b),
            parent: if parent == robot.base_body {
                None
            } else {
                Some(link_of(parent).context("parent body before child")?)
            },
            position: m.body_pos()[b],
            orientation: m.body_quat()[b],
            joints,
            mass: m.body_mass()[b],
            center_of_mass: m.body_ipos()[b],
        });
    }
    let extremities = robot
        .extremity_sites
        .iter()
        .map(|&s| {
            let site = name(MjtObjBase::mjOBJ_SITE, s);
            let link = link_of(m.site_bodyid()[s] as usize).with_context(|| {
                format!("site `{site}` is not on a body below the base: extremities must be")
            })?;
            Ok(Extremity {
                name: site,
                link,
                position: m.site_pos()[s],
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Kinematics {
        links,
        extremities,
        base_mass: m.body_mass()[robot.base_body],
        base_center_of_mass: m.body_ipos()[robot.base_body],
    })
}

/// The robot spec's `[balance]` reflex for `policy.yaml` (None: the spec has none).
fn balance(robot: &Robot, kin: &Kinematics) -> Result<Option<Balance>> {
    let Some(spec) = &robot.spec.balance else {
        return Ok(None);
    };
    if robot.feet.is_empty() {
        bail!(
            "robot `{}` has a [balance] reflex but no feet ([bodies] feet)",
            robot.name()
        );
    }
    let m = &robot.model;
    let feet = robot
        .feet
        .iter()
        .map(|&b| {
            let name = m.id_to_name(MjtObjBase::mjOBJ_BODY, b).unwrap_or("");
            kin.links
                .iter()
                .position(|l| l.name == name)
                .with_context(|| format!("foot `{name}` is not a link below the base"))
        })
        .collect::<Result<Vec<_>>>()?;
    let joints = robot
        .balance_joints
        .iter()
        .map(|(i, g)| BalanceJoint {
            joint: *i,
            forward: g.forward,
            forward_rate: g.forward_rate,
            left: g.left,
            left_rate: g.left_rate,
        })
        .collect();
    Ok(Some(Balance {
        max_correction: spec.max_correction,
        feet,
        joints,
        meaning: "acts on the PD period after the reading it is computed from (as trained), \
                  while that reading has one or more feet and no other link on the ground \
                  (Sensors::feet_alone_on_ground): the centre of mass from the links' masses, \
                  its velocity from the base's and the joints' (kinematics), relative to the \
                  feet links' mean origin"
            .into(),
    }))
}

/// `policy.yaml` for a policy trained on `task` for `robot`.
pub fn description(robot: &std::sync::Arc<Robot>, task: &TaskConfig) -> Result<Description> {
    let env = FallRecovery::new(robot.clone(), task.clone(), getup_task::InitMode::Rsi)
        .map_err(anyhow::Error::msg)?;
    let joints = robot
        .spec
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| Joint {
            name: j.name.clone(),
            kp: j.kp,
            kd: j.kd,
            torque_limit: j.torque_limit,
            velocity_limit: j.velocity_limit,
            full_torque_speed: j.full_torque_speed,
            target_at_minus_one: env.action_to_target(i, -1.0),
            target_at_zero: env.action_to_target(i, 0.0),
            target_at_plus_one: env.action_to_target(i, 1.0),
            center_slope: None,
            drive: (j.drive == getup_sim::Drive::Voltage
                && task.motor_model != getup_sim::MotorModel::Clip)
                .then(|| VOLTAGE_DRIVE.to_string()),
        })
        .collect::<Vec<_>>();
    // Marked only where the motor model uses the drive (not under `Clip`).
    let any_voltage = joints.iter().any(|j| j.drive.is_some());
    let l = env.layout();
    let n = joints.len();
    let sites = robot.extremity_sites.len();
    let names: Vec<String> = joints.iter().map(|j| j.name.clone()).collect();
    let kin = kinematics(robot)?;
    let balance = if task.balance_reflex {
        balance(robot, &kin)?
    } else {
        None
    };
    let site_names: Vec<String> = kin.extremities.iter().map(|e| e.name.clone()).collect();
    let component =
        |name: &str, start, size, frame: &str, units: &str, meaning: String| Component {
            name: name.into(),
            start,
            size,
            frame: frame.into(),
            units: units.into(),
            meaning,
        };
    let mut observation = vec![
        component(
            "gravity",
            l.gravity,
            3,
            "base",
            "unit vector",
            "the direction of gravity (0, 0, -1 in the world) seen from the base: R^T (0, 0, -1) \
             with R the base's orientation (base to world)"
                .into(),
        ),
        component(
            "angular_velocity",
            l.angular_velocity,
            3,
            "base",
            "rad/s",
            "the base's angular velocity (a gyro's reading)".into(),
        ),
        component(
            "linear_velocity",
            l.linear_velocity,
            3,
            "base",
            "m/s",
            "the base's linear velocity, R^T v with v in the world frame (a state estimator's)"
                .into(),
        ),
        component(
            "joint_positions",
            l.joint_positions,
            n,
            "joint",
            "rad",
            format!("joint angles in joint order: {}", names.join(", ")),
        ),
        component(
            "joint_velocities",
            l.joint_velocities,
            n,
            "joint",
            "rad/s",
            "joint speeds in joint order".into(),
        ),
        component(
            "extremities",
            l.extremities,
            3 * sites,
            "base",
            "m",
            format!(
                "x, y, z of each extremity ({}) relative to the base frame's origin, by forward \
                 kinematics of `kinematics` from the joint angles",
                site_names.join(", ")
            ),
        ),
    ];
    if let Some(start) = l.pd_targets {
        observation.push(component(
            getup_deploy::description::PD_TARGETS,
            start,
            n,
            "joint",
            "rad",
            "the PD targets the joints track at this instant, in joint order: the action \
             filter's output (before any balance reflex), not passed through the state filter"
                .into(),
        ));
    }
    let filter = |order, cutoff_hz| Filter {
        kind: "butterworth low-pass (bilinear transform, pre-warped: -3 dB at the cut-off)".into(),
        order,
        cutoff_hz,
        rate_hz: task.pd_hz,
        start: "at rest at its first input (its output equals it)".into(),
    };
    Ok(Description {
        // The oldest format that holds it, so older readers still take what they can run.
        format: if any_voltage {
            DRIVE_FORMAT
        } else if l.pd_targets.is_some() {
            PD_TARGETS_FORMAT
        } else {
            PD_TARGETS_FORMAT - 1
        },
        robot: robot.name().to_string(),
        getup_version: env!("CARGO_PKG_VERSION").into(),
        network: Network {
            file: ONNX_FILE.into(),
            input: format!(
                "{}: float32 [batch, {}], the observation (its Table I parts filtered, \
                 pd_targets as they are), unnormalised",
                getup_deploy::onnx::INPUT,
                l.len
            ),
            output: format!(
                "{}: float32 [batch, {n}], the deterministic action tanh(mean) in (-1, 1)",
                getup_deploy::onnx::OUTPUT
            ),
            normalisation: "inside the graph: clip((x - obs_mean) * obs_inv_std, -clip, clip) \
                            with the constants obs_mean, obs_inv_std, clip_min, clip_max"
                .into(),
        },
        policy_hz: task.policy_hz,
        pd_hz: task.pd_hz,
        joints,
        observation,
        state_filter: filter(task.state_filter_order, task.state_filter_hz),
        action_filter: filter(task.action_filter_order, task.action_filter_hz),
        action_map: "per joint, -1 -> target_at_minus_one, 0 -> target_at_zero, +1 -> \
                     target_at_plus_one, linear on each side of 0 (with center_slope s: \
                     target_at_zero + s a + (d - s) a^3 on each side, d the side's span); the \
                     policy's targets then pass the action filter at the PD rate"
            .into(),
        pd_law: "tau = kp (target - q) - kd qdot at pd_hz, then limited by the motor".into(),
        motor_model: match task.motor_model {
            getup_sim::MotorModel::TorqueSpeed => {
                "torque-speed: a torque in the direction the joint turns (driving) is at most \
                 torque_limit up to full_torque_speed, falling linearly to 0 at velocity_limit \
                 (the no-load speed), the same for either direction of turning; a torque \
                 against the motion (braking) is at most torque_limit at any speed"
            }
            getup_sim::MotorModel::Clip => "clip: |tau| <= torque_limit at any speed",
            getup_sim::MotorModel::DcBrake => {
                "dc-brake: the torque-speed line carried past velocity_limit into braking: \
                 with w = |qdot|, w0 = full_torque_speed, w1 = velocity_limit, the torque in the \
                 direction of turning lies in [-torque_limit, torque_limit x s] with s = 1 up to \
                 w0, else (w1 - w) / (w1 - w0) clamped to [-1, 1] (negative past w1: it brakes)"
            }
        }
        .to_string()
            + if any_voltage {
                "; joints with drive = voltage: clip(tau, +/-torque_limit) - torque_limit / \
                 velocity_limit x qdot (the PWM duty's torque less the back-EMF), within \
                 +/-torque_limit"
            } else {
                ""
            },
        kinematics: kin,
        balance,
        notes: vec![
            "the policy step: the observation after the last PD period's state filter update \
             goes to the network; its targets hold for the next pd_hz / policy_hz PD periods"
                .into(),
            format!(
                "trained in MuJoCo with the `{}` motor model{}",
                match task.motor_model {
                    getup_sim::MotorModel::TorqueSpeed => "torque-speed",
                    getup_sim::MotorModel::Clip => "clip",
                    getup_sim::MotorModel::DcBrake => "dc-brake",
                },
                if task.randomize == Default::default() {
                    ", no domain randomisation"
                } else {
                    " and domain randomisation"
                }
            ),
        ],
    })
}

/// Writes `out/policy.onnx` and `out/policy.yaml` for the policy folder `policy`.
pub fn export(policy: &Path, out: &Path) -> Result<()> {
    // The policy's own task settings (not eval's, which switch randomisation off) and robot.
    let info = crate::eval::policy_info(policy)?;
    let robot = crate::load_robot(&info.robot_source)?;
    let desc = description(&robot, &info.task)?;
    let n = desc.joints.len();
    let policy =
        Policy::load(&info.path, Some((desc.observation_size(), n))).map_err(anyhow::Error::msg)?;
    let net = actor_network(&policy);
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let doc = format!(
        "getup policy for {}: observation -> action; see {YAML_FILE}",
        robot.name()
    );
    crate::run_config::write_file_atomically(
        &out.join(ONNX_FILE),
        &net.to_onnx(env!("CARGO_PKG_VERSION"), &doc),
    )?;
    crate::run_config::write_file_atomically(&out.join(YAML_FILE), desc.to_yaml().as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hinge_with_a_ref_is_refused_by_name() {
        let a1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/a1");
        let dir = std::env::temp_dir().join(format!("getup-export-ref-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::copy(a1.join("robot.toml"), dir.join("robot.toml")).unwrap();
        let model = std::fs::read_to_string(a1.join("a1.xml")).unwrap();
        let with_ref = model.replace(
            r#"<joint name="FR_hip_joint" class="abduction"/>"#,
            r#"<joint name="FR_hip_joint" class="abduction" ref="0.1"/>"#,
        );
        assert_ne!(model, with_ref);
        std::fs::write(dir.join("a1.xml"), &model).unwrap();
        assert!(kinematics(&Robot::load(&dir).unwrap()).is_ok());
        std::fs::write(dir.join("a1.xml"), with_ref).unwrap();
        let err = kinematics(&Robot::load(&dir).unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("FR_hip_joint") && err.contains("ref=\"0.1\""),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
