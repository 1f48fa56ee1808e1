//! Butterworth low-pass filters (bilinear transform with pre-warping, so the gain at the
//! cut-off is exactly -3 dB), one independent channel per signal.

use std::f64::consts::{PI, SQRT_2};

/// A multi-channel Butterworth low-pass filter of order 1 or 2, as a direct-form-I biquad.
#[derive(Debug, Clone)]
pub struct Butterworth {
    b: [f64; 3],
    a: [f64; 3],
    /// Per channel: x[n-1], x[n-2], y[n-1], y[n-2].
    state: Vec<[f64; 4]>,
}

impl Butterworth {
    /// `order` 1 or 2, cut-off `cutoff_hz`, sampled at `sample_hz`, over `channels` signals.
    pub fn new(order: u32, cutoff_hz: f64, sample_hz: f64, channels: usize) -> Butterworth {
        assert!(
            cutoff_hz > 0.0 && cutoff_hz < sample_hz / 2.0,
            "cut-off must lie below Nyquist"
        );
        let k = (PI * cutoff_hz / sample_hz).tan();
        let (b, a) = match order {
            1 => {
                let n = 1.0 / (1.0 + k);
                ([k * n, k * n, 0.0], [1.0, (k - 1.0) * n, 0.0])
            }
            2 => {
                let n = 1.0 / (1.0 + SQRT_2 * k + k * k);
                (
                    [k * k * n, 2.0 * k * k * n, k * k * n],
                    [1.0, 2.0 * (k * k - 1.0) * n, (1.0 - SQRT_2 * k + k * k) * n],
                )
            }
            _ => panic!("Butterworth order {order} is not supported (1 or 2)"),
        };
        Butterworth {
            b,
            a,
            state: vec![[0.0; 4]; channels],
        }
    }

    pub fn channels(&self) -> usize {
        self.state.len()
    }

    /// Starts every channel at rest at `values` (the output equals the input at once).
    pub fn reset(&mut self, values: &[f64]) {
        for (s, &v) in self.state.iter_mut().zip(values) {
            *s = [v, v, v, v];
        }
    }

    /// Feeds one sample per channel; writes the filtered values into `out`.
    pub fn apply(&mut self, input: &[f64], out: &mut [f64]) {
        let (b, a) = (self.b, self.a);
        for ((s, &x), y) in self.state.iter_mut().zip(input).zip(out.iter_mut()) {
            let v = b[0] * x + b[1] * s[0] + b[2] * s[1] - a[1] * s[2] - a[2] * s[3];
            *s = [x, s[0], v, s[2]];
            *y = v;
        }
    }

    /// Magnitude of the frequency response at `freq_hz` for sample rate `sample_hz`.
    pub fn gain(&self, freq_hz: f64, sample_hz: f64) -> f64 {
        let w = 2.0 * PI * freq_hz / sample_hz;
        let z = |c: &[f64; 3]| {
            let re = c[0] + c[1] * w.cos() + c[2] * (2.0 * w).cos();
            let im = -c[1] * w.sin() - c[2] * (2.0 * w).sin();
            (re * re + im * im).sqrt()
        };
        z(&self.b) / z(&self.a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Amplitude of the filter's steady-state response to a unit sine at `f`, by correlating
    /// the output with sine and cosine over whole periods after the transient.
    fn measured_gain(order: u32, cutoff: f64, fs: f64, f: f64) -> f64 {
        let mut filt = Butterworth::new(order, cutoff, fs, 1);
        filt.reset(&[0.0]);
        let settle = (fs * 5.0) as usize;
        let n = (fs * 10.0) as usize; // 10 s: whole periods for every test frequency
        let (mut s, mut c) = (0.0, 0.0);
        let mut y = [0.0];
        for i in 0..settle + n {
            let phase = 2.0 * PI * f * i as f64 / fs;
            filt.apply(&[phase.sin()], &mut y);
            if i >= settle {
                s += y[0] * phase.sin();
                c += y[0] * phase.cos();
            }
        }
        2.0 / n as f64 * (s * s + c * c).sqrt()
    }

    fn db(g: f64) -> f64 {
        20.0 * g.log10()
    }

    #[test]
    fn cutoff_gain_is_minus_3_db_for_both_filters() {
        // The task's two filters: state 2nd order 10 Hz, action 1st order 5 Hz, both at 500 Hz.
        for &(order, fc) in &[(2, 10.0), (1, 5.0)] {
            let analytic = Butterworth::new(order, fc, 500.0, 1).gain(fc, 500.0);
            assert!(
                (db(analytic) + 3.0103).abs() < 0.01,
                "order {order}: {} dB",
                db(analytic)
            );
            let measured = measured_gain(order, fc, 500.0, fc);
            assert!(
                (db(measured) + 3.0103).abs() < 0.01,
                "order {order}: measured {} dB",
                db(measured)
            );
        }
    }

    #[test]
    fn response_matches_analytic_butterworth_magnitude() {
        // Bilinear Butterworth: |H| = 1/sqrt(1 + (tan(pi f/fs) / tan(pi fc/fs))^(2n)).
        let fs = 500.0;
        for &(order, fc) in &[(2u32, 10.0), (1, 5.0)] {
            for &f in &[1.0, 5.0, 10.0, 20.0, 40.0, 100.0] {
                let ratio = (PI * f / fs).tan() / (PI * fc / fs).tan();
                let want = 1.0 / (1.0 + ratio.powi(2 * order as i32)).sqrt();
                let got = measured_gain(order, fc, fs, f);
                assert!(
                    (got - want).abs() < 0.01 * want,
                    "order {order} f {f}: {got} vs {want}"
                );
                let analytic = Butterworth::new(order, fc, fs, 1).gain(f, fs);
                assert!(
                    (analytic - want).abs() < 1e-9 * want.max(1e-3),
                    "order {order} f {f}: {analytic} vs {want}"
                );
            }
        }
    }

    #[test]
    fn passes_dc_and_resets_to_rest() {
        let mut f = Butterworth::new(2, 10.0, 500.0, 2);
        f.reset(&[1.5, -2.0]);
        let mut y = [0.0; 2];
        for _ in 0..10 {
            f.apply(&[1.5, -2.0], &mut y);
        }
        assert!((y[0] - 1.5).abs() < 1e-12 && (y[1] + 2.0).abs() < 1e-12);
        // A step moves the output gradually, not at once.
        f.apply(&[2.5, -2.0], &mut y);
        assert!(y[0] > 1.5 && y[0] < 1.6, "{}", y[0]);
    }
}
