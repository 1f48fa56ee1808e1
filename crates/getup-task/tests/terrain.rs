//! The robot on uneven ground (IV.E.1): spawned above the local ground, resting on it.

use getup_rl::Env;
use getup_sim::{Robot, Terrain};
use getup_task::{FallRecovery, InitMode, TaskConfig};
use std::path::Path;
use std::sync::Arc;

fn a1_on(terrain: &Terrain) -> Arc<Robot> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/a1");
    Arc::new(Robot::load_on(&dir, Some(terrain)).unwrap())
}

/// Base height after a start from `init` has rested for 1 s, and whether anything touches.
fn rest(robot: &Arc<Robot>, init: InitMode, seed: u64) -> (f64, f64, bool) {
    let mut e = FallRecovery::new(robot.clone(), TaskConfig::default(), init).unwrap();
    let mut obs = vec![0.0f32; e.obs_dim()];
    e.reset(seed, &mut obs);
    let hold = e.hold_action();
    for _ in 0..25 {
        assert!(!e.step(&hold, &mut obs).unstable);
    }
    let touching = e.world().ground_contacts().iter().any(|&c| c);
    (
        e.status().base_height,
        e.world_mut().ground_clearance(),
        touching,
    )
}

#[test]
fn starts_rest_on_rugged_ground_without_sinking_or_floating() {
    let relief = 0.05;
    let terrain = Terrain::slopes(relief / 0.1, 0.1, 3.0, 11);
    let rugged = a1_on(&terrain);
    let flat = a1_on(&Terrain::slopes(0.0, 0.1, 3.0, 11));
    for posture in ["supine", "standing"] {
        let init = || InitMode::Posture(posture.into());
        let (h_flat, _, _) = rest(&flat, init(), 0);
        let (h, clearance, touching) = rest(&rugged, init(), 0);
        assert!(
            touching && clearance < 0.005,
            "{posture}: clearance {clearance}"
        );
        // On slopes between 0 and 5 cm the body rests up to the relief higher, never lower.
        assert!(
            h > h_flat - 0.01 && h < h_flat + relief + 0.01,
            "{posture}: {h} on terrain vs {h_flat} flat"
        );
    }
    for seed in 0..3 {
        let (_, clearance, touching) = rest(&rugged, InitMode::Rsi, seed);
        assert!(
            touching && clearance < 0.005,
            "rsi {seed}: clearance {clearance}"
        );
    }
}

#[test]
fn rugged_ground_is_not_flat_for_the_robot() {
    // Standing still on slopes up to 5 cm tilts the trunk more than on flat ground.
    let tilt = |lambda: f64| {
        let robot = a1_on(&Terrain::slopes(lambda, 0.1, 3.0, 3));
        let mut e = FallRecovery::new(
            robot,
            TaskConfig::default(),
            InitMode::Posture("standing".into()),
        )
        .unwrap();
        let mut obs = vec![0.0f32; e.obs_dim()];
        e.reset(0, &mut obs);
        let hold = e.hold_action();
        for _ in 0..25 {
            e.step(&hold, &mut obs);
        }
        let s = e.status();
        s.roll.abs() + s.pitch.abs()
    };
    let flat = tilt(0.0);
    let rugged = tilt(0.5);
    assert!(flat < 0.01, "flat {flat}");
    assert!(rugged > flat + 0.01, "rugged {rugged} vs flat {flat}");
}
