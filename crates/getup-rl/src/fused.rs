//! AdamW and Polyak averaging over a network's parameters as one flat vector, each in one pass.
//!
//! burn's AdamW runs about 14 tensor operations per parameter tensor, each a pass over memory
//! with its own allocation, and the Polyak update four more: profiled on this machine they took
//! 1.5 of the 8 ms of a SAC update (batch 128), more than the critic's own backward pass at
//! small batch. Here one loop reads parameter, gradient and both moments once. The arithmetic
//! is burn's AdamW's (`adamw_matches_burns_adamw` checks it step by step).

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
        }
    }

    /// The update itself, on flat slices.
    pub fn apply(&mut self, lr: f64, params: &mut [f32], grads: &[f32]) {
        self.step(lr, params, grads, None)
    }

    /// One step on `params` from their flat gradient; then, when given,
    /// `follower <- (1 - tau) follower + tau params` in the same pass (exactly [`polyak`]'s
    /// arithmetic).
    pub fn step(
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
        if floats.iter().any(|x| !x.is_finite()) {
            return Err(bad(
                "the moments are not all finite (NaN or infinite)".into()
            ));
        }
        self.time = time;
        self.moment_1 = floats[..n].to_vec();
        self.moment_2 = floats[n..].to_vec();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        // A NaN among the moments is refused, not resumed from.
        let mut bytes = std::fs::read(&path).unwrap();
        let n = bytes.len();
        bytes[n - 4..].copy_from_slice(&f32::NAN.to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let err = AdamW::new(1e-8, 0.0).load(&path, 3).unwrap_err();
        assert!(err.to_string().contains("not all finite"), "{err}");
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
