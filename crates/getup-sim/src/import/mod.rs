//! A starting robot folder from a URDF: MuJoCo's own URDF loader reads the links, joints,
//! limits, masses and inertias; getup writes them out as an MJCF with a floating base, primitive
//! collision shapes (the URDF's own where it has them), feet as their own bodies with sites, and
//! a `robot.toml` whose guessed values are marked `REVIEW`, so that `getup check` names what is
//! left to fill in.

mod mjcf;
mod shapes;
mod spec_text;
mod text;
mod tree;
mod urdf;

use crate::error::{Result, SimError};
use crate::math::{Quat, quat_mul};
use mujoco_rs::prelude::*;
use shapes::Geom;
use std::path::{Path, PathBuf};
use tree::Tree;

/// What the user tells the importer beyond the URDF.
#[derive(Debug, Clone, Default)]
pub struct ImportOptions {
    /// The robot's name (default: the URDF's `<robot name>`).
    pub name: Option<String>,
    /// Standing joint angles: `(joint, angle)`; unnamed joints stand at the URDF's zero.
    pub stand: Vec<(String, f64)>,
    /// The base height measured standing (m), once known; else the kinematic estimate is written.
    pub settled_height: Option<f64>,
}

/// The written robot: the MJCF, the spec, and what the user must review.
#[derive(Debug, Clone)]
pub struct Imported {
    pub name: String,
    pub model_file: String,
    pub mjcf: String,
    pub robot_toml: String,
    /// Hinge joints in action order.
    pub joints: Vec<String>,
    /// Feet found (leaf bodies, lowest in the standing pose).
    pub feet: Vec<String>,
    /// Base height standing, from the kinematics (lowest point on the ground), before settling.
    pub standing_height: f64,
    /// The URDF's total mass (kg).
    pub mass: f64,
    /// What was replaced or guessed, one line each: the user's review list.
    pub review: Vec<String>,
}

/// Bodies below this mass (kg) with no geometry are frames, not links.
pub(super) const MASSLESS: f64 = 1e-6;
/// Rotor inertia for every joint unless the user sets one (kg m^2): keeps light links stable at 500 Hz.
const PLACEHOLDER_ARMATURE: f64 = 0.01;

/// Imports `urdf`; nothing is written (see [`Imported`]).
pub fn import_urdf(urdf: &Path, options: &ImportOptions) -> Result<Imported> {
    let unusable = |message: String| SimError::Unusable {
        file: urdf.to_path_buf(),
        message,
    };
    let source = urdf::read(urdf)?;
    let name: String = (options.name.clone())
        .or(source.name.clone())
        .unwrap_or_else(|| "robot".into())
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let model = MjModel::from_xml_string(&source.mujoco_xml).map_err(|e| SimError::Model {
        file: urdf.to_path_buf(),
        message: e.to_string(),
    })?;
    let tree = Tree { model: &model };
    let mut review = Vec::new();

    let (base, base_quat) = floating_base(&tree).map_err(unusable)?;
    let joints = hinge_joints(&model).map_err(unusable)?;
    let stand = standing_angles(&joints, options, &mut review).map_err(unusable)?;
    let shapes = shapes::collision_shapes(&tree, base, &source.mesh_links, &mut review);
    let standing = Standing::measure(&tree, &shapes, base, &joints, &stand).map_err(unusable)?;
    if standing.base_up < 0.999 {
        review.push(format!(
            "the base's z axis is tilted in the standing pose (cos {:.3}): getup takes the base \
             frame as upright when roll = pitch = 0",
            standing.base_up
        ));
    }
    let feet = find_feet(&tree, base, &standing, &mut review);
    let upper_body: Vec<String> = tree
        .bodies()
        .filter(|b| !feet.contains(b) && !shapes[*b].is_empty())
        .filter(|&b| tree.is_below(b, base))
        .map(|b| tree.name(b))
        .collect();

    let mass = model.body_subtreemass()[base];
    let file_name = urdf
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let model_file = format!("{name}.xml");
    let mjcf = mjcf::write(&mjcf::MjcfInput {
        name: &name,
        file_name: &file_name,
        tree: &tree,
        shapes: &shapes,
        feet: &feet,
        base,
        start: ([0.0, 0.0, standing.height + 0.01], base_quat),
        armature: PLACEHOLDER_ARMATURE,
        review: &review,
    });
    let foot_names: Vec<String> = feet.iter().map(|&b| tree.name(b)).collect();
    let robot_toml = spec_text::write(
        &spec_text::SpecFacts {
            name: &name,
            file_name: &file_name,
            model_file: &model_file,
            mass,
            base: tree.name(base),
            nominal_height: options.settled_height.unwrap_or(standing.height),
            height_measured: options.settled_height.is_some(),
            feet: &foot_names,
            upper_body: &upper_body,
            joints: &joints,
            stand: &stand,
            urdf_joints: &source.joints,
        },
        &mut review,
    );

    Ok(Imported {
        name,
        model_file,
        mjcf,
        robot_toml,
        joints,
        feet: foot_names,
        standing_height: standing.height,
        mass,
        review,
    })
}

