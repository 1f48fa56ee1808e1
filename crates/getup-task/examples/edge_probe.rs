//! How far along an edge of the contact graph policies stand up from: runs each policy from
//! points a share t = 0, 0.1, ..., 1 of the way from one key posture to another (joints jittered
//! as `getup eval` jitters postures) and counts the runs that end standing.
//! `cargo run --release -p getup-task --example edge_probe -- <robot> <from> <to> <runs> <policy dir>...`
//! (run from the repository root). Each policy runs with its own training settings, set up for
//! evaluation as `getup eval` does (`getup_task::protocol`). Used for the edge-blend curriculum
//! on Sigmaban's kneeling -> squatting (docs/humanoids.md, run 11).
use getup_rl::{Env, Policy};

use getup_sim::Robot;
use getup_task::protocol::{TrainedTask, eval_task};
use getup_task::{FallRecovery, InitMode};
use std::sync::Arc;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: edge_probe <robot> <from> <to> <runs> <policy dir>...";
    assert!(args.len() >= 6, "{usage}");
    let robot = Arc::new(Robot::load(&std::path::Path::new("robots").join(&args[1])).unwrap());
    let (from, to) = (&args[2], &args[3]);
    let runs: u64 = args[4].parse().expect(usage);
    let init = InitMode::Posture(from.clone());
    for dir in &args[5..] {
        let mut policy = Policy::load(std::path::Path::new(dir), None).unwrap();
        let trained = TrainedTask::from_header(&policy.meta.task).unwrap();
        let task = eval_task(&trained.task, &init);
        let mut env = FallRecovery::new(robot.clone(), task, init.clone()).unwrap();
        let mut obs = vec![0.0f32; env.obs_dim()];
        let mut cells = Vec::new();
        for k in 0..=10 {
            let t = k as f64 / 10.0;
            let mut stood = 0;
            for seed in 0..runs {
                env.reset_on_edge(from, to, t, seed, &mut obs).unwrap();
                let episode =
                    getup_rl::run_episode(&mut env, &mut obs, |o| policy.act(o), |_, _, _| true);
                stood += episode.succeeded() as usize;
            }
            cells.push(format!("{t:.1}: {stood}/{runs}"));
        }
        println!("{dir} ({from} -> {to}): {}", cells.join("  "));
    }
}
