//! How a policy action in (-1, 1) becomes a PD target angle (III.C: "re-scaled to the limits of
//! each joint"), per joint.

/// The map of one joint: -1 -> `lo`, 0 -> `center`, +1 -> `hi`, monotone. Linear on each side of
/// the centre, or, with a centre slope, cubic: `center + s a + (d - s) a^3` with `d` the distance
/// to the range end, so small actions move the joint by `s` rad per unit (exploration noise around
/// a posture stays small) while the ends of the range stay reachable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointActionMap {
    pub lo: f64,
    pub center: f64,
    pub hi: f64,
    /// rad per action unit at the centre; None: linear on each side.
    pub center_slope: Option<f64>,
}

impl JointActionMap {
    /// Distance covered by the side of the range that `a` points to, for |a| in [0, 1].
    fn side(&self, x: f64, d: f64) -> f64 {
        match self.center_slope {
            Some(s) if s < d => s * x + (d - s) * x * x * x,
            _ => d * x,
        }
    }

    pub fn to_target(&self, a: f64) -> f64 {
        let a = a.clamp(-1.0, 1.0);
        if a < 0.0 {
            self.center - self.side(-a, self.center - self.lo)
        } else {
            self.center + self.side(a, self.hi - self.center)
        }
    }

    /// The inverse of [`Self::to_target`], clipped to [-1, 1].
    pub fn to_action(&self, q: f64) -> f64 {
        let (d, dist, sign) = if q < self.center {
            (self.center - self.lo, self.center - q, -1.0)
        } else {
            (self.hi - self.center, q - self.center, 1.0)
        };
        if d <= 0.0 || dist >= d {
            return sign;
        }
        // side() is increasing on [0, 1]: bisection, exact to 1e-12 in 40 halvings.
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if self.side(mid, d) < dist {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        sign * 0.5 * (lo + hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_centre_and_inverse() {
        for slope in [None, Some(0.5), Some(10.0)] {
            let m = JointActionMap {
                lo: -1.0,
                center: 0.8,
                hi: 4.2,
                center_slope: slope,
            };
            assert!((m.to_target(-1.0) + 1.0).abs() < 1e-12);
            assert!((m.to_target(0.0) - 0.8).abs() < 1e-12);
            assert!((m.to_target(1.0) - 4.2).abs() < 1e-12);
            assert_eq!(m.to_target(7.0), m.to_target(1.0));
            let mut last = f64::NEG_INFINITY;
            for i in -20..=20 {
                let a = i as f64 / 20.0;
                let q = m.to_target(a);
                assert!(q > last, "monotone");
                last = q;
                assert!((m.to_action(q) - a).abs() < 1e-9, "{slope:?} {a}");
            }
        }
    }

    #[test]
    fn centre_slope_is_the_given_one() {
        let m = JointActionMap {
            lo: -1.0,
            center: 0.8,
            hi: 4.2,
            center_slope: Some(0.5),
        };
        let h = 1e-6;
        assert!(((m.to_target(h) - m.to_target(-h)) / (2.0 * h) - 0.5).abs() < 1e-6);
        // Without it the slope above the centre is the whole side: 3.4 rad per unit.
        let linear = JointActionMap {
            center_slope: None,
            ..m
        };
        assert!(((linear.to_target(h) - 0.8) / h - 3.4).abs() < 1e-6);
    }
}
