//! Bad robot specs give errors that name the file and the field, never a panic.

use getup_sim::{Robot, RobotSpec, SimError};
use std::path::{Path, PathBuf};

fn a1_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/a1")
}

fn a1_text() -> String {
    std::fs::read_to_string(a1_dir().join("robot.toml")).unwrap()
}

/// Writes a modified copy of the A1 spec (and its model) into a temp folder and loads it.
fn load_modified(
    edit: impl Fn(String) -> String,
    model_edit: impl Fn(String) -> String,
) -> Result<Robot, SimError> {
    let dir = std::env::temp_dir().join(format!(
        "getup-spec-{}-{}",
        std::process::id(),
        rand_suffix()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("robot.toml"), edit(a1_text())).unwrap();
    let model = std::fs::read_to_string(a1_dir().join("a1.xml")).unwrap();
    std::fs::write(dir.join("a1.xml"), model_edit(model)).unwrap();
    let r = Robot::load(&dir);
    std::fs::remove_dir_all(&dir).ok();
    r
}

fn rand_suffix() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    N.fetch_add(1, Ordering::Relaxed)
}

fn field_error(r: Result<Robot, SimError>) -> (PathBuf, String, String) {
    match r {
        Err(SimError::Field {
            file,
            field,
            message,
        }) => (file, field, message),
        Err(e) => panic!("expected a field error, got: {e}"),
        Ok(_) => panic!("expected an error, the spec loaded"),
    }
}

#[test]
fn the_a1_spec_loads() {
    let robot = Robot::load(&a1_dir()).expect("A1 loads");
    assert_eq!(robot.dof(), 12);
    assert_eq!(robot.extremity_sites.len(), 4);
}

#[test]
fn missing_joint_names_the_field() {
    let (file, field, msg) = field_error(load_modified(
        |s| s.replacen("name = \"FR_calf_joint\"", "name = \"FR_knee\"", 1),
        |m| m,
    ));
    assert!(file.ends_with("robot.toml"));
    assert_eq!(field, "joints[2].name");
    assert!(msg.contains("FR_knee"), "{msg}");
}

#[test]
fn negative_torque_limit_names_the_field() {
    let (_, field, msg) = field_error(load_modified(
        |s| s.replacen("torque_limit = 33.5", "torque_limit = -33.5", 1),
        |m| m,
    ));
    assert_eq!(field, "joints[0].torque_limit (FR_hip_joint)");
    assert!(msg.contains("> 0"), "{msg}");
}

#[test]
fn positive_rbf_width_is_refused() {
    let (_, field, _) = field_error(load_modified(
        |s| s.replace("width = -22.2", "width = 22.2"),
        |m| m,
    ));
    assert_eq!(field, "reward.base_height.width");
}

#[test]
fn key_posture_of_wrong_length_names_the_posture() {
    let (_, field, msg) = field_error(load_modified(
        |s| {
            s.replacen(
                "joints = [0.0, 0.8, -1.6, 0.0, 0.8, -1.6, 0.0, 0.8, -1.6, 0.0, 0.8, -1.6]",
                "joints = [0.0, 0.8]",
                1,
            )
        },
        |m| m,
    ));
    assert_eq!(field, "postures[0].joints (standing)");
    assert!(
        msg.contains("2 angles") && msg.contains("12 joints"),
        "{msg}"
    );
}

#[test]
fn key_posture_outside_joint_range_is_refused() {
    let (_, field, msg) = field_error(load_modified(
        |s| s.replacen("joints = [0.0, 0.8, -1.6,", "joints = [0.0, 0.8, -0.2,", 1),
        |m| m,
    ));
    assert_eq!(field, "postures[0].joints[2] (standing)");
    assert!(msg.contains("outside the range"), "{msg}");
}

#[test]
fn model_that_does_not_parse_names_the_model_file() {
    match load_modified(|s| s, |m| m.replace("</worldbody>", "")) {
        Err(SimError::Model { file, .. }) => assert!(file.ends_with("a1.xml")),
        Err(e) => panic!("expected a model error, got {e}"),
        Ok(_) => panic!("a broken model loaded"),
    }
}

#[test]
fn unknown_field_and_bad_toml_name_the_file() {
    let bad = RobotSpec::from_toml("name = 3", Path::new("x/robot.toml")).unwrap_err();
    assert!(bad.to_string().starts_with("x/robot.toml"), "{bad}");
    let text = a1_text().replace("[base]", "[base]\nheigth = 1.0");
    let err = RobotSpec::from_toml(&text, Path::new("y/robot.toml")).unwrap_err();
    assert!(err.to_string().contains("heigth"), "{err}");
}

#[test]
fn unknown_body_and_transition_are_refused() {
    let (_, field, _) = field_error(load_modified(
        |s| s.replace("body = \"trunk\"", "body = \"torso\""),
        |m| m,
    ));
    assert_eq!(field, "base.body");
    let (_, field, msg) = field_error(load_modified(
        |s| {
            s.replacen(
                "transitions = [\"sitting\", \"prone\"]",
                "transitions = [\"flying\"]",
                1,
            )
        },
        |m| m,
    ));
    assert_eq!(field, "postures[0].transitions (standing)");
    assert!(msg.contains("flying"));
}

#[test]
fn balance_reflex_on_an_unknown_joint_names_the_field() {
    let (_, field, msg) = field_error(load_modified(
        |s| {
            s + "\n[balance]\nmax_correction = 0.3\njoints = [{ name = \"FR_ankle\", forward = 1.0 }]\n"
        },
        |m| m,
    ));
    assert_eq!(field, "balance.joints[0].name");
    assert!(msg.contains("FR_ankle"), "{msg}");
}

