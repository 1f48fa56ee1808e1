//! `getup import`'s library half on a small quadruped URDF written here: a massless root
//! frame, a collision-only link, fixed foot links, a mesh collision that must be replaced.

use getup_sim::Robot;
use getup_sim::import::{ImportOptions, import_urdf, write_robot_folder};
use std::path::{Path, PathBuf};

const THIGH: f64 = 0.2;
const CALF: f64 = 0.2;
const FOOT_RADIUS: f64 = 0.02;
const TRUNK_MASS: f64 = 6.0;
const LEG_MASSES: [f64; 4] = [0.6, 0.9, 0.15, 0.05]; // hip, thigh, calf, foot

fn inertial(mass: f64, z: f64) -> String {
    let i = mass * 1e-3;
    format!(
        "<inertial><origin xyz=\"0 0 {z}\"/><mass value=\"{mass}\"/>\
         <inertia ixx=\"{i}\" iyy=\"{i}\" izz=\"{}\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>",
        i / 4.0
    )
}

/// A 12-joint quadruped; with `mesh_thigh` the thighs' collision is a (missing) mesh.
fn quad_urdf(mesh_thigh: bool, extra_joint: &str) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<robot name=\"quad test\">\n<material name=\"grey\"><color rgba=\"0.5 0.5 0.5 1\"/></material>\n\
         <link name=\"base\"/>\n<joint name=\"base_to_trunk\" type=\"fixed\"><parent link=\"base\"/><child link=\"trunk\"/></joint>\n",
    );
    s += &format!(
        "<link name=\"trunk\"><visual><geometry><mesh filename=\"package://quad/trunk.dae\"/></geometry></visual>\
         <collision><geometry><box size=\"0.267 0.194 0.114\"/></geometry></collision>{}</link>\n",
        inertial(TRUNK_MASS, 0.0)
    );
    for (leg, x, y) in [
        ("FR", 0.18, -0.047),
        ("FL", 0.18, 0.047),
        ("RR", -0.18, -0.047),
        ("RL", -0.18, 0.047),
    ] {
        let thigh_collision = if mesh_thigh {
            "<collision><geometry><mesh filename=\"package://quad/thigh.stl\"/></geometry></collision>".to_string()
        } else {
            format!(
                "<collision><origin xyz=\"0 0 {}\"/><geometry><cylinder radius=\"0.015\" length=\"{THIGH}\"/></geometry></collision>",
                -THIGH / 2.0
            )
        };
        s += &format!(
            "<joint name=\"{leg}_hip\" type=\"revolute\"><origin xyz=\"{x} {y} 0\"/><parent link=\"trunk\"/><child link=\"{leg}_hip_link\"/>\
             <axis xyz=\"1 0 0\"/><limit lower=\"-0.8\" upper=\"0.8\" effort=\"30\" velocity=\"20\"/></joint>\n\
             <link name=\"{leg}_hip_link\"><collision><geometry><sphere radius=\"0.04\"/></geometry></collision>{}</link>\n\
             <joint name=\"{leg}_guard_fixed\" type=\"fixed\"><origin xyz=\"0 {y} 0\"/><parent link=\"{leg}_hip_link\"/><child link=\"{leg}_guard\"/></joint>\n\
             <link name=\"{leg}_guard\"><collision><geometry><sphere radius=\"0.01\"/></geometry></collision></link>\n\
             <joint name=\"{leg}_thigh\" type=\"revolute\"><origin xyz=\"0 {} 0\"/><parent link=\"{leg}_hip_link\"/><child link=\"{leg}_thigh_link\"/>\
             <axis xyz=\"0 1 0\"/><limit lower=\"-1.0\" upper=\"3.0\" effort=\"30\" velocity=\"20\"/><dynamics damping=\"0.1\" friction=\"0.2\"/></joint>\n\
             <link name=\"{leg}_thigh_link\">{thigh_collision}{}</link>\n\
             <joint name=\"{leg}_calf\" type=\"revolute\"><origin xyz=\"0 0 {}\"/><parent link=\"{leg}_thigh_link\"/><child link=\"{leg}_calf_link\"/>\
             <axis xyz=\"0 1 0\"/><limit lower=\"-2.6\" upper=\"-0.9\" effort=\"40\" velocity=\"15\"/></joint>\n\
             <link name=\"{leg}_calf_link\"><collision><origin xyz=\"0 0 {}\"/><geometry><cylinder radius=\"0.01\" length=\"{CALF}\"/></geometry></collision>{}</link>\n\
             <joint name=\"{leg}_foot_fixed\" type=\"fixed\"><origin xyz=\"0 0 {}\"/><parent link=\"{leg}_calf_link\"/><child link=\"{leg}_foot\"/></joint>\n\
             <link name=\"{leg}_foot\"><collision><geometry><sphere radius=\"{FOOT_RADIUS}\"/></geometry></collision>{}</link>\n",
            inertial(LEG_MASSES[0], 0.0),
            y * 1.8,
            inertial(LEG_MASSES[1], -THIGH / 2.0),
            -THIGH,
            -CALF / 2.0,
            inertial(LEG_MASSES[2], -CALF / 2.0),
            -CALF,
            inertial(LEG_MASSES[3], 0.0),
        );
    }
    s += extra_joint;
    s += "</robot>\n";
    s
}

