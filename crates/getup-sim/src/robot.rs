//! A robot = its spec + the compiled MuJoCo scene (model + ground) + the indices getup needs.

use crate::error::{Result, SimError};
use crate::spec::{BalanceJoint, RobotSpec};
use crate::terrain::Terrain;
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_editing::MjtBuiltin;
use std::path::{Path, PathBuf};

/// Where a joint of the spec lives in MuJoCo's arrays.
#[derive(Debug, Clone)]
pub struct JointIndex {
    pub qpos: usize,
    pub dof: usize,
    /// The model's joint range.
    pub range: [f64; 2],
    /// Range of target angles the action (-1, 1) maps onto.
    pub action_range: [f64; 2],
}

/// A loaded and checked robot. Shared read-only by every world that simulates it.
pub struct Robot {
    pub spec: RobotSpec,
    pub spec_path: PathBuf,
    pub model_path: PathBuf,
    /// The compiled scene: robot plus flat ground. Worlds clone it.
    pub model: MjModel,
    pub base_body: usize,
    /// qpos address of the free joint (position xyz then quaternion wxyz); qvel address `base_dof`.
    pub base_qpos: usize,
    pub base_dof: usize,
    pub joints: Vec<JointIndex>,
    pub extremity_sites: Vec<usize>,
    pub feet: Vec<usize>,
    pub upper_body: Vec<usize>,
    pub torso_body: Option<usize>,
    pub head_body: Option<usize>,
    pub left_foot_body: Option<usize>,
    pub right_foot_body: Option<usize>,
    pub floor_geom: usize,
    /// The uneven ground the robot was loaded on, if any.
    pub terrain: Option<Terrain>,
    /// Mass of the robot: the subtree of the base body (kg).
    pub total_mass: f64,
    /// The balance reflex's joints (spec joint index, gains); empty when the spec has none.
    pub balance_joints: Vec<(usize, BalanceJoint)>,
}

/// Name of the ground geom getup adds to every scene.
pub const FLOOR: &str = "floor";
/// Name of the heightfield (asset and geom) of uneven ground.
const TERRAIN: &str = "getup_terrain";

impl Robot {
    /// Loads `robot.toml` (or a folder holding one) and its model, checking one against the other.
    pub fn load(path: &Path) -> Result<Robot> {
        Self::load_on(path, None)
    }

