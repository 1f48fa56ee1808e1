//! `getup import --urdf FILE --out DIR`: a starting robot folder from a URDF, its standing
//! height measured, then every `getup check` run on it.

use anyhow::{Context, Result, bail};
use getup_sim::Robot;
use getup_sim::import::{ImportOptions, import_urdf, write_robot_folder};
use std::path::Path;
use std::sync::Arc;

/// `--stand` values: `joint=angle` pairs, or one angle per revolute joint in `joints`' order
/// (MuJoCo's depth-first body order of the URDF's links).
pub fn parse_stand(items: &[String], joints: &[String]) -> Result<Vec<(String, f64)>> {
    let items: Vec<&str> = items
        .iter()
        .flat_map(|s| s.split(','))
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if items.iter().all(|s| s.parse::<f64>().is_ok()) && !items.is_empty() {
        if items.len() != joints.len() {
            bail!(
                "--stand gives {} angles; the URDF has {} revolute joints ({}, MuJoCo's \
                 depth-first order): give one per joint in that order, or `joint=angle` pairs",
                items.len(),
                joints.len(),
                joints.join(", ")
            );
        }
        return Ok(joints
            .iter()
            .cloned()
            .zip(items.iter().map(|s| s.parse().expect("checked")))
            .collect());
    }
    items
        .iter()
        .map(|item| {
            let (name, angle) = item
                .split_once('=')
                .with_context(|| format!("--stand `{item}`: expected `joint=angle`"))?;
            let angle: f64 = angle
                .trim()
                .parse()
                .with_context(|| format!("--stand `{item}`: `{angle}` is not a number (rad)"))?;
            Ok((name.trim().to_string(), angle))
        })
        .collect()
}

pub fn import(urdf: &Path, out: &Path, name: Option<String>, stand: &[String]) -> Result<()> {
    // The joints first (for an ordered --stand), then the real import.
    let probe = import_urdf(
        urdf,
        &ImportOptions {
            name: name.clone(),
            ..Default::default()
        },
    )?;
    let mut options = ImportOptions {
        name,
        stand: parse_stand(stand, &probe.joints)?,
        settled_height: None,
    };
    if !options.stand.is_empty() {
        // Angles given by position go in MuJoCo's depth-first order, which need not be the
        // URDF's: say which joint took which.
        let pairs: Vec<String> = options
            .stand
            .iter()
            .map(|(j, a)| format!("{j}={a}"))
            .collect();
        eprintln!("standing angles: {}", pairs.join(", "));
    }
    let kinematic = import_urdf(urdf, &options)?;
    let spec = write_robot_folder(&kinematic, out, false)?;
    // Measure the standing height with getup's own PD loop and write it in.
    let robot = Arc::new(Robot::load(&spec)?);
    let settled = getup_task::check::settled_standing_height(&robot);
    let imported = match settled {
        Some(h) => {
            options.settled_height = Some(h);
            let again = import_urdf(urdf, &options)?;
            write_robot_folder(&again, out, true)?;
            again
        }
        None => kinematic,
    };
    println!(
        "imported {} from {}: {} revolute joints, {:.2} kg, feet {}",
        imported.name,
        urdf.display(),
        imported.joints.len(),
        imported.mass,
        if imported.feet.is_empty() {
            "none found".to_string()
        } else {
            imported.feet.join(", ")
        }
    );
    match settled {
        Some(h) => println!(
            "standing height {:.3} m (kinematic {:.3} m, settled after 5 s on getup's PD loop)",
            h, imported.standing_height
        ),
        None => println!(
            "standing height {:.3} m (kinematic; the standing hold blew up, see the checks)",
            imported.standing_height
        ),
    }
    println!(
        "wrote {} and {}",
        spec.display(),
        out.join(&imported.model_file).display()
    );
    println!("\nto review (marked REVIEW in robot.toml):");
    for line in &imported.review {
        println!("  - {line}");
    }
    println!();
    let robot = Arc::new(Robot::load(&spec)?);
    let failed = crate::print_checks(&robot);
    if failed == 0 {
        println!(
            "\nnext: replace the REVIEW values, add the robot's own key postures, then \
             `getup check --robot {}` and `getup train --robot {}`",
            out.display(),
            out.display()
        );
    } else {
        println!(
            "\n{failed} check(s) fail: fix them (the lines above name how), then `getup check \
             --robot {}`",
            out.display()
        );
    }
    Ok(())
}
