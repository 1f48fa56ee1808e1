//! Uneven terrain of the robustness test (IV.E.1): interconnected slopes as a MuJoCo heightfield.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A square heightfield centred on the origin: heights (m) on a regular grid, row-major with
/// rows along y. MuJoCo joins neighbouring grid points by planar triangles, so each cell is a
/// slope of width `spacing` between two random heights.
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    /// Half the side of the square (m).
    pub half_extent: f64,
    /// Distance between grid points: the slope width l (m).
    pub spacing: f64,
    /// Grid points per side.
    pub n: usize,
    pub heights: Vec<f64>,
}

impl Terrain {
    /// Slopes of width `slope_width` whose end heights are drawn from U(0, ruggedness * slope_width):
    /// the ruggedness lambda = h / l of the paper. Ruggedness 0 gives flat ground.
    pub fn slopes(ruggedness: f64, slope_width: f64, half_extent: f64, seed: u64) -> Terrain {
        assert!(slope_width > 0.0 && half_extent > slope_width && ruggedness >= 0.0);
        let n = (2.0 * half_extent / slope_width).round() as usize + 1;
        let max = ruggedness * slope_width;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let heights = (0..n * n)
            .map(|_| {
                if max > 0.0 {
                    rng.random_range(0.0..max)
                } else {
                    0.0
                }
            })
            .collect();
        Terrain {
            half_extent,
            spacing: 2.0 * half_extent / (n - 1) as f64,
            n,
            heights,
        }
    }

    pub fn max_height(&self) -> f64 {
        self.heights.iter().cloned().fold(0.0, f64::max)
    }

    pub fn is_flat(&self) -> bool {
        self.max_height() == 0.0
    }

    /// The highest grid point inside the rectangle [lo, hi] (x, y), 0 if none is inside.
    pub fn max_height_within(&self, lo: [f64; 2], hi: [f64; 2]) -> f64 {
        let index =
            |v: f64| ((v + self.half_extent) / self.spacing).clamp(0.0, (self.n - 1) as f64);
        let (j0, j1) = (index(lo[0]).floor() as usize, index(hi[0]).ceil() as usize);
        let (i0, i1) = (index(lo[1]).floor() as usize, index(hi[1]).ceil() as usize);
        let mut max: f64 = 0.0;
        for i in i0..=i1 {
            for j in j0..=j1 {
                max = max.max(self.node(i, j));
            }
        }
        max
    }

    /// Height of grid point (row `i` along y, column `j` along x).
    pub fn node(&self, i: usize, j: usize) -> f64 {
        self.heights[i * self.n + j]
    }

    /// World (x, y) of grid point (i, j).
    pub fn node_position(&self, i: usize, j: usize) -> [f64; 2] {
        [
            -self.half_extent + j as f64 * self.spacing,
            -self.half_extent + i as f64 * self.spacing,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_at_zero_ruggedness() {
        let t = Terrain::slopes(0.0, 0.1, 2.0, 1);
        assert!(t.is_flat());
        assert_eq!(t.n, 41);
    }

    #[test]
    fn heights_span_zero_to_lambda_l_and_slopes_are_l_wide() {
        for lambda in [0.1, 0.3, 0.5] {
            let t = Terrain::slopes(lambda, 0.1, 3.0, 7);
            let max = lambda * 0.1;
            assert!((t.spacing - 0.1).abs() < 1e-12);
            assert!(t.heights.iter().all(|&h| (0.0..max).contains(&h)));
            // Uniform: the sample mean is near max/2 and the extremes near the bounds.
            let mean = t.heights.iter().sum::<f64>() / t.heights.len() as f64;
            assert!((mean - max / 2.0).abs() < 0.02 * max, "{mean}");
            assert!(t.max_height() > 0.99 * max);
            let min = t.heights.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(min < 0.01 * max);
            // Neighbouring points differ: every cell is a slope, not a plateau.
            let flat_pairs = (0..t.n - 1)
                .filter(|&j| t.node(0, j) == t.node(0, j + 1))
                .count();
            assert_eq!(flat_pairs, 0);
        }
        assert_ne!(
            Terrain::slopes(0.3, 0.1, 1.0, 1).heights,
            Terrain::slopes(0.3, 0.1, 1.0, 2).heights
        );
        assert_eq!(
            Terrain::slopes(0.3, 0.1, 1.0, 1),
            Terrain::slopes(0.3, 0.1, 1.0, 1)
        );
    }
}
