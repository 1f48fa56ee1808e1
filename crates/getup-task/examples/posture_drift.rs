//! How far policies' deterministic actions at a settled key posture are from holding it:
//! `cargo run --release -p getup-task --example posture_drift -- <robot> <posture> <policy dir>...`
//! (run from the repository root). Used to show a humanoid's standing action drifting at the
//! first actor updates (docs/humanoids.md, run 7).
use getup_rl::{Env, Policy};
use getup_sim::Robot;
use getup_task::protocol::{TrainedTask, eval_task};
use getup_task::{FallRecovery, InitMode, TaskConfig};
use std::sync::Arc;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: posture_drift <robot> <posture> <policy dir>...";
    assert!(args.len() >= 4, "{usage}");
    let r = Arc::new(Robot::load(&std::path::Path::new("robots").join(&args[1])).unwrap());
    let init = InitMode::Posture(args[2].clone());
    for dir in &args[3..] {
        let mut p = Policy::load(std::path::Path::new(dir), None).unwrap();
        // The posture settled as this policy was trained (its action map, filters, rates),
        // exactly, not jittered as evaluation starts are.
        let trained = TrainedTask::from_header(&p.meta.task).unwrap();
        let task = TaskConfig {
            ksi_joint_jitter: trained.task.ksi_joint_jitter,
            ..eval_task(&trained.task, &init)
        };
        let mut e = FallRecovery::new(r.clone(), task, init.clone()).unwrap();
        let mut obs = vec![0.0f32; e.obs_dim()];
        e.reset(0, &mut obs);
        let hold = e.hold_action();
        let a = p.act(&obs);
        let d: Vec<f32> = a.iter().zip(&hold).map(|(x, y)| x - y).collect();
        let max = d.iter().fold(0.0f32, |m, x| m.max(x.abs()));
        let rms = (d.iter().map(|x| x * x).sum::<f32>() / d.len() as f32).sqrt();
        println!("{dir}: max |a - hold| {max:.4}, rms {rms:.4}");
    }
}
