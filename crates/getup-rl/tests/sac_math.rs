//! The math of SAC, checked against independent references.

use burn::prelude::*;
use burn::tensor::TensorData;
use getup_rl::nets::Critic;
use getup_rl::sac::{soft_update, tanh_gaussian_sample};
use getup_rl::{Batch, Entropy, Sac, SacConfig};

fn t(v: &[f32], rows: usize, cols: usize) -> Tensor<2> {
    Tensor::from_data(TensorData::new(v.to_vec(), [rows, cols]), &Device::flex())
}

fn vals(x: Tensor<2>) -> Vec<f32> {
    x.into_data().try_to_vec::<f32>().unwrap()
}

/// log-density of a = tanh(u), u ~ N(mu, sigma^2), by change of variables with a numerical
/// derivative of atanh.
fn reference_logp(a: f64, mu: f64, sigma: f64) -> f64 {
    let u = a.atanh();
    let h = 1e-6;
    let du_da = ((a + h).atanh() - (a - h).atanh()) / (2.0 * h);
    let normal = (-(u - mu).powi(2) / (2.0 * sigma * sigma)).exp()
        / (sigma * (2.0 * std::f64::consts::PI).sqrt());
    (normal * du_da).ln()
}

#[test]
fn tanh_gaussian_log_prob_matches_numerical_reference() {
    let cases = [
        (0.0f32, 0.0f32, 0.3f32),
        (0.5, -0.7, 1.2),
        (-1.0, 0.2, -0.4),
        (2.0, -1.5, 0.8),
    ];
    for &(mu, log_std, eps) in &cases {
        let (a, logp) = tanh_gaussian_sample(t(&[mu], 1, 1), t(&[log_std], 1, 1), t(&[eps], 1, 1));
        let a = vals(a)[0] as f64;
        let want = reference_logp(a, mu as f64, (log_std as f64).exp());
        let got = vals(logp)[0] as f64;
        assert!(
            (got - want).abs() < 1e-3,
            "mu {mu} log_std {log_std} eps {eps}: {got} vs {want}"
        );
    }
    // Two dimensions: log-probs add.
    let (_, lp2) = tanh_gaussian_sample(
        t(&[0.5, 2.0], 1, 2),
        t(&[-0.7, -1.5], 1, 2),
        t(&[1.2, 0.8], 1, 2),
    );
    let (_, la) = tanh_gaussian_sample(t(&[0.5], 1, 1), t(&[-0.7], 1, 1), t(&[1.2], 1, 1));
    let (_, lb) = tanh_gaussian_sample(t(&[2.0], 1, 1), t(&[-1.5], 1, 1), t(&[0.8], 1, 1));
    assert!((vals(lp2)[0] - vals(la)[0] - vals(lb)[0]).abs() < 1e-5);
}

#[test]
fn tanh_gaussian_density_integrates_to_one() {
    // Numerical integral of exp(log pi(a)) over a in (-1, 1), via the sampler's formula.
    let (mu, log_std) = (0.4f64, -0.3f64);
    let sigma = log_std.exp();
    let n = 20_000;
    let mut eps = Vec::with_capacity(n);
    let mut da = Vec::with_capacity(n);
    for k in 0..n {
        let a0 = -1.0 + 2.0 * (k as f64) / n as f64;
        let a1 = -1.0 + 2.0 * (k as f64 + 1.0) / n as f64;
        let mid = 0.5 * (a0 + a1);
        eps.push(((mid.atanh() - mu) / sigma) as f32);
        da.push(a1 - a0);
    }
    let (_, logp) = tanh_gaussian_sample(
        t(&vec![mu as f32; n], n, 1),
        t(&vec![log_std as f32; n], n, 1),
        t(&eps, n, 1),
    );
    let total: f64 = vals(logp)
        .iter()
        .zip(&da)
        .map(|(l, d)| (*l as f64).exp() * d)
        .sum();
    assert!((total - 1.0).abs() < 0.01, "integral {total}");
}

