//! The A1 fall-recovery task, end to end on MuJoCo.

mod common;
use common::a1;
use getup_rl::{Env, VecEnv};
use getup_task::{FallRecovery, InitMode, TaskConfig};

fn env(init: InitMode) -> FallRecovery {
    FallRecovery::new(a1(), TaskConfig::default(), init).unwrap()
}

/// Steps holding the PD targets the episode started with (the "do nothing" policy).
fn hold(env: &mut FallRecovery, steps: usize, obs: &mut [f32]) -> getup_rl::Step {
    let a = env.hold_action();
    let mut last = Default::default();
    for _ in 0..steps {
        last = env.step(&a, obs);
    }
    last
}

#[test]
fn observation_has_45_entries_laid_out_as_table_i() {
    let mut e = env(InitMode::Posture("standing".into()));
    let mut obs = vec![0.0f32; e.obs_dim()];
    assert_eq!(e.obs_dim(), 45);
    e.reset(0, &mut obs);
    let l = e.layout();
    assert_eq!(
        (
            l.gravity,
            l.angular_velocity,
            l.linear_velocity,
            l.joint_positions,
            l.joint_velocities,
            l.extremities
        ),
        (0, 3, 6, 9, 21, 33)
    );
    // Upright: gravity straight down the base z axis.
    assert!(
        (obs[2] + 1.0).abs() < 0.01 && obs[0].abs() < 0.05 && obs[1].abs() < 0.05,
        "{:?}",
        &obs[..3]
    );
    // Joint positions are the standing key posture, velocities near zero after settling.
    let standing = &e.robot().spec.posture("standing").unwrap().joints;
    for (k, &q) in standing.iter().enumerate() {
        assert!(
            (obs[9 + k] as f64 - q).abs() < 0.08,
            "joint {k}: {} vs {q}",
            obs[9 + k]
        );
        assert!(
            obs[21 + k].abs() < 0.5,
            "joint velocity {k}: {}",
            obs[21 + k]
        );
    }
    // Feet below the base by about the standing height, front feet ahead, left feet to the left.
    let foot = |k: usize| [obs[33 + 3 * k], obs[34 + 3 * k], obs[35 + 3 * k]];
    let (fr, fl, rr) = (foot(0), foot(1), foot(2));
    assert!(fr[2] < -0.2 && fr[2] > -0.3, "FR foot z {}", fr[2]);
    assert!(
        fr[0] > 0.1 && rr[0] < -0.1,
        "front {} rear {}",
        fr[0],
        rr[0]
    );
    assert!(fl[1] > fr[1] + 0.2, "left {} right {}", fl[1], fr[1]);
}

#[test]
fn reward_is_near_max_standing_and_low_supine() {
    let mut obs = vec![0.0f32; 45];
    let mut stand = env(InitMode::Posture("standing".into()));
    stand.reset(0, &mut obs);
    hold(&mut stand, 5, &mut obs);
    let standing = stand.last_reward().total;
    let mut sup = env(InitMode::Posture("supine".into()));
    sup.reset(0, &mut obs);
    hold(&mut sup, 5, &mut obs);
    let supine = sup.last_reward().total;
    assert!(
        standing > 0.9,
        "standing reward {standing}: {:?}",
        stand.last_reward().terms
    );
    assert!(
        supine < 0.45,
        "supine reward {supine}: {:?}",
        sup.last_reward().terms
    );
    // Named terms, each no larger than its weight.
    let names: Vec<_> = stand.last_reward().terms.iter().map(|t| t.0).collect();
    assert_eq!(
        names,
        [
            "base_pose",
            "base_height",
            "base_velocity",
            "joint_torque",
            "joint_velocity",
            "body_contact"
        ]
    );
    let terms = sup.last_reward().terms.clone();
    let get = |n: &str| terms.iter().find(|t| t.0 == n).unwrap().1;
    assert_eq!(get("body_contact"), 0.0, "the trunk lies on the ground");
    assert!(get("base_pose") < 0.01, "upside down");
}

