//! The SAC update of [`crate::Sac`] written out by hand on flat parameter vectors: the same
//! matrix products as the floor (`floor::sac_update_gemms`, one `gemm` call each, one thread),
//! with bias, ReLU, the tanh-Gaussian and the losses' gradients each fused into one pass.
//!
//! Why: through burn's autodiff the update took about 2x the time of its matrix products alone
//! (allocations, copies, bookkeeping per operation). The arithmetic is that of the autodiff
//! update in `reference.rs` (tests and the `burn-reference` feature only), which stays as the
//! readable reference: `hand_written_update_matches_autodiff` checks the two step by step.
//!
//! Layout: a network's parameters as one flat vector, per layer the weight (inputs x outputs,
//! row-major) then the bias, the order burn's `Linear` layers visit them in.

/// Layer sizes of an MLP with ReLU between layers (none after the last), and where each
/// layer's parameters start in the flat vector.
#[derive(Debug, Clone, PartialEq)]
pub struct MlpLayout {
    /// (inputs, outputs, offset of the weight) of each layer.
    layers: Vec<(usize, usize, usize)>,
}

impl MlpLayout {
    pub fn new(input: usize, hidden: &[usize], output: usize) -> MlpLayout {
        let mut sizes = vec![input];
        sizes.extend_from_slice(hidden);
        sizes.push(output);
        let mut offset = 0;
        let layers = sizes
            .windows(2)
            .map(|w| {
                let at = offset;
                offset += w[0] * w[1] + w[1];
                (w[0], w[1], at)
            })
            .collect();
        MlpLayout { layers }
    }

    /// (inputs, outputs, offset of the weight) of each layer.
    pub fn layers(&self) -> &[(usize, usize, usize)] {
        &self.layers
    }

    pub fn input(&self) -> usize {
        self.layers[0].0
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        let &(i, o, at) = self.layers.last().expect("at least one layer");
        at + i * o + o
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Fresh parameters, each U(-1/sqrt(fan_in), 1/sqrt(fan_in)) (PyTorch's `Linear` default),
    /// drawn from `rng` in the flat order: per layer the weight, then the bias (a bias takes
    /// its weight's fan-in).
    pub fn init_uniform(&self, rng: &mut impl rand::Rng) -> Vec<f32> {
        let mut params = Vec::with_capacity(self.len());
        for &(i, o, _) in &self.layers {
            let bound = 1.0 / (i as f64).sqrt();
            params.extend((0..i * o + o).map(|_| rng.random_range(-bound..bound) as f32));
        }
        params
    }

    /// Each layer as (inputs, outputs, weight row-major inputs x outputs, bias) of `params`,
    /// the last layer cut to its first `keep_outputs` outputs: an actor's deterministic path
    /// keeps the means and drops the log-stds.
    pub fn dense_layers(
        &self,
        params: &[f32],
        keep_outputs: usize,
    ) -> Vec<(usize, usize, Vec<f32>, Vec<f32>)> {
        let last = self.layers.len() - 1;
        self.layers
            .iter()
            .enumerate()
            .map(|(l, &(i, o, at))| {
                let (weight, bias) = (&params[at..at + i * o], &params[at + i * o..at + i * o + o]);
                let kept = if l == last { keep_outputs.min(o) } else { o };
                let weight = weight.chunks_exact(o).flat_map(|row| &row[..kept]);
                (i, kept, weight.copied().collect(), bias[..kept].to_vec())
            })
            .collect()
    }
}

/// C (m x n) = op(A) (m x k) * op(B) (k x n), plus C when `accumulate`; row-major storage,
/// A stored k x m when `ta`, B stored n x k when `tb`.
#[allow(clippy::too_many_arguments)]
fn gemm(
    m: usize,
    k: usize,
    n: usize,
    a: &[f32],
    ta: bool,
    b: &[f32],
    tb: bool,
    c: &mut [f32],
    accumulate: bool,
) {
    assert!(a.len() >= m * k && b.len() >= k * n && c.len() >= m * n);
    let (rsa, csa) = if ta { (1, m as isize) } else { (k as isize, 1) };
    let (rsb, csb) = if tb { (1, k as isize) } else { (n as isize, 1) };
    // SAFETY: the asserts above keep every index the strides reach inside the slices.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            c.as_mut_ptr(),
            1,
            n as isize,
            accumulate,
            a.as_ptr(),
            csa,
            rsa,
            b.as_ptr(),
            csb,
            rsb,
            if accumulate { 1.0 } else { 0.0 },
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        )
    }
}