    /// As [`Robot::load`], on uneven ground: the floor is the terrain's heightfield.
    pub fn load_on(path: &Path, terrain: Option<&Terrain>) -> Result<Robot> {
        let spec_path = if path.is_dir() {
            path.join("robot.toml")
        } else {
            path.to_path_buf()
        };
        let spec = RobotSpec::from_file(&spec_path)?;
        let model_path = spec_path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&spec.model);
        if !model_path.is_file() {
            return Err(SimError::field(
                &spec_path,
                "model",
                format!("model file {} does not exist", model_path.display()),
            ));
        }
        let terrain = terrain.filter(|t| !t.is_flat()).cloned();
        let model = compile_scene(&model_path, terrain.as_ref())?;
        let mut robot = Self::index(spec, spec_path, model_path, model)?;
        robot.terrain = terrain;
        Ok(robot)
    }

    fn index(
        spec: RobotSpec,
        spec_path: PathBuf,
        model_path: PathBuf,
        model: MjModel,
    ) -> Result<Robot> {
        let f = |field: String, msg: String| SimError::field(&spec_path, field, msg);
        if model.nu() > 0 {
            return Err(SimError::Unusable {
                file: model_path.clone(),
                message: format!(
                    "the model has {} actuators; getup applies PD torques itself (robot.toml gains), remove them",
                    model.nu()
                ),
            });
        }
        // getup adds the ground (and any terrain); a second one doubles every ground contact
        // under MuJoCo's softer default contact settings.
        let own_ground = (0..model.ngeom() as usize).find(|&g| {
            let kind = model.geom_type()[g];
            model.geom_bodyid()[g] == 0
                && (kind == MjtGeomBase::mjGEOM_PLANE || kind == MjtGeomBase::mjGEOM_HFIELD)
                && !matches!(
                    model.id_to_name(MjtObjBase::mjOBJ_GEOM, g),
                    Some(FLOOR | TERRAIN)
                )
        });
        if let Some(g) = own_ground {
            return Err(SimError::Unusable {
                file: model_path.clone(),
                message: format!(
                    "the model brings its own ground (geom {g}, `{}`); getup adds the ground and \
                     terrain itself: remove it",
                    model
                        .id_to_name(MjtObjBase::mjOBJ_GEOM, g)
                        .unwrap_or("unnamed")
                ),
            });
        }
        let body_id = |field: &str, name: &str| {
            model
                .name_to_id(MjtObjBase::mjOBJ_BODY, name)
                .ok_or_else(|| {
                    f(
                        field.into(),
                        format!("no body named `{name}` in {}", model_path.display()),
                    )
                })
        };
        let base_body = body_id("base.body", &spec.base.body)?;
        let base_joint = (0..model.njnt() as usize)
            .find(|&j| {
                model.jnt_bodyid()[j] as usize == base_body
                    && model.jnt_type()[j] == MjtJoint::mjJNT_FREE
            })
            .ok_or_else(|| {
                f(
                    "base.body".into(),
                    format!("body `{}` has no free joint", spec.base.body),
                )
            })?;
        let base_qpos = model.jnt_qposadr()[base_joint] as usize;
        let base_dof = model.jnt_dofadr()[base_joint] as usize;
        // getup poses the base by its free joint's quaternion, which replaces the body's own
        // `quat`: a base made upright by that quat would lie on its side in every start.
        let [_, qx, qy, _] = model.qpos0()[base_qpos + 3..base_qpos + 7] else {
            unreachable!("a free joint has a 4-component quaternion")
        };
        let up = 1.0 - 2.0 * (qx * qx + qy * qy);
        if up < 0.999 {
            return Err(f(
                "base.body".into(),
                format!(
                    "body `{}` in {} is tilted by its `quat` (its z axis {:.0} degrees from \
                     vertical); getup sets the base's orientation itself, so the body's own frame \
                     must be upright (z up, x forward): rotate its geoms and child bodies instead",
                    spec.base.body,
                    model_path.display(),
                    up.clamp(-1.0, 1.0).acos().to_degrees()
                ),
            ));
        }

        let mut joints = Vec::with_capacity(spec.joints.len());
        for (i, js) in spec.joints.iter().enumerate() {
            let field = format!("joints[{i}].name");
            let id = model
                .name_to_id(MjtObjBase::mjOBJ_JOINT, &js.name)
                .ok_or_else(|| {
                    f(
                        field.clone(),
                        format!("no joint named `{}` in {}", js.name, model_path.display()),
                    )
                })?;
            let kind = model.jnt_type()[id];
            if kind != MjtJoint::mjJNT_HINGE && kind != MjtJoint::mjJNT_SLIDE {
                return Err(f(
                    field,
                    format!("joint `{}` is not a hinge or slide joint", js.name),
                ));
            }
            let limited = model.jnt_limited()[id];
            let range = model.jnt_range()[id];
            let action_range = match (js.action_range, limited) {
                (Some(r), _) => r,
                (None, true) => range,
                (None, false) => {
                    return Err(f(
                        format!("joints[{i}].action_range"),
                        format!(
                            "joint `{}` has no range in the model, so robot.toml must give one",
                            js.name
                        ),
                    ));
                }
            };
            joints.push(JointIndex {
                qpos: model.jnt_qposadr()[id] as usize,
                dof: model.jnt_dofadr()[id] as usize,
                range: if limited {
                    range
                } else {
                    [f64::NEG_INFINITY, f64::INFINITY]
                },
                action_range,
            });
        }
        let joint_name = |j: usize| {
            model
                .id_to_name(MjtObjBase::mjOBJ_JOINT, j)
                .unwrap_or("unnamed")
        };
        // Every joint but the base's free one is a motor the spec lists: one left out (or a
        // ball joint, which no PD law drives) would move unactuated.
        if let Some(j) = (0..model.njnt() as usize).find(|&j| {
            j != base_joint
                && !matches!(
                    model.jnt_type()[j],
                    MjtJoint::mjJNT_HINGE | MjtJoint::mjJNT_SLIDE
                )
        }) {
            return Err(SimError::Unusable {
                file: model_path.clone(),
                message: format!(
                    "joint `{}` is neither a hinge nor a slide (nor the base's free joint): \
                     getup drives hinges and slides only",
                    joint_name(j)
                ),
            });
        }
        let unlisted: Vec<&str> = (0..model.njnt() as usize)
            .filter(|&j| {
                j != base_joint
                    && !joints
                        .iter()
                        .any(|ji| ji.qpos == model.jnt_qposadr()[j] as usize)
            })
            .map(joint_name)
            .collect();
        if !unlisted.is_empty() {
            return Err(f(
                "joints".into(),
                format!(
                    "lists {} joints; the model's {} are not among them: every joint but the \
                     base's needs a [[joints]] entry (its motor)",
                    joints.len(),
                    unlisted.join(", ")
                ),
            ));
        }
        for (p, posture) in spec.postures.iter().enumerate() {
            for (k, (&q, j)) in posture.joints.iter().zip(&joints).enumerate() {
                if q < j.range[0] - 1e-6 || q > j.range[1] + 1e-6 {
                    return Err(f(
                        format!("postures[{p}].joints[{k}] ({})", posture.name),
                        format!(
                            "{q} is outside the range [{}, {}] of `{}`",
                            j.range[0], j.range[1], spec.joints[k].name
                        ),
                    ));
                }
            }
        }
        let mut extremity_sites = Vec::new();
        for (i, name) in spec.bodies.extremity_sites.iter().enumerate() {
            extremity_sites.push(model.name_to_id(MjtObjBase::mjOBJ_SITE, name).ok_or_else(
                || {
                    f(
                        format!("bodies.extremity_sites[{i}]"),
                        format!("no site named `{name}` in {}", model_path.display()),
                    )
                },
            )?);
        }
        let ids = |field: &str, names: &[String]| -> Result<Vec<usize>> {
            names
                .iter()
                .enumerate()
                .map(|(i, n)| body_id(&format!("{field}[{i}]"), n))
                .collect()
        };
        let feet = ids("bodies.feet", &spec.bodies.feet)?;
        let upper_body = ids("bodies.upper_body", &spec.bodies.upper_body)?;
        let opt = |field: &str, name: &Option<String>| {
            name.as_deref().map(|n| body_id(field, n)).transpose()
        };
        let torso_body = opt("bodies.torso", &spec.bodies.torso)?;
        let head_body = opt("bodies.head", &spec.bodies.head)?;
        let left_foot_body = opt("bodies.left_foot", &spec.bodies.left_foot)?;
        let right_foot_body = opt("bodies.right_foot", &spec.bodies.right_foot)?;
        let floor_geom = model
            .name_to_id(MjtObjBase::mjOBJ_GEOM, FLOOR)
            .expect("scene adds the floor");
        let total_mass = model.body_subtreemass()[base_body];
        // Names were checked against the spec's joints in `RobotSpec::validate`.
        let balance_joints = spec
            .balance
            .iter()
            .flat_map(|b| &b.joints)
            .filter_map(|bj| {
                let i = spec.joints.iter().position(|j| j.name == bj.name)?;
                Some((i, bj.clone()))
            })
            .collect();
        Ok(Robot {
            spec,
            spec_path,
            model_path,
            model,
            base_body,
            base_qpos,
            base_dof,
            joints,
            extremity_sites,
            feet,
            upper_body,
            torso_body,
            head_body,
            left_foot_body,
            right_foot_body,
            floor_geom,
            terrain: None,
            total_mass,
            balance_joints,
        })
    }

    pub fn name(&self) -> &str {
        &self.spec.name
    }

    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    pub fn body_name(&self, body: usize) -> &str {
        self.model
            .id_to_name(MjtObjBase::mjOBJ_BODY, body)
            .unwrap_or("?")
    }

    /// Number of bodies in the model, world body included.
    pub fn nbody(&self) -> usize {
        self.model.nbody() as usize
    }
}

