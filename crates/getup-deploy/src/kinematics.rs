//! Forward kinematics of the exported tree: where each extremity is, in the base frame, from
//! the joint angles alone (as a robot computes it from its encoders).

use crate::description::Kinematics;

pub type Vec3 = [f64; 3];
/// Rotation matrix, row-major.
pub type Mat3 = [f64; 9];

pub fn quat_to_mat(q: &[f64; 4]) -> Mat3 {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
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

/// Rotation by `angle` about the unit `axis`.
pub fn axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = (0.5 * angle).sin_cos();
    quat_to_mat(&[c, s * axis[0], s * axis[1], s * axis[2]])
}

pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [0.0; 9];
    for r in 0..3 {
        for c in 0..3 {
            m[3 * r + c] = (0..3).map(|k| a[3 * r + k] * b[3 * k + c]).sum();
        }
    }
    m
}

/// `R v`.
pub fn apply(r: &Mat3, v: &Vec3) -> Vec3 {
    [
        r[0] * v[0] + r[1] * v[1] + r[2] * v[2],
        r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
        r[6] * v[0] + r[7] * v[1] + r[8] * v[2],
    ]
}

/// `R^T v`.
pub fn apply_transposed(r: &Mat3, v: &Vec3) -> Vec3 {
    [
        r[0] * v[0] + r[3] * v[1] + r[6] * v[2],
        r[1] * v[0] + r[4] * v[1] + r[7] * v[2],
        r[2] * v[0] + r[5] * v[1] + r[8] * v[2],
    ]
}

pub fn add(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn sub(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

const IDENTITY: Mat3 = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

impl Kinematics {
    /// Each extremity's position relative to the base frame's origin, in the base frame (m),
    /// at joint angles `q` (action order), written as x, y, z per extremity into `out`.
    pub fn extremities(&self, q: &[f64], out: &mut [f64]) {
        self.extremities_with(q, &mut Vec::with_capacity(self.links.len()), out);
    }

    /// [`Self::extremities`] with the links' frames in a buffer the caller keeps (no allocation
    /// per call once it has grown: a controller calls this every PD period).
    pub fn extremities_with(&self, q: &[f64], frames: &mut Vec<(Vec3, Mat3)>, out: &mut [f64]) {
        self.link_frames(q, frames);
        for (k, e) in self.extremities.iter().enumerate() {
            let (p, r) = frames[e.link];
            out[3 * k..3 * k + 3].copy_from_slice(&add(&p, &apply(&r, &e.position)));
        }
    }

    /// Every link's frame (origin, orientation) in the base frame at joint angles `q`.
    pub fn link_frames(&self, q: &[f64], frames: &mut Vec<(Vec3, Mat3)>) {
        frames.clear();
        for link in &self.links {
            let (p0, r0) = link.parent.map_or(([0.0; 3], IDENTITY), |i| frames[i]);
            let mut p = add(&p0, &apply(&r0, &link.position));
            let mut r = mul(&r0, &quat_to_mat(&link.orientation));
            // As MuJoCo moves a body by its joints: each turns the frame about its anchor.
            for h in &link.joints {
                let anchor = add(&p, &apply(&r, &h.anchor));
                r = mul(&r, &axis_angle(&h.axis, q[h.joint]));
                p = sub(&anchor, &apply(&r, &h.anchor));
            }
            frames.push((p, r));
        }
    }

    /// The robot's mass (kg): the base's and every link's.
    pub fn mass(&self) -> f64 {
        self.base_mass + self.links.iter().map(|l| l.mass).sum::<f64>()
    }

    /// The robot's centre of mass in the base frame (m), from [`Self::link_frames`]' output.
    pub fn center_of_mass(&self, frames: &[(Vec3, Mat3)]) -> Vec3 {
        let mut c = self.base_center_of_mass.map(|x| x * self.base_mass);
        for (link, (p, r)) in self.links.iter().zip(frames) {
            let at = add(p, &apply(r, &link.center_of_mass));
            for k in 0..3 {
                c[k] += link.mass * at[k];
            }
        }
        c.map(|x| x / self.mass())
    }
}
