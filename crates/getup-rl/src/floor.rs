//! The matrix products of one SAC update ([`crate::Sac::update`]) and the time a plain
//! single-threaded sgemm takes for them: the floor that `getup bench` measures an update against.
//! Elementwise work (activations, Adam, the target update) is left out, so the floor is a lower
//! bound on what any implementation of the same update can reach on this CPU.

use std::time::Instant;

/// One product C (m x n) = op(A) (m x k) * op(B) (k x n), with the transposes a layer's backward
/// pass uses (row-major storage throughout).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Gemm {
    pub m: usize,
    pub k: usize,
    pub n: usize,
    pub transpose_a: bool,
    pub transpose_b: bool,
}

impl Gemm {
    pub fn macs(&self) -> u64 {
        (self.m * self.k * self.n) as u64
    }
}

/// Which parts of a linear stack's backward pass an update needs.
#[derive(Clone, Copy)]
struct Backward {
    weights: bool,
    input: bool,
}

/// (inputs, outputs) of each layer of an MLP (the layout the update itself uses).
fn layers(input: usize, hidden: &[usize], output: usize) -> Vec<(usize, usize)> {
    crate::kernel::MlpLayout::new(input, hidden, output)
        .layers()
        .iter()
        .map(|&(i, o, _)| (i, o))
        .collect()
}

fn forward(out: &mut Vec<Gemm>, batch: usize, net: &[(usize, usize)]) {
    for &(i, o) in net {
        // Y = X W: (batch x i) (i x o)
        out.push(Gemm {
            m: batch,
            k: i,
            n: o,
            transpose_a: false,
            transpose_b: false,
        });
    }
}

fn backward(out: &mut Vec<Gemm>, batch: usize, net: &[(usize, usize)], need: Backward) {
    for (layer, &(i, o)) in net.iter().enumerate().rev() {
        if need.weights {
            // dW = X^T dY: (i x batch) (batch x o)
            out.push(Gemm {
                m: i,
                k: batch,
                n: o,
                transpose_a: true,
                transpose_b: false,
            });
        }
        // The input's gradient is needed below every layer but the first, and at the first only
        // when the gradient flows on into whatever produced the input (the actor's action).
        if layer > 0 || need.input {
            // dX = dY W^T: (batch x o) (o x i)
            out.push(Gemm {
                m: batch,
                k: o,
                n: i,
                transpose_a: false,
                transpose_b: true,
            });
        }
    }
}

/// The products of one update with twin critics: the critic step (actor on s', both target
/// critics, both critics forward and backward) and the actor step (actor forward, both critics
/// forward, the gradient through the frozen critics into the action, the actor backward).
pub fn sac_update_gemms(obs: usize, act: usize, hidden: &[usize], batch: usize) -> Vec<Gemm> {
    let actor = layers(obs, hidden, 2 * act);
    let critic = layers(obs + act, hidden, 1);
    let mut g = Vec::new();
    let weights_only = Backward {
        weights: true,
        input: false,
    };
    forward(&mut g, batch, &actor);
    for _ in 0..2 {
        forward(&mut g, batch, &critic); // target critics on (s', a')
    }
    for _ in 0..2 {
        forward(&mut g, batch, &critic);
        backward(&mut g, batch, &critic, weights_only);
    }
    forward(&mut g, batch, &actor);
    for _ in 0..2 {
        forward(&mut g, batch, &critic);
        backward(
            &mut g,
            batch,
            &critic,
            Backward {
                weights: false,
                input: true,
            },
        );
    }
    backward(&mut g, batch, &actor, weights_only);
    g
}

pub fn total_macs(gemms: &[Gemm]) -> u64 {
    gemms.iter().map(Gemm::macs).sum()
}

/// The sgemm implementations the floor is measured with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// The `matrixmultiply` crate (ndarray's).
    MatrixMultiply,
    /// The `gemm` crate (the one burn's `flex` backend calls), one thread.
    Gemm,
    /// `gemm` on both cores of a 2-core machine (its own threading, through rayon): whether the
    /// second core, idle once the collector has stepped its round, would speed the products.
    GemmTwoThreads,
}

struct Operands {
    a: Vec<f32>,
    b: Vec<f32>,
    c: Vec<f32>,
}

