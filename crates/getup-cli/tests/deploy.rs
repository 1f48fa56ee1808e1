//! The doors out: `getup export` writes an ONNX graph and a description that reproduce getup's
//! own policy; getup-deploy's `Controller`, reading only sensors, stands the robot up as getup
//! does (the A1; Sigmaban with its balance reflex, which the controller runs); its forward
//! kinematics and centre of mass are MuJoCo's.

mod common;
use common::getup_ok;
use getup_deploy::{Controller, Description, OnnxPolicy, Sensors};
use getup_rl::{Env, Policy};
use getup_sim::{Robot, World};
use getup_task::{FallRecovery, InitMode, TaskConfig};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A committed policy and its robot.
struct Subject {
    policy: &'static str,
    robot: &'static str,
}

const A1: Subject = Subject {
    policy: "results/a1-motor/policy",
    robot: "robots/a1",
};

/// A humanoid over the balance reflex.
const SIGMABAN: Subject = Subject {
    policy: "results/sigmaban/policy",
    robot: "robots/sigmaban",
};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `getup export` of a committed policy into a scratch folder.
fn exported(subject: &Subject, name: &str) -> PathBuf {
    let out = std::env::temp_dir().join(format!("getup-deploy-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&out).ok();
    getup_ok(&[
        "export",
        "--policy",
        subject.policy,
        "--out",
        out.to_str().unwrap(),
    ]);
    out
}

fn robot(subject: &Subject) -> Arc<Robot> {
    Arc::new(Robot::load(&repo().join(subject.robot)).unwrap())
}

/// The policy's own task, with random falls settled first (as `getup eval` starts them).
fn policy_task(subject: &Subject) -> TaskConfig {
    let meta = getup_rl::checkpoint::read_meta(&repo().join(subject.policy)).unwrap();
    let trained = getup_task::protocol::TrainedTask::from_header(&meta.task).unwrap();
    getup_task::protocol::eval_task(&trained.task, &getup_task::InitMode::Rsi)
}

fn load_policy(subject: &Subject) -> Policy {
    Policy::load(&repo().join(subject.policy), None).unwrap()
}

fn env_of(subject: &Subject) -> FallRecovery {
    FallRecovery::new(robot(subject), policy_task(subject), InitMode::Rsi).unwrap()
}

/// Observations of a real rollout: getup's policy from seeded random falls.
fn recorded_observations(falls: u64, steps: usize) -> Vec<Vec<f32>> {
    let mut policy = load_policy(&A1);
    let mut env = env_of(&A1);
    let mut obs = vec![0.0f32; env.obs_dim()];
    let mut recorded = Vec::new();
    for seed in 0..falls {
        env.reset(seed, &mut obs);
        for _ in 0..steps {
            recorded.push(obs.clone());
            let a = policy.act(&obs);
            env.step(&a, &mut obs);
        }
    }
    recorded
}

#[test]
fn the_onnx_graph_gives_getups_actions_in_tract_and_onnxruntime() {
    let out = exported(&A1, "onnx");
    let desc = Description::load(&out.join("policy.yaml")).unwrap();
    assert_eq!(desc.robot, "a1");
    assert!(desc.balance.is_none(), "the A1 has no balance reflex");
    assert_eq!(desc.joints.len(), 12);
    assert_eq!(desc.observation_size(), 45);
    let onnx = OnnxPolicy::load(&out.join(&desc.network.file)).unwrap();
    let mut policy = load_policy(&A1);
    let observations = recorded_observations(3, 60);
    let mut worst: f32 = 0.0;
    for o in &observations {
        let ours = policy.act(o);
        let theirs = onnx.act(o);
        for (a, b) in ours.iter().zip(&theirs) {
            worst = worst.max((a - b).abs());
        }
    }
    eprintln!(
        "tract: largest difference from getup {worst:e} over {} observations",
        observations.len()
    );
    assert!(worst < 1e-5, "tract differs from getup by {worst}");

    // onnxruntime, where Python has it (CI installs it: there it must run).
    let has_ort = std::process::Command::new("python3")
        .args(["-c", "import onnxruntime, numpy"])
        .status()
        .is_ok_and(|s| s.success());
    if !has_ort {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have onnxruntime (pip install onnxruntime numpy)"
        );
        eprintln!("onnxruntime not installed: its comparison skipped");
        return;
    }
    let obs_file = out.join("observations.json");
    std::fs::write(&obs_file, serde_json::to_string(&observations).unwrap()).unwrap();
    let script = r#"
import json, sys
import numpy as np, onnxruntime as ort
s = ort.InferenceSession(sys.argv[1], providers=["CPUExecutionProvider"])
x = np.array(json.load(open(sys.argv[2])), dtype=np.float32)
y = s.run(["action"], {"observation": x})[0]
json.dump(y.tolist(), sys.stdout)
"#;
    let run = std::process::Command::new("python3")
        .args(["-c", script])
        .arg(out.join("policy.onnx"))
        .arg(&obs_file)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "onnxruntime: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let actions: Vec<Vec<f32>> = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(actions.len(), observations.len());
    let mut worst: f32 = 0.0;
    for (o, theirs) in observations.iter().zip(&actions) {
        for (a, b) in policy.act(o).iter().zip(theirs) {
            worst = worst.max((a - b).abs());
        }
    }
    eprintln!("onnxruntime: largest difference from getup {worst:e}");
    assert!(worst < 1e-5, "onnxruntime differs from getup by {worst}");
}

/// The sensors a robot would read, from MuJoCo's state.
struct Reading {
    q: Vec<f64>,
    dq: Vec<f64>,
    orientation: [f64; 4],
    gyro: [f64; 3],
    velocity: [f64; 3],
    feet_alone: bool,
}

impl Reading {
    fn of(w: &World) -> Reading {
        let n = w.robot.dof();
        let (mut q, mut dq) = (vec![0.0; n], vec![0.0; n]);
        w.joint_positions(&mut q);
        w.joint_velocities(&mut dq);
        let b = w.robot.base_qpos + 3;
        let qpos = w.data().qpos();
        Reading {
            q,
            dq,
            orientation: [qpos[b], qpos[b + 1], qpos[b + 2], qpos[b + 3]],
            gyro: w.base_angular_velocity_body(),
            velocity: w.base_linear_velocity_world(),
            feet_alone: w.feet_alone_on_ground(),
        }
    }

    fn sensors(&self) -> Sensors<'_> {
        Sensors {
            base_orientation: self.orientation,
            gyro: self.gyro,
            base_linear_velocity: self.velocity,
            joint_positions: &self.q,
            joint_velocities: &self.dq,
            feet_alone_on_ground: self.feet_alone,
        }
    }
}

