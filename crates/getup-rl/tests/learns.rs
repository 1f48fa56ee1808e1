//! SAC must learn a small continuous-control task; this fails if it does not.

use getup_rl::Env;
use getup_rl::toy::PointMass;
use getup_rl::{Learner, LearnerConfig, SacConfig, run_episodes};

#[test]
fn sac_learns_to_hold_a_point_mass_at_the_origin() {
    let cfg = LearnerConfig {
        num_envs: 4,
        warmup_steps: 1000,
        updates_per_step: 0.5,
        seed: 3,
        ..Default::default()
    };
    let sac = SacConfig {
        hidden: vec![64, 64],
        discount: 0.95,
        tau: 0.01,
        learning_rate: 1e-3,
        batch_size: 64,
        ..Default::default()
    };
    let envs = (0..4).map(|_| PointMass::new()).collect();
    let mut learner = Learner::new(cfg, sac, envs);
    // The deterministic policy (the deployed actor, on normalised observations), its mean
    // return over ten seeded episodes, run in parallel as the trainer's validation runs them.
    let score = |learner: &Learner<PointMass>| {
        let (sampler, normalizer) = (learner.sac.deployed_sampler(), &learner.normalizer);
        let policy = || {
            let mut actor = sampler.clone();
            move |o: &[f32]| {
                let mut x = o.to_vec();
                normalizer.apply(&mut x);
                actor.act(&x, 1, true)
            }
        };
        let mut envs: Vec<_> = (0..10).map(|_| PointMass::new()).collect();
        let ended = run_episodes(
            &mut envs,
            &policy,
            |i, e, o| e.reset(10_000 + i as u64, o),
            |_, e| (e.episode_return, e.steps),
        );
        assert!(ended.iter().all(|r| r.1 == PointMass::HORIZON));
        ended.iter().map(|r| r.0).sum::<f64>() / 10.0
    };
    let before = score(&learner);
    learner.run(12_000);
    let after = score(&learner);
    // Optimal play scores ~40 of 50; random drifting scores far less.
    assert!(
        after > 25.0 && after > before + 10.0,
        "return before {before:.1}, after {after:.1}"
    );
}

#[test]
fn overlapped_collection_gives_the_same_run_as_serial() {
    let run = |overlap: bool| {
        let cfg = LearnerConfig {
            num_envs: 2,
            warmup_steps: 64,
            uniform_warmup: false,
            updates_per_step: 0.5,
            hold_exploration: 0.0,
            seed: 4,
            round_steps: 8,
            overlap,
        };
        let sac = SacConfig {
            hidden: vec![16],
            batch_size: 16,
            ..Default::default()
        };
        let mut l = Learner::new(cfg, sac, vec![PointMass::new(), PointMass::new()]);
        let s = l.run(400);
        (
            s.updates,
            s.last_update.map(|u| u.critic_loss),
            l.sac.act(&[0.1, 0.2, 0.0, 0.0], 1, true),
        )
    };
    let (a, b) = (run(true), run(false));
    assert!(a.0 > 50, "updates happened: {}", a.0);
    assert_eq!(a, b);
}

#[test]
fn a_run_does_not_depend_on_the_number_of_threads() {
    let run = |threads: usize, uniform_warmup: bool| {
        let cfg = LearnerConfig {
            num_envs: 3,
            warmup_steps: 96,
            uniform_warmup,
            updates_per_step: 0.5,
            hold_exploration: 0.0,
            seed: 9,
            round_steps: 8,
            overlap: true,
        };
        let sac = SacConfig {
            hidden: vec![16],
            batch_size: 16,
            ..Default::default()
        };
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let envs = (0..3).map(|_| PointMass::new()).collect();
                let mut l = Learner::new(cfg, sac, envs);
                let s = l.run(480);
                (
                    s.updates,
                    s.episode_returns,
                    l.sac.act(&[0.1, 0.2, 0.0, 0.0], 1, true),
                )
            })
    };
    for uniform in [false, true] {
        let one = run(1, uniform);
        assert!(one.1.len() >= 6, "episodes ended: {}", one.1.len());
        assert_eq!(one, run(3, uniform), "uniform warm-up: {uniform}");
    }
}

/// Hold exploration: in every round (share 1) the environment's goal action is what is taken
/// wherever it is offered (the point mass offers zero force within 0.5 of the origin), the
/// actor's elsewhere; off, the actor's everywhere.
#[test]
fn hold_exploration_takes_the_goal_action_where_offered() {
    let stored = |hold: f64| {
        let cfg = LearnerConfig {
            num_envs: 2,
            warmup_steps: 10_000,
            hold_exploration: hold,
            seed: 1,
            ..Default::default()
        };
        let sac = SacConfig {
            hidden: vec![8, 8],
            ..Default::default()
        };
        let mut learner = Learner::new(cfg, sac, vec![PointMass::new(), PointMass::new()]);
        learner.run(2000);
        let mut batch = getup_rl::Batch::default();
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(2);
        learner.replay.sample(2000, &mut rng, &mut batch);
        let (mut near, mut far) = (Vec::new(), Vec::new());
        for (o, a) in batch.obs.chunks(4).zip(batch.act.chunks(2)) {
            let zero = a.iter().all(|&x| x == 0.0);
            if o[0].hypot(o[1]) < 0.5 {
                near.push(zero);
            } else {
                far.push(zero);
            }
        }
        (near, far)
    };
    let (near, far) = stored(1.0);
    assert!(
        near.len() > 100 && far.len() > 100,
        "{} {}",
        near.len(),
        far.len()
    );
    assert!(near.iter().all(|&z| z), "the hold where offered");
    assert!(far.iter().all(|&z| !z), "the actor elsewhere");
    let (near, _) = stored(0.0);
    assert!(near.iter().all(|&z| !z), "off: never the hold");
}
