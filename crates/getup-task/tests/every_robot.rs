//! Every bundled robot (issue 4): it loads, weighs what its reference says, stands under PD,
//! rests in each key posture, and is judged successful only when standing.

use getup_rl::Env;
use getup_sim::{MotorModel, Robot};
use getup_task::{FallRecovery, InitMode, TaskConfig, observation_size};
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn robots_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

/// (name, Table I observation size) of the six robots of the paper.
const PAPER_ROBOTS: [(&str, usize); 6] = [
    ("spotmicro", 45),
    ("jueying_pro", 45),
    ("a1", 45),
    ("b1", 45),
    ("sigmaban", 57),
    ("valkyrie", 67),
];

fn load(name: &str) -> Arc<Robot> {
    Arc::new(Robot::load(&robots_dir().join(name)).unwrap_or_else(|e| panic!("{name}: {e}")))
}

fn env(robot: &Arc<Robot>, posture: &str) -> FallRecovery {
    FallRecovery::new(
        robot.clone(),
        TaskConfig::default(),
        InitMode::Posture(posture.into()),
    )
    .unwrap()
}

fn posture_action(e: &FallRecovery, name: &str) -> Vec<f32> {
    let q = &e.robot().spec.posture(name).unwrap().joints;
    (0..q.len())
        .map(|k| e.target_to_action(k, q[k]) as f32)
        .collect()
}

#[test]
fn all_six_paper_robots_are_bundled_with_table_i_observations() {
    let listed = getup_sim::list_robots();
    for (name, size) in PAPER_ROBOTS {
        assert!(
            listed.iter().any(|n| n == name),
            "{name} missing: {listed:?}"
        );
        let r = load(name);
        assert_eq!(observation_size(&r), size, "{name}");
    }
}

/// `getup check`'s checks (`getup_task::check`): mass within 10 % of the reference, standing held
/// 5 s within 3 % of the nominal height on all feet and nothing else, free of self-collision,
/// every key posture at rest after 1 s, and only standing passing IV.E's test.
#[test]
fn every_bundled_robot_passes_getup_check() {
    for (name, _) in PAPER_ROBOTS {
        let r = load(name);
        let checks = getup_task::check::check_robot(&r);
        // mass, size, standing, and two per posture
        assert_eq!(checks.len(), 3 + 2 * r.spec.postures.len(), "{name}");
        for c in checks {
            assert!(
                c.passed,
                "{name}: {} failed: {} [{}]",
                c.name, c.measured, c.bound
            );
        }
    }
}

#[test]
fn humanoids_have_the_graph_of_issue_4() {
    for name in ["sigmaban", "valkyrie"] {
        let r = load(name);
        for p in [
            "supine",
            "prone",
            "left_side",
            "right_side",
            "sitting",
            "kneeling",
            "squatting",
            "standing",
        ] {
            assert!(r.spec.posture(p).is_some(), "{name}: no posture {p}");
        }
        assert_eq!(r.spec.initial_states.ksi_a, ["standing", "kneeling"]);
        assert!(r.spec.reward.head_height.is_some() && r.spec.reward.torso_pose.is_some());
        assert!(r.spec.reward.left_foot_placement.is_some());
        let total: f64 = r
            .spec
            .reward
            .rbf_terms()
            .iter()
            .map(|t| t.1.weight)
            .sum::<f64>()
            + r.spec
                .reward
                .body_contact
                .as_ref()
                .map_or(0.0, |c| c.weight);
        assert!((total - 1.0).abs() < 1e-4, "{name}: weights sum to {total}");
    }
}

#[test]
fn holding_standing_raises_the_large_quadrupeds_from_prone() {
    // Spotmicro's 3 N m servos cannot push straight up from prone; its policy learns another way.
    for name in ["a1", "b1", "jueying_pro"] {
        let r = load(name);
        let mut e = env(&r, "prone");
        let mut obs = vec![0.0f32; e.obs_dim()];
        e.reset(0, &mut obs);
        let a = posture_action(&e, "standing");
        let mut last = None;
        for _ in 0..250 {
            last = Some(e.step(&a, &mut obs));
        }
        assert!(last.unwrap().success, "{name}: {:?}", e.status());
    }
}

/// Steps from the episode's start with PD targets moved linearly from posture `from` to posture
/// `to` over `seconds`, then held; true when the last of 10 s succeeds.
fn ramp_succeeds(
    robot: &Arc<Robot>,
    from: &str,
    to: &str,
    seconds: f64,
    motor: MotorModel,
) -> bool {
    let cfg = TaskConfig {
        motor_model: motor,
        ..TaskConfig::default()
    };
    let mut e = FallRecovery::new(robot.clone(), cfg, InitMode::Posture(from.into())).unwrap();
    let mut obs = vec![0.0f32; e.obs_dim()];
    e.reset(0, &mut obs);
    let (a, b) = (posture_action(&e, from), posture_action(&e, to));
    let ramp = ((seconds * e.config().policy_hz) as usize).max(1);
    let mut last = None;
    for t in 0..e.config().episode_steps() {
        let f = (t as f32 / ramp as f32).min(1.0);
        let act: Vec<f32> = a.iter().zip(&b).map(|(x, y)| x + f * (y - x)).collect();
        last = Some(e.step(&act, &mut obs));
    }
    last.is_some_and(|s| s.success)
}

#[test]
fn humanoids_rise_from_squatting_when_the_targets_move_slowly_and_fall_when_they_jump() {
    // The top of the graph is within the robots' strength and balance: what a policy must
    // learn is the timing. With plain torque clipping a jump of the targets throws both over
    // backwards; their motors' torque-speed lines slow the jump down.
    for name in ["sigmaban", "valkyrie"] {
        let r = load(name);
        for motor in [MotorModel::TorqueSpeed, MotorModel::Clip] {
            assert!(
                ramp_succeeds(&r, "squatting", "standing", 4.0, motor),
                "{name}, {motor:?}: a 4-s ramp from squatting to standing does not stand"
            );
        }
        assert!(
            !ramp_succeeds(&r, "squatting", "standing", 0.0, MotorModel::Clip),
            "{name}: jumping to the standing targets stands"
        );
        // Measured: Sigmaban's MX-106 line (4.7 rad/s) slows the jump into a stand; Valkyrie
        // still goes over.
        assert_eq!(
            ramp_succeeds(&r, "squatting", "standing", 0.0, MotorModel::TorqueSpeed),
            name == "sigmaban",
            "{name}: a jump to standing under the torque-speed lines"
        );
    }
}

#[test]
fn the_humanoids_balance_reflex_follows_the_task_config() {
    for (name, has_reflex) in [("sigmaban", true), ("valkyrie", true), ("a1", false)] {
        let robot = load(name);
        let on = env(&robot, "standing");
        assert_eq!(on.world().balance_reflex(), has_reflex, "{name}");
        let cfg = TaskConfig {
            balance_reflex: false,
            ..TaskConfig::default()
        };
        let off = FallRecovery::new(robot, cfg, InitMode::Posture("standing".into())).unwrap();
        assert!(!off.world().balance_reflex(), "{name}");
    }
    // A run's config written before the switch existed reads as on (the default).
    let old: TaskConfig = toml::from_str("policy_hz = 25.0").unwrap();
    assert!(old.balance_reflex);
}
