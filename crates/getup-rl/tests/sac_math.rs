//! The math of SAC, checked against independent references (the hand-written update against
//! burn's autodiff: `getup_rl::reference`'s tests).

use getup_rl::fused::polyak;
use getup_rl::kernel::squash_batch;
use getup_rl::{Batch, Entropy, Sac, SacConfig};

/// The log-std bounds of the tests' squash (SacConfig's defaults).
const BOUNDS: (f32, f32) = (-5.0, 2.0);

/// The kernel's tanh-Gaussian on one row: means, log-stds (inside [`BOUNDS`]) and noises, one
/// per dimension; returns (actions, log pi of the row).
fn squash(mean: &[f32], log_std: &[f32], eps: &[f32]) -> (Vec<f32>, f32) {
    let (lo, hi) = (BOUNDS.0 as f64, BOUNDS.1 as f64);
    // The raw output whose bounded log-std is `log_std`: (tanh(raw) + 1) (hi - lo) / 2 + lo.
    let raw = log_std
        .iter()
        .map(|&l| ((l as f64 - lo) / (0.5 * (hi - lo)) - 1.0).atanh() as f32);
    let out: Vec<f32> = mean.iter().copied().chain(raw).collect();
    let (mut action, mut logp) = (vec![0.0; mean.len()], vec![0.0; 1]);
    squash_batch(&out, eps, BOUNDS, &mut action, &mut logp, None);
    (action, logp[0])
}

/// Many rows of one dimension at once: (actions, log pi per row).
fn squash_rows(mean: f32, log_std: f32, eps: &[f32]) -> (Vec<f32>, Vec<f32>) {
    let (lo, hi) = (BOUNDS.0 as f64, BOUNDS.1 as f64);
    let raw = ((log_std as f64 - lo) / (0.5 * (hi - lo)) - 1.0).atanh() as f32;
    let out: Vec<f32> = eps.iter().flat_map(|_| [mean, raw]).collect();
    let (mut action, mut logp) = (vec![0.0; eps.len()], vec![0.0; eps.len()]);
    squash_batch(&out, eps, BOUNDS, &mut action, &mut logp, None);
    (action, logp)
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
        let (a, logp) = squash(&[mu], &[log_std], &[eps]);
        let a = a[0] as f64;
        assert!((a - ((mu + log_std.exp() * eps) as f64).tanh()).abs() < 1e-5);
        let want = reference_logp(a, mu as f64, (log_std as f64).exp());
        assert!(
            (logp as f64 - want).abs() < 1e-3,
            "mu {mu} log_std {log_std} eps {eps}: {logp} vs {want}"
        );
    }
    // Two dimensions: log-probs add.
    let (_, lp2) = squash(&[0.5, 2.0], &[-0.7, -1.5], &[1.2, 0.8]);
    let (_, la) = squash(&[0.5], &[-0.7], &[1.2]);
    let (_, lb) = squash(&[2.0], &[-1.5], &[0.8]);
    assert!((lp2 - la - lb).abs() < 1e-5);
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
    let (_, logp) = squash_rows(mu as f32, log_std as f32, &eps);
    let total: f64 = logp
        .iter()
        .zip(&da)
        .map(|(l, d)| (*l as f64).exp() * d)
        .sum();
    assert!((total - 1.0).abs() < 0.01, "integral {total}");
}

#[test]
fn soft_update_moves_target_by_tau() {
    let online = [0.3f32, -1.0, 2.5, 0.0];
    let target = [1.0f32, 1.0, -1.0, 4.0];
    let mixed = |tau: f64| {
        let mut t = target;
        polyak(&mut t, &online, tau);
        t
    };
    // tau = 1 copies the online network; tau = 0 keeps the target; else the weighted mean.
    assert_eq!(mixed(1.0), online);
    assert_eq!(mixed(0.0), target);
    for ((m, o), g) in mixed(0.25).iter().zip(online).zip(target) {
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
        anchor_obs: Vec::new(),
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
        let online = averaged.actor_params().to_vec();
        if expected.is_empty() {
            expected = online;
        } else {
            for (e, o) in expected.iter_mut().zip(online) {
                *e = 0.7 * *e + 0.3 * o;
            }
        }
    }
    let deployed = averaged.deployed_params().to_vec();
    for (d, e) in deployed.iter().zip(&expected) {
        assert!((d - e).abs() < 1e-6, "{d} vs {e}");
    }
    // Off, the deployed actor is the online one; on, they differ after several steps.
    assert_eq!(plain.deployed_params(), plain.actor_params());
    assert_ne!(deployed, averaged.actor_params());
    // Deterministic actions come from the deployed actor.
    let obs = [0.1f32, -0.3, 0.2];
    assert_ne!(plain.act(&obs, 1, true), averaged.act(&obs, 1, true));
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
        let mut p = s.actor_params().to_vec();
        p.extend(s.critic_params());
        p.extend(s.target_params());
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
