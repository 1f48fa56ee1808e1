//! SAC must learn a small continuous-control task; this fails if it does not.

use getup_rl::Env;
use getup_rl::toy::PointMass;
use getup_rl::{Learner, LearnerConfig, SacConfig, evaluate};

#[test]
fn sac_learns_to_hold_a_point_mass_at_the_origin() {
    let cfg = LearnerConfig {
        num_envs: 4,
        warmup_steps: 1000,
        updates_per_step: 0.5,
        seed: 3,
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
    // Before learning: the mean action of an untrained policy.
    let mut env = PointMass::new();
    let score = |learner: &mut Learner<PointMass>, env: &mut PointMass| {
        (0..10u64)
            .map(|s| {
                evaluate(
                    env,
                    &mut learner.sac,
                    &learner.normalizer,
                    |e: &mut PointMass, o: &mut [f32]| e.reset(10_000 + s, o),
                )
                .0
            })
            .sum::<f64>()
            / 10.0
    };
    let before = score(&mut learner, &mut env);
    learner.run(12_000);
    let after = score(&mut learner, &mut env);
    // Optimal play scores ~40 of 50; random drifting scores far less.
    assert!(
        after > 25.0 && after > before + 10.0,
        "return before {before:.1}, after {after:.1}"
    );
}
