//! The doors out: `getup export` writes an ONNX graph and a description that reproduce getup's
//! own policy; getup-deploy's `Controller`, reading only sensors, stands the robot up as getup
//! does; its forward kinematics is MuJoCo's.

mod common;
use common::getup_ok;
use getup_deploy::{Controller, Description, OnnxPolicy, Sensors};
use getup_rl::{Env, Policy};
use getup_sim::{Robot, World};
use getup_task::{FallRecovery, InitMode, TaskConfig};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;

const POLICY: &str = "results/a1-motor/policy";

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `getup export` of the committed A1 policy into a scratch folder.
fn exported(name: &str) -> PathBuf {
    let out = std::env::temp_dir().join(format!("getup-deploy-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&out).ok();
    getup_ok(&["export", "--policy", POLICY, "--out", out.to_str().unwrap()]);
    out
}

fn a1() -> Arc<Robot> {
    Arc::new(Robot::load(&repo().join("robots/a1")).unwrap())
}

/// The policy's own task, with random falls settled first (as `getup eval` starts them).
fn policy_task() -> TaskConfig {
    let meta = getup_rl::checkpoint::read_meta(&repo().join(POLICY)).unwrap();
    let trained = getup_task::protocol::TrainedTask::from_header(&meta.task).unwrap();
    getup_task::protocol::eval_task(&trained.task, &getup_task::InitMode::Rsi)
}

fn load_policy() -> Policy {
    Policy::load(&repo().join(POLICY), None).unwrap()
}

/// Observations of a real rollout: getup's policy from seeded random falls.
fn recorded_observations(falls: u64, steps: usize) -> Vec<Vec<f32>> {
    let mut policy = load_policy();
    let mut env = FallRecovery::new(a1(), policy_task(), InitMode::Rsi).unwrap();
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
    let out = exported("onnx");
    let desc = Description::load(&out.join("policy.yaml")).unwrap();
    assert_eq!(desc.robot, "a1");
    assert_eq!(desc.joints.len(), 12);
    assert_eq!(desc.observation_size(), 45);
    let onnx = OnnxPolicy::load(&out.join(&desc.network.file)).unwrap();
    let mut policy = load_policy();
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
        }
    }

    fn sensors(&self) -> Sensors<'_> {
        Sensors {
            base_orientation: self.orientation,
            gyro: self.gyro,
            base_linear_velocity: self.velocity,
            joint_positions: &self.q,
            joint_velocities: &self.dq,
        }
    }
}

#[test]
fn forward_kinematics_matches_mujocos_sites_in_rollouts() {
    let out = exported("fk");
    let desc = Description::load(&out.join("policy.yaml")).unwrap();
    let mut policy = load_policy();
    let mut env = FallRecovery::new(a1(), policy_task(), InitMode::Rsi).unwrap();
    let mut obs = vec![0.0f32; env.obs_dim()];
    let mut fk = vec![0.0; 3 * desc.kinematics.extremities.len()];
    let mut worst: f64 = 0.0;
    for seed in 0..3 {
        env.reset(seed, &mut obs);
        for _ in 0..40 {
            let a = policy.act(&obs);
            env.step(&a, &mut obs);
            // After a step MuJoCo's positions of bodies and sites are those of the state
            // before it (mj_step computes them, then integrates): recomputed for this state.
            env.world_mut().data_mut().forward();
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

/// One seeded fall, ended standing or not: getup's own path (`FallRecovery::step`) or the
/// robot's (MuJoCo driven by `Controller` from sensor readings alone).
fn stands(seed: u64, through_controller: Option<&Path>) -> bool {
    let mut env = FallRecovery::new(a1(), policy_task(), InitMode::Rsi).unwrap();
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.reset(seed, &mut obs);
    let steps = env.config().episode_steps();
    let Some(dir) = through_controller else {
        let mut policy = load_policy();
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
    c.reset(&Reading::of(w).sensors(), Some(&hold));
    for _ in 0..steps * substeps {
        let targets = c.step(&Reading::of(w).sensors()).to_vec();
        w.pd_step(&targets);
    }
    w.refresh_contacts();
    env.status().success
}

#[test]
fn a1_driven_by_the_controller_alone_stands_from_the_falls_getup_stands_from() {
    let out = exported("sim2sim");
    let seeds: Vec<u64> = (0..60).map(|i| 1_000_000_000 + i).collect();
    let results: Vec<(bool, bool)> = seeds
        .par_iter()
        .map(|&s| (stands(s, None), stands(s, Some(&out))))
        .collect();
    let getup = results.iter().filter(|r| r.0).count();
    let controller = results.iter().filter(|r| r.1).count();
    let different = results.iter().filter(|r| r.0 != r.1).count();
    eprintln!("getup {getup}/60, controller {controller}/60, {different} different");
    assert!(getup >= 54, "getup's own path stood from {getup}/60");
    assert!(different <= 1, "{different} of 60 falls ended differently");
}
