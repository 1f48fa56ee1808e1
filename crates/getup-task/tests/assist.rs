//! The assist force: it lifts an upright robot when it carries more than its weight, not a
//! lying one, and a new environment (every evaluation's) has none.

use getup_rl::Env;
use getup_sim::Robot;
use getup_task::assist::Assist;
use getup_task::{FallRecovery, InitMode, TaskConfig};
use std::path::Path;
use std::sync::Arc;

fn sigmaban(posture: &str) -> FallRecovery {
    let robot =
        Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/sigmaban")).unwrap();
    let cfg = TaskConfig {
        assist: Assist {
            start: 0.6,
            ..Assist::default()
        },
        ..TaskConfig::default()
    };
    FallRecovery::new(Arc::new(robot), cfg, InitMode::Posture(posture.into())).unwrap()
}

/// The base's height change over one second of holding the start's posture.
fn rise(e: &mut FallRecovery, level: f64) -> f64 {
    let mut obs = vec![0.0f32; e.obs_dim()];
    e.reset(0, &mut obs);
    e.set_assist_level(level);
    let z0 = e.world().base_position()[2];
    let a = e.hold_action();
    for _ in 0..25 {
        e.step(&a, &mut obs);
    }
    e.world().base_position()[2] - z0
}

#[test]
fn more_than_the_weight_lifts_an_upright_robot_and_not_a_lying_one() {
    let mut standing = sigmaban("standing");
    assert_eq!(
        standing.assist_level(),
        0.0,
        "a new environment has no assist"
    );
    let held = rise(&mut standing, 0.0);
    assert!(held.abs() < 0.02, "standing still moved {held} m");
    // 1.5 x the weight: a net 0.5 g upward, about 2.5 m in 1 s if nothing held it down.
    let lifted = rise(&mut standing, 1.5);
    assert!(lifted > 0.5, "lifted only {lifted} m");
    let mut supine = sigmaban("supine");
    let lying = rise(&mut supine, 1.5);
    assert!(lying.abs() < 0.05, "a lying robot moved {lying} m");
}