fn write_urdf(tag: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("getup-import-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("quad.urdf");
    std::fs::write(&path, text).unwrap();
    path
}

/// Straight legs stand the trunk at thigh + calf + foot radius: calf at the knee's lower limit
/// is not straight, so stand at the limit-free angles 0 (hip, thigh) and the calf's nearest.
fn stand() -> Vec<(String, f64)> {
    ["FR", "FL", "RR", "RL"]
        .iter()
        .flat_map(|l| [(format!("{l}_thigh"), 0.8), (format!("{l}_calf"), -1.6)])
        .collect()
}

fn expected_height() -> f64 {
    // Thigh at 0.8 rad, calf at -1.6 rad relative: the foot under the hip at
    // z = -THIGH cos(0.8) - CALF cos(0.8 - 1.6), minus the foot's radius.
    THIGH * 0.8f64.cos() + CALF * (-0.8f64).cos() + FOOT_RADIUS
}

/// The committed fixture (`tests/fixtures/quad.urdf`, also `getup import`'s CLI test input)
/// is this generator's output: regenerate with `GETUP_WRITE_FIXTURE=1`.
#[test]
fn the_fixture_file_is_the_generated_urdf() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/quad.urdf");
    if std::env::var_os("GETUP_WRITE_FIXTURE").is_some() {
        std::fs::write(&path, quad_urdf(false, "")).unwrap();
    }
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        quad_urdf(false, "")
    );
}

#[test]
fn a_urdf_becomes_a_robot_folder_getup_loads() {
    let urdf = write_urdf("ok", &quad_urdf(false, ""));
    let options = ImportOptions {
        stand: stand(),
        ..Default::default()
    };
    let im = import_urdf(&urdf, &options).unwrap();
    assert_eq!(im.name, "quad_test");
    let legs = ["FR", "FL", "RR", "RL"];
    let joints: Vec<String> = legs
        .iter()
        .flat_map(|l| ["hip", "thigh", "calf"].map(|j| format!("{l}_{j}")))
        .collect();
    assert_eq!(im.joints, joints);
    let feet: Vec<String> = legs.iter().map(|l| format!("{l}_foot")).collect();
    assert_eq!(im.feet, feet);
    let mass = TRUNK_MASS + 4.0 * LEG_MASSES.iter().sum::<f64>();
    assert!((im.mass - mass).abs() < 1e-9, "{} vs {mass}", im.mass);
    assert!(
        (im.standing_height - expected_height()).abs() < 1e-6,
        "{} vs {}",
        im.standing_height,
        expected_height()
    );
    // Nothing was a mesh: no shape replaced.
    assert!(
        !im.review.iter().any(|r| r.contains("replaced")),
        "{:?}",
        im.review
    );

    let dir = urdf.parent().unwrap().join("robot");
    let spec = write_robot_folder(&im, &dir, false).unwrap();
    let robot = Robot::load(&spec).unwrap();
    // The collision-only guard links stay massless (no density-from-geometry mass).
    assert!(
        (robot.total_mass - mass).abs() < 1e-9,
        "{}",
        robot.total_mass
    );
    assert_eq!(robot.dof(), 12);
    assert_eq!(robot.feet.len(), 4);
    assert_eq!(
        robot.spec.base.body, "trunk",
        "the massless root frame is dropped"
    );
    let ranges: Vec<[f64; 2]> = robot.joints.iter().map(|j| j.range).collect();
    for (i, r) in ranges.iter().enumerate() {
        let want = [[-0.8, 0.8], [-1.0, 3.0], [-2.6, -0.9]][i % 3];
        assert!(
            (r[0] - want[0]).abs() < 1e-9 && (r[1] - want[1]).abs() < 1e-9,
            "{i}: {r:?}"
        );
    }
    let thigh = &robot.spec.joints[1];
    assert_eq!((thigh.torque_limit, thigh.velocity_limit), (30.0, 20.0));
    assert_eq!(robot.spec.postures[0].joints[1], 0.8);
    // A second import into the same folder is refused, naming the file.
    let err = write_robot_folder(&im, &dir, false)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("robot.toml") && err.contains("already exists"),
        "{err}"
    );
}