#[test]
fn a_full_torque_speed_at_or_past_the_no_load_speed_is_refused() {
    let (_, field, msg) = field_error(load_modified(
        |s| {
            s.replacen(
                "torque_limit = 33.5\nvelocity_limit = 21.0",
                "torque_limit = 33.5\nvelocity_limit = 21.0\nfull_torque_speed = 21.0",
                1,
            )
        },
        |m| m,
    ));
    assert_eq!(field, "joints[0].full_torque_speed (FR_hip_joint)");
    assert!(msg.contains("velocity_limit"), "{msg}");
}

#[test]
fn a_voltage_drive_with_a_full_torque_speed_is_refused() {
    let (_, field, msg) = field_error(load_modified(
        |s| {
            s.replacen(
                "torque_limit = 33.5\nvelocity_limit = 21.0",
                "torque_limit = 33.5\nvelocity_limit = 21.0\nfull_torque_speed = 5.0\ndrive = \"voltage\"",
                1,
            )
        },
        |m| m,
    ));
    assert_eq!(field, "joints[0].full_torque_speed (FR_hip_joint)");
    assert!(msg.contains("voltage"), "{msg}");
}

#[test]
fn a_standing_posture_that_is_not_a_posture_is_named_with_the_choices() {
    let (_, field, msg) = field_error(load_modified(
        |s| {
            s.replacen(
                "success_height = 0.25",
                "success_height = 0.25\nstanding_posture = \"stand\"",
                1,
            )
        },
        |m| m,
    ));
    assert_eq!(field, "base.standing_posture");
    assert!(
        msg.contains("`stand`") && msg.contains("standing, sitting"),
        "{msg}"
    );
}

#[test]
fn a_foot_listed_as_upper_body_is_refused_by_field() {
    let (_, field, msg) = field_error(load_modified(
        |s| {
            s.replacen(
                "upper_body = [\"trunk\", ",
                "upper_body = [\"trunk\", \"FR_foot\", ",
                1,
            )
        },
        |m| m,
    ));
    assert_eq!(field, "bodies.upper_body");
    assert!(msg.contains("`FR_foot` is a foot"), "{msg}");
}

#[test]
fn a_model_that_brings_its_own_ground_is_told_to_remove_it() {
    for (geom, says) in [
        (
            r#"<geom name="ground" type="plane" size="5 5 0.1"/>"#,
            "own ground",
        ),
        (
            r#"<geom name="floor" type="plane" size="5 5 0.1"/>"#,
            "remove the model's own",
        ),
    ] {
        let err = load_modified(
            |s| s,
            |m| m.replacen("<worldbody>", &format!("<worldbody>{geom}"), 1),
        )
        .err()
        .expect("the model has a ground of its own")
        .to_string();
        assert!(err.contains(says) && err.contains("a1.xml"), "{err}");
    }
}

#[test]
fn a_joint_the_spec_leaves_out_or_a_ball_joint_is_named() {
    // A toe hinge the spec does not list would move unactuated.
    let err = load_modified(
        |s| s,
        |m| {
            m.replacen(
                r#"<body name="FR_foot" pos="0 0 -0.2">"#,
                r#"<body name="FR_foot" pos="0 0 -0.2"><joint name="FR_toe" axis="0 1 0"/>"#,
                1,
            )
        },
    )
    .err()
    .expect("a joint is left out")
    .to_string();
    assert!(
        err.contains("FR_toe are not among them") && err.contains("joints"),
        "{err}"
    );
    let err = load_modified(
        |s| s,
        |m| {
            m.replacen(
                r#"<body name="FR_foot" pos="0 0 -0.2">"#,
                r#"<body name="FR_foot" pos="0 0 -0.2"><joint name="FR_ankle_ball" type="ball"/>"#,
                1,
            )
        },
    )
    .err()
    .expect("a ball joint")
    .to_string();
    assert!(
        err.contains("`FR_ankle_ball` is neither a hinge nor a slide"),
        "{err}"
    );
}

#[test]
fn a_posture_angle_in_degrees_is_refused_by_field() {
    let (_, field, msg) = field_error(load_modified(
        |s| {
            s.replacen(
                "name = \"sitting\"\nroll = 0.0",
                "name = \"sitting\"\nroll = 90.0",
                1,
            )
        },
        |m| m,
    ));
    assert!(
        field.starts_with("postures[") && field.contains(".roll (sitting)"),
        "{field}"
    );
    assert!(msg.contains("radians"), "{msg}");
}

#[test]
fn a_base_made_upright_by_its_quat_is_refused_but_a_yaw_is_not() {
    let tilt = |quat: &'static str| {
        move |m: String| {
            m.replacen(
                r#"<body name="trunk" pos="0 0 0.3""#,
                &format!(r#"<body name="trunk" pos="0 0 0.3" quat="{quat}""#),
                1,
            )
        }
    };
    // 90 degrees about x: the trunk's own frame lies on its side.
    let (file, field, msg) = field_error(load_modified(|s| s, tilt("0.7071068 0.7071068 0 0")));
    assert!(file.ends_with("robot.toml"), "{}", file.display());
    assert_eq!(field, "base.body");
    assert!(
        msg.contains("tilted by its `quat`")
            && msg.contains("90 degrees")
            && msg.contains("a1.xml"),
        "{msg}"
    );
    // 90 degrees about z turns the robot on the spot: still upright.
    load_modified(|s| s, tilt("0.7071068 0 0 0.7071068")).expect("a yawed base loads");
}
