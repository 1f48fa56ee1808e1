//! A starting robot folder from a URDF: MuJoCo's own URDF loader reads the links, joints,
//! limits, masses and inertias; getup writes them out as an MJCF with a floating base, primitive
//! collision shapes (the URDF's own where it has them), feet as their own bodies with sites, and
//! a `robot.toml` whose guessed values are marked `REVIEW`, so that `getup check` names what is
//! left to fill in.

use crate::error::{Result, SimError};
use crate::math::{Quat, Vec3, quat_mul, quat_to_mat};
use mujoco_rs::prelude::*;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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
const MASSLESS: f64 = 1e-6;
/// Torque at which a placeholder PD gain saturates (rad of error): kp = torque_limit / this.
const PLACEHOLDER_SATURATION_ERROR: f64 = 0.3;
/// Placeholder kd as a share of kp (A1: 100 and 2).
const PLACEHOLDER_KD_SHARE: f64 = 0.02;
/// Rotor inertia for every joint unless the user sets one (kg m^2): keeps light links stable at 500 Hz.
const PLACEHOLDER_ARMATURE: f64 = 0.01;

struct UrdfJoint {
    kind: String,
    effort: Option<f64>,
    velocity: Option<f64>,
}

/// Imports `urdf`; nothing is written (see [`Imported`]).
pub fn import_urdf(urdf: &Path, options: &ImportOptions) -> Result<Imported> {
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
    let name = options
        .name
        .clone()
        .or_else(|| robot.attribute("name").map(str::to_string))
        .unwrap_or_else(|| "robot".into());
    let name: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let mut review = Vec::new();

    // The URDF's facts MuJoCo does not keep (actuator limits), and which links lose a mesh.
    let mut joints_of_urdf = HashMap::new();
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
        joints_of_urdf.insert(
            jname,
            UrdfJoint {
                kind,
                effort: number("effort"),
                velocity: number("velocity"),
            },
        );
    }
    // Byte ranges to cut: visuals (meshes not needed), mesh collisions (replaced by primitives
    // below), the URDF's own <mujoco> block, materials (textures).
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
    let mut cleaned = String::with_capacity(text.len() + 128);
    let mut at = 0;
    cleaned.push_str(&text[..open_end]);
    cleaned.push_str(
        "<mujoco><compiler discardvisual=\"true\" fusestatic=\"false\" inertiafromgeom=\"false\" angle=\"radian\"/></mujoco>",
    );
    at = at.max(open_end);
    for r in cut {
        if r.start >= at {
            cleaned.push_str(&text[at..r.start]);
            at = r.end;
        }
    }
    cleaned.push_str(&text[at..]);
    let model = MjModel::from_xml_string(&cleaned).map_err(|e| SimError::Model {
        file: urdf.to_path_buf(),
        message: e.to_string(),
    })?;

    let nbody = model.nbody() as usize;
    let body_name = |b: usize| {
        model
            .id_to_name(MjtObjBase::mjOBJ_BODY, b)
            .unwrap_or_default()
            .to_string()
    };
    let parent = |b: usize| model.body_parentid()[b] as usize;
    let children = |b: usize| -> Vec<usize> { (1..nbody).filter(|&c| parent(c) == b).collect() };
    let geoms_of = |b: usize| -> Vec<usize> {
        let n = model.body_geomnum()[b] as usize;
        let a = model.body_geomadr()[b].max(0) as usize;
        (a..a + n).collect()
    };
    let jnts_of = |b: usize| -> Vec<usize> {
        let n = model.body_jntnum()[b] as usize;
        let a = model.body_jntadr()[b].max(0) as usize;
        (a..a + n).collect()
    };

    // The base: the first body down from the URDF's root that has mass or shape (URDFs often
    // start with a massless `base` frame welded to the trunk). Its offset from the root does not
    // matter once it floats; its orientation does (the base frame's z is "up").
    let roots = children(0);
    let [mut base] = roots[..] else {
        return Err(unusable(format!(
            "{} root links; a robot has one",
            roots.len()
        )));
    };
    let mut base_quat: Quat = [1.0, 0.0, 0.0, 0.0];
    loop {
        let kids = children(base);
        let frame = model.body_mass()[base] < MASSLESS && geoms_of(base).is_empty();
        if frame && kids.len() == 1 && jnts_of(kids[0]).is_empty() {
            base_quat = quat_mul(base_quat, model.body_quat()[kids[0]]);
            base = kids[0];
        } else {
            break;
        }
    }

    // Joints in MuJoCo's (depth-first) order: the action order.
    let mut joints = Vec::new();
    for j in 0..model.njnt() as usize {
        let jname = model
            .id_to_name(MjtObjBase::mjOBJ_JOINT, j)
            .unwrap_or_default()
            .to_string();
        if model.jnt_type()[j] != MjtJoint::mjJNT_HINGE {
            return Err(unusable(format!(
                "joint `{jname}` is not a hinge: getup controls hinge joints only"
            )));
        }
        joints.push(jname);
    }
    if joints.is_empty() {
        return Err(unusable("no revolute joints".into()));
    }
    let mut stand = vec![0.0; joints.len()];
    for (jname, angle) in &options.stand {
        let Some(i) = joints.iter().position(|j| j == jname) else {
            return Err(unusable(format!(
                "--stand names `{jname}`, which is not a revolute joint of the URDF (joints: {})",
                joints.join(", ")
            )));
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

    // Primitive shapes for links whose collision was a mesh, or that have mass and no shape.
    let mut fitted: HashMap<usize, Vec<Geom>> = HashMap::new();
    for b in 1..nbody {
        let bname = body_name(b);
        let lost_mesh = mesh_links.contains(&bname);
        let bare = geoms_of(b).is_empty() && model.body_mass()[b] > 1e-3;
        if !(lost_mesh || bare) || model.body_mass()[b] < MASSLESS {
            continue;
        }
        let shapes = fit_primitives(&model, b, b == base, &children(b));
        let what = shapes
            .iter()
            .map(|g| g.kind.as_str())
            .collect::<Vec<_>>()
            .join(" + ");
        review.push(format!(
            "{bname}: {} collision replaced by {what} fitted to its inertia and child joints",
            if lost_mesh { "mesh" } else { "no" }
        ));
        fitted.insert(b, shapes);
    }
    let geoms_for = |b: usize| -> Vec<Geom> {
        let mut shapes: Vec<Geom> = geoms_of(b)
            .into_iter()
            .filter_map(|g| Geom::of_model(&model, g))
            .collect();
        shapes.extend(fitted.get(&b).cloned().unwrap_or_default());
        shapes
    };

    // Standing kinematics with the base at the origin: the lowest point of each body.
    let mut data = MjData::new(&model);
    for (i, jname) in joints.iter().enumerate() {
        let j = model
            .name_to_id(MjtObjBase::mjOBJ_JOINT, jname)
            .expect("joint");
        data.qpos_mut()[model.jnt_qposadr()[j] as usize] = stand[i];
    }
    data.kinematics();
    let lowest = |b: usize| -> Option<f64> {
        geoms_for(b)
            .iter()
            .map(|g| g.lowest_z(data.xpos()[b], data.xmat()[b]))
            .reduce(f64::min)
    };
    let ground = (1..nbody)
        .filter_map(lowest)
        .reduce(f64::min)
        .ok_or_else(|| unusable("no link has a collision shape or mass".into()))?;
    let standing_height = data.xpos()[base][2] - ground;
    let base_xmat = data.xmat()[base];
    if base_xmat[8] < 0.999 {
        review.push(format!(
            "the base's z axis is tilted in the standing pose (cos {:.3}): getup takes the base \
             frame as upright when roll = pitch = 0",
            base_xmat[8]
        ));
    }
    // Feet: leaf bodies below at least one joint, touching the ground standing.
    let below_joint = |mut b: usize| {
        while b != base && b != 0 {
            if !jnts_of(b).is_empty() {
                return true;
            }
            b = parent(b);
        }
        false
    };
    let touch = (0.02 * standing_height).max(0.005);
    let feet: Vec<usize> = (1..nbody)
        .filter(|&b| children(b).is_empty() && below_joint(b))
        .filter(|&b| lowest(b).is_some_and(|z| z < ground + touch))
        .collect();
    let lowest_body = (1..nbody)
        .find(|&b| lowest(b).is_some_and(|z| z < ground + 1e-9))
        .unwrap_or(base);
    if feet.is_empty() {
        review.push(format!(
            "no foot found: the lowest point standing is on `{}`, which is not a leaf link; give \
             each foot its own link (a fixed joint and a collision sphere or box)",
            body_name(lowest_body)
        ));
    } else if !(feet.len() == 2 || feet.len() == 4) {
        review.push(format!(
            "{} feet found standing ({}): check [bodies] feet and the --stand angles",
            feet.len(),
            feet.iter()
                .map(|&b| body_name(b))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let upper_body: Vec<String> = (1..nbody)
        .filter(|b| !feet.contains(b) && !geoms_for(*b).is_empty())
        .filter(|&b| b == base || is_below(b, base, &parent))
        .map(body_name)
        .collect();

    let mass = model.body_subtreemass()[base];
    let file_name = urdf
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let model_file = format!("{name}.xml");

    // The MJCF.
    let mut x = String::new();
    let _ = writeln!(
        x,
        "<!--\n  {name}: imported by `getup import` from {file_name} through MuJoCo's URDF loader \
         (links, joints, limits,\n  masses, inertias). Visual meshes dropped; collision shapes \
         are primitives. Each foot is its own body\n  with a site. No actuators: getup applies \
         the PD torques itself (gains and limits in robot.toml).{}\n-->",
        review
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
        num(PLACEHOLDER_ARMATURE)
    );
    let _ = writeln!(x, "    </default>\n  </default>\n  <worldbody>");
    let writer = MjcfWriter {
        model: &model,
        body_name: &body_name,
        children: &children,
        jnts_of: &jnts_of,
        geoms_for: &geoms_for,
        feet: &feet,
    };
    let start = [0.0, 0.0, standing_height + 0.01];
    writer.body(&mut x, base, 2, Some((start, base_quat)), &name);
    let _ = writeln!(x, "  </worldbody>\n</mujoco>");

    // robot.toml.
    let foot_names: Vec<String> = feet.iter().map(|&b| body_name(b)).collect();
    let quoted = |v: &[String]| {
        v.iter()
            .map(|s| format!("\"{s}\""))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut limits = Vec::new();
    let mut placeholder_limits = Vec::new();
    for jname in &joints {
        let u = joints_of_urdf.get(jname);
        let effort = u.and_then(|u| u.effort).filter(|&e| e > 0.0);
        let velocity = u.and_then(|u| u.velocity).filter(|&v| v > 0.0);
        // Common placeholders in public URDFs: effort 1000 and velocity below 1 rad/s.
        let suspicious = effort.is_some_and(|e| e >= 500.0) || velocity.is_some_and(|v| v < 1.0);
        if effort.is_none() || velocity.is_none() || suspicious {
            placeholder_limits.push(jname.clone());
        }
        let continuous = u.is_some_and(|u| u.kind == "continuous");
        limits.push((effort.unwrap_or(10.0), velocity.unwrap_or(10.0), continuous));
    }
    if !placeholder_limits.is_empty() {
        review.push(format!(
            "torque/velocity limits missing or placeholders in the URDF for {}: set them from \
             the actuator's datasheet",
            placeholder_limits.join(", ")
        ));
    }
    review.push(
        "PD gains: placeholders (kp = torque_limit / 0.3 rad, kd = kp / 50); start from the \
         maker's controller"
            .into(),
    );
    review.push(format!(
        "reference_mass: the URDF's total ({mass:.2} kg); use the real robot's"
    ));
    review.push(
        "postures: only standing and the three lying postures with the standing angles; add \
         the robot's own (prone, sitting, kneeling) for KSI"
            .into(),
    );
    let humanoid = feet.len() == 2;
    if humanoid {
        review.push(
            "two feet: a humanoid; add [bodies] torso, head, left_foot, right_foot and their \
             reward terms (see robots/sigmaban/robot.toml)"
                .into(),
        );
    }
    let mean = |f: &dyn Fn(&(f64, f64, bool)) -> f64| {
        limits.iter().map(f).sum::<f64>() / limits.len() as f64
    };
    let (torque, speed) = (mean(&|l| l.0), mean(&|l| l.1));

    let mut t = String::new();
    let _ = writeln!(
        t,
        "# {name}: imported by `getup import` from {file_name}. Values marked REVIEW are guesses;\n\
         # `getup check --robot <this folder>` says what still fails. Fields: docs/robots.md."
    );
    let _ = writeln!(t, "name = \"{name}\"");
    let _ = writeln!(t, "description = \"{name}, imported from {file_name}\"");
    let _ = writeln!(t, "model = \"{model_file}\"");
    let _ = writeln!(
        t,
        "# REVIEW: the URDF's total; use the real robot's mass.\nreference_mass = {}\n",
        num(round_to(mass, 3))
    );
    let _ = writeln!(t, "[base]\nbody = \"{}\"", body_name(base));
    let nominal = options.settled_height.unwrap_or(standing_height);
    let _ = writeln!(
        t,
        "# Base height standing (m): {}.\nnominal_height = {}",
        if options.settled_height.is_some() {
            "measured after holding the standing targets 5 s"
        } else {
            "kinematic (lowest point on the ground), before settling"
        },
        num(round_to(nominal, 4))
    );
    let _ = writeln!(
        t,
        "# REVIEW: a stand counts above this (paper IV.E): below standing, above every other posture.\n\
         success_height = {}\n",
        num(round_to(0.85 * nominal, 4))
    );
    let _ = writeln!(t, "[bodies]");
    let _ = writeln!(t, "extremity_sites = [{}]", quoted(&foot_names));
    let _ = writeln!(t, "feet = [{}]", quoted(&foot_names));
    let _ = writeln!(t, "upper_body = [{}]\n", quoted(&upper_body));
    let _ = writeln!(
        t,
        "# Limits from the URDF's <limit effort velocity>; REVIEW gains (placeholders)."
    );
    for (jname, (effort, velocity, continuous)) in joints.iter().zip(&limits) {
        let kp = round_to(effort / PLACEHOLDER_SATURATION_ERROR, 2);
        let _ = writeln!(t, "[[joints]]\nname = \"{jname}\"");
        let _ = writeln!(
            t,
            "kp = {}\nkd = {}",
            num(kp),
            num(round_to(kp * PLACEHOLDER_KD_SHARE, 2))
        );
        let _ = writeln!(
            t,
            "torque_limit = {}\nvelocity_limit = {}",
            num(*effort),
            num(*velocity)
        );
        if *continuous {
            let _ = writeln!(
                t,
                "# REVIEW: a continuous joint; the action maps onto this range.\naction_range = [-3.1416, 3.1416]"
            );
        }
    }
    let height_width = -2.0 / (nominal * nominal);
    let _ = writeln!(
        t,
        "\n# Table IV terms; widths c = -2 / x^2 with x this robot's own scale (docs/robots.md):\n\
         # the standing height, the mean torque limit, the mean velocity limit. Weights: Table V's\n\
         # quadruped column (robots/table-v.toml; a humanoid takes \"humanoid\" and its four terms).\n\
         [reward]\n\
         weights = \"quadruped\"\n\
         base_pose = {{ width = -1.02 }}\n\
         base_height = {{ width = {} }}\n\
         base_velocity = {{ width = -2.0 }}\n\
         joint_torque = {{ width = {} }}\n\
         joint_velocity = {{ width = {} }}\n\
         body_contact = {{}}\n",
        num(round_to(height_width, 3)),
        num(round_to(-2.0 / (torque * torque), 3)),
        num(round_to(-2.0 / (speed * speed), 3)),
    );
    let angles = stand
        .iter()
        .map(|a| num(round_to(*a, 4)))
        .collect::<Vec<_>>()
        .join(", ");
    let _ = writeln!(
        t,
        "# Key postures (Fig. 2). REVIEW: the lying ones use the standing angles; add the robot's own."
    );
    for (pname, roll, transitions) in [
        ("standing", 0.0, "[]"),
        (
            "left_side",
            std::f64::consts::FRAC_PI_2,
            "[\"standing\", \"supine\"]",
        ),
        (
            "right_side",
            -std::f64::consts::FRAC_PI_2,
            "[\"standing\", \"supine\"]",
        ),
        (
            "supine",
            std::f64::consts::PI,
            "[\"left_side\", \"right_side\"]",
        ),
    ] {
        let _ = writeln!(
            t,
            "[[postures]]\nname = \"{pname}\"\nroll = {}\npitch = 0.0\njoints = [{angles}]\ntransitions = {transitions}\n",
            num(round_to(roll, 4))
        );
    }
    let _ = writeln!(
        t,
        "[initial_states]\nksi_a = [\"standing\"]\nrsi_max_roll = {}\ntest_posture = \"supine\"",
        if humanoid { "1.5708" } else { "3.1416" }
    );

    Ok(Imported {
        name,
        model_file,
        mjcf: x,
        robot_toml: t,
        joints,
        feet: foot_names,
        standing_height,
        mass,
        review,
    })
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

fn is_below(mut b: usize, ancestor: usize, parent: &dyn Fn(usize) -> usize) -> bool {
    while b != 0 {
        if b == ancestor {
            return true;
        }
        b = parent(b);
    }
    false
}

/// A collision primitive in its body's frame.
#[derive(Debug, Clone)]
struct Geom {
    kind: String,
    /// MJCF `size` (as many numbers as the type takes).
    size: Vec<f64>,
    pos: Vec3,
    quat: Quat,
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
    fn lowest_z(&self, xpos: Vec3, xmat: [f64; 9]) -> f64 {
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

struct MjcfWriter<'a> {
    model: &'a MjModel,
    body_name: &'a dyn Fn(usize) -> String,
    children: &'a dyn Fn(usize) -> Vec<usize>,
    jnts_of: &'a dyn Fn(usize) -> Vec<usize>,
    geoms_for: &'a dyn Fn(usize) -> Vec<Geom>,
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
        let m = self.model;
        let pad = "  ".repeat(depth);
        let (pos, quat) = root.unwrap_or((m.body_pos()[b], m.body_quat()[b]));
        let _ = write!(
            x,
            "{pad}<body name=\"{}\" pos=\"{}\"{}",
            (self.body_name)(b),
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
        for j in (self.jnts_of)(b) {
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
        let geoms = (self.geoms_for)(b);
        for g in &geoms {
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
                (self.body_name)(b),
                vec3(&at)
            );
        }
        for c in (self.children)(b) {
            self.body(x, c, depth + 1, None, class);
        }
        let _ = writeln!(x, "{pad}</body>");
    }
}

fn round_to(v: f64, significant: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(significant - 1 - v.abs().log10().floor() as i32);
    (v * scale).round() / scale
}

/// A number as MJCF and TOML read it: shortest form, nine decimals at most.
fn num(v: f64) -> String {
    let s = format!("{:.9}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    let s = if s == "-0" { "0" } else { s };
    if s.contains('.') || s.contains('e') {
        s.to_string()
    } else {
        format!("{s}.0")
    }
}

fn vec3(v: &Vec3) -> String {
    v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(" ")
}

fn quat_attr(q: &Quat) -> String {
    if (q[0] - 1.0).abs() < 1e-12 && q[1..].iter().all(|v| v.abs() < 1e-12) {
        String::new()
    } else {
        format!(
            " quat=\"{}\"",
            q.iter().map(|x| num(*x)).collect::<Vec<_>>().join(" ")
        )
    }
}
