//! Running mean and variance of observations (Welford), used to standardise network inputs.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Normalizer {
    pub count: f64,
    pub mean: Vec<f64>,
    pub m2: Vec<f64>,
    /// Standardised values are clipped to +/- this.
    pub clip: f64,
}

impl Normalizer {
    pub fn new(dim: usize) -> Normalizer {
        Normalizer {
            count: 0.0,
            mean: vec![0.0; dim],
            m2: vec![0.0; dim],
            clip: 10.0,
        }
    }

    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    pub fn update(&mut self, x: &[f32]) {
        self.count += 1.0;
        for ((m, s), &v) in self.mean.iter_mut().zip(self.m2.iter_mut()).zip(x) {
            let v = v as f64;
            let d = v - *m;
            *m += d / self.count;
            *s += d * (v - *m);
        }
    }

    pub fn std(&self, i: usize) -> f64 {
        if self.count < 2.0 {
            1.0
        } else {
            (self.m2[i] / (self.count - 1.0)).sqrt().max(1e-3)
        }
    }

    /// Standardises rows of `dim` values in place.
    pub fn apply(&self, rows: &mut [f32]) {
        let d = self.dim();
        let scale: Vec<f64> = (0..d).map(|i| 1.0 / self.std(i)).collect();
        for row in rows.chunks_mut(d) {
            for (i, v) in row.iter_mut().enumerate() {
                *v = (((*v as f64 - self.mean[i]) * scale[i]).clamp(-self.clip, self.clip)) as f32;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standardises_to_zero_mean_unit_std() {
        let mut n = Normalizer::new(2);
        let data: Vec<[f32; 2]> = (0..1000)
            .map(|i| [i as f32, 5.0 + 0.1 * (i % 7) as f32])
            .collect();
        for x in &data {
            n.update(x);
        }
        let mut rows: Vec<f32> = data.iter().flatten().copied().collect();
        n.apply(&mut rows);
        let mean0: f32 = rows.iter().step_by(2).sum::<f32>() / 1000.0;
        let var0: f32 = rows.iter().step_by(2).map(|v| v * v).sum::<f32>() / 1000.0;
        assert!(
            mean0.abs() < 1e-3 && (var0 - 1.0).abs() < 0.01,
            "{mean0} {var0}"
        );
    }
}
