//! The imported robot's MJCF: the loaded model's bodies, joints and inertias written back with a
//! floating base, primitive collision shapes and a site on each foot.

use super::shapes::Geom;
use super::text::{num, quat_attr, vec3};
use super::tree::Tree;
use crate::math::{Quat, Vec3};
use mujoco_rs::prelude::*;
use std::fmt::Write as _;

/// What the MJCF is written from.
pub(super) struct MjcfInput<'a> {
    pub name: &'a str,
    pub file_name: &'a str,
    pub tree: &'a Tree<'a>,
    pub shapes: &'a [Vec<Geom>],
    pub feet: &'a [usize],
    pub base: usize,
    /// The base's starting position and orientation.
    pub start: (Vec3, Quat),
    /// Rotor inertia written as every joint's default.
    pub armature: f64,
    /// The review lines that describe replaced collisions, for the header comment.
    pub review: &'a [String],
}

pub(super) fn write(input: &MjcfInput) -> String {
    let name = input.name;
    let mut x = String::new();
    let _ = writeln!(
        x,
        "<!--\n  {name}: imported by `getup import` from {} through MuJoCo's URDF loader \
         (links, joints, limits,\n  masses, inertias). Visual meshes dropped; collision shapes \
         are primitives. Each foot is its own body\n  with a site. No actuators: getup applies \
         the PD torques itself (gains and limits in robot.toml).{}\n-->",
        input.file_name,
        input
            .review
            .iter()
            .filter(|r| r.contains("collision replaced"))
            .map(|r| format!("\n  {r}."))
            .collect::<String>()
    );
    let _ = writeln!(x, "<mujoco model=\"{name}\">");
    // Masses come from the URDF's <inertial> alone: a collision-only link stays massless.
    let _ = writeln!(
        x,
        "  <compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"false\"/>"
    );
    let _ = writeln!(x, "  <default>\n    <default class=\"{name}\">");
    let _ = writeln!(
        x,
        "      <!-- Stiff contacts: MuJoCo's default solref 0.02 lets bodies sink centimetres. -->\n      \
         <geom solref=\"0.005 1\" friction=\"1.0 0.005 0.0001\" rgba=\"0.4 0.4 0.45 1\"/>\n      \
         <joint armature=\"{}\"/>",
        num(input.armature)
    );
    let _ = writeln!(x, "    </default>\n  </default>\n  <worldbody>");
    let writer = MjcfWriter {
        tree: input.tree,
        shapes: input.shapes,
        feet: input.feet,
    };
    writer.body(&mut x, input.base, 2, Some(input.start), name);
    let _ = writeln!(x, "  </worldbody>\n</mujoco>");
    x
}

struct MjcfWriter<'a> {
    tree: &'a Tree<'a>,
    shapes: &'a [Vec<Geom>],
    feet: &'a [usize],
}

impl MjcfWriter<'_> {
    fn body(
        &self,
        x: &mut String,
        b: usize,
        depth: usize,
        root: Option<(Vec3, Quat)>,
        class: &str,
    ) {
        let m = self.tree.model;
        let pad = "  ".repeat(depth);
        let (pos, quat) = root.unwrap_or((m.body_pos()[b], m.body_quat()[b]));
        let _ = write!(
            x,
            "{pad}<body name=\"{}\" pos=\"{}\"{}",
            self.tree.name(b),
            vec3(&pos),
            quat_attr(&quat)
        );
        if root.is_some() {
            let _ = writeln!(
                x,
                " childclass=\"{class}\">\n{pad}  <freejoint name=\"root\"/>"
            );
        } else {
            let _ = writeln!(x, ">");
        }
        let mass = m.body_mass()[b];
        if mass > 0.0 {
            let _ = writeln!(
                x,
                "{pad}  <inertial mass=\"{}\" pos=\"{}\"{} diaginertia=\"{}\"/>",
                num(mass),
                vec3(&m.body_ipos()[b]),
                quat_attr(&m.body_iquat()[b]),
                vec3(&m.body_inertia()[b])
            );
        }
        for j in self.tree.joints(b) {
            let dof = m.jnt_dofadr()[j] as usize;
            let name = m.id_to_name(MjtObjBase::mjOBJ_JOINT, j).unwrap_or_default();
            let range = if m.jnt_limited()[j] {
                format!(
                    " range=\"{} {}\"",
                    num(m.jnt_range()[j][0]),
                    num(m.jnt_range()[j][1])
                )
            } else {
                String::new()
            };
            let _ = writeln!(
                x,
                "{pad}  <joint name=\"{name}\" pos=\"{}\" axis=\"{}\"{range} damping=\"{}\" frictionloss=\"{}\"/>",
                vec3(&m.jnt_pos()[j]),
                vec3(&m.jnt_axis()[j]),
                num(m.dof_damping()[dof]),
                num(m.dof_frictionloss()[dof]),
            );
        }
        let geoms = &self.shapes[b];
        for g in geoms {
            let size = g.size.iter().map(|v| num(*v)).collect::<Vec<_>>().join(" ");
            let _ = writeln!(
                x,
                "{pad}  <geom type=\"{}\" size=\"{size}\" pos=\"{}\"{}/>",
                g.kind,
                vec3(&g.pos),
                quat_attr(&g.quat)
            );
        }
        if self.feet.contains(&b) {
            // The observed extremity: the centre of the foot's first shape.
            let at = geoms.first().map_or([0.0; 3], |g| g.pos);
            let _ = writeln!(
                x,
                "{pad}  <site name=\"{}\" pos=\"{}\"/>",
                self.tree.name(b),
                vec3(&at)
            );
        }
        for c in self.tree.children(b) {
            self.body(x, c, depth + 1, None, class);
        }
        let _ = writeln!(x, "{pad}</body>");
    }
}