#[test]
fn twin_q_minimum_is_elementwise() {
    let c = Critic::new(3, 2, &[8], &Device::flex());
    let obs = t(&[0.1, -0.2, 0.3, 1.0, 0.5, -0.5], 2, 3);
    let act = t(&[0.2, -0.1, 0.9, 0.4], 2, 2);
    let (q1, q2) = c.forward(obs.clone(), act.clone());
    let m = vals(c.min_q(obs, act));
    for ((a, b), m) in vals(q1).iter().zip(vals(q2)).zip(m) {
        assert_eq!(m, a.min(b));
    }
}

#[test]
fn soft_update_moves_target_by_tau() {
    let dev = Device::flex();
    let online = Critic::new(3, 1, &[4], &dev);
    let target = Critic::new(3, 1, &[4], &dev);
    let x = t(&[0.3, -0.1, 0.8, 0.5], 1, 4);
    let get = |c: &Critic| {
        let (q1, _) = c.forward(x.clone().narrow(1, 0, 3), x.clone().narrow(1, 3, 1));
        vals(q1)[0]
    };
    // tau = 1 copies the online network; tau = 0 keeps the target.
    assert_eq!(
        get(&soft_update(target.clone(), &online, 1.0)),
        get(&online)
    );
    assert_eq!(
        get(&soft_update(target.clone(), &online, 0.0)),
        get(&target)
    );
    // Parameters are averaged: check on the records (weights), tau = 0.25.
    let mixed = soft_update(target.clone(), &online, 0.25);
    let flat = |c: &Critic| {
        let mut all = Vec::new();
        struct V<'a>(&'a mut Vec<f32>);
        impl burn::module::ModuleVisitor for V<'_> {
            fn visit_float<const D: usize>(&mut self, p: &burn::module::Param<Tensor<D>>) {
                self.0
                    .extend(p.val().into_data().try_to_vec::<f32>().unwrap());
            }
        }
        c.visit(&mut V(&mut all));
        all
    };
    for ((m, o), g) in flat(&mixed).iter().zip(flat(&online)).zip(flat(&target)) {
        assert!((m - (0.25 * o + 0.75 * g)).abs() < 1e-6);
    }
}

fn batch(n: usize, d: usize, a: usize) -> Batch {
    Batch {
        size: n,
        obs: (0..n * d)
            .map(|i| ((i * 7 % 13) as f32 / 13.0) - 0.5)
            .collect(),
        act: (0..n * a)
            .map(|i| ((i * 5 % 11) as f32 / 11.0) - 0.5)
            .collect(),
        reward: (0..n).map(|i| (i % 3) as f32).collect(),
        next_obs: (0..n * d)
            .map(|i| ((i * 3 % 17) as f32 / 17.0) - 0.5)
            .collect(),
        terminal: vec![0.0; n],
        reference: vec![0.0; n * a],
    }
}

#[test]
fn temperature_falls_when_entropy_is_above_target_and_rises_below() {
    // Entropy far above target (target -100 per dim): alpha must decrease.
    let cfg = SacConfig {
        hidden: vec![16],
        entropy: Entropy::Auto {
            initial_alpha: 0.5,
            target_per_dim: -100.0,
        },
        ..Default::default()
    };
    let mut sac = Sac::new(cfg, 3, 2, 0);
    let b = batch(32, 3, 2);
    let a0 = sac.alpha();
    for _ in 0..5 {
        sac.update(&b);
    }
    assert!(sac.alpha() < a0, "alpha {} -> {}", a0, sac.alpha());
    // Entropy far below target (target +100 per dim): alpha must increase.
    let cfg = SacConfig {
        hidden: vec![16],
        entropy: Entropy::Auto {
            initial_alpha: 0.5,
            target_per_dim: 100.0,
        },
        ..Default::default()
    };
    let mut sac = Sac::new(cfg, 3, 2, 0);
    for _ in 0..5 {
        sac.update(&b);
    }
    assert!(sac.alpha() > a0);
}

