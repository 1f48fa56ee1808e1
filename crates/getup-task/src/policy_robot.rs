//! A policy carries its robot: training copies the robot folder (spec, model, any files beside
//! them but the training settings) into every policy folder it writes, so that a policy
//! evaluates, renders and exports anywhere with nothing else (the command line and the Python
//! package alike), and an edit of the robot after training is noticed.

use std::path::{Path, PathBuf};

/// The robot's copy inside a policy folder.
pub const ROBOT_COPY: &str = "robot";
/// A robot folder's training settings, beside its spec: they change how a policy is trained,
/// not the robot it runs on, so a policy's copy leaves them out.
pub const ROBOT_TRAIN_FILE: &str = "train.toml";
/// A robot folder larger than this is not copied (meshes belong beside the spec, not in it).
const MAX_BYTES: u64 = 64 << 20;

fn io_error(doing: String) -> impl FnOnce(std::io::Error) -> String {
    move |e| format!("{doing}: {e}")
}

/// Every file of the robot folder `dir` (relative to it, sorted) but its [`ROBOT_TRAIN_FILE`].
fn files(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut out = Vec::new();
    let mut stack = vec![PathBuf::new()];
    while let Some(rel) = stack.pop() {
        let here = dir.join(&rel);
        let reading = || format!("reading {}", here.display());
        for entry in std::fs::read_dir(&here).map_err(io_error(reading()))? {
            let entry = entry.map_err(io_error(reading()))?;
            let name = rel.join(entry.file_name());
            if entry.file_type().map_err(io_error(reading()))?.is_dir() {
                stack.push(name);
            } else if name != Path::new(ROBOT_TRAIN_FILE) {
                out.push(name);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Copies the folder of the robot spec `spec_path` into `policy/robot/`.
pub fn copy_robot(spec_path: &Path, policy: &Path) -> Result<(), String> {
    let from = spec_path.parent().unwrap_or(Path::new("."));
    let list = files(from)?;
    let bytes: u64 = list
        .iter()
        .map(|f| std::fs::metadata(from.join(f)).map_or(0, |m| m.len()))
        .sum();
    if bytes > MAX_BYTES {
        return Err(format!(
            "robot folder {} holds {} MB: too large to copy into each policy (at most {} MB)",
            from.display(),
            bytes >> 20,
            MAX_BYTES >> 20
        ));
    }
    let to = policy.join(ROBOT_COPY);
    for f in &list {
        let target = to.join(f);
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent)
                .map_err(io_error(format!("creating {}", parent.display())))?;
        }
        std::fs::copy(from.join(f), &target).map_err(io_error(format!(
            "copying {} into {}",
            from.join(f).display(),
            to.display()
        )))?;
    }
    Ok(())
}

/// The files that differ between the policy's robot copy and the folder `original`: changed,
/// missing from either side.
pub fn differences(copy: &Path, original: &Path) -> Result<Vec<String>, String> {
    let (a, b) = (files(copy)?, files(original)?);
    let read = |p: PathBuf| std::fs::read(&p).map_err(io_error(format!("reading {}", p.display())));
    let mut out = Vec::new();
    for f in &a {
        if !b.contains(f) {
            out.push(format!("{} was removed", f.display()));
        } else if read(copy.join(f))? != read(original.join(f))? {
            out.push(format!("{} changed", f.display()));
        }
    }
    for f in b.iter().filter(|f| !a.contains(f)) {
        out.push(format!("{} was added", f.display()));
    }
    Ok(out)
}

/// Where a policy's robot loads from.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSource {
    /// The policy's own copy if it has one, else the robot its header names.
    pub path: String,
    /// Set when the robot it was trained on has changed since: a note saying so.
    pub note: Option<String>,
}

/// Where to load a policy's robot from: its own copy if it has one (with a note when the robot
/// it was trained on, `named`, has changed since), else the robot its header names.
pub fn robot_source(policy: &Path, named: &str) -> Result<RobotSource, String> {
    let copy = policy.join(ROBOT_COPY);
    if !copy.join("robot.toml").is_file() {
        return Ok(RobotSource {
            path: named.to_string(),
            note: None,
        });
    }
    let mut note = None;
    if let Ok(original) = getup_sim::find_robot_folder(named) {
        let changed = differences(&copy, &original)?;
        if !changed.is_empty() {
            note = Some(format!(
                "robot `{named}` ({}) has changed since {} was trained ({}); using the policy's \
                 own copy, {}",
                original.display(),
                policy.display(),
                changed.join(", "),
                copy.display()
            ));
        }
    }
    Ok(RobotSource {
        path: copy.display().to_string(),
        note,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robots_training_settings_are_not_part_of_the_robot_a_policy_carries() {
        let dir = std::env::temp_dir().join(format!("getup-policy-robot-{}", std::process::id()));
        let (robot, policy) = (dir.join("robot"), dir.join("policy"));
        std::fs::create_dir_all(&robot).unwrap();
        std::fs::write(robot.join("robot.toml"), "spec").unwrap();
        std::fs::write(robot.join("model.xml"), "model").unwrap();
        std::fs::write(robot.join(ROBOT_TRAIN_FILE), "[task]").unwrap();
        copy_robot(&robot.join("robot.toml"), &policy).unwrap();
        let copy = policy.join(ROBOT_COPY);
        assert_eq!(
            files(&copy).unwrap(),
            [PathBuf::from("model.xml"), PathBuf::from("robot.toml")]
        );
        assert!(!copy.join(ROBOT_TRAIN_FILE).exists());
        // Editing the training settings changes no robot; editing the model does.
        std::fs::write(robot.join(ROBOT_TRAIN_FILE), "[sac]").unwrap();
        assert!(differences(&copy, &robot).unwrap().is_empty());
        std::fs::write(robot.join("model.xml"), "another model").unwrap();
        assert_eq!(differences(&copy, &robot).unwrap(), ["model.xml changed"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
