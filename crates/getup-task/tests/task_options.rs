//! The task options beyond the paper that the humanoid runs measure (docs/humanoids.md): delta
//! actions, the stand-still reward, the success-hold termination and physics under the PD rate.

mod common;
use common::a1;
use getup_rl::Env;
use getup_task::{ActionMode, FallRecovery, InitMode, TaskConfig};

fn standing(cfg: TaskConfig) -> (FallRecovery, Vec<f32>) {
    let mut e = FallRecovery::new(a1(), cfg, InitMode::Posture("standing".into())).unwrap();
    let mut obs = vec![0.0f32; e.obs_dim()];
    e.reset(0, &mut obs);
    (e, obs)
}

fn joint_angles(e: &FallRecovery) -> Vec<f64> {
    let mut q = vec![0.0; e.robot().dof()];
    e.world().joint_positions(&mut q);
    q
}

#[test]
fn delta_actions_move_targets_from_the_measured_angles_within_the_range() {
    let cfg = TaskConfig {
        action_mode: ActionMode::Delta,
        delta_action_scale: 0.2,
        ..TaskConfig::default()
    };
    let (mut e, mut obs) = standing(cfg);
    let q = joint_angles(&e);
    let range = e.robot().joints[2].action_range;
    for (i, &qi) in q.iter().enumerate() {
        assert!((e.action_to_target(i, 0.0) - qi).abs() < 1e-12);
        let up = e.action_to_target(i, 0.5);
        assert!((up - (qi + 0.1)).abs() < 1e-12 || up == e.robot().joints[i].action_range[1]);
        assert!((e.target_to_action(i, qi + 0.05) - 0.25).abs() < 1e-9);
    }
    // Clamped to the joint's range however far the action asks.
    let far = e.action_to_target(2, 1.0e6);
    assert_eq!(far, range[1]);
    // The action that holds the measured posture (the smoothing loss's reference) is zero.
    let mut hold = vec![1.0f32; e.act_dim()];
    assert!(e.action_reference(&mut hold));
    assert!(hold.iter().all(|&h| h.abs() < 1e-6), "{hold:?}");
    // Zeros command the angles measured at each step: the filtered PD targets trail the
    // measured posture (which sags without a correction) instead of holding the standing one.
    let zero = vec![0.0f32; e.act_dim()];
    for _ in 0..25 {
        e.step(&zero, &mut obs);
    }
    let now = joint_angles(&e);
    let trail = e
        .pd_targets()
        .iter()
        .zip(&now)
        .map(|(t, q)| (t - q).abs())
        .fold(0.0, f64::max);
    assert!(trail < 0.05, "{trail}");
    let bad = TaskConfig {
        action_mode: ActionMode::Delta,
        delta_action_scale: 0.0,
        ..TaskConfig::default()
    };
    assert!(bad.check().unwrap_err().contains("delta_action_scale"));
}

#[test]
fn the_stand_still_reward_is_paid_while_standing_and_falls_with_the_action() {
    let cfg = TaskConfig {
        stand_still_reward: 0.5,
        ..TaskConfig::default()
    };
    let (mut e, mut obs) = standing(cfg.clone());
    let mut still = vec![0.0f32; e.act_dim()];
    let term = |e: &FallRecovery| reward_term(e, "stand_still");
    for _ in 0..5 {
        assert!(e.action_reference(&mut still));
        assert!(e.step(&still, &mut obs).success);
    }
    let paid_still = term(&e);
    assert!(paid_still > 0.49 && paid_still <= 0.5, "{paid_still}");
    let mut moved = still.clone();
    moved[1] += 0.6;
    moved[4] -= 0.6;
    e.step(&moved, &mut obs);
    // exp(-0.5 (0.36 + 0.36)) = 0.70 of the weight, give or take the posture's drift.
    let paid_moved = term(&e);
    assert!(paid_moved > 0.3 && paid_moved < 0.4, "{paid_moved}");
    // Lying down, nothing.
    let mut lying = FallRecovery::new(a1(), cfg, InitMode::Posture("supine".into())).unwrap();
    lying.reset(0, &mut obs);
    let hold = lying.hold_action();
    assert!(!lying.step(&hold, &mut obs).success);
    assert_eq!(term(&lying), 0.0);
}

#[test]
fn a_held_success_ends_a_training_episode_but_not_an_evaluation() {
    let cfg = TaskConfig {
        success_hold_seconds: 0.4,
        ..TaskConfig::default()
    };
    let (mut e, mut obs) = standing(cfg.clone());
    let hold = e.hold_action();
    let mut steps = 0;
    loop {
        steps += 1;
        let s = e.step(&hold, &mut obs);
        assert!(s.success);
        if s.truncated {
            break;
        }
        assert!(steps < 100, "never ended");
    }
    // 0.4 s at 25 Hz.
    assert_eq!(steps, 10);
    let eval = getup_task::protocol::eval_task(&cfg, &InitMode::Posture("standing".into()));
    let (mut e, mut obs) = standing(eval);
    let hold = e.hold_action();
    for _ in 0..20 {
        assert!(!e.step(&hold, &mut obs).truncated);
    }
}