/// Compiles the robot's MJCF with getup's ground and light added.
fn compile_scene(model_path: &Path, terrain: Option<&Terrain>) -> Result<MjModel> {
    let model_err = |message: String| SimError::Model {
        file: model_path.to_path_buf(),
        message,
    };
    let mut spec = MjSpec::from_xml(model_path).map_err(|e| model_err(e.to_string()))?;
    // Off-screen frames up to 1280x720 for `getup render`.
    spec.visual_mut().global.offwidth = 1280;
    spec.visual_mut().global.offheight = 720;
    spec.add_texture()
        .with_name("getup_grid")
        .with_type(MjtTexture::mjTEXTURE_2D)
        .with_builtin(MjtBuiltin::mjBUILTIN_CHECKER)
        .with_rgb1([0.82, 0.82, 0.78])
        .with_rgb2([0.68, 0.68, 0.64])
        .with_width(300)
        .with_height(300);
    spec.add_texture()
        .with_name("getup_sky")
        .with_type(MjtTexture::mjTEXTURE_SKYBOX)
        .with_builtin(MjtBuiltin::mjBUILTIN_GRADIENT)
        .with_rgb1([0.55, 0.7, 0.9])
        .with_rgb2([1.0, 1.0, 1.0])
        .with_width(64)
        .with_height(384);
    let floor_material = spec
        .add_material()
        .with_name("getup_floor")
        .with_texrepeat([4.0, 4.0])
        .with_texuniform(true);
    floor_material.set_texture(MjtTextureRoleBase::mjTEXROLE_RGB, "getup_grid");
    if let Some(t) = terrain {
        // MuJoCo stores heights normalised to [0, 1] and scales them by the elevation size.
        let top = t.max_height();
        let normalised: Vec<f32> = t.heights.iter().map(|h| (h / top) as f32).collect();
        let hfield = spec
            .add_hfield()
            .with_size([t.half_extent, t.half_extent, top, 0.05])
            .with_nrow(t.n as i32)
            .with_ncol(t.n as i32);
        hfield.set_userdata(normalised);
        hfield
            .set_name(TERRAIN)
            .map_err(|e| model_err(e.to_string()))?;
    }
    let world = spec.world_body_mut();
    if terrain.is_some() {
        // The slopes lie on the floor plane: heights start at 0, so the plane is never above them.
        world
            .add_geom()
            .with_type(MjtGeomBase::mjGEOM_HFIELD)
            .with_hfieldname(TERRAIN)
            .with_material("getup_floor")
            .with_solref([0.005, 1.0])
            .with_friction([1.0, 0.005, 0.0001])
            .set_name(TERRAIN)
            .map_err(|e| model_err(e.to_string()))?;
    }
    world
        .add_geom()
        .with_type(MjtGeomBase::mjGEOM_PLANE)
        .with_size([0.0, 0.0, 0.05])
        .with_material("getup_floor")
        // Stiff ground: solref 0.005 keeps penetration ~2 mm where MuJoCo's 0.02 lets bodies sink cm.
        .with_solref([0.005, 1.0])
        .with_friction([1.0, 0.005, 0.0001])
        .set_name(FLOOR)
        .map_err(|e| {
            model_err(format!(
                "{e} (getup adds the ground, a plane named `{FLOOR}`: remove the model's own)"
            ))
        })?;
    world
        .add_light()
        .with_pos([0.0, -1.0, 3.0])
        .with_dir([0.0, 0.3, -1.0]);
    spec.compile().map_err(|e| model_err(e.to_string()))
}

