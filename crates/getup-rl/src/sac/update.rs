//! The SAC update written out by hand on the agent's flat vectors ([`crate::kernel`]): the
//! critics, the actor through the frozen critics, the temperature, then the target critics and
//! the averaged actor. burn's autodiff version of the same arithmetic is `reference.rs`.

use super::*;

/// Buffers of the hand-written update, kept between updates so that none allocates.
#[derive(Debug, Default, Clone)]
pub(super) struct Workspace {
    actor: Tape,
    anchor: Tape,
    q1: Tape,
    q2: Tape,
    eps: Vec<f32>,
    logp: Vec<f32>,
    y: Vec<f32>,
    q_min: Vec<f32>,
    pi_a: Vec<f32>,
    std: Vec<f32>,
    tanh_raw: Vec<f32>,
    grad_q1: Vec<f32>,
    grad_q2: Vec<f32>,
    grad_in1: Vec<f32>,
    grad_in2: Vec<f32>,
    grad_out: Vec<f32>,
    scratch: Vec<f32>,
    actor_grads: Vec<f32>,
    critic_grads: Vec<f32>,
}

/// The smoothing loss's reference, a measured joint angle in action space, taken before the
/// squash like the mean it is compared with (clamped off +-1, where atanh is infinite).
fn pre_squash(q: f32) -> f32 {
    q.clamp(-0.995, 0.995).atanh()
}

/// Both critics (parameters `params`, the twins one after the other) on rows of (obs, act),
/// into `q1` and `q2`.
#[allow(clippy::too_many_arguments)]
fn forward_twins(
    layout: &MlpLayout,
    params: &[f32],
    q1: &mut Tape,
    q2: &mut Tape,
    obs: &[f32],
    act: &[f32],
    d: usize,
    a: usize,
) {
    let half = layout.len();
    let rows = obs.len() / d;
    for (tape, p) in [(q1, &params[..half]), (q2, &params[half..])] {
        kernel::forward(layout, p, rows, tape, |x| {
            for ((row, o), ac) in x
                .chunks_exact_mut(d + a)
                .zip(obs.chunks_exact(d))
                .zip(act.chunks_exact(a))
            {
                row[..d].copy_from_slice(o);
                row[d..].copy_from_slice(ac);
            }
        });
    }
}

impl Sac {
    /// Temperature, target critics, the averaged actor and the counter: the end of an update.
    /// The target critics and the averaged actor follow the new parameters here unless the
    /// optimiser steps did so already.
    pub(crate) fn finish_update(&mut self, mean_logp: f64, followed: Followed) {
        let follow_here = followed == Followed::NotYet;
        if self.cfg.policy_average > 0.0 {
            if self.averaged.is_empty() {
                self.averaged = self.actor.clone();
            } else if follow_here {
                polyak(&mut self.averaged, &self.actor, self.cfg.policy_average);
            }
        }
        // Temperature: minimise -log_alpha (log pi + target entropy); gradient is -(mean log pi + H).
        if let Entropy::Auto { target_per_dim, .. } = &self.cfg.entropy {
            let target_entropy = target_per_dim * self.act_dim as f64;
            let grad = -(mean_logp + target_entropy);
            self.log_alpha -= self.alpha_opt.step(self.cfg.learning_rate, grad);
        }
        if follow_here {
            polyak(&mut self.target, &self.critic, self.cfg.tau);
        }
        self.updates += 1;
    }

    /// `len` standard normal draws from `rng`, in order.
    pub(crate) fn noise_into(rng: &mut ChaCha8Rng, out: &mut Vec<f32>, len: usize) {
        out.clear();
        out.extend((0..len).map(|_| -> f32 { StandardNormal.sample(rng) }));
    }