/// The base: the first body down from the URDF's root that has mass or shape (URDFs often start
/// with a massless `base` frame welded to the trunk), and the frames' rotation down to it. Its
/// offset from the root does not matter once it floats; its orientation does (the base frame's z
/// is "up").
fn floating_base(tree: &Tree) -> std::result::Result<(usize, Quat), String> {
    let model = tree.model;
    let roots = tree.children(0);
    let [mut base] = roots[..] else {
        return Err(format!("{} root links; a robot has one", roots.len()));
    };
    let mut base_quat: Quat = [1.0, 0.0, 0.0, 0.0];
    loop {
        let kids = tree.children(base);
        let frame = model.body_mass()[base] < MASSLESS && tree.geoms(base).is_empty();
        if frame && kids.len() == 1 && tree.joints(kids[0]).is_empty() {
            base_quat = quat_mul(base_quat, model.body_quat()[kids[0]]);
            base = kids[0];
        } else {
            return Ok((base, base_quat));
        }
    }
}

/// Joints in MuJoCo's (depth-first) order: the action order.
fn hinge_joints(model: &MjModel) -> std::result::Result<Vec<String>, String> {
    let mut joints = Vec::new();
    for j in 0..model.njnt() as usize {
        let jname = model
            .id_to_name(MjtObjBase::mjOBJ_JOINT, j)
            .unwrap_or_default()
            .to_string();
        if model.jnt_type()[j] != MjtJoint::mjJNT_HINGE {
            return Err(format!(
                "joint `{jname}` is not a hinge: getup controls hinge joints only"
            ));
        }
        joints.push(jname);
    }
    if joints.is_empty() {
        return Err("no revolute joints".into());
    }
    Ok(joints)
}

/// The standing angle of every joint, from `--stand` (unnamed joints at 0).
fn standing_angles(
    joints: &[String],
    options: &ImportOptions,
    review: &mut Vec<String>,
) -> std::result::Result<Vec<f64>, String> {
    let mut stand = vec![0.0; joints.len()];
    for (jname, angle) in &options.stand {
        let Some(i) = joints.iter().position(|j| j == jname) else {
            return Err(format!(
                "--stand names `{jname}`, which is not a revolute joint of the URDF (joints: {})",
                joints.join(", ")
            ));
        };
        stand[i] = *angle;
    }
    if options.stand.is_empty() {
        review.push(
            "standing posture: the URDF's zero angles (pass --stand with the robot's standing \
             angles)"
                .into(),
        );
    }
    Ok(stand)
}

/// The standing kinematics with the base at the origin.
struct Standing {
    /// The lowest point of each body's shapes (index = body id; `None`: no shape).
    lowest: Vec<Option<f64>>,
    /// The lowest point of all: the ground.
    ground: f64,
    /// Base height above the ground.
    height: f64,
    /// The base z axis's vertical component (1: upright).
    base_up: f64,
}

