//! Small rigid-body helpers on MuJoCo's conventions: quaternions are (w, x, y, z) and
//! `xmat` is a row-major 3x3 rotation from body to world.

pub type Vec3 = [f64; 3];
pub type Quat = [f64; 4];

/// Quaternion of intrinsic Z-Y-X (yaw, pitch, roll) Euler angles.
pub fn quat_from_rpy(roll: f64, pitch: f64, yaw: f64) -> Quat {
    let (sr, cr) = (roll * 0.5).sin_cos();
    let (sp, cp) = (pitch * 0.5).sin_cos();
    let (sy, cy) = (yaw * 0.5).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

/// Roll and pitch (Z-Y-X convention) of a body-to-world rotation matrix.
pub fn roll_pitch(xmat: &[f64; 9]) -> (f64, f64) {
    let roll = xmat[7].atan2(xmat[8]);
    let pitch = (-xmat[6]).clamp(-1.0, 1.0).asin();
    (roll, pitch)
}

/// `R^T v`: a world vector expressed in the body frame.
pub fn world_to_body(xmat: &[f64; 9], v: &Vec3) -> Vec3 {
    [
        xmat[0] * v[0] + xmat[3] * v[1] + xmat[6] * v[2],
        xmat[1] * v[0] + xmat[4] * v[1] + xmat[7] * v[2],
        xmat[2] * v[0] + xmat[5] * v[1] + xmat[8] * v[2],
    ]
}

/// `R v`: a body vector expressed in the world frame.
pub fn body_to_world(xmat: &[f64; 9], v: &Vec3) -> Vec3 {
    [
        xmat[0] * v[0] + xmat[1] * v[1] + xmat[2] * v[2],
        xmat[3] * v[0] + xmat[4] * v[1] + xmat[5] * v[2],
        xmat[6] * v[0] + xmat[7] * v[1] + xmat[8] * v[2],
    ]
}

/// Row-major rotation matrix (body to world) of a unit quaternion.
pub fn quat_to_mat(q: Quat) -> [f64; 9] {
    let [w, x, y, z] = q;
    [
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    ]
}

/// The rotation `a` then `b` in `a`'s frame: `a * b`.
pub fn quat_mul(a: Quat, b: Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

pub fn sub(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn norm_sq(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roll_pitch_round_trip() {
        for &(r, p) in &[(0.3, -0.4), (-2.5, 1.2), (3.0, 0.0), (0.0, -1.5)] {
            let (r2, p2) = roll_pitch(&quat_to_mat(quat_from_rpy(r, p, 0.0)));
            assert!(
                (r - r2).abs() < 1e-9 && (p - p2).abs() < 1e-9,
                "{r},{p} -> {r2},{p2}"
            );
        }
    }

    #[test]
    fn gravity_in_body_frame_of_upside_down_body() {
        let m = quat_to_mat(quat_from_rpy(std::f64::consts::PI, 0.0, 0.0));
        let g = world_to_body(&m, &[0.0, 0.0, -1.0]);
        assert!((g[2] - 1.0).abs() < 1e-9);
        let back = body_to_world(&m, &g);
        assert!((back[2] + 1.0).abs() < 1e-9);
    }
}