#[test]
fn success_bonus_is_paid_only_while_the_stand_succeeds() {
    let mut obs = vec![0.0f32; 45];
    // IV.E's bonus, paid whole (the stance bonus: the test after next).
    let cfg = TaskConfig {
        success_bonus: 0.5,
        success_bonus_test: getup_task::SuccessTest::Paper,
        ..TaskConfig::default()
    };
    for (name, paid) in [("standing", 0.5), ("supine", 0.0)] {
        let mut plain = env(InitMode::Posture(name.into()));
        let mut bonus =
            FallRecovery::new(a1(), cfg.clone(), InitMode::Posture(name.into())).unwrap();
        plain.reset(0, &mut obs);
        bonus.reset(0, &mut obs);
        let (p, b) = (hold(&mut plain, 5, &mut obs), hold(&mut bonus, 5, &mut obs));
        assert_eq!(b.success, name == "standing");
        assert!(
            (b.reward - p.reward - paid).abs() < 1e-6,
            "{name}: {} vs {}",
            b.reward,
            p.reward
        );
        let term = bonus.last_reward().terms.last().unwrap();
        assert_eq!(*term, ("success_bonus", paid as f64));
    }
    let bad = TaskConfig {
        success_bonus: -1.0,
        ..TaskConfig::default()
    };
    assert!(bad.check().unwrap_err().contains("success_bonus"));
}

#[test]
fn success_at_standing_and_not_when_lying() {
    let mut obs = vec![0.0f32; 45];
    for name in [
        "standing",
        "sitting",
        "prone",
        "supine",
        "left_side",
        "right_side",
    ] {
        let mut e = env(InitMode::Posture(name.into()));
        e.reset(0, &mut obs);
        let s = hold(&mut e, 10, &mut obs);
        assert_eq!(s.success, name == "standing", "{name}: {:?}", e.status());
    }
}

/// Standing with the front thighs 0.45 rad forward and the rear ones 0.45 rad back: feet down,
/// IV.E's success, a long stance.
fn splayed(e: &FallRecovery) -> Vec<f32> {
    let mut a = e.hold_action();
    for (thigh, q) in [(1, 0.35), (4, 0.35), (7, 1.25), (10, 1.25)] {
        a[thigh] = e.target_to_action(thigh, q) as f32;
    }
    a
}

#[test]
fn the_stance_test_passes_a_held_stand_after_2_s_and_fails_wide_legs_and_a_lifted_foot() {
    let mut obs = vec![0.0f32; 45];
    let mut e = env(InitMode::Posture("standing".into()));
    e.reset(0, &mut obs);
    hold(&mut e, 49, &mut obs);
    assert!(!e.stance_held(), "49 steps are under 2 s");
    hold(&mut e, 1, &mut obs);
    assert!(e.stance_held(), "{:?}", e.stance_inputs());
    let wide = splayed(&e);
    let mut s = getup_rl::Step::default();
    for _ in 0..50 {
        s = e.step(&wide, &mut obs);
    }
    let inputs = e.stance_inputs();
    assert!(s.success && inputs.all_feet_down, "{inputs:?}");
    assert!(inputs.joint_offset > 0.35 && !e.stance_held(), "{inputs:?}");
    // A foot lifted off the ground.
    let mut e = env(InitMode::Posture("standing".into()));
    e.reset(0, &mut obs);
    let mut lifted = e.hold_action();
    lifted[1] = e.target_to_action(1, 1.6) as f32;
    lifted[2] = e.target_to_action(2, -2.6) as f32;
    hold(&mut e, 50, &mut obs);
    e.step(&lifted, &mut obs);
    e.step(&lifted, &mut obs);
    assert!(!e.stance_inputs().all_feet_down && !e.stance_held());
    // Sitting is no stance either.
    let mut sit = env(InitMode::Posture("sitting".into()));
    sit.reset(0, &mut obs);
    hold(&mut sit, 60, &mut obs);
    assert!(!sit.stance_held());
}