fn run(kernel: Kernel, g: &Gemm, x: &mut Operands) {
    let (m, k, n) = (g.m, g.k, g.n);
    // Row-major A is m x k (stored k x m when transposed); likewise B.
    let (rsa, csa) = if g.transpose_a {
        (1, m as isize)
    } else {
        (k as isize, 1)
    };
    let (rsb, csb) = if g.transpose_b {
        (1, k as isize)
    } else {
        (n as isize, 1)
    };
    let (a, b, c) = (x.a.as_ptr(), x.b.as_ptr(), x.c.as_mut_ptr());
    // SAFETY: the buffers hold at least m*k, k*n and m*n floats and the strides stay inside them.
    unsafe {
        match kernel {
            Kernel::MatrixMultiply => matrixmultiply::sgemm(
                m, k, n, 1.0, a, rsa, csa, b, rsb, csb, 0.0, c, n as isize, 1,
            ),
            Kernel::Gemm | Kernel::GemmTwoThreads => gemm::gemm(
                m,
                n,
                k,
                c,
                1,
                n as isize,
                false,
                a,
                csa,
                rsa,
                b,
                csb,
                rsb,
                0.0f32,
                1.0f32,
                false,
                false,
                false,
                if kernel == Kernel::GemmTwoThreads {
                    gemm::Parallelism::Rayon(2)
                } else {
                    gemm::Parallelism::None
                },
            ),
        }
    }
}

/// Median seconds of one call of `f`, calls timed one by one for about `seconds` after one
/// warm-up call. The median, not the mean: on a shared machine another tenant's burst lands in a
/// few calls and would shift a mean.
pub fn median_seconds(seconds: f64, mut f: impl FnMut()) -> f64 {
    f();
    let start = Instant::now();
    let mut times = Vec::new();
    while times.is_empty() || start.elapsed().as_secs_f64() < seconds {
        let t = Instant::now();
        f();
        times.push(t.elapsed().as_secs_f64());
    }
    median(times)
}

/// The middle value (the upper of the two middles for an even count).
pub fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// Median seconds per pass over `gemms` with `kernel`, timed over about `seconds`.
pub fn time_gemms(kernel: Kernel, gemms: &[Gemm], seconds: f64) -> f64 {
    let largest = |f: fn(&Gemm) -> usize| gemms.iter().map(f).max().unwrap_or(0);
    let mut x = Operands {
        a: vec![0.5; largest(|g| g.m * g.k)],
        b: vec![0.25; largest(|g| g.k * g.n)],
        c: vec![0.0; largest(|g| g.m * g.n)],
    };
    median_seconds(seconds, || {
        gemms.iter().for_each(|g| run(kernel, g, &mut x))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_the_products_of_one_update() {
        // obs 3, act 1, one hidden layer of 4, batch 2. Actor 3->4->2, critic 4->4->1.
        let g = sac_update_gemms(3, 1, &[4], 2);
        let actor_fwd = 2 * (3 * 4 + 4 * 2);
        let critic_fwd = 2 * (4 * 4 + 4);
        let critic_dw = 4 * 2 * 4 + 4 * 2; // both layers' weights
        let critic_dx = 2 * 4 + 2 * 4 * 4; // layer 2 always, layer 1 only into the action
        let actor_dw = 3 * 2 * 4 + 4 * 2 * 2;
        let actor_dx_hidden = 2 * 2 * 4; // layer 2 only
        let expected = actor_fwd // on s'
            + 2 * critic_fwd // targets
            + 2 * (critic_fwd + critic_dw + 2 * 4) // critic step: dX of layer 2 only
            + actor_fwd
            + 2 * (critic_fwd + critic_dx)
            + actor_dw
            + actor_dx_hidden;
        assert_eq!(total_macs(&g), expected as u64);
    }

    /// Both kernels compute the same transposed product as a naive loop.
    #[test]
    fn kernels_multiply_with_the_given_transposes() {
        let g = Gemm {
            m: 3,
            k: 2,
            n: 4,
            transpose_a: true,
            transpose_b: true,
        };
        // A^T stored k x m, B^T stored n x k.
        let a: Vec<f32> = (0..6).map(|v| v as f32).collect();
        let b: Vec<f32> = (0..8).map(|v| 1.0 + v as f32).collect();
        let mut expected = vec![0.0f32; 12];
        for i in 0..3 {
            for j in 0..4 {
                expected[i * 4 + j] = (0..2).map(|p| a[p * 3 + i] * b[j * 2 + p]).sum();
            }
        }
        for kernel in [Kernel::MatrixMultiply, Kernel::Gemm] {
            let mut x = Operands {
                a: a.clone(),
                b: b.clone(),
                c: vec![0.0; 12],
            };
            run(kernel, &g, &mut x);
            assert_eq!(x.c, expected, "{kernel:?}");
        }
    }
}