/// The inputs of every layer of one forward pass (the first is the network's input, the others
/// ReLU outputs) and the network's output: what the backward pass reads.
#[derive(Debug, Default, Clone)]
pub struct Tape {
    inputs: Vec<Vec<f32>>,
    pub output: Vec<f32>,
    rows: usize,
}

/// Runs `layout` with `params` on `rows` inputs; `fill` writes the input (rows x inputs).
pub fn forward(
    layout: &MlpLayout,
    params: &[f32],
    rows: usize,
    tape: &mut Tape,
    fill: impl FnOnce(&mut [f32]),
) {
    let layers = layout.layers();
    tape.rows = rows;
    tape.inputs.resize_with(layers.len(), Vec::new);
    tape.inputs[0].resize(rows * layout.input(), 0.0);
    fill(&mut tape.inputs[0]);
    let last = layers.len() - 1;
    for (l, &(i, o, at)) in layers.iter().enumerate() {
        let mut out = if l == last {
            std::mem::take(&mut tape.output)
        } else {
            std::mem::take(&mut tape.inputs[l + 1])
        };
        out.resize(rows * o, 0.0);
        let (w, bias) = (&params[at..at + i * o], &params[at + i * o..at + i * o + o]);
        gemm(
            rows,
            i,
            o,
            &tape.inputs[l],
            false,
            w,
            false,
            &mut out,
            false,
        );
        add_bias(&mut out, bias, l != last);
        if l == last {
            tape.output = out;
        } else {
            tape.inputs[l + 1] = out;
        }
    }
}

/// Backward pass of the forward pass on `tape` from the output's gradient `grad_out`
/// (consumed as scratch). Writes the parameters' gradients into `grads` (layout-sized) when
/// given, and returns the input's gradient in `grad_in` when given.
pub fn backward(
    layout: &MlpLayout,
    params: &[f32],
    tape: &Tape,
    grad_out: &mut Vec<f32>,
    mut grads: Option<&mut [f32]>,
    mut grad_in: Option<&mut Vec<f32>>,
    scratch: &mut Vec<f32>,
) {
    let rows = tape.rows;
    // The two gradient buffers trade places at each layer and only ever grow: resizing them
    // to each layer's size zero-filled up to 128 KB per layer (the products overwrite them).
    let grow = |v: &mut Vec<f32>, len: usize| {
        if v.len() < len {
            v.resize(len, 0.0);
        }
    };
    for (l, &(i, o, at)) in layout.layers().iter().enumerate().rev() {
        let x = &tape.inputs[l];
        let dy = &grad_out[..rows * o];
        if let Some(g) = grads.as_deref_mut() {
            let (dw, db) = g[at..at + i * o + o].split_at_mut(i * o);
            gemm(i, rows, o, x, true, dy, false, dw, false);
            column_sums(db, dy);
        }
        let w = &params[at..at + i * o];
        if l > 0 {
            grow(scratch, rows * i);
            let dx = &mut scratch[..rows * i];
            gemm(rows, o, i, dy, false, w, true, dx, false);
            relu_mask(dx, x);
            std::mem::swap(grad_out, scratch);
        } else if let Some(gi) = grad_in.take() {
            gi.resize(rows * i, 0.0);
            gemm(rows, o, i, dy, false, w, true, gi, false);
        }
    }
}

// The elementwise passes between the products, compiled for AVX-512 and AVX2 as well and
// picked at run time (the crate itself targets baseline x86-64).

/// Bias, then ReLU when `relu`, in one pass over `out` (rows x bias.len()).
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl", "x86_64+avx2+fma"))]
fn add_bias(out: &mut [f32], bias: &[f32], relu: bool) {
    for row in out.chunks_exact_mut(bias.len()) {
        for (v, b) in row.iter_mut().zip(bias) {
            let z = *v + b;
            *v = if relu { z.max(0.0) } else { z };
        }
    }
}

