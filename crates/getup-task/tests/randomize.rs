//! Domain randomisation: each parameter changes the simulation as stated, from the episode's
//! seed, and is kept for the logs.

mod common;
use common::a1;
use getup_rl::Env;
use getup_task::randomize::{ObservationNoise, Randomize};
use getup_task::{FallRecovery, InitMode, TaskConfig};

fn env(randomize: Randomize) -> FallRecovery {
    let cfg = TaskConfig {
        randomize,
        // A nearly transparent action filter, so that an action reaches the PD loop at once.
        action_filter_hz: 200.0,
        ..TaskConfig::default()
    };
    FallRecovery::new(a1(), cfg, InitMode::Posture("standing".into())).unwrap()
}

/// Torques of every physics step of the first policy step after a reset from `seed`, with
/// the thigh's action moved far from standing.
fn first_step_torques(e: &mut FallRecovery, seed: u64) -> Vec<Vec<f64>> {
    let mut obs = vec![0.0f32; e.obs_dim()];
    e.reset(seed, &mut obs);
    let mut a = e.hold_action();
    a[1] = 1.0;
    let mut torques = Vec::new();
    e.step_with(&a, &mut obs, |w| torques.push(w.joint_torques().to_vec()));
    torques
}

#[test]
fn masses_and_the_base_com_are_drawn_within_their_ranges_and_the_same_seed_draws_the_same() {
    let mut e = env(Randomize {
        link_mass: 0.15,
        base_com: 0.02,
        ..Default::default()
    });
    let mut obs = vec![0.0f32; e.obs_dim()];
    let nominal = a1().total_mass;
    let base = a1().base_body;
    let ipos0 = a1().model.body_ipos()[base];
    let mut masses = Vec::new();
    for seed in 0..4 {
        e.reset(seed, &mut obs);
        let d = e.randomization().expect("logged").clone();
        let m = e.world().mass();
        assert!(
            (m / nominal - 1.0).abs() <= 0.15 && m != nominal,
            "{m} vs {nominal}"
        );
        let body_mass = e.world().data().model().body_mass().to_vec();
        for (b, &s) in d.mass_scale.iter().enumerate().skip(1) {
            let m0 = a1().model.body_mass()[b];
            assert!((body_mass[b] - m0 * s).abs() < 1e-12);
        }
        let ipos = e.world().data().model().body_ipos()[base];
        for k in 0..3 {
            assert!((ipos[k] - ipos0[k] - d.base_com_offset[k]).abs() < 1e-12);
            assert!(d.base_com_offset[k].abs() <= 0.02);
        }
        masses.push(m);
    }
    e.reset(0, &mut obs);
    assert_eq!(e.world().mass(), masses[0], "seed 0 again: the same robot");
    // The test rollout's posture starts run the nominal robot.
    e.reset_to_posture("standing", &mut obs).unwrap();
    assert!((e.world().mass() - nominal).abs() < 1e-9);
    assert!(e.randomization().is_none());
}

#[test]
fn friction_motor_strength_and_gains_change_what_the_motors_and_the_ground_do() {
    let mut obs = vec![0.0f32; 45];
    let mut e = env(Randomize {
        friction: Some([0.3, 0.6]),
        ..Default::default()
    });
    e.reset(3, &mut obs);
    let mu = e.randomization().unwrap().friction.unwrap();
    assert!((0.3..=0.6).contains(&mu));
    assert!(
        e.world()
            .data()
            .model()
            .geom_friction()
            .iter()
            .all(|f| f[0] == mu)
    );

    let nominal = first_step_torques(&mut env(Randomize::default()), 3);
    let mut strong = env(Randomize {
        motor_strength: 0.15,
        ..Default::default()
    });
    let torques = first_step_torques(&mut strong, 3);
    let s = strong.randomization().unwrap().strength_scale[1];
    // The thigh is driven into saturation at rest: the full torque, times its strength.
    assert!((nominal[0][1] - 33.5).abs() < 0.01, "{}", nominal[0][1]);
    assert!((torques[0][1] / nominal[0][1] - s).abs() < 1e-4 && s != 1.0);

    let mut gains = env(Randomize {
        pd_gains: 0.15,
        ..Default::default()
    });
    let mut obs = vec![0.0f32; 45];
    gains.reset(3, &mut obs);
    let kp = gains.randomization().unwrap().kp_scale.clone();
    let mut plain = env(Randomize::default());
    plain.reset(3, &mut obs);
    // Holding standing: torques are Kp x the small settling error (and Kd x speed), scaled.
    let hold = |e: &mut FallRecovery| {
        let a = e.hold_action();
        let mut t = Vec::new();
        e.step_with(&a, &mut [0.0f32; 45], |w| {
            t.push(w.joint_torques().to_vec())
        });
        t[0].clone()
    };
    let (tg, tp) = (hold(&mut gains), hold(&mut plain));
    assert!(
        tg.iter().zip(&tp).any(|(a, b)| (a - b).abs() > 1e-6),
        "{tg:?} vs {tp:?}"
    );
    assert!(kp.iter().all(|s| (0.85..=1.15).contains(s)));
}