#[test]
fn forward_kinematics_matches_mujocos_sites_in_rollouts() {
    let out = exported(&A1, "fk");
    let desc = Description::load(&out.join("policy.yaml")).unwrap();
    let mut policy = load_policy(&A1);
    let mut env = env_of(&A1);
    let mut obs = vec![0.0f32; env.obs_dim()];
    let mut fk = vec![0.0; 3 * desc.kinematics.extremities.len()];
    let mut worst: f64 = 0.0;
    for seed in 0..3 {
        env.reset(seed, &mut obs);
        for _ in 0..40 {
            let a = policy.act(&obs);
            // Read right after the step: getup's world leaves MuJoCo's bodies and sites at the
            // state the step reached (getup-sim's `pd_step`), as the joint angles are.
            env.step(&a, &mut obs);
            let w = env.world();
            desc.kinematics.extremities(&Reading::of(w).q, &mut fk);
            let xmat = w.base_xmat();
            let base = w.base_position();
            for (k, &site) in w.robot.extremity_sites.iter().enumerate() {
                let p = w.site_position(site);
                let d = [p[0] - base[0], p[1] - base[1], p[2] - base[2]];
                // R^T d: MuJoCo's site relative to the base, in the base frame.
                let local = [
                    xmat[0] * d[0] + xmat[3] * d[1] + xmat[6] * d[2],
                    xmat[1] * d[0] + xmat[4] * d[1] + xmat[7] * d[2],
                    xmat[2] * d[0] + xmat[5] * d[1] + xmat[8] * d[2],
                ];
                for i in 0..3 {
                    worst = worst.max((fk[3 * k + i] - local[i]).abs());
                }
            }
        }
    }
    eprintln!("forward kinematics: largest difference from MuJoCo {worst:e} m");
    assert!(worst < 1e-6, "forward kinematics off MuJoCo by {worst} m");
}