/// The bias gradient: `sums` = the column sums of `rows` (n x sums.len()).
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl", "x86_64+avx2+fma"))]
fn column_sums(sums: &mut [f32], rows: &[f32]) {
    sums.iter_mut().for_each(|v| *v = 0.0);
    for row in rows.chunks_exact(sums.len()) {
        for (d, v) in sums.iter_mut().zip(row) {
            *d += v;
        }
    }
}

/// ReLU's backward: the gradient passes where the layer's input (a ReLU output) is positive
/// (a select, not a branch, so that it vectorises).
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl", "x86_64+avx2+fma"))]
fn relu_mask(grad: &mut [f32], relu_out: &[f32]) {
    for (d, &v) in grad.iter_mut().zip(relu_out) {
        *d = if v > 0.0 { *d } else { 0.0 };
    }
}

/// Lanes of [`squash_batch`]'s vector arithmetic.
const LANES: usize = 8;

/// The tanh-Gaussian of [`crate::sac::tanh_gaussian_sample`] on every row of an actor's output
/// (`rows` of mean then raw log-std, `a` each, with `a = action.len() / rows`): fills the actions
/// and each row's log pi; `keep` receives (std, tanh(raw)) per entry for the backward pass.
///
/// Vectorised over the whole batch: the scalar library calls (exp, ln_1p, tanh per entry) were
/// 5 % of an update.
pub fn squash_batch(
    out: &[f32],
    eps: &[f32],
    log_std_bounds: (f32, f32),
    action: &mut [f32],
    logp: &mut [f32],
    mut keep: Option<(&mut [f32], &mut [f32])>,
) {
    use wide::f32x8;
    let rows = logp.len();
    let len = action.len();
    let a = len / rows;
    assert!(out.len() == 2 * len && eps.len() == len && a * rows == len);
    let (lo, hi) = log_std_bounds;
    let (half_span, lo) = (f32x8::splat(0.5 * (hi - lo)), f32x8::splat(lo));
    let half_ln_2pi = f32x8::splat(0.5 * (2.0 * std::f32::consts::PI).ln());
    let (one, two, ln_2) = (
        f32x8::ONE,
        f32x8::splat(2.0),
        f32x8::splat(std::f32::consts::LN_2),
    );
    // Means and raw log-stds apart, each contiguous in entry order (k = a row + j).
    let (mut means, mut raws) = (Vec::with_capacity(len), Vec::with_capacity(len));
    for row in out.chunks_exact(2 * a) {
        means.extend_from_slice(&row[..a]);
        raws.extend_from_slice(&row[a..]);
    }
    let mut entry_logp = vec![0.0f32; len];
    for at in (0..len).step_by(LANES) {
        let m = LANES.min(len - at);
        let lanes = |v: &[f32]| {
            let mut x = [0.0f32; LANES];
            x[..m].copy_from_slice(&v[at..at + m]);
            f32x8::new(x)
        };
        let (mean, raw, e_k) = (lanes(&means), lanes(&raws), lanes(eps));
        let t = raw.tanh();
        let ls = (t + one) * half_span + lo;
        let std = ls.exp();
        let u = mean + std * e_k;
        let log_normal = f32x8::splat(-0.5) * e_k * e_k - ls - half_ln_2pi;
        // One exponential serves both tanh(u) and softplus(-2u): with e = exp(-2|u|),
        // tanh(|u|) = (1 - e) / (1 + e) and softplus(-2u) = max(-2u, 0) + ln(1 + e).
        let e = (-two * u.abs()).exp();
        let softplus = (-two * u).max(f32x8::ZERO) + e.ln_1p();
        let log_det = two * (ln_2 - u - softplus);
        let span = at..at + m;
        action[span.clone()]
            .copy_from_slice(&((one - e) / (one + e)).flip_signs(u).to_array()[..m]);
        entry_logp[span.clone()].copy_from_slice(&(log_normal - log_det).to_array()[..m]);
        if let Some((kstd, kt)) = keep.as_mut() {
            kstd[span.clone()].copy_from_slice(&std.to_array()[..m]);
            kt[span].copy_from_slice(&t.to_array()[..m]);
        }
    }
    for (l, row) in logp.iter_mut().zip(entry_logp.chunks_exact(a)) {
        *l = row.iter().sum();
    }
}