impl Standing {
    fn measure(
        tree: &Tree,
        shapes: &[Vec<Geom>],
        base: usize,
        joints: &[String],
        stand: &[f64],
    ) -> std::result::Result<Standing, String> {
        let model = tree.model;
        let mut data = MjData::new(model);
        for (jname, angle) in joints.iter().zip(stand) {
            let j = model
                .name_to_id(MjtObjBase::mjOBJ_JOINT, jname)
                .expect("a joint listed from the model");
            data.qpos_mut()[model.jnt_qposadr()[j] as usize] = *angle;
        }
        data.kinematics();
        let lowest: Vec<Option<f64>> = (0..model.nbody() as usize)
            .map(|b| {
                shapes[b]
                    .iter()
                    .map(|g| g.lowest_z(data.xpos()[b], data.xmat()[b]))
                    .reduce(f64::min)
            })
            .collect();
        let ground = tree
            .bodies()
            .filter_map(|b| lowest[b])
            .reduce(f64::min)
            .ok_or_else(|| "no link has a collision shape or mass".to_string())?;
        Ok(Standing {
            height: data.xpos()[base][2] - ground,
            base_up: data.xmat()[base][8],
            lowest,
            ground,
        })
    }
}

/// Feet: bodies below at least one joint, touching the ground standing, with no collision shape
/// below them (a leaf link, or one that carries only massless frames such as a sole site).
fn find_feet(
    tree: &Tree,
    base: usize,
    standing: &Standing,
    review: &mut Vec<String>,
) -> Vec<usize> {
    let below_joint = |mut b: usize| {
        while b != base && b != 0 {
            if !tree.joints(b).is_empty() {
                return true;
            }
            b = tree.parent(b);
        }
        false
    };
    let touch = (0.02 * standing.height).max(0.005);
    let near_ground =
        |b: usize, margin: f64| standing.lowest[b].is_some_and(|z| z < standing.ground + margin);
    let shapes_below = |b: usize| {
        tree.bodies()
            .any(|c| c != b && tree.is_below(c, b) && standing.lowest[c].is_some())
    };
    let feet: Vec<usize> = tree
        .bodies()
        .filter(|&b| !shapes_below(b) && below_joint(b))
        .filter(|&b| near_ground(b, touch))
        .collect();
    if feet.is_empty() {
        let lowest_body = tree
            .bodies()
            .find(|&b| near_ground(b, 1e-9))
            .unwrap_or(base);
        review.push(format!(
            "no foot found: the lowest point standing is on `{}`, which has links with collision \
             shapes below it; give each foot its own link (a fixed joint and a collision sphere \
             or box)",
            tree.name(lowest_body)
        ));
    } else if !(feet.len() == 2 || feet.len() == 4) {
        review.push(format!(
            "{} feet found standing ({}): check [bodies] feet and the --stand angles",
            feet.len(),
            feet.iter()
                .map(|&b| tree.name(b))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    feet
}

/// Writes `imported` into `dir` (created); refuses to overwrite a robot folder unless `replace`.
pub fn write_robot_folder(imported: &Imported, dir: &Path, replace: bool) -> Result<PathBuf> {
    let spec = dir.join("robot.toml");
    if spec.exists() && !replace {
        return Err(SimError::Unusable {
            file: spec,
            message: "already exists; choose another --out or delete it".into(),
        });
    }
    let io = |file: PathBuf| move |source| SimError::Io { file, source };
    std::fs::create_dir_all(dir).map_err(io(dir.to_path_buf()))?;
    let model = dir.join(&imported.model_file);
    std::fs::write(&model, &imported.mjcf).map_err(io(model.clone()))?;
    std::fs::write(&spec, &imported.robot_toml).map_err(io(spec.clone()))?;
    Ok(spec)
}
