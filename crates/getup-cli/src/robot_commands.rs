//! `getup robots` and `getup check`, and loading a robot for any command.

use anyhow::{Context, Result};
use getup_sim::{Robot, find_robot, list_robots};
use getup_task::{TaskConfig, observation_size};
use std::path::Path;
use std::sync::Arc;

/// Loads a robot by name or folder and checks that its key postures settle.
pub(crate) fn load_robot(name: &str) -> Result<Arc<Robot>> {
    let path = find_robot(name)?;
    let robot = Arc::new(Robot::load(&path)?);
    getup_task::check_postures_settle(&robot, &TaskConfig::default())
        .map_err(anyhow::Error::msg)?;
    Ok(robot)
}

fn print_check_table(checks: &[getup_task::check::Check]) {
    let width = checks.iter().map(|c| c.name.len()).max().unwrap_or(0);
    for c in checks {
        println!(
            "{}  {:width$}  {}  [{}]",
            if c.passed { "pass" } else { "FAIL" },
            c.name,
            c.measured,
            c.bound
        );
    }
}

/// Every check as a table, with the fix under each failure; returns how many failed.
pub(crate) fn print_checks(robot: &Arc<Robot>) -> usize {
    let checks = getup_task::check::check_robot(robot);
    print_check_table(&checks);
    let failed: Vec<_> = checks.iter().filter(|c| !c.passed).collect();
    for c in &failed {
        println!("{}: {}", c.name, c.fix);
    }
    failed.len()
}

/// `getup check`: every check of `getup_task::check`, as a table.
pub(crate) fn check(name: &str, postures: Option<&Path>) -> Result<()> {
    let path = find_robot(name)?;
    let robot = Arc::new(Robot::load(&path)?);
    println!("{} ({})", robot.name(), robot.spec_path.display());
    let checks = getup_task::check::check_robot(&robot);
    print_check_table(&checks);
    if let Some(out) = postures {
        #[cfg(feature = "render")]
        {
            let n = crate::render::postures(&robot.spec_path.display().to_string(), out, 320, 240)?;
            println!("wrote {} ({n} postures)", out.display());
        }
        #[cfg(not(feature = "render"))]
        anyhow::bail!("--postures {}: this build has no renderer", out.display());
    }
    // Training settings the folder ships are part of being ready to train: a bad one fails
    // here, naming its file and field, not at the first `getup train`.
    crate::default_train_config(name, None, 0, false)?;
    let recipe = crate::settings::Recipe::of(name)?;
    println!(
        "trains as a {} without --config: --init {} and {} ([reward] weights names the kind, \
         else the count of feet)",
        recipe.kind(),
        recipe.init(),
        recipe.file().0
    );
    if let Some(file) = crate::settings::robot_train_file(name)? {
        println!("{}: valid training settings", file.display());
    }
    let failed: Vec<_> = checks.iter().filter(|c| !c.passed).collect();
    if failed.is_empty() {
        println!("all {} checks passed", checks.len());
        return Ok(());
    }
    for c in &failed {
        eprintln!("{}: {}", c.name, c.fix);
    }
    anyhow::bail!(
        "{} of {} checks failed ({})",
        failed.len(),
        checks.len(),
        robot.spec_path.display()
    )
}

pub(crate) fn robots() -> Result<()> {
    println!(
        "{:<12} {:>4} {:>9} {:>5}  description",
        "robot", "DoF", "mass/kg", "obs"
    );
    for name in list_robots() {
        let robot = load_robot(&name).with_context(|| format!("loading robot `{name}`"))?;
        println!(
            "{:<12} {:>4} {:>9.2} {:>5}  {}",
            name,
            robot.dof(),
            robot.total_mass,
            observation_size(&robot),
            robot.spec.description
        );
    }
    Ok(())
}
