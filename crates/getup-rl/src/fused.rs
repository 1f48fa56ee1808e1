//! AdamW and Polyak averaging over a module's parameters as one flat vector, each in one pass.
//!
//! burn's AdamW runs about 14 tensor operations per parameter tensor, each a pass over memory
//! with its own allocation, and the Polyak update four more: profiled on this machine they took
//! 1.5 of the 8 ms of a SAC update (batch 128), more than the critic's own backward pass at
//! small batch. Here one loop reads parameter, gradient and both moments once. The arithmetic
//! is burn's AdamW's (`adamw_matches_burns_adamw` checks it step by step).

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::prelude::*;
use burn::tensor::{Gradients, TensorData};

/// Every float parameter of a module, flattened and concatenated in visiting order.
struct Flatten(Vec<f32>);
impl ModuleVisitor for Flatten {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let data = param.val().into_data();
        self.0
            .extend_from_slice(data.as_slice::<f32>().expect("f32 parameters"));
    }
}

/// Gradients of every float parameter, flattened like [`Flatten`]; zero where a parameter
/// took no part in the loss.
struct FlattenGrads<'a> {
    grads: &'a mut Gradients,
    out: &'a mut Vec<f32>,
}
impl ModuleVisitor for FlattenGrads<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let val = param.val();
        // Removed rather than read: the gradient's buffer is then this tensor's alone and
        // comes out without a copy.
        match val.grad_remove(self.grads) {
            Some(g) => self
                .out
                .extend_from_slice(g.into_data().as_slice::<f32>().expect("f32 gradients")),
            None => self
                .out
                .extend(std::iter::repeat_n(0.0, val.shape().num_elements())),
        }
    }
}

/// Writes a flat vector back into a module's parameters (ids kept, so the module stays the
/// same module to autodiff and to records).
struct Unflatten<'a> {
    values: &'a [f32],
    at: usize,
}
impl ModuleMapper for Unflatten<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (values, at) = (self.values, &mut self.at);
        param.map(|t| {
            let dims = t.dims();
            let n = t.shape().num_elements();
            let fresh = Tensor::<D>::from_data(
                TensorData::new(values[*at..*at + n].to_vec(), dims),
                &t.device(),
            );
            *at += n;
            if t.is_autodiff() {
                fresh.autodiff().require_grad()
            } else {
                fresh
            }
        })
    }
}

/// The parameters of `module` as one vector.
pub fn flatten<M: Module>(module: &M) -> Vec<f32> {
    let mut f = Flatten(Vec::new());
    module.visit(&mut f);
    f.0
}

/// `module` with its parameters replaced by `values` (in [`flatten`]'s order).
pub fn unflatten<M: Module>(module: M, values: &[f32]) -> M {
    let mut u = Unflatten { values, at: 0 };
    let m = module.map(&mut u);
    assert_eq!(u.at, values.len(), "flat vector does not fit the module");
    m
}

/// target <- tau * online + (1 - tau) * target, parameter by parameter (same architecture).
pub fn soft_update<M: Module>(target: M, online: &M, tau: f64) -> M {
    let mut values = flatten(&target);
    polyak(&mut values, &flatten(online), tau);
    unflatten(target, &values)
}

/// target <- tau * online + (1 - tau) * target on flat vectors.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl", "x86_64+avx2+fma"))]
pub fn polyak(target: &mut [f32], online: &[f32], tau: f64) {
    assert_eq!(target.len(), online.len(), "same architecture");
    let (tau, keep) = (tau as f32, 1.0 - tau as f32);
    for (t, o) in target.iter_mut().zip(online) {
        *t = keep * *t + tau * o;
    }
}

/// AdamW (decoupled weight decay) with its moments as flat vectors.
///
/// It keeps the module's parameters as a flat copy between steps (reading them back out of
/// the module cost as much as the update): whoever replaces the module's parameters by other
/// means (loading a checkpoint) calls [`AdamW::forget_params`].
#[derive(Debug, Clone)]
pub struct AdamW {
    pub beta_1: f32,
    pub beta_2: f32,
    pub epsilon: f32,
    pub weight_decay: f32,
    /// Steps taken (for the bias corrections).
    pub time: i32,
    moment_1: Vec<f32>,
    moment_2: Vec<f32>,
    params: Vec<f32>,
    grads: Vec<f32>,
}

impl AdamW {
    /// Adam's usual betas (0.9, 0.999).
    pub fn new(epsilon: f32, weight_decay: f32) -> AdamW {
        AdamW {
            beta_1: 0.9,
            beta_2: 0.999,
            epsilon,
            weight_decay,
            time: 0,
            moment_1: Vec::new(),
            moment_2: Vec::new(),
            params: Vec::new(),
            grads: Vec::new(),
        }
    }

