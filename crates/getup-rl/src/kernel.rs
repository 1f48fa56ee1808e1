//! The SAC update of [`crate::Sac`] written out by hand on flat parameter vectors: the same
//! matrix products as the floor (`floor::sac_update_gemms`, one `gemm` call each, one thread),
//! with bias, ReLU, the tanh-Gaussian and the losses' gradients each fused into one pass.
//!
//! Why: through burn's autodiff the update took about 2x the time of its matrix products alone
//! (allocations, copies, bookkeeping per operation). The arithmetic is that of
//! [`crate::Sac::update_autodiff`], which stays as the readable reference:
//! `hand_written_update_matches_autodiff` checks the two step by step.
//!
//! Layout: a network's parameters as [`crate::fused::flatten`] lays out burn's `Linear` layers,
//! per layer the weight (inputs x outputs, row-major) then the bias.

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
    for (l, &(i, o, at)) in layout.layers().iter().enumerate().rev() {
        let x = &tape.inputs[l];
        if let Some(g) = grads.as_deref_mut() {
            let (dw, db) = g[at..at + i * o + o].split_at_mut(i * o);
            gemm(i, rows, o, x, true, grad_out, false, dw, false);
            column_sums(db, grad_out);
        }
        let w = &params[at..at + i * o];
        if l > 0 {
            scratch.resize(rows * i, 0.0);
            gemm(rows, o, i, grad_out, false, w, true, scratch, false);
            relu_mask(scratch, x);
            std::mem::swap(grad_out, scratch);
        } else if let Some(gi) = grad_in.take() {
            gi.resize(rows * i, 0.0);
            gemm(rows, o, i, grad_out, false, w, true, gi, false);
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

/// The tanh-Gaussian of [`crate::sac::tanh_gaussian_sample`] on one actor output row
/// (mean then raw log-std): fills the action, returns log pi; `keep` receives (u, log-std,
/// tanh(raw)) per dimension for the backward pass.
pub fn squash_sample(
    out_row: &[f32],
    eps: &[f32],
    log_std_bounds: (f32, f32),
    action: &mut [f32],
    mut keep: Option<(&mut [f32], &mut [f32], &mut [f32])>,
) -> f32 {
    let a = action.len();
    let (lo, hi) = log_std_bounds;
    let half_ln_2pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
    let mut logp = 0.0f32;
    for j in 0..a {
        let (mean, raw) = (out_row[j], out_row[a + j]);
        let t = raw.tanh();
        let ls = (t + 1.0) * (0.5 * (hi - lo)) + lo;
        let u = mean + ls.exp() * eps[j];
        let log_normal = -0.5 * eps[j] * eps[j] - ls - half_ln_2pi;
        // One exponential serves both tanh(u) and softplus(-2u): with e = exp(-2|u|),
        // tanh(|u|) = (1 - e) / (1 + e) and softplus(-2u) = max(-2u, 0) + ln(1 + e).
        let e = (-2.0 * u.abs()).exp();
        let softplus = (-2.0 * u).max(0.0) + e.ln_1p();
        let log_det = 2.0 * (std::f32::consts::LN_2 - u - softplus);
        logp += log_normal - log_det;
        action[j] = ((1.0 - e) / (1.0 + e)).copysign(u);
        if let Some((ku, kls, kt)) = keep.as_mut() {
            (ku[j], kls[j], kt[j]) = (u, ls, t);
        }
    }
    logp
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
