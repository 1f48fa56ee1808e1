//! Collision primitives: the URDF's own where it has them, shapes fitted to a link's inertia
//! and child joints where its collision was a mesh or missing.

use super::MASSLESS;
use super::tree::Tree;
use crate::math::{Quat, Vec3, quat_to_mat};
use mujoco_rs::prelude::*;

/// Every body's collision shapes (index = body id), and a review line for each fitted link.
pub(super) fn collision_shapes(
    tree: &Tree,
    base: usize,
    mesh_links: &[String],
    review: &mut Vec<String>,
) -> Vec<Vec<Geom>> {
    let model = tree.model;
    let mut shapes: Vec<Vec<Geom>> = (0..model.nbody() as usize)
        .map(|b| {
            tree.geoms(b)
                .filter_map(|g| Geom::of_model(model, g))
                .collect()
        })
        .collect();
    for b in tree.bodies() {
        let bname = tree.name(b);
        let lost_mesh = mesh_links.contains(&bname);
        let bare = tree.geoms(b).is_empty() && model.body_mass()[b] > 1e-3;
        if !(lost_mesh || bare) || model.body_mass()[b] < MASSLESS {
            continue;
        }
        let fitted = fit_primitives(model, b, b == base, &tree.children(b));
        let what = fitted
            .iter()
            .map(|g| g.kind.as_str())
            .collect::<Vec<_>>()
            .join(" + ");
        review.push(format!(
            "{bname}: {} collision replaced by {what} fitted to its inertia and child joints",
            if lost_mesh { "mesh" } else { "no" }
        ));
        shapes[b].extend(fitted);
    }
    shapes
}

/// A collision primitive in its body's frame.
#[derive(Debug, Clone)]
pub(super) struct Geom {
    pub kind: String,
    /// MJCF `size` (as many numbers as the type takes).
    pub size: Vec<f64>,
    pub pos: Vec3,
    pub quat: Quat,
}

impl Geom {
    fn of_model(model: &MjModel, g: usize) -> Option<Geom> {
        let s = model.geom_size()[g];
        let (kind, size) = match model.geom_type()[g] {
            MjtGeomBase::mjGEOM_SPHERE => ("sphere", vec![s[0]]),
            MjtGeomBase::mjGEOM_CAPSULE => ("capsule", vec![s[0], s[1]]),
            MjtGeomBase::mjGEOM_CYLINDER => ("cylinder", vec![s[0], s[1]]),
            MjtGeomBase::mjGEOM_BOX => ("box", s.to_vec()),
            MjtGeomBase::mjGEOM_ELLIPSOID => ("ellipsoid", s.to_vec()),
            _ => return None,
        };
        Some(Geom {
            kind: kind.into(),
            size,
            pos: model.geom_pos()[g],
            quat: model.geom_quat()[g],
        })
    }

    /// World z of the geom's lowest point, its body at `xpos`/`xmat`.
    pub fn lowest_z(&self, xpos: Vec3, xmat: [f64; 9]) -> f64 {
        let local = quat_to_mat(self.quat);
        // Row z of the geom's world rotation, and its centre's height.
        let mut rz = [0.0; 3];
        for (k, r) in rz.iter_mut().enumerate() {
            *r = (0..3).map(|i| xmat[6 + i] * local[3 * i + k]).sum();
        }
        let z = xpos[2] + (0..3).map(|i| xmat[6 + i] * self.pos[i]).sum::<f64>();
        let s = &self.size;
        let support = match self.kind.as_str() {
            "sphere" => s[0],
            "capsule" => s[0] + s[1] * rz[2].abs(),
            "cylinder" => s[1] * rz[2].abs() + s[0] * (1.0 - rz[2] * rz[2]).max(0.0).sqrt(),
            "box" => (0..3).map(|k| s[k] * rz[k].abs()).sum(),
            _ => (0..3).map(|k| (s[k] * rz[k]).powi(2)).sum::<f64>().sqrt(),
        };
        z - support
    }
}

/// Shapes for a link whose URDF collision was a mesh (or missing): a capsule to each child
/// joint for a limb, a box of the link's equivalent inertia for the base and for end links.
fn fit_primitives(model: &MjModel, b: usize, is_base: bool, kids: &[usize]) -> Vec<Geom> {
    let mass = model.body_mass()[b];
    let inertia = model.body_inertia()[b];
    // The solid box with this mass and principal inertia: a^2 = 6 (I2 + I3 - I1) / m, ...
    let half = |i: usize| {
        let (a, b2, c) = (inertia[i], inertia[(i + 1) % 3], inertia[(i + 2) % 3]);
        (0.5 * (6.0 * (b2 + c - a) / mass).max(0.0).sqrt()).max(0.005)
    };
    let inertia_box = Geom {
        kind: "box".into(),
        size: vec![half(0), half(1), half(2)],
        pos: model.body_ipos()[b],
        quat: model.body_iquat()[b],
    };
    let limbs: Vec<Vec3> = kids
        .iter()
        .map(|&c| model.body_pos()[c])
        .filter(|p| p.iter().map(|v| v * v).sum::<f64>().sqrt() > 0.02)
        .collect();
    if is_base || limbs.is_empty() {
        return vec![inertia_box];
    }
    // A rod's radius from its smallest principal inertia (about its axis): I = m r^2 / 2.
    let imin = inertia.iter().cloned().fold(f64::INFINITY, f64::min);
    limbs
        .iter()
        .map(|p| {
            let length = p.iter().map(|v| v * v).sum::<f64>().sqrt();
            let radius = (2.0 * imin / mass).sqrt().clamp(0.005, 0.25 * length);
            let mid = [p[0] / 2.0, p[1] / 2.0, p[2] / 2.0];
            Geom {
                kind: "capsule".into(),
                size: vec![radius, length / 2.0],
                pos: mid,
                quat: quat_z_to(p),
            }
        })
        .collect()
}

/// The rotation taking the z axis onto direction `d`.
fn quat_z_to(d: &Vec3) -> Quat {
    let n = d.iter().map(|v| v * v).sum::<f64>().sqrt();
    let u = [d[0] / n, d[1] / n, d[2] / n];
    // Half-way vector between z and u: q = (1 + u.z, z x u) normalised.
    let (w, x, y) = (1.0 + u[2], -u[1], u[0]);
    let norm = (w * w + x * x + y * y).sqrt();
    if norm < 1e-9 {
        return [0.0, 1.0, 0.0, 0.0]; // u = -z: half a turn about x
    }
    [w / norm, x / norm, y / norm, 0.0]
}