#[test]
fn the_stance_bonus_falls_with_the_distance_from_standing_the_paper_bonus_does_not() {
    let mut obs = vec![0.0f32; 45];
    let mut bonus = |test: getup_task::SuccessTest, wide: bool| {
        let cfg = TaskConfig {
            success_bonus: 0.5,
            success_bonus_test: test,
            ..TaskConfig::default()
        };
        let mut e = FallRecovery::new(a1(), cfg, InitMode::Posture("standing".into())).unwrap();
        e.reset(0, &mut obs);
        let a = if wide { splayed(&e) } else { e.hold_action() };
        for _ in 0..50 {
            e.step(&a, &mut obs);
        }
        assert!(e.status().success, "{:?}", e.status());
        let (name, paid) = *e.last_reward().terms.last().unwrap();
        assert_eq!(name, "success_bonus");
        paid
    };
    use getup_task::SuccessTest::{Paper, Posture, Stance};
    let held = bonus(Stance, false);
    assert!(held > 0.49, "{held}");
    let wide = bonus(Stance, true);
    assert!(wide > 0.0 && wide < 0.45, "{wide}");
    // The posture shape lacks the targets' RBF and the worst-joint ramp: it pays the splayed
    // stand more, and still less than the held one.
    let (held_posture, wide_posture) = (bonus(Posture, false), bonus(Posture, true));
    assert!(held_posture > 0.49, "{held_posture}");
    assert!(
        wide_posture > wide && wide_posture < 0.49,
        "{wide_posture} vs {wide}"
    );
    assert_eq!(bonus(Paper, true), 0.5);
    assert_eq!(bonus(Paper, false), 0.5);
}

#[test]
fn standing_holds_its_height_within_2cm_for_5s() {
    let mut e = env(InitMode::Posture("standing".into()));
    let mut obs = vec![0.0f32; 45];
    e.reset(0, &mut obs);
    let nominal = e.robot().spec.base.nominal_height;
    let mut a = vec![0.0; 12];
    let standing = e.robot().spec.posture("standing").unwrap().joints.clone();
    for (k, q) in standing.iter().enumerate() {
        a[k] = e.target_to_action(k, *q) as f32;
    }
    assert_eq!(a.len(), e.hold_action().len());
    for step in 0..(5 * 25) {
        let s = e.step(&a, &mut obs);
        let h = e.status().base_height;
        assert!(
            (h - nominal).abs() < 0.02,
            "step {step}: height {h} vs nominal {nominal}"
        );
        assert!(s.success && !s.unstable);
    }
}

#[test]
fn every_key_posture_is_stationary() {
    let mut obs = vec![0.0f32; 45];
    for p in &a1().spec.postures {
        let mut e = env(InitMode::Posture(p.name.clone()));
        e.reset(0, &mut obs);
        let start = e.world().base_position();
        hold(&mut e, 25, &mut obs);
        let end = e.world().base_position();
        let moved = ((end[0] - start[0]).powi(2)
            + (end[1] - start[1]).powi(2)
            + (end[2] - start[2]).powi(2))
        .sqrt();
        let speed = e.world().max_speed();
        assert!(moved < 0.02, "{}: base moved {moved} m in 1 s", p.name);
        assert!(speed < 0.1, "{}: still moving at {speed}", p.name);
    }
}

#[test]
fn ksi_draws_every_posture_and_ablations_split_them() {
    let mut obs = vec![0.0f32; 45];
    let count = |mode: InitMode, n: u64| {
        let mut e = env(mode);
        let mut seen = std::collections::BTreeMap::<String, usize>::new();
        for seed in 0..n {
            e.reset(seed, &mut obs.clone());
            *seen
                .entry(e.start_posture().unwrap().to_string())
                .or_default() += 1;
        }
        seen
    };
    let ksi = count(InitMode::Ksi, 120);
    assert_eq!(ksi.len(), 6, "{ksi:?}");
    assert!(
        ksi.values().all(|&c| c >= 8),
        "roughly uniform over 6: {ksi:?}"
    );
    let a = count(InitMode::KsiA, 30);
    assert_eq!(
        a.keys().cloned().collect::<Vec<_>>(),
        ["sitting", "standing"]
    );
    let b = count(InitMode::KsiB, 60);
    assert!(
        !b.contains_key("standing") && !b.contains_key("sitting") && b.len() == 4,
        "{b:?}"
    );
    let _ = &mut obs;
}