    /// One step on `module` from the gradients of a loss that it took part in (its entries
    /// are taken out of `grads`).
    pub fn step<M: Module>(&mut self, lr: f64, module: M, grads: &mut Gradients) -> M {
        if self.params.is_empty() {
            self.params = flatten(&module);
        }
        let mut buf = std::mem::take(&mut self.grads);
        buf.clear();
        module.visit(&mut FlattenGrads {
            grads,
            out: &mut buf,
        });
        let mut params = std::mem::take(&mut self.params);
        self.apply(lr, &mut params, &buf);
        let module = unflatten(module, &params);
        (self.params, self.grads) = (params, buf);
        module
    }

    /// The module's parameters after the last step (empty before the first).
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// Sets the flat parameters when none are held yet (before a first [`AdamW::step_flat`]).
    pub fn hold_params(&mut self, params: impl FnOnce() -> Vec<f32>) {
        if self.params.is_empty() {
            self.params = params();
        }
    }

    /// One step on the held parameters from their flat gradient; then, when given,
    /// `follower <- (1 - tau) follower + tau params` in the same pass (exactly [`polyak`]'s
    /// arithmetic).
    pub fn step_flat(&mut self, lr: f64, grads: &[f32], follower: Option<(&mut [f32], f64)>) {
        let mut params = std::mem::take(&mut self.params);
        assert!(!params.is_empty(), "hold_params before step_flat");
        self.apply_followed(lr, &mut params, grads, follower);
        self.params = params;
    }

    /// Drops the flat copy of the parameters: the next step reads them from the module.
    pub fn forget_params(&mut self) {
        self.params.clear();
    }

    /// The update itself, on flat slices.
    pub fn apply(&mut self, lr: f64, params: &mut [f32], grads: &[f32]) {
        self.apply_followed(lr, params, grads, None)
    }

    fn apply_followed(
        &mut self,
        lr: f64,
        params: &mut [f32],
        grads: &[f32],
        follower: Option<(&mut [f32], f64)>,
    ) {
        assert_eq!(params.len(), grads.len());
        if self.moment_1.is_empty() {
            self.moment_1 = vec![0.0; params.len()];
            self.moment_2 = vec![0.0; params.len()];
        }
        assert_eq!(
            self.moment_1.len(),
            params.len(),
            "optimiser of another module"
        );
        self.time += 1;
        let (b1, b2) = (self.beta_1, self.beta_2);
        let c1 = 1.0 / (1.0 - b1.powi(self.time));
        let c2 = 1.0 / (1.0 - b2.powi(self.time));
        let decay = (1.0 - lr * self.weight_decay as f64) as f32;
        let lr = lr as f32;
        let step = AdamStep {
            b1,
            b2,
            c1,
            c2,
            decay,
            lr,
            eps: self.epsilon,
        };
        let (m1, m2) = (&mut self.moment_1, &mut self.moment_2);
        match follower {
            Some((follower, tau)) => {
                assert_eq!(follower.len(), params.len(), "follower of another module");
                adam_elementwise_followed(step, params, grads, m1, m2, follower, tau as f32)
            }
            None => adam_elementwise(step, params, grads, m1, m2),
        }
    }

    /// Writes the moments and step count (little-endian: time, length, first, second moments).
    pub fn save(&self, path: &std::path::Path) -> std::io::Result<()> {
        use std::io::Write;
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        f.write_all(&self.time.to_le_bytes())?;
        f.write_all(&(self.moment_1.len() as u64).to_le_bytes())?;
        for x in self.moment_1.iter().chain(&self.moment_2) {
            f.write_all(&x.to_le_bytes())?;
        }
        f.flush()
    }

