//! `getup import` on the makers' URDFs (Unitree's A1 and B1, `../shared/reference-robots`, or
//! `GETUP_REFERENCE_ROBOTS`): the imported A1 matches the bundled, hand-authored A1, and both
//! imported robots pass every `getup check` once their standing height is measured.
//! The URDFs are not in the repository (licences, and "author, never copy"): where they are
//! absent these tests say so and return; `getup-sim/tests/import.rs` covers the importer on a
//! URDF of its own everywhere.

use getup_sim::Robot;
use getup_sim::import::{ImportOptions, Imported, import_urdf, write_robot_folder};
use getup_task::check::{check_robot, settled_standing_height};
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn reference(file: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("GETUP_REFERENCE_ROBOTS")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/reference-robots")
        });
    let path = dir.join(file);
    if path.is_file() {
        Some(path)
    } else {
        eprintln!(
            "skipped: no {} (set GETUP_REFERENCE_ROBOTS)",
            path.display()
        );
        None
    }
}

fn bundled(name: &str) -> Arc<Robot> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(name);
    Arc::new(Robot::load(&dir).unwrap())
}

/// The bundled robot's standing angles, by joint name.
fn standing_of(robot: &Robot) -> Vec<(String, f64)> {
    let pose = robot.spec.standing().unwrap();
    robot
        .spec
        .joints
        .iter()
        .zip(&pose.joints)
        .map(|(j, a)| (j.name.clone(), *a))
        .collect()
}

/// As the CLI does it: import, measure standing, import again with the measured height.
fn import_measured(urdf: &Path, stand: Vec<(String, f64)>, tag: &str) -> (Imported, Arc<Robot>) {
    let dir = std::env::temp_dir().join(format!("getup-import-ref-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut options = ImportOptions {
        stand,
        ..Default::default()
    };
    let first = import_urdf(urdf, &options).unwrap();
    let spec = write_robot_folder(&first, &dir, false).unwrap();
    let robot = Arc::new(Robot::load(&spec).unwrap());
    options.settled_height = settled_standing_height(&robot);
    assert!(options.settled_height.is_some(), "{tag}: standing blew up");
    let again = import_urdf(urdf, &options).unwrap();
    write_robot_folder(&again, &dir, true).unwrap();
    (again, Arc::new(Robot::load(&spec).unwrap()))
}

fn assert_all_checks_pass(robot: &Arc<Robot>, tag: &str) {
    let failed: Vec<_> = check_robot(robot)
        .into_iter()
        .filter(|c| !c.passed)
        .collect();
    assert!(failed.is_empty(), "{tag}: {failed:#?}");
}

#[test]
fn the_imported_a1_matches_the_bundled_a1() {
    let Some(urdf) = reference("a1/a1.urdf") else {
        return;
    };
    let a1 = bundled("a1");
    let (im, robot) = import_measured(&urdf, standing_of(&a1), "a1");
    // Same joints in the same (action) order, same ranges and actuator limits.
    let names: Vec<&str> = a1.spec.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(im.joints, names);
    for (got, want) in robot.joints.iter().zip(&a1.joints) {
        for k in 0..2 {
            assert!(
                (got.range[k] - want.range[k]).abs() < 1e-5,
                "{:?} vs {:?}",
                got.range,
                want.range
            );
        }
    }
    for (got, want) in robot.spec.joints.iter().zip(&a1.spec.joints) {
        assert_eq!(
            (got.torque_limit, got.velocity_limit),
            (want.torque_limit, want.velocity_limit)
        );
    }
    assert_eq!(robot.spec.bodies.feet, a1.spec.bodies.feet);
    // The URDF's 13.74 kg (SOURCES.md); the bundled model follows const.xacro's lighter legs
    // (hip 0.595, thigh 0.888 kg against the URDF's 0.696, 1.013): within 15 %.
    assert!(
        (robot.total_mass - 13.741).abs() < 1e-3,
        "{}",
        robot.total_mass
    );
    let rel = (robot.total_mass - a1.total_mass).abs() / a1.total_mass;
    assert!(
        rel < 0.15,
        "{} vs bundled {}",
        robot.total_mass,
        a1.total_mass
    );
    // Standing on the same angles, the trunk at the bundled nominal height within 1 cm.
    let h = robot.spec.base.nominal_height;
    assert!(
        (h - a1.spec.base.nominal_height).abs() < 0.01,
        "{h} vs {}",
        a1.spec.base.nominal_height
    );
    assert_all_checks_pass(&robot, "a1");
}

#[test]
fn the_imported_b1_replaces_its_mesh_collisions_and_passes_every_check() {
    let Some(urdf) = reference("b1/b1.urdf") else {
        return;
    };
    let b1 = bundled("b1");
    let (im, robot) = import_measured(&urdf, standing_of(&b1), "b1");
    for link in ["trunk", "FR_thigh", "RL_calf"] {
        assert!(
            im.review
                .iter()
                .any(|r| r.starts_with(&format!("{link}: mesh collision replaced"))),
            "{link}: {:?}",
            im.review
        );
    }
    assert_eq!(robot.feet.len(), 4);
    assert!(
        (robot.total_mass - 62.58).abs() < 0.01,
        "{}",
        robot.total_mass
    );
    assert_all_checks_pass(&robot, "b1");
}