#[test]
fn key_posture_starts_jitter_by_seed_only_when_asked() {
    let start = |jitter: f64, seed: u64| {
        let cfg = TaskConfig {
            ksi_joint_jitter: jitter,
            ..TaskConfig::default()
        };
        let mut e = FallRecovery::new(a1(), cfg, InitMode::Posture("standing".into())).unwrap();
        let mut obs = vec![0.0f32; e.obs_dim()];
        e.reset(seed, &mut obs);
        let mut q = vec![0.0; e.act_dim()];
        e.world().joint_positions(&mut q);
        (q, e.start_posture().map(String::from))
    };
    // The paper's KSI: one exact start whatever the seed.
    assert_eq!(start(0.0, 1), start(0.0, 2));
    // Jittered: each seed its own start, the same one again for the same seed, near the posture.
    let (a, b) = (start(0.05, 1), start(0.05, 2));
    assert_ne!(a.0, b.0);
    assert_eq!(a, start(0.05, 1));
    assert_eq!(a.1.as_deref(), Some("standing"));
    let exact = start(0.0, 1).0;
    let off = a.0.iter().zip(&exact).map(|(x, y)| (x - y).abs());
    assert!(off.fold(0.0, f64::max) < 0.15, "{a:?} vs {exact:?}");
    // A negative jitter is refused by name.
    let bad = TaskConfig {
        ksi_joint_jitter: -0.1,
        ..TaskConfig::default()
    };
    assert!(bad.check().unwrap_err().contains("ksi_joint_jitter"));
}

#[test]
fn failed_starts_are_replayed_exactly_until_stood_from_or_out_of_tries() {
    let task = |replay: f64| TaskConfig {
        failed_start_replay: replay,
        episode_seconds: 0.4,
        ..TaskConfig::default()
    };
    let steps = task(1.0).episode_steps();
    let mut e = FallRecovery::new(a1(), task(1.0), InitMode::Rsi).unwrap();
    let mut obs = vec![0.0f32; e.obs_dim()];
    e.reset(1, &mut obs);
    assert_eq!((e.start_replays(), e.failed_starts_kept()), (0, 0));
    let (first_obs, first_state) = (obs.clone(), e.world().integration_state());
    // Held still, a random fall ends lying: its start is kept.
    let end = hold(&mut e, steps, &mut obs);
    assert!(end.truncated && !end.success);
    let first_end = e.world().integration_state();
    assert_eq!(e.failed_starts_kept(), 1);
    // The next reset, whatever its seed, begins from that very start and runs the same way.
    e.reset(2, &mut obs);
    assert_eq!((e.start_replays(), e.failed_starts_kept()), (1, 0));
    assert_eq!(obs, first_obs);
    assert_eq!(e.world().integration_state(), first_state);
    assert_eq!(e.start_posture(), None);
    hold(&mut e, steps, &mut obs);
    assert_eq!(e.world().integration_state(), first_end);
    // Failed again: back in the pool for its next replays up to the last, then gone.
    for replay in 2..=getup_task::env::FAILED_START_TRIES {
        assert_eq!(e.failed_starts_kept(), 1);
        e.reset(1 + replay as u64, &mut obs);
        assert_eq!(e.start_replays(), replay);
        hold(&mut e, steps, &mut obs);
    }
    assert_eq!(e.failed_starts_kept(), 0);
    e.reset(40, &mut obs);
    assert_eq!(e.start_replays(), 0);
    assert_ne!(obs, first_obs);

    // Kept starts survive a checkpoint: written out and given to a new environment, the next
    // reset begins from the very same start.
    e.reset(5, &mut obs);
    let (start_obs, start_state) = (obs.clone(), e.world().integration_state());
    hold(&mut e, steps, &mut obs);
    let saved = serde_json::to_string(&e.kept_starts()).unwrap();
    let mut resumed = FallRecovery::new(a1(), task(1.0), InitMode::Rsi).unwrap();
    resumed.set_kept_starts(serde_json::from_str(&saved).unwrap());
    assert_eq!(resumed.failed_starts_kept(), 1);
    resumed.reset(6, &mut obs);
    assert_eq!(resumed.start_replays(), 1);
    assert_eq!(
        (obs.clone(), resumed.world().integration_state()),
        (start_obs, start_state)
    );

    // A start stood from is not kept; without the replay nothing is.
    let mut standing =
        FallRecovery::new(a1(), task(1.0), InitMode::Posture("standing".into())).unwrap();
    standing.reset(1, &mut obs);
    assert!(hold(&mut standing, steps, &mut obs).success);
    assert_eq!(standing.failed_starts_kept(), 0);
    let mut off = FallRecovery::new(a1(), task(0.0), InitMode::Rsi).unwrap();
    off.reset(1, &mut obs);
    hold(&mut off, steps, &mut obs);
    assert_eq!(off.failed_starts_kept(), 0);
    // Not a share: refused by name.
    assert!(
        task(1.5)
            .check()
            .unwrap_err()
            .contains("failed_start_replay")
    );
}