    pub(super) fn hand_written_update(&mut self, b: &Batch) -> UpdateStats {
        let (n, d, a) = (b.size, self.obs_dim, self.act_dim);
        let held = self.actor_held();
        let anchor_weight = self.active_anchor_weight();
        let alpha = self.alpha() as f32;
        let bounds = (self.cfg.log_std_min as f32, self.cfg.log_std_max as f32);
        let (al, cl) = (&self.actor_layout, &self.critic_layout);
        let half = cl.len();
        let w = &mut self.work;
        let nf = n as f32;

        // Critic target: y = r + gamma (1 - terminal) (min Q'(s', a') - alpha log pi(a'|s')).
        Self::noise_into(&mut self.rng, &mut w.eps, n * a);
        kernel::forward(al, &self.actor, n, &mut w.actor, |x| {
            x.copy_from_slice(&b.next_obs)
        });
        w.pi_a.resize(n * a, 0.0);
        w.logp.resize(n, 0.0);
        let out = &w.actor.output;
        kernel::squash_batch(out, &w.eps, bounds, &mut w.pi_a, &mut w.logp, None);
        let (q1, q2) = (&mut w.q1, &mut w.q2);
        forward_twins(cl, &self.target, q1, q2, &b.next_obs, &w.pi_a, d, a);
        let (scale, discount) = (self.cfg.reward_scale as f32, self.cfg.discount as f32);
        w.y.clear();
        w.y.extend((0..n).map(|r| {
            let next_q = w.q1.output[r].min(w.q2.output[r]) - w.logp[r] * alpha;
            b.reward[r] * scale + (1.0 - b.terminal[r]) * (next_q * discount)
        }));

        // Critics: mean (Q1 - y)^2 + mean (Q2 - y)^2.
        let params = &self.critic;
        forward_twins(cl, params, &mut w.q1, &mut w.q2, &b.obs, &b.act, d, a);
        let q_mean = w.q1.output.iter().map(|&q| q as f64).sum::<f64>() / n as f64;
        let mut critic_loss = 0.0f64;
        for (tape, grad) in [(&w.q1, &mut w.grad_q1), (&w.q2, &mut w.grad_q2)] {
            grad.clear();
            grad.extend(
                tape.output
                    .iter()
                    .zip(&w.y)
                    .map(|(q, y)| 2.0 * (q - y) / nf),
            );
            critic_loss += tape
                .output
                .iter()
                .zip(&w.y)
                .map(|(q, y)| ((q - y) as f64).powi(2))
                .sum::<f64>()
                / n as f64;
        }
        w.critic_grads.resize(2 * half, 0.0);
        let (g1, g2) = w.critic_grads.split_at_mut(half);
        let twins = [
            (&params[..half], &w.q1, &mut w.grad_q1, g1),
            (&params[half..], &w.q2, &mut w.grad_q2, g2),
        ];
        for (p, tape, grad_q, grads) in twins {
            kernel::backward(cl, p, tape, grad_q, Some(grads), None, &mut w.scratch);
        }
        if !critic_loss.is_finite() || !w.critic_grads.iter().all(|g| g.is_finite()) {
            self.fault = Some(format!(
                "update {}: the critic loss or its gradient is not finite (loss {critic_loss})",
                self.updates + 1
            ));
            return UpdateStats::default();
        }
        let target = Some((&mut self.target[..], self.cfg.tau));
        let lr = self.cfg.learning_rate;
        self.critic_opt
            .step(lr, &mut self.critic, &w.critic_grads, target);

        // Actor: alpha log pi - min Q(s, a~pi) + lambda |mu - atanh(q_measured)|^2.
        Self::noise_into(&mut self.rng, &mut w.eps, n * a);
        kernel::forward(al, &self.actor, n, &mut w.actor, |x| {
            x.copy_from_slice(&b.obs)
        });
        for v in [&mut w.std, &mut w.tanh_raw] {
            v.resize(n * a, 0.0);
        }
        let keep = Some((&mut w.std[..], &mut w.tanh_raw[..]));
        let out = &w.actor.output;
        kernel::squash_batch(out, &w.eps, bounds, &mut w.pi_a, &mut w.logp, keep);
        let params = &self.critic;
        forward_twins(cl, params, &mut w.q1, &mut w.q2, &b.obs, &w.pi_a, d, a);
        // d(-mean min Q)/dQ: -1/n into the smaller twin of each row.
        w.q_min.clear();
        w.grad_q1.clear();
        w.grad_q2.clear();
        for (&q1, &q2) in w.q1.output.iter().zip(&w.q2.output) {
            let first = q1 <= q2;
            w.q_min.push(if first { q1 } else { q2 });
            w.grad_q1.push(if first { -1.0 / nf } else { 0.0 });
            w.grad_q2.push(if first { 0.0 } else { -1.0 / nf });
        }
        let twins = [
            (&params[..half], &w.q1, &mut w.grad_q1, &mut w.grad_in1),
            (&params[half..], &w.q2, &mut w.grad_q2, &mut w.grad_in2),
        ];
        for (p, tape, grad_q, grad_in) in twins {
            kernel::backward(cl, p, tape, grad_q, None, Some(grad_in), &mut w.scratch);
        }
        let lambda = self.cfg.smoothing as f32;
        let (lo, hi) = bounds;
        w.grad_out.resize(n * 2 * a, 0.0);
        let (mut policy_term, mut smoothing, mut anchoring) = (0.0f64, 0.0f64, 0.0f64);
        if let Some((anchor, _)) = self.anchor.as_ref().filter(|_| anchor_weight > 0.0) {
            let inputs = if b.anchor_obs.is_empty() {
                &b.obs
            } else {
                &b.anchor_obs
            };
            kernel::forward(al, anchor, n, &mut w.anchor, |x| x.copy_from_slice(inputs));
        }
        for r in 0..n {
            policy_term += (alpha * w.logp[r] - w.q_min[r]) as f64;
            for j in 0..a {
                let k = r * a + j;
                let mean = w.actor.output[r * 2 * a + j];
                let diff = mean - pre_squash(b.reference[k]);
                smoothing += (diff * diff) as f64;
                let action = w.pi_a[k];
                let grad_action = w.grad_in1[r * (d + a) + d + j] + w.grad_in2[r * (d + a) + d + j];
                // d log pi / du = 2 tanh(u); d tanh(u) / du = 1 - tanh(u)^2.
                let grad_u = alpha / nf * 2.0 * action + grad_action * (1.0 - action * action);
                let grad_log_std = grad_u * w.std[k] * w.eps[k] - alpha / nf;
                let t = w.tanh_raw[k];
                w.grad_out[r * 2 * a + j] = grad_u + lambda * 2.0 * diff / nf;
                w.grad_out[r * 2 * a + a + j] = grad_log_std * 0.5 * (hi - lo) * (1.0 - t * t);
                if anchor_weight > 0.0 {
                    // Both raw outputs, the mean and the log-std: the anchor keeps the saved
                    // policy's spread too, which an entropy bonus still at its start would widen.
                    for k in [r * 2 * a + j, r * 2 * a + a + j] {
                        let off = w.actor.output[k] - w.anchor.output[k];
                        anchoring += (off * off) as f64;
                        w.grad_out[k] += anchor_weight * 2.0 * off / nf;
                    }
                }
            }
        }
        let (policy_term, smoothing) = (policy_term / n as f64, smoothing / n as f64);
        let anchoring = anchoring / n as f64;
        w.actor_grads.resize(al.len(), 0.0);
        kernel::backward(
            al,
            &self.actor,
            &w.actor,
            &mut w.grad_out,
            Some(&mut w.actor_grads),
            None,
            &mut w.scratch,
        );
        if !(policy_term + anchoring).is_finite() || !w.actor_grads.iter().all(|g| g.is_finite()) {
            // The critics took this update's step already; the actor and the rest do not.
            self.fault = Some(format!(
                "update {}: the actor loss or its gradient is not finite (loss {policy_term})",
                self.updates + 1
            ));
            return UpdateStats::default();
        }
        if !held {
            let average = self.cfg.policy_average;
            let averaged = (average > 0.0 && !self.averaged.is_empty())
                .then(|| (&mut self.averaged[..], average));
            self.actor_opt
                .step(lr, &mut self.actor, &w.actor_grads, averaged);
        }
        let mean_logp = w.logp.iter().map(|&l| l as f64).sum::<f64>() / n as f64;
        self.finish_update(mean_logp, Followed::InTheStep);
        UpdateStats {
            critic_loss,
            actor_loss: policy_term
                + self.cfg.smoothing * smoothing
                + anchor_weight as f64 * anchoring,
            smoothing_loss: smoothing,
            alpha: alpha as f64,
            entropy: -mean_logp,
            q_mean,
        }
    }
}