#[test]
fn physics_under_the_pd_rate_keeps_time_and_stands_the_same() {
    let finer = TaskConfig {
        physics_steps_per_pd: 2,
        ..TaskConfig::default()
    };
    let (mut plain, mut obs) = standing(TaskConfig::default());
    let (mut fine, _) = standing(finer);
    assert_eq!(fine.world().timestep(), plain.world().timestep() / 2.0);
    let (t0, f0) = (plain.world().time(), fine.world().time());
    let hold = plain.hold_action();
    for _ in 0..25 {
        plain.step(&hold, &mut obs);
        fine.step(&hold, &mut obs);
    }
    // One second of policy steps is one second of physics either way.
    assert!((plain.world().time() - t0 - 1.0).abs() < 1e-9);
    assert!((fine.world().time() - f0 - 1.0).abs() < 1e-9);
    // The same stand, integrated finer: the base within a centimetre, not bit-identical.
    let (p, f) = (plain.world().base_position(), fine.world().base_position());
    let gap = ((p[0] - f[0]).powi(2) + (p[1] - f[1]).powi(2) + (p[2] - f[2]).powi(2)).sqrt();
    assert!(gap < 0.01 && gap > 0.0, "{gap}");
    assert!(
        TaskConfig {
            physics_steps_per_pd: 0,
            ..TaskConfig::default()
        }
        .check()
        .unwrap_err()
        .contains("physics_steps_per_pd")
    );
}

#[test]
fn the_posture_reward_is_paid_upright_by_closeness_and_not_lying() {
    let cfg = TaskConfig {
        posture_reward: 0.5,
        ..TaskConfig::default()
    };
    let term = |e: &FallRecovery| reward_term(e, "posture");
    let (mut e, mut obs) = standing(cfg.clone());
    let mut still = vec![0.0f32; e.act_dim()];
    for _ in 0..5 {
        assert!(e.action_reference(&mut still));
        e.step(&still, &mut obs);
    }
    let at_posture = term(&e);
    assert!(at_posture > 0.4 && at_posture <= 0.5, "{at_posture}");
    // Targets far from the posture: less, while still upright.
    let mut bent = still.clone();
    bent.iter_mut().for_each(|a| *a = (*a + 0.5).min(1.0));
    e.step(&bent, &mut obs);
    let bent_paid = term(&e);
    assert!(bent_paid < at_posture * 0.95, "{bent_paid} vs {at_posture}");
    // Lying on its back: not upright, nothing.
    let mut lying = FallRecovery::new(a1(), cfg, InitMode::Posture("supine".into())).unwrap();
    lying.reset(0, &mut obs);
    let hold = lying.hold_action();
    lying.step(&hold, &mut obs);
    assert_eq!(term(&lying), 0.0);
}

#[test]
fn the_stance_bonus_ramp_end_sets_how_far_off_a_joint_is_still_paid() {
    // The same steps (standing, then every target bent away) under two ramps: the narrow one
    // pays the bent stance less; an end inside the stance tolerance is refused by name.
    let bonus_after_bending = |ramp_end: f64| {
        let cfg = TaskConfig {
            success_bonus: 1.0,
            stance_bonus_ramp_end: ramp_end,
            ..TaskConfig::default()
        };
        let (mut e, mut obs) = standing(cfg);
        let mut still = vec![0.0f32; e.act_dim()];
        for _ in 0..5 {
            assert!(e.action_reference(&mut still));
            e.step(&still, &mut obs);
        }
        let upright = reward_term(&e, "success_bonus");
        let bent: Vec<f32> = still.iter().map(|a| (a + 0.6).min(1.0)).collect();
        for _ in 0..3 {
            e.step(&bent, &mut obs);
        }
        (upright, reward_term(&e, "success_bonus"))
    };
    let (upright_wide, wide) = bonus_after_bending(2.5);
    let (upright_narrow, narrow) = bonus_after_bending(0.4);
    assert_eq!(
        upright_wide, upright_narrow,
        "at the posture the ramp is whole"
    );
    assert!(
        narrow < wide && wide > 0.0,
        "narrow {narrow} vs wide {wide}"
    );
    let refused = TaskConfig {
        stance_bonus_ramp_end: 0.3,
        ..TaskConfig::default()
    };
    assert!(
        refused
            .check()
            .unwrap_err()
            .contains("stance_bonus_ramp_end")
    );
}

#[test]
fn the_overspeed_penalty_counts_speeds_near_the_limit_only() {
    let cfg = TaskConfig {
        overspeed_penalty: 1.0,
        ..TaskConfig::default()
    };
    let term = |e: &FallRecovery| reward_term(e, "overspeed");
    // Standing still: nothing.
    let (mut e, mut obs) = standing(cfg.clone());
    let mut still = vec![0.0f32; e.act_dim()];
    for _ in 0..3 {
        assert!(e.action_reference(&mut still));
        e.step(&still, &mut obs);
    }
    assert_eq!(term(&e), 0.0);
    // Thrashing every joint from one end of its range to the other: A1's motors reach most of
    // their 21 rad/s, so the penalty is paid.
    let mut worst = 0.0f64;
    for k in 0..20 {
        let a = vec![if k % 2 == 0 { 1.0f32 } else { -1.0 }; e.act_dim()];
        e.step(&a, &mut obs);
        worst = worst.min(term(&e));
    }
    assert!(worst < 0.0, "{worst}");
}

/// The named term of the last step's reward.
fn reward_term(e: &FallRecovery, name: &str) -> f64 {
    e.last_reward()
        .terms
        .iter()
        .find(|t| t.0 == name)
        .unwrap_or_else(|| panic!("a `{name}` reward term"))
        .1
}