#[test]
fn ksi_rsi_mixes_random_falls_with_key_postures() {
    let mut e = env("ksi+rsi".parse().unwrap());
    let mut obs = vec![0.0f32; 45];
    let mut postures = std::collections::BTreeSet::new();
    let mut falls = 0;
    for seed in 0..60 {
        e.reset(seed, &mut obs);
        match e.start_posture() {
            Some(p) => {
                postures.insert(p.to_string());
            }
            None => falls += 1,
        }
    }
    assert!((18..=42).contains(&falls), "{falls} random falls of 60");
    assert!(postures.len() >= 5, "{postures:?}");
}

#[test]
fn rsi_starts_are_random_free_of_self_collision_and_above_ground() {
    let mut e = env(InitMode::Rsi);
    let mut obs = vec![0.0f32; 45];
    let (mut rolls, mut pitches) = (Vec::new(), Vec::new());
    for seed in 0..200 {
        e.reset(seed, &mut obs);
        assert!(
            !e.world_mut().self_collides(),
            "seed {seed} starts in self-collision"
        );
        assert!(
            e.world_mut().ground_clearance() > 0.05,
            "seed {seed} starts touching the ground"
        );
        let (r, p) = e.world().base_roll_pitch();
        rolls.push(r);
        pitches.push(p);
        // Yaw is zero: the base x axis has no world-y component beyond what roll/pitch give.
        let m = e.world().base_xmat();
        let yaw = m[3].atan2(m[0]);
        assert!(
            yaw.abs() < 1e-6 || (yaw.abs() - std::f64::consts::PI).abs() < 1e-6,
            "yaw {yaw}"
        );
    }
    let frac = |v: &[f64], f: &dyn Fn(f64) -> bool| {
        v.iter().filter(|x| f(**x)).count() as f64 / v.len() as f64
    };
    // roll ~ U(-pi, pi): a quarter in each quadrant; pitch ~ U(-pi/2, pi/2).
    assert!(frac(&rolls, &|r| r > std::f64::consts::FRAC_PI_2) > 0.15);
    assert!(frac(&rolls, &|r| r < -std::f64::consts::FRAC_PI_2) > 0.15);
    assert!(frac(&pitches, &|p| p > 0.7) > 0.2 && frac(&pitches, &|p| p < -0.7) > 0.2);
    assert!(
        pitches
            .iter()
            .all(|p| p.abs() <= std::f64::consts::FRAC_PI_2 + 1e-9)
    );
}

fn random_rollout(seed: u64) -> (Vec<f32>, Box<[f64]>) {
    use rand::{Rng, SeedableRng};
    let mut e = env(InitMode::Ksi);
    let mut obs = vec![0.0f32; 45];
    e.reset(seed, &mut obs);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut trace = Vec::new();
    for _ in 0..50 {
        let a: Vec<f32> = (0..12).map(|_| rng.random_range(-1.0..1.0)).collect();
        let s = e.step(&a, &mut obs);
        trace.push(s.reward);
        trace.extend_from_slice(&obs);
    }
    (trace, e.world().integration_state())
}

