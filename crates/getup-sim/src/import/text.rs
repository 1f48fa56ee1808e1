//! Numbers as MJCF and TOML read them.

use crate::math::{Quat, Vec3};

/// `v` rounded to `significant` digits.
pub(super) fn round_to(v: f64, significant: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(significant - 1 - v.abs().log10().floor() as i32);
    (v * scale).round() / scale
}

/// Shortest form, nine decimals at most, always with a decimal point (TOML reads it as a float).
pub(super) fn num(v: f64) -> String {
    let s = format!("{:.9}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    let s = if s == "-0" { "0" } else { s };
    if s.contains('.') || s.contains('e') {
        s.to_string()
    } else {
        format!("{s}.0")
    }
}

pub(super) fn vec3(v: &Vec3) -> String {
    v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(" ")
}

/// ` quat="..."`, or nothing for the identity.
pub(super) fn quat_attr(q: &Quat) -> String {
    if (q[0] - 1.0).abs() < 1e-12 && q[1..].iter().all(|v| v.abs() < 1e-12) {
        String::new()
    } else {
        format!(
            " quat=\"{}\"",
            q.iter().map(|x| num(*x)).collect::<Vec<_>>().join(" ")
        )
    }
}
