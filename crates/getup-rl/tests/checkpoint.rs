//! Checkpoints: a resumed learner is the saved one; bad files give clear errors.

use getup_rl::toy::PointMass;
use getup_rl::{CheckpointError, Learner, LearnerConfig, Policy, SacConfig};

fn learner(seed: u64) -> Learner<PointMass> {
    learner_with(seed, 0.0)
}

fn learner_with(seed: u64, policy_average: f64) -> Learner<PointMass> {
    let cfg = LearnerConfig {
        num_envs: 2,
        warmup_steps: 100,
        updates_per_step: 0.5,
        seed,
        ..Default::default()
    };
    let sac = SacConfig {
        hidden: vec![16, 16],
        batch_size: 32,
        replay_capacity: 10_000,
        policy_average,
        ..Default::default()
    };
    Learner::new(cfg, sac, vec![PointMass::new(), PointMass::new()])
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("getup-ckpt-{}-{name}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

#[test]
fn resume_restores_networks_buffer_and_counters() {
    let mut a = learner(1);
    a.run(400);
    let dir = tmp("resume");
    a.save(
        &dir,
        serde_json::json!({"robot": "point"}),
        serde_json::json!({"episode": 7}),
    )
    .unwrap();
    let mut b = learner(2);
    let (task, extra) = b.resume(&dir).unwrap();
    assert_eq!(task["robot"], "point");
    assert_eq!(extra["episode"], 7);
    assert_eq!(b.transitions, a.transitions);
    assert_eq!(b.replay.len(), a.replay.len());
    assert_eq!(b.normalizer, a.normalizer);
    assert_eq!(b.sac.alpha(), a.sac.alpha());
    let obs = [0.3f32, -0.2, 0.1, 0.0];
    assert_eq!(a.sac.act(&obs, 1, true), b.sac.act(&obs, 1, true));
    // The next update on the same batch is identical: optimiser moments, temperature and the
    // noise generator came back too. (Environments restart episodes, so new data would differ.)
    let mut batch = getup_rl::Batch::default();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(5);
    a.replay.sample(32, &mut rng, &mut batch);
    let (ua, ub) = (a.sac.update(&batch), b.sac.update(&batch));
    assert_eq!(
        (ua.critic_loss, ua.actor_loss),
        (ub.critic_loss, ub.actor_loss)
    );
    // The policy alone loads for inference.
    let mut p = Policy::load(&dir, Some((4, 2))).unwrap();
    assert_eq!(p.act(&obs).len(), 2);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_averaged_policy_is_saved_and_survives_a_resume() {
    let mut a = learner_with(1, 0.05);
    a.run(400);
    let dir = tmp("average");
    a.save(&dir, serde_json::json!({}), serde_json::json!({}))
        .unwrap();
    let raw = [0.3f32, -0.2, 0.1, 0.0];
    let mut obs = raw.to_vec();
    a.normalizer.apply(&mut obs);
    let deployed = a.sac.act(&obs, 1, true);
    // The policy file holds the average (Policy::act normalises itself), not the online actor.
    let mut p = Policy::load(&dir, Some((4, 2))).unwrap();
    assert_eq!(p.act(&raw), deployed);
    assert_ne!(a.sac.sampler(0).act(&obs, 1, true), deployed);
    let mut b = learner_with(2, 0.05);
    b.resume(&dir).unwrap();
    assert_eq!(b.sac.act(&obs, 1, true), deployed);
    // Averaging goes on from the restored average.
    let mut batch = getup_rl::Batch::default();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(5);
    a.replay.sample(32, &mut rng, &mut batch);
    a.sac.update(&batch);
    b.sac.update(&batch);
    assert_eq!(a.sac.act(&obs, 1, true), b.sac.act(&obs, 1, true));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn mismatched_and_corrupt_checkpoints_are_refused() {
    let mut a = learner(1);
    a.run(200);
    let dir = tmp("bad");
    a.save(&dir, serde_json::json!({}), serde_json::json!({}))
        .unwrap();
    match Policy::load(&dir, Some((45, 12))) {
        Err(CheckpointError::Mismatch { message, .. }) => {
            assert!(message.contains("45"), "{message}")
        }
        other => panic!("expected a mismatch, got {:?}", other.err()),
    }
    // A checkpoint of an older getup (its networks as burn records) is named as such.
    std::fs::rename(dir.join("critic.safetensors"), dir.join("critic.bpk")).unwrap();
    match learner(1).resume(&dir) {
        Err(CheckpointError::Mismatch { message, .. }) => {
            assert!(message.contains("older getup"), "{message}")
        }
        other => panic!("expected an older checkpoint, got {:?}", other.err()),
    }
    std::fs::write(dir.join("actor.safetensors"), b"not a tensor file").unwrap();
    match Policy::load(&dir, Some((4, 2))) {
        Err(CheckpointError::Corrupt { path, .. }) => assert!(path.ends_with("actor.safetensors")),
        other => panic!("expected corrupt, got {:?}", other.err()),
    }
    std::fs::write(dir.join("policy.json"), b"{").unwrap();
    assert!(matches!(
        Policy::load(&dir, None),
        Err(CheckpointError::Corrupt { .. })
    ));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_zero_fixed_temperature_survives_a_resume() {
    // Its log is -inf, which JSON cannot hold as a number.
    let make = |seed| {
        let cfg = LearnerConfig {
            num_envs: 2,
            warmup_steps: 64,
            updates_per_step: 0.5,
            seed,
            ..Default::default()
        };
        let sac = SacConfig {
            hidden: vec![8],
            batch_size: 16,
            replay_capacity: 1_000,
            ..SacConfig::authors_fixed_entropy()
        };
        Learner::new(cfg, sac, vec![PointMass::new(), PointMass::new()])
    };
    let mut a = make(1);
    a.run(200);
    assert_eq!(a.sac.alpha(), 0.0);
    let dir = tmp("zero-alpha");
    a.save(&dir, serde_json::json!({}), serde_json::json!({}))
        .unwrap();
    let mut b = make(2);
    b.resume(&dir).unwrap();
    assert_eq!(b.sac.alpha(), 0.0);
    let obs = [0.3f32, -0.2, 0.1, 0.0];
    assert_eq!(a.sac.act(&obs, 1, true), b.sac.act(&obs, 1, true));
    std::fs::remove_dir_all(&dir).ok();
}

/// The learner averages the environments' named metrics over every step it collects, each
/// read before an ended episode resets (the task's reward terms become curve columns so).
#[test]
fn collected_metrics_are_per_step_means_read_before_each_reset() {
    let mut learner = learner_with(0, 0.0);
    // Two environments, 50-step episodes: 100 transitions in rounds of 2 x 16 make 128.
    let stats = learner.run(2 * PointMass::HORIZON);
    let means = stats.metric_means();
    let names: Vec<&str> = means.iter().map(|m| m.0).collect();
    assert_eq!(names, ["reward", "step"]);
    assert_eq!(stats.metric_steps, stats.transitions);
    // Each episode's steps count 1..=50 (its last read before the reset), then the next 1..14.
    let per_env: f64 = (1..=50).chain(1..=14).map(|t| t as f64).sum();
    assert_eq!(stats.transitions, 2 * 64);
    assert!(
        (means[1].1 - 2.0 * per_env / 128.0).abs() < 1e-9,
        "{means:?}"
    );
    // The reward metric sums to the rewards of the finished episodes plus the running ones.
    let finished: f64 = stats.episode_returns.iter().sum();
    assert!(
        means[0].1 * 128.0 >= finished - 1e-6,
        "{means:?} vs {finished}"
    );
}

#[test]
fn a_checkpoint_without_its_replay_buffer_resumes_and_refills_it_before_updating() {
    let mut a = learner(1);
    a.run(400);
    let dir = tmp("no-replay");
    a.save(
        &dir,
        serde_json::json!({}),
        serde_json::json!({"episode": 3}),
    )
    .unwrap();
    std::fs::remove_file(dir.join(getup_rl::checkpoint::REPLAY_FILE)).unwrap();
    let mut b = learner(2);
    let (_, extra) = b.resume(&dir).unwrap();
    assert_eq!(extra["episode"], 3);
    assert_eq!((b.transitions, b.replay.len()), (a.transitions, 0));
    let obs = [0.3f32, -0.2, 0.1, 0.0];
    assert_eq!(a.sac.act(&obs, 1, true), b.sac.act(&obs, 1, true));
    // The warm-up (100 transitions here) is refilled by the policy before any update.
    assert_eq!(b.refilling(), 100);
    let refill = b.run(60);
    assert_eq!(refill.updates, 0);
    assert_eq!(b.refilling(), 100 - b.replay.len());
    let mut updated = 0;
    for _ in 0..10 {
        updated += b.run(60).updates;
    }
    assert_eq!(b.refilling(), 0);
    assert!(updated > 0, "no update after the refill");
    // The same checkpoint with its buffer needs no refill.
    let mut c = learner(2);
    a.save(&dir, serde_json::json!({}), serde_json::json!({}))
        .unwrap();
    c.resume(&dir).unwrap();
    assert_eq!(c.refilling(), 0);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_run_started_from_a_saved_policy_acts_as_it_and_holds_its_actor_while_the_critics_learn() {
    let mut a = learner_with(1, 0.05);
    a.run(400);
    let dir = tmp("warm-start");
    a.save(&dir, serde_json::json!({}), serde_json::json!({}))
        .unwrap();
    let raw = [0.3f32, -0.2, 0.1, 0.0];
    let normalised = |l: &Learner<PointMass>| {
        let mut obs = raw.to_vec();
        l.normalizer.apply(&mut obs);
        obs
    };
    let saved_action = a.sac.act(&normalised(&a), 1, true);

    // Another seed's networks, then the saved policy's actor and normaliser.
    let mut b = learner_with(2, 0.05);
    assert_ne!(b.sac.act(&normalised(&b), 1, true), saved_action);
    b.start_from_policy(&dir, None).unwrap();
    assert_eq!(b.normalizer, a.normalizer);
    assert_eq!(b.sac.act(&normalised(&b), 1, true), saved_action);
    let critic_before = b.sac.critic_params().to_vec();

    // Held: the critics learn, the actor (and what is deployed) does not.
    b.sac.hold_actor_until(60);
    let mut batch = getup_rl::Batch::default();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(5);
    let actor_before = b.sac.actor_params().to_vec();
    for _ in 0..60 {
        assert!(b.sac.actor_held());
        a.replay.sample(32, &mut rng, &mut batch);
        b.sac.update(&batch);
    }
    assert_eq!(b.sac.actor_params(), &actor_before[..]);
    assert_eq!(b.sac.deployed_params(), &actor_before[..]);
    assert_ne!(b.sac.critic_params(), &critic_before[..]);
    // Then the actor learns again.
    assert!(!b.sac.actor_held());
    a.replay.sample(32, &mut rng, &mut batch);
    b.sac.update(&batch);
    assert_ne!(b.sac.actor_params(), &actor_before[..]);

    // Anchored to the saved actor, a run's actor stays near it (its means and its spread)
    // where a free one wanders off.
    let drift = |anchor: f64| {
        let mut l = learner_with(2, 0.0);
        l.start_from_policy(&dir, None).unwrap();
        let start = l.sac.actor_params().to_vec();
        l.sac.anchor_to(start.clone(), anchor).unwrap();
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(9);
        let mut batch = getup_rl::Batch::default();
        for _ in 0..200 {
            a.replay.sample(32, &mut rng, &mut batch);
            l.sac.update(&batch);
        }
        // The network's raw outputs on an observation: each action's mean, then its log-std.
        let obs = normalised(&l);
        let layout = getup_rl::actor::actor_layout(&l.sac.cfg, 4, 2);
        let outputs = |params: &[f32]| {
            let mut tape = getup_rl::kernel::Tape::default();
            getup_rl::kernel::forward(&layout, params, 1, &mut tape, |x| x.copy_from_slice(&obs));
            tape.output
        };
        let (now, then) = (outputs(l.sac.actor_params()), outputs(&start));
        let off =
            |range: std::ops::Range<usize>| range.map(|k| (now[k] - then[k]).abs()).sum::<f32>();
        (off(0..2), off(2..4))
    };
    let (free, anchored) = (drift(0.0), drift(100.0));
    assert!(
        anchored.0 < 0.25 * free.0,
        "mean: anchored {anchored:?}, free {free:?}"
    );
    assert!(
        anchored.1 < 0.25 * free.1,
        "spread: anchored {anchored:?}, free {free:?}"
    );

    // A fading anchor: full until its start, half-way down in the middle, gone at its end;
    // or down to its floor and held there.
    let mut f = learner_with(2, 0.0);
    f.sac.anchor_to(f.sac.actor_params().to_vec(), 2.0).unwrap();
    for (floor, at) in [
        (0.0, [2.0, 2.0, 1.0, 0.0, 0.0]),
        (0.5, [2.0, 2.0, 1.25, 0.5, 0.5]),
    ] {
        f.sac.fade_anchor(100, 100, floor);
        for (updates, weight) in [0, 100, 150, 200, 900].into_iter().zip(at) {
            f.sac.updates = updates;
            assert_eq!(
                f.sac.anchor_weight(),
                weight,
                "floor {floor}, update {updates}"
            );
        }
    }

    // A run saved within the hold holds on after a resume just as long: the hold counts the
    // checkpoint's updates.
    let mut c = learner_with(2, 0.05);
    c.start_from_policy(&dir, None).unwrap();
    c.sac.hold_actor_until(40);
    for _ in 0..25 {
        a.replay.sample(32, &mut rng, &mut batch);
        c.sac.update(&batch);
    }
    let mid = tmp("warm-start-mid-hold");
    c.save(&mid, serde_json::json!({}), serde_json::json!({}))
        .unwrap();
    let mut d = learner_with(3, 0.05);
    d.resume(&mid).unwrap();
    d.sac.hold_actor_until(40);
    for _ in 25..40 {
        assert!(d.sac.actor_held());
        a.replay.sample(32, &mut rng, &mut batch);
        d.sac.update(&batch);
    }
    assert_eq!(d.sac.actor_params(), &actor_before[..]);
    assert!(!d.sac.actor_held());
    std::fs::remove_dir_all(&mid).ok();

    // Another network is refused, naming the file and the field.
    let mut wider = Learner::new(
        LearnerConfig {
            num_envs: 2,
            ..Default::default()
        },
        SacConfig {
            hidden: vec![32, 32],
            ..Default::default()
        },
        vec![PointMass::new(), PointMass::new()],
    );
    let e = wider.start_from_policy(&dir, None).unwrap_err().to_string();
    assert!(
        e.contains("policy.json") && e.contains("sac.hidden is [16, 16]") && e.contains("[32, 32]"),
        "{e}"
    );
    // Other log-std bounds are the same network: a quieter fine-tuning takes the actor as it is
    // (the means it deploys unchanged; only the exploration's spread maps into its bounds).
    let mut quiet = Learner::new(
        LearnerConfig {
            num_envs: 2,
            ..Default::default()
        },
        SacConfig {
            hidden: vec![16, 16],
            log_std_max: 0.05f64.ln(),
            ..Default::default()
        },
        vec![PointMass::new(), PointMass::new()],
    );
    quiet.start_from_policy(&dir, None).unwrap();
    assert_eq!(quiet.sac.actor_params(), &actor_before[..]);
    assert_eq!(quiet.sac.act(&normalised(&quiet), 1, true), saved_action);
    // As is one that observes less than the run, unless the inputs it lacks are appended.
    let appended = getup_rl::AppendedInputs { like: vec![0, 1] };
    let e = b
        .start_from_policy(&dir, Some(&appended))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("observes 4 inputs (+2 appended)") && e.contains("this run observes 4"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_anchor_reads_its_inputs_through_the_saved_policys_normaliser() {
    let mut a = learner_with(1, 0.0);
    a.run(400);
    let dir = tmp("anchor-normaliser");
    a.save(&dir, serde_json::json!({}), serde_json::json!({}))
        .unwrap();
    let saved = Policy::load(&dir, None).unwrap();
    let layout = getup_rl::actor::actor_layout(&a.sac.cfg, 4, 2);
    // The network's raw outputs (means, log-stds) on raw observations through a normaliser.
    let outputs = |params: &[f32], normalizer: &getup_rl::Normalizer, raw: &[f32]| {
        let mut x = raw.to_vec();
        normalizer.apply(&mut x);
        let mut tape = getup_rl::kernel::Tape::default();
        let rows = raw.len() / 4;
        getup_rl::kernel::forward(&layout, params, rows, &mut tape, |i| i.copy_from_slice(&x));
        tape.output
    };
    let mut probe = getup_rl::Batch::default();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(4);
    a.replay.sample(64, &mut rng, &mut probe);
    let deployed = outputs(saved.actor_params(), &saved.meta.normalizer, &probe.obs);

    // A fine-tuning whose normaliser has moved off the policy's (as new postures move it),
    // strongly anchored: through the policy's own normaliser the run's deployed policy stays
    // the saved one, so its actor must move to make up for the shift; through the run's
    // moving normaliser the actor stays put and what it deploys does not.
    let off_deployed = |exact: bool| {
        let mut l = learner_with(2, 0.0);
        l.start_from_policy(&dir, None).unwrap();
        for k in 0..4 {
            l.normalizer.mean[k] += 0.5 * l.normalizer.std(k);
        }
        let actor = l.sac.actor_params().to_vec();
        if exact {
            l.anchor_to(actor, saved.meta.normalizer.clone(), 100.0)
                .unwrap();
        } else {
            l.sac.anchor_to(actor, 100.0).unwrap();
        }
        l.run(1200);
        let now = outputs(l.sac.actor_params(), &l.normalizer, &probe.obs);
        now.iter()
            .zip(&deployed)
            .map(|(p, q)| (p - q).abs())
            .sum::<f32>()
            / now.len() as f32
    };
    let (exact, live) = (off_deployed(true), off_deployed(false));
    assert!(
        exact < 0.5 * live,
        "mean |output - saved|: exact {exact}, live {live}"
    );
    let mut l = learner_with(2, 0.0);
    let err = l
        .anchor_to(
            l.sac.actor_params().to_vec(),
            getup_rl::Normalizer::new(3),
            1.0,
        )
        .unwrap_err();
    assert!(err.contains("3 inputs"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