#[test]
fn same_seed_gives_bit_identical_rollout() {
    let (a, sa) = random_rollout(7);
    let (b, sb) = random_rollout(7);
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(
        sa.iter()
            .zip(sb.iter())
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    let (c, _) = random_rollout(8);
    assert_ne!(a, c, "another seed gives another rollout");
}

#[test]
fn instability_is_reported_and_never_reaches_the_observation() {
    let mut e = env(InitMode::Ksi);
    let mut obs = vec![0.0f32; 45];
    e.reset(0, &mut obs);
    let s = e.step(&[f32::NAN; 12], &mut obs);
    assert!(s.unstable && s.done(), "{s:?}");
    assert!(obs.iter().all(|o| *o == 0.0));
    // The environment recovers on reset.
    e.reset(1, &mut obs);
    let s = e.step(&[0.0; 12], &mut obs);
    assert!(!s.unstable && obs.iter().all(|o| o.is_finite()));
}

#[test]
fn vectorised_envs_match_serial_envs() {
    let n = 4;
    let envs: Vec<_> = (0..n).map(|_| env(InitMode::Ksi)).collect();
    let mut vec_env = VecEnv::new(envs, 100);
    let mut serial: Vec<_> = (0..n).map(|_| env(InitMode::Ksi)).collect();
    let mut sobs = vec![vec![0.0f32; 45]; n];
    for (i, e) in serial.iter_mut().enumerate() {
        e.reset(100 + i as u64, &mut sobs[i]);
    }
    assert_eq!(vec_env.observations(), sobs.concat().as_slice());
    let actions: Vec<f32> = (0..n * 12)
        .map(|k| ((k * 37 % 19) as f32 / 19.0) * 2.0 - 1.0)
        .collect();
    let mut next = vec![0.0f32; n * 45];
    let mut out = vec![Default::default(); n];
    for _ in 0..5 {
        vec_env.step(&actions, &mut next, &mut out);
        for (i, e) in serial.iter_mut().enumerate() {
            let s = e.step(&actions[i * 12..(i + 1) * 12], &mut sobs[i]);
            assert_eq!(s, out[i].step);
        }
        assert_eq!(next, sobs.concat());
    }
}

#[test]
fn action_map_spans_each_range_and_centres_on_standing() {
    let e = env(InitMode::Ksi);
    let standing = &e.robot().spec.posture("standing").unwrap().joints;
    for (k, j) in e.robot().joints.iter().enumerate() {
        assert!(
            (e.action_to_target(k, 0.0) - standing[k]).abs()
                < 1e-2 * (j.action_range[1] - j.action_range[0])
        );
        assert_eq!(e.action_to_target(k, -1.0), j.action_range[0]);
        assert_eq!(e.action_to_target(k, 1.0), j.action_range[1]);
        assert_eq!(e.action_to_target(k, 5.0), j.action_range[1], "clipped");
        for a in [-0.9, -0.3, 0.2, 0.7] {
            let q = e.action_to_target(k, a);
            assert!((e.target_to_action(k, q) - a).abs() < 1e-12);
        }
    }
    // Without a centre posture the zero action is the middle of each range.
    let cfg = TaskConfig {
        action_center_posture: None,
        ..TaskConfig::default()
    };
    let mid = FallRecovery::new(a1(), cfg, InitMode::Ksi).unwrap();
    let j = &mid.robot().joints[1];
    assert!(
        (mid.action_to_target(1, 0.0) - 0.5 * (j.action_range[0] + j.action_range[1])).abs()
            < 1e-12
    );
    // A TOML file says none with "" (configs/paper.toml): the same map.
    let paper: getup_task::TaskConfig = toml::from_str("action_center_posture = \"\"").unwrap();
    let paper = FallRecovery::new(a1(), paper, InitMode::Ksi).unwrap();
    for k in 0..12 {
        assert_eq!(paper.action_to_target(k, 0.0), mid.action_to_target(k, 0.0));
    }
    let bad = TaskConfig {
        action_center_posture: Some("handstand".into()),
        ..TaskConfig::default()
    };
    assert!(
        FallRecovery::new(a1(), bad, InitMode::Ksi)
            .err()
            .unwrap()
            .contains("handstand")
    );
}

#[test]
fn a_scheduled_push_gives_its_impulse_only_in_its_window() {
    use getup_task::Push;
    let mut e = env(InitMode::Posture("standing".into()));
    let mut obs = vec![0.0f32; 45];
    let mass = e.robot().total_mass;
    // 0.5 N s/kg sideways from 0.2 s for 0.2 s.
    e.set_push(Some(Push::sideways(0.5, mass, 0.2, 0.2)));
    e.reset(0, &mut obs);
    // Without gravity nothing presses on the ground, so friction cannot take momentum away.
    e.world_mut().set_gravity([0.0; 3]);
    let hold = e.hold_action();
    let momentum_y = |e: &mut FallRecovery| e.world_mut().linear_momentum()[1];
    for _ in 0..5 {
        e.step(&hold, &mut obs);
    }
    let impulse = 0.5 * mass;
    let before = momentum_y(&mut e);
    assert!(before.abs() < 0.01 * impulse, "before the push: {before}");
    for _ in 0..10 {
        e.step(&hold, &mut obs);
    }
    let p = momentum_y(&mut e);
    assert!(
        (p - before - impulse).abs() < 0.02 * impulse,
        "gained {} vs impulse {impulse}",
        p - before
    );
    for _ in 0..5 {
        e.step(&hold, &mut obs);
    }
    assert!(
        (momentum_y(&mut e) - p).abs() < 1e-3 * p,
        "no force after the window"
    );
}

#[test]
fn a_start_on_an_edge_of_the_graph_lies_between_its_two_postures() {
    let robot = a1();
    let spec = &robot.spec;
    let mut e = FallRecovery::new(robot.clone(), TaskConfig::default(), InitMode::Ksi).unwrap();
    let mut obs = vec![0.0f32; e.obs_dim()];
    // A chosen point of an edge: its ends are the postures, halfway is the mean of the two.
    let (a, b) = (
        spec.posture("prone").unwrap(),
        spec.posture("standing").unwrap(),
    );
    for (t, want) in [(0.0, 0.0), (0.5, 0.5), (1.0, 1.0)] {
        e.reset_on_edge("prone", "standing", t, 7, &mut obs)
            .unwrap();
        assert_eq!(e.start_posture(), Some("prone~standing"));
        for (q, (x, y)) in e.pd_targets().iter().zip(a.joints.iter().zip(&b.joints)) {
            assert!((q - (x + want * (y - x))).abs() < 1e-12, "t {t}");
        }
    }
    assert!(
        e.reset_on_edge("prone", "flying", 0.5, 0, &mut obs)
            .is_err()
    );
    assert!(
        e.reset_on_edge("prone", "standing", 1.5, 0, &mut obs)
            .is_err()
    );
    // Key-posture starts are the postures themselves.
    e.reset(3, &mut obs);
    assert!(spec.posture(e.start_posture().unwrap()).is_some());
}

/// The goal action the hold exploration tries: the standing posture's targets (with the
/// standing action centre, near zero), offered while upright, not while lying on the back.
#[test]
fn the_goal_action_is_the_stand_offered_only_upright() {
    let mut obs = vec![0.0f32; 45];
    let mut e = env(InitMode::Posture("standing".into()));
    e.reset(0, &mut obs);
    let mut goal = vec![9.0f32; 12];
    assert!(e.goal_action(&mut goal));
    assert!(goal.iter().all(|a| a.abs() < 0.01), "{goal:?}");
    // Held, it tracks the standing posture's targets.
    let mut last = Default::default();
    for _ in 0..25 {
        last = e.step(&goal, &mut obs);
    }
    assert!(last.success, "held from standing, A1 stands");
    let standing: Vec<f64> = e
        .world()
        .robot
        .spec
        .posture("standing")
        .unwrap()
        .joints
        .clone();
    for (t, s) in e.pd_targets().iter().zip(&standing) {
        assert!((t - s).abs() < 0.01, "{t} vs {s}");
    }
    let mut e = env(InitMode::Posture("supine".into()));
    e.reset(0, &mut obs);
    assert!(
        !e.goal_action(&mut goal),
        "lying on its back: no hold offered"
    );
}