#[test]
fn critic_regresses_toward_reward_on_terminal_transitions() {
    // All transitions terminal: the target is the reward, so the critic loss must fall.
    let cfg = SacConfig {
        hidden: vec![32, 32],
        learning_rate: 3e-3,
        ..Default::default()
    };
    let mut sac = Sac::new(cfg, 3, 2, 1);
    let mut b = batch(64, 3, 2);
    b.terminal = vec![1.0; 64];
    b.reward = (0..64).map(|i| 2.0 * b.obs[3 * i] + b.act[2 * i]).collect();
    let first = sac.update(&b).critic_loss;
    let mut last = first;
    for _ in 0..200 {
        last = sac.update(&b).critic_loss;
    }
    assert!(last < 0.05 * first, "critic loss {first} -> {last}");
}

#[test]
fn same_seed_same_updates() {
    let run = || {
        let mut sac = Sac::new(
            SacConfig {
                hidden: vec![16],
                ..Default::default()
            },
            3,
            2,
            9,
        );
        let b = batch(16, 3, 2);
        (0..3)
            .map(|_| sac.update(&b).actor_loss)
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

#[test]
fn policy_average_is_an_ema_of_the_actor_and_leaves_learning_unchanged() {
    use getup_rl::fused::flatten;
    let cfg = |policy_average| SacConfig {
        hidden: vec![16],
        learning_rate: 1e-2,
        policy_average,
        ..Default::default()
    };
    let (mut plain, mut averaged) = (Sac::new(cfg(0.0), 3, 2, 4), Sac::new(cfg(0.3), 3, 2, 4));
    let b = batch(16, 3, 2);
    let mut expected: Vec<f32> = Vec::new();
    for _ in 0..4 {
        let (up, ua) = (plain.update(&b), averaged.update(&b));
        assert_eq!(up.actor_loss, ua.actor_loss, "averaging changed learning");
        let online = flatten(&averaged.actor());
        if expected.is_empty() {
            expected = online;
        } else {
            for (e, o) in expected.iter_mut().zip(online) {
                *e = 0.7 * *e + 0.3 * o;
            }
        }
    }
    let deployed = flatten(&averaged.deployed_actor());
    for (d, e) in deployed.iter().zip(&expected) {
        assert!((d - e).abs() < 1e-6, "{d} vs {e}");
    }
    // Off, the deployed actor is the online one; on, they differ after several steps.
    assert_eq!(flatten(&plain.deployed_actor()), flatten(&plain.actor()));
    assert_ne!(deployed, flatten(&averaged.actor()));
    // Deterministic actions come from the deployed actor.
    let obs = [0.1f32, -0.3, 0.2];
    assert_ne!(plain.act(&obs, 1, true), averaged.act(&obs, 1, true));
}

#[test]
fn hand_written_update_matches_autodiff() {
    use getup_rl::fused::flatten;
    // Non-zero references and terminals, a smoothing weight large enough to matter, and a
    // learning rate that moves the networks visibly, so every gradient term shows.
    let cfg = SacConfig {
        hidden: vec![32, 24],
        learning_rate: 3e-3,
        smoothing: 0.1,
        policy_average: 0.2,
        ..Default::default()
    };
    let (d, a, n) = (5, 3, 48);
    let mut b = batch(n, d, a);
    b.terminal = (0..n).map(|i| (i % 5 == 0) as u8 as f32).collect();
    b.reference = (0..n * a)
        .map(|i| ((i * 11 % 19) as f32 / 10.0) - 0.9)
        .collect();
    let (mut fast, mut reference) = (Sac::new(cfg.clone(), d, a, 3), Sac::new(cfg, d, a, 3));
    let close = |x: &[f32], y: &[f32], what: &str| {
        let scale = y.iter().map(|v| v.abs()).fold(0.0f32, f32::max);
        for (i, (p, q)) in x.iter().zip(y).enumerate() {
            assert!(
                (p - q).abs() <= 1e-4 * scale.max(1.0),
                "{what}[{i}]: {p} vs {q}"
            );
        }
    };
    let before = flatten(&reference.actor());
    for step in 0..6 {
        let (f, r) = (fast.update(&b), reference.update_autodiff(&b));
        for (x, y, what) in [
            (f.critic_loss, r.critic_loss, "critic loss"),
            (f.actor_loss, r.actor_loss, "actor loss"),
            (f.smoothing_loss, r.smoothing_loss, "smoothing loss"),
            (f.entropy, r.entropy, "entropy"),
            (f.q_mean, r.q_mean, "mean Q"),
            (f.alpha, r.alpha, "alpha"),
        ] {
            assert!(
                (x - y).abs() <= 1e-4 * y.abs().max(1.0),
                "step {step} {what}: {x} vs {y}"
            );
        }
        for (x, y, what) in [
            (flatten(&fast.actor()), flatten(&reference.actor()), "actor"),
            (
                flatten(&fast.critic()),
                flatten(&reference.critic()),
                "critic",
            ),
            (
                flatten(&fast.target()),
                flatten(&reference.target()),
                "target",
            ),
        ] {
            close(&x, &y, what);
        }
    }
    close(
        &flatten(&fast.deployed_actor()),
        &flatten(&reference.deployed_actor()),
        "average",
    );
    assert_ne!(before, flatten(&fast.actor()), "the actor moved");
    // The two can be mixed: an autodiff update after hand-written ones starts from their state.
    let (f, r) = (fast.update_autodiff(&b), reference.update(&b));
    assert!((f.actor_loss - r.actor_loss).abs() <= 1e-4 * r.actor_loss.abs().max(1.0));
}

#[test]
fn removed_settings_read_from_older_files_only_where_they_did_nothing() {
    // A policy header of a build that had them: all inert.
    let old = r#"{"initial_log_std": null, "actor_delay_updates": 0, "actor_learning_rate": null}"#;
    let cfg: SacConfig = serde_json::from_str(old).unwrap();
    assert!(cfg.check().is_ok());
    assert!(
        !serde_json::to_string(&cfg)
            .unwrap()
            .contains("initial_log_std")
    );
    // A run that used one asks for something that no longer exists: refused by name.
    for (key, value) in [
        ("initial_log_std", "-4.0"),
        ("actor_delay_updates", "40000"),
        ("actor_learning_rate", "3e-5"),
    ] {
        let cfg: SacConfig = serde_json::from_str(&format!("{{\"{key}\": {value}}}")).unwrap();
        let err = cfg.check().unwrap_err();
        assert!(err.contains(key) && err.contains("removed"), "{err}");
    }
}

#[test]
fn a_non_finite_loss_stops_the_updates_before_any_parameter_changes() {
    let cfg = SacConfig {
        hidden: vec![16],
        ..Default::default()
    };
    let mut sac = Sac::new(cfg, 3, 2, 0);
    let good = batch(32, 3, 2);
    sac.update(&good);
    assert!(sac.fault().is_none());
    let params = |s: &Sac| {
        let mut p = getup_rl::fused::flatten(&s.actor());
        p.extend(getup_rl::fused::flatten(&s.critic()));
        p.extend(getup_rl::fused::flatten(&s.target()));
        p
    };
    let before = (params(&sac), sac.alpha(), sac.updates);
    let mut bad = batch(32, 3, 2);
    bad.reward[5] = f32::NAN;
    sac.update(&bad);
    let fault = sac.fault().expect("the NaN reward is caught").to_string();
    assert!(fault.contains("critic loss"), "{fault}");
    // Later updates, even on good data, change nothing either.
    sac.update(&good);
    assert_eq!((params(&sac), sac.alpha(), sac.updates), before);
    assert!(sac.non_finite_network().is_none());
}