/// Sets the CPU to flush denormal floats to zero (inputs and results) until dropped, on x86-64.
///
/// Parameters of dead ReLU units get exact zero gradients, their Adam moments then decay
/// geometrically into the denormal range (the first moment after ~800 steps), and every
/// multiply on a denormal takes a slow microcode path: measured, AdamW alone became a quarter of
/// an update. Values below 1e-38 carry nothing for learning.
pub struct FlushDenormals {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

impl FlushDenormals {
    #[allow(deprecated)] // _mm_getcsr/_mm_setcsr: deprecated for inline asm, still correct
    pub fn new() -> FlushDenormals {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
            const FLUSH_TO_ZERO: u32 = 1 << 15;
            const DENORMALS_ARE_ZERO: u32 = 1 << 6;
            // SAFETY: only the two denormal bits of this thread's MXCSR change; drop restores it.
            unsafe {
                let saved = _mm_getcsr();
                _mm_setcsr(saved | FLUSH_TO_ZERO | DENORMALS_ARE_ZERO);
                FlushDenormals { saved }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        FlushDenormals {}
    }
}

impl Default for FlushDenormals {
    fn default() -> Self {
        FlushDenormals::new()
    }
}

impl Drop for FlushDenormals {
    #[allow(deprecated)]
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: puts back the state `new` found.
        unsafe {
            std::arch::x86_64::_mm_setcsr(self.saved)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the textbook formula in f64, on a batch whose size is no multiple of the lanes
    /// and with actions far into the squash's tails.
    #[test]
    fn squash_batch_is_the_tanh_gaussian() {
        let (rows, a, bounds) = (5, 3, (-5.0f32, 2.0f32));
        let out: Vec<f32> = (0..rows * 2 * a)
            .map(|i| ((i * 7 % 11) as f32 - 5.0) * 0.9)
            .collect();
        let eps: Vec<f32> = (0..rows * a)
            .map(|i| ((i * 5 % 9) as f32 - 4.0) * 0.6)
            .collect();
        let (mut action, mut logp) = (vec![0.0; rows * a], vec![0.0; rows]);
        let (mut std, mut t) = (vec![0.0; rows * a], vec![0.0; rows * a]);
        squash_batch(
            &out,
            &eps,
            bounds,
            &mut action,
            &mut logp,
            Some((&mut std, &mut t)),
        );
        let (lo, hi) = (bounds.0 as f64, bounds.1 as f64);
        for r in 0..rows {
            let mut expected_logp = 0.0f64;
            for j in 0..a {
                let k = r * a + j;
                let (mean, raw) = (out[r * 2 * a + j] as f64, out[r * 2 * a + a + j] as f64);
                let ls = (raw.tanh() + 1.0) * 0.5 * (hi - lo) + lo;
                let e = eps[k] as f64;
                let u = mean + ls.exp() * e;
                let log_normal = -0.5 * e * e - ls - 0.5 * (2.0 * std::f64::consts::PI).ln();
                // log(1 - tanh^2 u) = log(4) - 2|u| - 2 log(1 + exp(-2|u|)), stable in the tails.
                let log_det = 4f64.ln() - 2.0 * u.abs() - 2.0 * (-2.0 * u.abs()).exp().ln_1p();
                expected_logp += log_normal - log_det;
                assert!((action[k] as f64 - u.tanh()).abs() < 1e-6, "action {k}");
                assert!(
                    (std[k] as f64 - ls.exp()).abs() < 1e-6 * ls.exp(),
                    "std {k}"
                );
                assert!((t[k] as f64 - raw.tanh()).abs() < 1e-6, "tanh {k}");
            }
            let err = (logp[r] as f64 - expected_logp).abs();
            assert!(
                err < 1e-4 * expected_logp.abs().max(1.0),
                "row {r}: {} vs {expected_logp}",
                logp[r]
            );
        }
    }
}