/// The exported reflex is the spec's, and the controller's input to it (the centre of mass
/// over the feet and its velocity, from sensor readings) is MuJoCo's, while Sigmaban's policy
/// stands up from seeded falls.
#[test]
fn the_balance_reflexs_input_from_sensors_matches_mujoco_on_sigmaban() {
    let out = exported(&SIGMABAN, "balance");
    let desc = Description::load(&out.join("policy.yaml")).unwrap();
    let balance = desc
        .balance
        .as_ref()
        .expect("Sigmaban's policy has a balance reflex");
    let spec = robot(&SIGMABAN).spec.balance.clone().unwrap();
    assert_eq!(balance.max_correction, spec.max_correction);
    assert_eq!(balance.joints.len(), spec.joints.len());
    for (j, s) in balance.joints.iter().zip(&spec.joints) {
        assert_eq!(desc.joints[j.joint].name, s.name);
        assert_eq!([j.forward, j.forward_rate], [s.forward, s.forward_rate]);
        assert_eq!([j.left, j.left_rate], [s.left, s.left_rate]);
    }
    let mass = robot(&SIGMABAN).spec.reference_mass;
    assert!(
        (desc.kinematics.mass() - mass).abs() < 0.05 * mass,
        "the exported links weigh {} kg",
        desc.kinematics.mass()
    );
    let mut c = Controller::load(&out).unwrap();
    let mut policy = load_policy(&SIGMABAN);
    let mut env = env_of(&SIGMABAN);
    let mut obs = vec![0.0f32; env.obs_dim()];
    let (mut compared, mut worst) = (0, [0.0f64; 2]);
    for seed in 0..3 {
        env.reset(seed, &mut obs);
        let hold = env.pd_targets().to_vec();
        c.reset(&Reading::of(env.world()).sensors(), Some(&hold));
        for _ in 0..env.config().episode_steps() / 2 {
            let a = policy.act(&obs);
            env.step(&a, &mut obs);
            let w = env.world_mut();
            let reading = Reading::of(w);
            c.step(&reading.sensors());
            let theirs = w.com_over_feet();
            assert_eq!(
                c.balance_input().is_some(),
                theirs.is_some(),
                "the reflex acts in one and not the other"
            );
            if let (Some(ours), Some((offset, velocity))) = (c.balance_input(), theirs) {
                compared += 1;
                for k in 0..2 {
                    worst[0] = worst[0].max((ours.offset[k] - offset[k]).abs());
                    worst[1] = worst[1].max((ours.velocity[k] - velocity[k]).abs());
                }
            }
        }
    }
    eprintln!(
        "balance input at {compared} standing steps: largest difference from MuJoCo {:e} m, \
         {:e} m/s",
        worst[0], worst[1]
    );
    assert!(compared > 100, "stood at only {compared} policy steps");
    assert!(
        worst[0] < 1e-6,
        "centre of mass off MuJoCo by {} m",
        worst[0]
    );
    assert!(
        worst[1] < 1e-5,
        "its velocity off MuJoCo by {} m/s",
        worst[1]
    );
}

/// One seeded fall, ended standing or not: getup's own path (`FallRecovery::step`) or the
/// robot's (MuJoCo driven by `Controller` from sensor readings alone; a balance reflex runs in
/// the controller, not in MuJoCo's PD loop).
fn stands(subject: &Subject, seed: u64, through_controller: Option<&Path>) -> bool {
    let mut env = env_of(subject);
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.reset(seed, &mut obs);
    let steps = env.config().episode_steps();
    let Some(dir) = through_controller else {
        let mut policy = load_policy(subject);
        let mut last = Default::default();
        for _ in 0..steps {
            let a = policy.act(&obs);
            last = env.step(&a, &mut obs);
        }
        return last.success;
    };
    let mut c = Controller::load(dir).unwrap();
    let hold = env.pd_targets().to_vec();
    let substeps = env.config().substeps();
    let w = env.world_mut();
    w.set_balance_reflex(false);
    c.reset(&Reading::of(w).sensors(), Some(&hold));
    for _ in 0..steps * substeps {
        let targets = c.step(&Reading::of(w).sensors()).to_vec();
        w.pd_step(&targets);
    }
    w.refresh_contacts();
    env.status().success
}

/// Falls that getup's own path and the controller's both run: how many each stood up from
/// and how many ended differently.
fn sim_to_sim(subject: &Subject, name: &str, falls: u64) -> (usize, usize, usize) {
    let out = exported(subject, name);
    let seeds: Vec<u64> = (0..falls).map(|i| 1_000_000_000 + i).collect();
    let results: Vec<(bool, bool)> = seeds
        .par_iter()
        .map(|&s| (stands(subject, s, None), stands(subject, s, Some(&out))))
        .collect();
    let getup = results.iter().filter(|r| r.0).count();
    let controller = results.iter().filter(|r| r.1).count();
    let different = results.iter().filter(|r| r.0 != r.1).count();
    eprintln!(
        "{}: getup {getup}/{falls}, controller {controller}/{falls}, {different} different",
        subject.robot
    );
    (getup, controller, different)
}