#[test]
fn latencies_delay_the_action_by_physics_and_by_policy_steps() {
    let nominal = first_step_torques(&mut env(Randomize::default()), 5);
    let lagged = |r: Randomize| {
        let mut e = env(r);
        // A seed whose draw is the largest delay.
        let seed = (0..100)
            .find(|&s| {
                let mut obs = vec![0.0f32; 45];
                e.reset(s, &mut obs);
                let d = e.randomization().unwrap();
                d.physics_latency_steps == 2 || d.policy_latency_steps == 1
            })
            .expect("some seed draws the largest delay");
        first_step_torques(&mut e, seed)
    };
    let physics = lagged(Randomize {
        physics_latency_steps: 2,
        ..Default::default()
    });
    // The new target reaches the PD loop two physics steps late: the first two hold.
    assert!(
        physics[0][1].abs() < 5.0 && physics[1][1].abs() < 5.0,
        "{:?}",
        &physics[..3]
    );
    assert!(nominal[0][1] > 30.0 && physics[2][1] > 1.0);
    let policy = lagged(Randomize {
        policy_latency_steps: 1,
        ..Default::default()
    });
    // The whole first policy step acts on the previous (holding) action.
    assert!(
        policy.iter().all(|t| t[1].abs() < 5.0),
        "{:?}",
        &policy[..3]
    );
}

#[test]
fn observation_noise_and_random_pushes_reach_the_policy_and_the_base() {
    let mut plain = env(Randomize::default());
    let mut noisy = env(Randomize {
        observation_noise: ObservationNoise {
            joint_positions: 0.01,
            ..Default::default()
        },
        ..Default::default()
    });
    let (mut a, mut b) = (vec![0.0f32; 45], vec![0.0f32; 45]);
    plain.reset(1, &mut a);
    noisy.reset(1, &mut b);
    let diff: Vec<f32> = a.iter().zip(&b).map(|(x, y)| y - x).collect();
    let l = plain.layout();
    assert!(diff[..l.joint_positions].iter().all(|d| *d == 0.0));
    let joints = &diff[l.joint_positions..l.joint_velocities];
    assert!(joints.iter().all(|d| d.abs() < 0.06) && joints.iter().any(|d| *d != 0.0));

    let mut pushed = env(Randomize {
        push_probability: 1.0,
        push_impulse: 2.0,
        ..Default::default()
    });
    let mut obs = vec![0.0f32; 45];
    pushed.reset(2, &mut obs);
    let (start, duration, force) = pushed.randomization().unwrap().push.unwrap();
    assert!(force[2] == 0.0 && (force[0].hypot(force[1]) * duration) <= 2.0 * a1().total_mass);
    let hold = pushed.hold_action();
    let push_step = ((start + duration) * 25.0).ceil() as usize;
    let mut peak = 0.0f64;
    for _ in 0..push_step.min(249) + 1 {
        pushed.step(&hold, &mut obs);
        let v = pushed.world().base_linear_velocity_world();
        peak = peak.max(v[0].hypot(v[1]));
    }
    assert!(peak > 0.05, "the base moved with the push: {peak}");
}