    /// Reads what [`AdamW::save`] wrote; `expect` parameters, or an error that says why not.
    pub fn load(&mut self, path: &std::path::Path, expect: usize) -> std::io::Result<()> {
        let bad = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidData, m);
        let bytes = std::fs::read(path)?;
        if bytes.len() < 12 {
            return Err(bad(format!("{} bytes: too short", bytes.len())));
        }
        let time = i32::from_le_bytes(bytes[0..4].try_into().expect("4 bytes"));
        let n = u64::from_le_bytes(bytes[4..12].try_into().expect("8 bytes")) as usize;
        if n != expect && n != 0 {
            return Err(bad(format!(
                "moments of {n} parameters, the network has {expect}"
            )));
        }
        if bytes.len() != 12 + 8 * n {
            return Err(bad(format!(
                "{} bytes where {n} parameters need {}",
                bytes.len(),
                12 + 8 * n
            )));
        }
        let floats: Vec<f32> = bytes[12..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
            .collect();
        self.time = time;
        self.moment_1 = floats[..n].to_vec();
        self.moment_2 = floats[n..].to_vec();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::Mlp;
    use burn::optim::{AdamWConfig, GradientsParams};

    fn loss(net: &Mlp, device: &Device, step: usize) -> Tensor<1> {
        let x: Vec<f32> = (0..24)
            .map(|i| ((i * 7 + step) % 11) as f32 / 5.0 - 1.0)
            .collect();
        let x = Tensor::<2>::from_data(TensorData::new(x, [6, 4]), device);
        net.forward(x).square().mean()
    }

    #[test]
    fn adamw_matches_burns_adamw() {
        let device = Device::flex().autodiff();
        let start = Mlp::new(4, &[8], 3, &device);
        let mut burn_opt = AdamWConfig::new()
            .with_epsilon(1e-8)
            .with_weight_decay(0.01)
            .init();
        let mut ours = AdamW::new(1e-8, 0.01);
        let (mut a, mut b) = (start.clone(), start);
        for step in 0..6 {
            let ga = GradientsParams::from_grads(loss(&a, &device, step).backward(), &a);
            a = burn_opt.step(1e-2, a, ga);
            let mut gb = loss(&b, &device, step).backward();
            b = ours.step(1e-2, b, &mut gb);
        }
        let (fa, fb) = (flatten(&a), flatten(&b));
        let moved = flatten(&Mlp::new(4, &[8], 3, &device)).len();
        assert_eq!(fa.len(), moved);
        for (x, y) in fa.iter().zip(&fb) {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
        assert_eq!(ours.params(), &fb[..]);
        // A module replaced behind the optimiser's back is read afresh once it is told.
        let other = Mlp::new(4, &[8], 3, &device);
        let other_params = flatten(&other);
        ours.forget_params();
        let mut g = loss(&other, &device, 0).backward();
        let stepped = flatten(&ours.step(1e-9, other, &mut g));
        for (x, y) in stepped.iter().zip(&other_params) {
            assert!((x - y).abs() < 1e-6);
        }
    }

    #[test]
    fn moments_survive_a_round_trip_and_refuse_another_network() {
        let mut opt = AdamW::new(1e-8, 0.0);
        let mut p = vec![0.5f32, -1.0, 2.0];
        opt.apply(1e-3, &mut p, &[0.1, 0.2, -0.3]);
        let path = std::env::temp_dir().join(format!("getup-adamw-{}", std::process::id()));
        opt.save(&path).unwrap();
        let mut back = AdamW::new(1e-8, 0.0);
        back.load(&path, 3).unwrap();
        assert_eq!(
            (back.time, &back.moment_1, &back.moment_2),
            (opt.time, &opt.moment_1, &opt.moment_2)
        );
        let err = AdamW::new(1e-8, 0.0).load(&path, 4).unwrap_err();
        assert!(err.to_string().contains("4"), "{err}");
        std::fs::remove_file(&path).ok();
    }
}

/// One AdamW step's constants.
#[derive(Clone, Copy)]
struct AdamStep {
    b1: f32,
    b2: f32,
    c1: f32,
    c2: f32,
    decay: f32,
    lr: f32,
    eps: f32,
}

#[inline(always)]
fn adam_one(s: &AdamStep, p: &mut f32, g: f32, m: &mut f32, v: &mut f32) {
    *m = s.b1 * *m + (1.0 - s.b1) * g;
    *v = s.b2 * *v + (1.0 - s.b2) * g * g;
    let delta = (*m * s.c1) / ((*v * s.c2).sqrt() + s.eps);
    *p = *p * s.decay - s.lr * delta;
}

// Memory-bound more than compute-bound: AVX-512 took AdamW from 6.5 % to 4.6 % of an update.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl", "x86_64+avx2+fma"))]
fn adam_elementwise(
    s: AdamStep,
    params: &mut [f32],
    grads: &[f32],
    m1: &mut [f32],
    m2: &mut [f32],
) {
    for (((p, &g), m), v) in params.iter_mut().zip(grads).zip(m1).zip(m2) {
        adam_one(&s, p, g, m, v);
    }
}

/// [`adam_elementwise`] with [`polyak`] of a follower onto the new parameters in the same pass:
/// each parameter is read once for both (the separate Polyak pass was 3 % of an update).
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl", "x86_64+avx2+fma"))]
fn adam_elementwise_followed(
    s: AdamStep,
    params: &mut [f32],
    grads: &[f32],
    m1: &mut [f32],
    m2: &mut [f32],
    follower: &mut [f32],
    tau: f32,
) {
    let keep = 1.0 - tau;
    let rows = params.iter_mut().zip(grads).zip(m1).zip(m2).zip(follower);
    for ((((p, &g), m), v), t) in rows {
        adam_one(&s, p, g, m, v);
        *t = keep * *t + tau * *p;
    }
}