/// The folder of bundled robots: `$GETUP_ROBOTS`, else the source tree's `robots/`.
pub fn robots_dir() -> PathBuf {
    // Not `./robots`: a folder of that name in the working folder would hide the bundled
    // robots without a word. A robot folder of one's own is passed as a path.
    if let Ok(dir) = std::env::var("GETUP_ROBOTS") {
        return PathBuf::from(dir);
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

/// Resolves `--robot`: a bundled robot's name, a robot folder, or a `robot.toml` path.
pub fn find_robot(name_or_path: &str) -> Result<PathBuf> {
    let p = Path::new(name_or_path);
    if p.is_file() || p.join("robot.toml").is_file() {
        return Ok(p.to_path_buf());
    }
    let dir = robots_dir().join(name_or_path);
    if dir.join("robot.toml").is_file() {
        return Ok(dir);
    }
    Err(SimError::UnknownRobot {
        name: name_or_path.to_string(),
        searched: format!(
            "{} (known: {})",
            robots_dir().display(),
            list_robots().join(", ")
        ),
    })
}

/// The folder of the robot `--robot` names (`find_robot`'s, or the folder of its `robot.toml`).
pub fn find_robot_folder(name_or_path: &str) -> Result<PathBuf> {
    let found = find_robot(name_or_path)?;
    Ok(if found.is_file() {
        found.parent().unwrap_or(Path::new(".")).to_path_buf()
    } else {
        found
    })
}

/// Names of the bundled robots, sorted.
pub fn list_robots() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(robots_dir())
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().join("robot.toml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}