/// A foot link that carries a massless frame (a sole or contact site, common in vendors' URDFs)
/// is still the foot: the frame has no collision shape, so nothing below the foot touches.
#[test]
fn a_foot_with_a_massless_sole_frame_below_it_is_still_a_foot() {
    let soles: String = ["FR", "FL", "RR", "RL"]
        .iter()
        .map(|l| {
            format!(
                "<joint name=\"{l}_sole_fixed\" type=\"fixed\"><origin xyz=\"0 0 -{FOOT_RADIUS}\"/>\
                 <parent link=\"{l}_foot\"/><child link=\"{l}_sole\"/></joint><link name=\"{l}_sole\"/>"
            )
        })
        .collect();
    let urdf = write_urdf("sole", &quad_urdf(false, &soles));
    let options = ImportOptions {
        stand: stand(),
        ..Default::default()
    };
    let im = import_urdf(&urdf, &options).unwrap();
    let feet: Vec<String> = ["FR", "FL", "RR", "RL"]
        .iter()
        .map(|l| format!("{l}_foot"))
        .collect();
    assert_eq!(im.feet, feet, "review: {:?}", im.review);
    assert!(
        !im.review.iter().any(|r| r.contains("foot")),
        "{:?}",
        im.review
    );
}

#[test]
fn mesh_collisions_become_primitives_and_the_user_is_told() {
    let urdf = write_urdf("mesh", &quad_urdf(true, ""));
    let im = import_urdf(
        &urdf,
        &ImportOptions {
            stand: stand(),
            ..Default::default()
        },
    )
    .unwrap();
    for leg in ["FR", "FL", "RR", "RL"] {
        let line = format!("{leg}_thigh_link: mesh collision replaced by capsule");
        assert!(
            im.review.iter().any(|r| r.starts_with(&line)),
            "{line} not in {:?}",
            im.review
        );
    }
    // The capsule runs from the thigh joint to the knee: the foot still lands where it did.
    assert!((im.standing_height - expected_height()).abs() < 1e-6);
    assert!(!im.mjcf.contains("type=\"mesh\"") && !im.mjcf.contains(".stl"));
    assert!(
        im.mjcf.contains("FR_thigh_link: mesh collision replaced"),
        "the MJCF says so too"
    );
    let dir = urdf.parent().unwrap().join("robot");
    let spec = write_robot_folder(&im, &dir, false).unwrap();
    Robot::load(&spec).unwrap();
}

#[test]
fn zero_angles_without_stand_are_flagged() {
    let urdf = write_urdf("zero", &quad_urdf(false, ""));
    let im = import_urdf(&urdf, &ImportOptions::default()).unwrap();
    assert!(
        im.review.iter().any(|r| r.contains("--stand")),
        "{:?}",
        im.review
    );
    // Straight legs, calf at 0 (outside its range, which the importer does not judge).
    assert!((im.standing_height - (THIGH + CALF + FOOT_RADIUS)).abs() < 1e-6);
}

#[test]
fn bad_urdfs_are_refused_with_the_reason() {
    let slider = "<joint name=\"lift\" type=\"prismatic\"><parent link=\"trunk\"/><child link=\"mast\"/>\
                  <limit lower=\"0\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint><link name=\"mast\"/>";
    let cases: [(&str, String, &str); 3] = [
        (
            "prismatic",
            quad_urdf(false, slider),
            "joint `lift` is prismatic",
        ),
        ("mjcf", "<mujoco><worldbody/></mujoco>".into(), "not a URDF"),
        (
            "broken",
            "<robot name=\"x\"><link name=\"a\">".into(),
            "not valid XML",
        ),
    ];
    for (tag, text, want) in cases {
        let urdf = write_urdf(tag, &text);
        let err = import_urdf(&urdf, &ImportOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(want) && err.contains("quad.urdf"),
            "{tag}: {err}"
        );
    }
    let urdf = write_urdf("stand", &quad_urdf(false, ""));
    let options = ImportOptions {
        stand: vec![("FR_knee".into(), 1.0)],
        ..Default::default()
    };
    let err = import_urdf(&urdf, &options).unwrap_err().to_string();
    assert!(
        err.contains("`FR_knee`") && err.contains("FR_calf"),
        "{err}"
    );
    let err = import_urdf(
        Path::new("/nonexistent/robot.urdf"),
        &ImportOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("/nonexistent/robot.urdf"), "{err}");
}