#[test]
fn a1_driven_by_the_controller_alone_stands_from_the_falls_getup_stands_from() {
    let (getup, _, different) = sim_to_sim(&A1, "sim2sim", 60);
    assert!(getup >= 54, "getup's own path stood from {getup}/60");
    assert!(different <= 1, "{different} of 60 falls ended differently");
}

#[test]
fn sigmaban_driven_by_the_controller_and_its_reflex_stands_as_in_getup() {
    let (getup, _, different) = sim_to_sim(&SIGMABAN, "sim2sim-sigmaban", 12);
    assert!(getup >= 11, "getup's own path stood from {getup}/12");
    assert!(different <= 1, "{different} of 12 falls ended differently");
}

/// A policy.yaml of format 1 (no masses, no reflex, no drives) still reads; a reflex that names
/// a missing foot, or comes without the masses it needs, a drive or a filter the controller
/// would misread, is refused by its field and file.
#[test]
fn an_older_policy_yaml_reads_and_a_bad_balance_drive_or_filter_is_refused_by_name() {
    let out = exported(&SIGMABAN, "format");
    let path = out.join("policy.yaml");
    let desc = Description::load(&path).unwrap();
    // Sigmaban's servos are voltage-driven, announced by format 4 (readers from before the
    // field refuse it: the format tells them the file is newer than they are).
    assert!(
        desc.joints
            .iter()
            .all(|j| j.drive.as_deref() == Some("voltage"))
    );
    assert_eq!(desc.format, getup_deploy::description::DRIVE_FORMAT);
    let mut old = serde_json::to_value(&desc).unwrap();
    old["format"] = 1.into();
    old.as_object_mut().unwrap().remove("balance");
    for joint in old["joints"].as_array_mut().unwrap() {
        joint.as_object_mut().unwrap().remove("drive");
    }
    let kin = old["kinematics"].as_object_mut().unwrap();
    kin.remove("base_mass");
    kin.remove("base_center_of_mass");
    for link in kin["links"].as_array_mut().unwrap() {
        let link = link.as_object_mut().unwrap();
        link.remove("mass");
        link.remove("center_of_mass");
    }
    // JSON is YAML.
    let older = out.join("older.yaml");
    std::fs::write(&older, old.to_string()).unwrap();
    let read = Description::load(&older).unwrap();
    assert!(read.balance.is_none());
    assert_eq!(read.kinematics.mass(), 0.0);
    assert_eq!(read.kinematics.links.len(), desc.kinematics.links.len());

    let refused = |d: &Description| {
        let bad = out.join("bad.yaml");
        std::fs::write(&bad, d.to_yaml()).unwrap();
        let e = Description::load(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.yaml"), "{e}");
        e
    };
    let mut no_foot = desc.clone();
    no_foot.balance.as_mut().unwrap().feet = vec![999];
    let e = refused(&no_foot);
    assert!(e.contains("balance.feet"), "{e}");
    let mut massless = desc.clone();
    massless.kinematics.base_mass = 0.0;
    massless
        .kinematics
        .links
        .iter_mut()
        .for_each(|l| l.mass = 0.0);
    let e = refused(&massless);
    assert!(e.contains("balance") && e.contains("masses"), "{e}");
    let mut negative = desc.clone();
    negative.balance.as_mut().unwrap().max_correction = -0.1;
    assert!(refused(&negative).contains("balance.max_correction"));
    let mut older_with_reflex = desc.clone();
    older_with_reflex.format = 1;
    older_with_reflex
        .joints
        .iter_mut()
        .for_each(|j| j.drive = None);
    assert!(refused(&older_with_reflex).contains("format-1"));

    let mut pwm = desc.clone();
    pwm.joints[3].drive = Some("pwm".into());
    let e = refused(&pwm);
    assert!(
        e.contains("joints[3]") && e.contains(".drive: `pwm`"),
        "{e}"
    );
    // getup wrote drives into format-3 files before format 4 announced them: they still read.
    let mut older_with_drive = desc.clone();
    older_with_drive.format = 3;
    let earlier = out.join("earlier.yaml");
    std::fs::write(&earlier, older_with_drive.to_yaml()).unwrap();
    assert!(Description::load(&earlier).is_ok());
    let mut third_order = desc.clone();
    third_order.state_filter.order = 3;
    assert!(refused(&third_order).contains("state_filter.order: 3"));
    let mut slow = desc.clone();
    slow.action_filter.rate_hz = desc.policy_hz;
    assert!(refused(&slow).contains("action_filter.rate_hz"));
    let mut aliased = desc.clone();
    aliased.state_filter.cutoff_hz = desc.pd_hz;
    assert!(refused(&aliased).contains("state_filter.cutoff_hz"));
}

/// A policy trained with `[task] observe_pd_targets` exports the `pd_targets` component, and
/// the controller, reading sensors alone, fills it as getup's environment does at every policy
/// step of seeded falls (the MuJoCo world stepped by getup, the controller fed its readings).
#[test]
fn the_observed_pd_targets_reach_the_controller_as_getup_observes_them() {
    let config = common::tiny_a1_config(5)
        .replace("init = \"ksi\"", "init = \"rsi\"")
        .replace("[task]\n", "[task]\nobserve_pd_targets = true\n");
    assert!(config.contains("observe_pd_targets") && config.contains("rsi"));
    let (run, cfg) = common::scratch_run("deploy-pd-targets", &config);
    let r = run.to_str().unwrap();
    getup_ok(&[
        "train",
        "--out",
        r,
        "--config",
        cfg.to_str().unwrap(),
        "--episodes",
        "1",
    ]);
    let out = run.with_extension("export");
    std::fs::remove_dir_all(&out).ok();
    let policy = run.join("policy");
    getup_ok(&[
        "export",
        "--policy",
        policy.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let desc = Description::load(&out.join("policy.yaml")).unwrap();
    let component = desc
        .component(getup_deploy::description::PD_TARGETS)
        .expect("the exported observation has the PD targets");
    assert_eq!((component.start, component.size), (45, 12));
    assert_eq!(desc.observation_size(), 57);
    assert_eq!(desc.format, getup_deploy::description::PD_TARGETS_FORMAT);

    let meta = getup_rl::checkpoint::read_meta(&policy).unwrap();
    let trained = getup_task::protocol::TrainedTask::from_header(&meta.task).unwrap();
    assert!(trained.task.observe_pd_targets);
    let task = getup_task::protocol::eval_task(&trained.task, &InitMode::Rsi);
    let mut env = FallRecovery::new(robot(&A1), task, InitMode::Rsi).unwrap();
    let mut c = Controller::load(&out).unwrap();
    let mut obs = vec![0.0f32; env.obs_dim()];
    let (mut compared, mut worst) = (0, 0.0f32);
    for seed in 0..2 {
        env.reset(seed, &mut obs);
        let hold = env.pd_targets().to_vec();
        c.reset(&Reading::of(env.world()).sensors(), Some(&hold));
        // The first PD period: the controller acts on the reset's reading.
        c.step(&Reading::of(env.world()).sensors());
        for _ in 0..40 {
            assert_eq!(
                c.observation()[45..],
                obs[45..],
                "the controller's PD targets differ from getup's"
            );
            // Every component, the state filter's included: the world's bodies and sites are
            // read at the same instant as its joints, as the controller's sensors are.
            for (a, b) in c.observation().iter().zip(&obs) {
                worst = worst.max((a - b).abs());
            }
            compared += 1;
            let action = c.action().to_vec();
            env.step_with(&action, &mut obs, |w| {
                c.step(&Reading::of(w).sensors());
            });
        }
    }
    assert_eq!(compared, 80);
    assert!(worst < 1e-5, "the observations differ by {worst}");

    // A description the controller would misread is refused, by its field.
    let refused = |d: &Description| {
        let bad = out.join("bad.yaml");
        std::fs::write(&bad, d.to_yaml()).unwrap();
        Description::load(&bad).unwrap_err().to_string()
    };
    let mut older = desc.clone();
    older.format = 2;
    assert!(refused(&older).contains("came in format 3"));
    let mut renamed = desc.clone();
    renamed.observation.last_mut().unwrap().name = "last_action".into();
    assert!(refused(&renamed).contains("unknown component `last_action`"));
    let mut first = desc.clone();
    let targets = first.observation.pop().unwrap();
    first.observation.insert(0, targets);
    let mut at = 0;
    for c in &mut first.observation {
        c.start = at;
        at += c.size;
    }
    assert!(refused(&first).contains("must be the last component"));
    for p in [&run, &out] {
        std::fs::remove_dir_all(p).ok();
    }
    std::fs::remove_file(&cfg).ok();
}
