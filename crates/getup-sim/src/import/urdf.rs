//! Reading the URDF itself: the facts MuJoCo's loader drops (actuator limits, joint kinds), and
//! the file cut down to what the loader should see.

use crate::error::SimError;
use std::collections::HashMap;
use std::path::Path;

/// A URDF joint's facts that MuJoCo does not keep.
pub(super) struct UrdfJoint {
    pub kind: String,
    pub effort: Option<f64>,
    pub velocity: Option<f64>,
}

/// The URDF as read: its facts, and the XML to hand MuJoCo.
pub(super) struct UrdfSource {
    /// `<robot name>`.
    pub name: Option<String>,
    pub joints: HashMap<String, UrdfJoint>,
    /// Links whose collision shapes were meshes (cut: primitives replace them).
    pub mesh_links: Vec<String>,
    /// The URDF without visuals, mesh collisions, materials or its own `<mujoco>` block, with
    /// getup's compiler settings instead.
    pub mujoco_xml: String,
}

pub(super) fn read(urdf: &Path) -> Result<UrdfSource, SimError> {
    let text = std::fs::read_to_string(urdf).map_err(|source| SimError::Io {
        file: urdf.to_path_buf(),
        source,
    })?;
    let unusable = |message: String| SimError::Unusable {
        file: urdf.to_path_buf(),
        message,
    };
    let doc = roxmltree::Document::parse(&text).map_err(|e| SimError::Parse {
        file: urdf.to_path_buf(),
        message: format!("not valid XML: {e}"),
    })?;
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(unusable(format!(
            "not a URDF: the root element is <{}>, not <robot>",
            robot.tag_name().name()
        )));
    }

    let mut joints = HashMap::new();
    for j in robot.children().filter(|n| n.has_tag_name("joint")) {
        let jname = j.attribute("name").unwrap_or_default().to_string();
        let kind = j.attribute("type").unwrap_or_default().to_string();
        if matches!(kind.as_str(), "floating" | "planar" | "prismatic") {
            return Err(unusable(format!(
                "joint `{jname}` is {kind}: getup controls revolute (and continuous) joints only"
            )));
        }
        let limit = j.children().find(|n| n.has_tag_name("limit"));
        let number = |a: &str| {
            limit
                .and_then(|l| l.attribute(a))
                .and_then(|v| v.parse().ok())
        };
        joints.insert(
            jname,
            UrdfJoint {
                kind,
                effort: number("effort"),
                velocity: number("velocity"),
            },
        );
    }
    // Byte ranges to cut: visuals (meshes not needed), mesh collisions (replaced by primitives),
    // the URDF's own <mujoco> block, materials (textures).
    let mut cut = Vec::new();
    let mut mesh_links = Vec::new();
    for node in robot.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "mujoco" | "material" => cut.push(node.range()),
            "link" => {
                for part in node.children().filter(|n| n.is_element()) {
                    let is_mesh = part.descendants().any(|d| d.has_tag_name("mesh"));
                    match part.tag_name().name() {
                        "visual" => cut.push(part.range()),
                        "collision" if is_mesh => {
                            cut.push(part.range());
                            mesh_links.push(node.attribute("name").unwrap_or_default().to_string());
                        }
                        _ => {}
                    }
                }
            }
            _ => {}
        }
    }
    cut.sort_by_key(|r| r.start);
    let open_end = robot.range().start
        + text[robot.range().start..]
            .find('>')
            .ok_or_else(|| unusable("the <robot> tag is not closed".into()))?
        + 1;
    let mut mujoco_xml = String::with_capacity(text.len() + 128);
    mujoco_xml.push_str(&text[..open_end]);
    mujoco_xml.push_str(
        "<mujoco><compiler discardvisual=\"true\" fusestatic=\"false\" inertiafromgeom=\"false\" angle=\"radian\"/></mujoco>",
    );
    let mut at = open_end;
    for r in cut {
        if r.start >= at {
            mujoco_xml.push_str(&text[at..r.start]);
            at = r.end;
        }
    }
    mujoco_xml.push_str(&text[at..]);
    Ok(UrdfSource {
        name: robot.attribute("name").map(str::to_string),
        joints,
        mesh_links,
        mujoco_xml,
    })
}
