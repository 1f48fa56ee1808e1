//! `getup robustness`: success rate against one changed condition (IV.E.1-3, Fig. 10): uneven
//! terrain, low friction or sideways pushes, each value evaluated as `getup eval` does.

use crate::eval::{Conditions, EvalSetup, EvalSummary, evaluate_policies, policy_info};
use crate::plot::{PALETTE, Series, rate_chart};
use anyhow::{Context, Result};
use getup_task::InitMode;
use plotters::style::RGBColor;
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sweep {
    /// Ruggedness lambda = h / l of 0.1 m wide slopes.
    Terrain,
    /// Friction coefficient of every contact.
    Friction,
    /// Sideways impulse on the base over 0.2 s, per robot mass (N s / kg).
    Push,
}

impl Sweep {
    /// The values of the paper's figure, or a similar spread.
    pub fn default_values(self) -> Vec<f64> {
        match self {
            Sweep::Terrain => vec![0.0, 0.1, 0.2, 0.3, 0.4, 0.5],
            Sweep::Friction => vec![0.2, 0.4, 0.6, 0.8, 1.0],
            Sweep::Push => vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0],
        }
    }

    fn conditions(self, v: f64) -> Conditions {
        match self {
            Sweep::Terrain => Conditions {
                ruggedness: Some(v),
                ..Default::default()
            },
            Sweep::Friction => Conditions {
                friction: Some(v),
                ..Default::default()
            },
            Sweep::Push => Conditions {
                push_impulse_per_kg: Some(v),
                ..Default::default()
            },
        }
    }

    fn axis(self) -> &'static str {
        match self {
            Sweep::Terrain => "ruggedness h/l",
            Sweep::Friction => "friction coefficient",
            Sweep::Push => "impulse / mass (N s/kg)",
        }
    }
}

#[derive(Debug, Serialize)]
pub struct SweepPoint {
    pub robot: String,
    pub value: f64,
    pub success_rate: f64,
    pub fall_rate: Option<f64>,
    pub runs: usize,
}

/// Evaluates every value for the policies of each robot (one line per robot, as Fig. 10 draws
/// them); writes `<sweep>.csv`, `<sweep>.json` and `<sweep>.png` into `out`.
pub fn sweep(
    policies: &[PathBuf],
    runs: usize,
    init: &InitMode,
    sweep: Sweep,
    values: &[f64],
    out: &Path,
) -> Result<Vec<SweepPoint>> {
    for &v in values {
        let ok = v.is_finite()
            && match sweep {
                Sweep::Friction => v > 0.0,
                _ => v >= 0.0,
            };
        if !ok {
            anyhow::bail!("--values: {v} is not a {sweep:?} value (friction > 0, others >= 0)");
        }
    }
    let groups = by_robot(policies)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let bar = indicatif::ProgressBar::new((values.len() * groups.len()) as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:30}] {pos}/{len} evaluations (robot x value), {elapsed}",
        )
        .expect("template"),
    );
    bar.set_message(format!("{sweep:?}"));
    let mut points = Vec::new();
    let mut summaries: Vec<EvalSummary> = Vec::new();
    for (robot, group) in &groups {
        for &v in values {
            let setup = EvalSetup {
                init: init.clone(),
                conditions: sweep.conditions(v),
                randomize: None,
            };
            let s = evaluate_policies(group, runs, &setup)?;
            points.push(SweepPoint {
                robot: robot.clone(),
                value: v,
                success_rate: s.success_rate,
                fall_rate: s.fall_rate,
                runs: s.runs,
            });
            summaries.push(s);
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    let name = format!("{sweep:?}").to_lowercase();
    let mut csv = String::from("robot,value,success_rate,fall_rate,runs\n");
    for p in &points {
        csv += &format!(
            "{},{},{},{},{}\n",
            p.robot,
            p.value,
            p.success_rate,
            p.fall_rate.map_or(String::new(), |f| f.to_string()),
            p.runs
        );
    }
    std::fs::write(out.join(format!("{name}.csv")), csv)?;
    std::fs::write(
        out.join(format!("{name}.json")),
        serde_json::to_string_pretty(
            &serde_json::json!({ "sweep": sweep, "points": points, "evaluations": summaries }),
        )?,
    )?;
    // One success line per robot; pushes add how often a standing robot fell, in a lighter shade.
    let labels: Vec<(String, String)> = groups
        .iter()
        .map(|(robot, group)| {
            let label = if groups.len() == 1 {
                String::new()
            } else {
                format!("{robot}: ")
            };
            let n = group.len();
            let plural = if n == 1 { "policy" } else { "policies" };
            (
                format!("{label}success rate ({n} {plural})"),
                format!("{label}fell after the push"),
            )
        })
        .collect();
    let mut series = Vec::new();
    for (k, ((robot, _), (success, fell))) in groups.iter().zip(&labels).enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let of_robot = || points.iter().filter(|p| &p.robot == robot);
        series.push(Series {
            name: success,
            points: of_robot().map(|p| (p.value, p.success_rate)).collect(),
            color,
        });
        if sweep == Sweep::Push {
            let RGBColor(r, g, b) = color;
            let light = |c: u8| c + (255 - c) / 2;
            series.push(Series {
                name: fell,
                points: of_robot()
                    .map(|p| (p.value, p.fall_rate.unwrap_or(0.0)))
                    .collect(),
                color: RGBColor(light(r), light(g), light(b)),
            });
        }
    }
    let robots = groups
        .iter()
        .map(|(r, _)| r.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    rate_chart(
        &out.join(format!("{name}.png")),
        &format!("{robots}: {name} ({runs} runs per policy and value)"),
        sweep.axis(),
        &series,
    )?;
    Ok(points)
}

/// The policies grouped by the robot they were trained for, in the order first given.
fn by_robot(policies: &[PathBuf]) -> Result<Vec<(String, Vec<PathBuf>)>> {
    let mut groups: Vec<(String, Vec<PathBuf>)> = Vec::new();
    for p in policies {
        let robot = policy_info(p)?.robot;
        match groups.iter_mut().find(|(r, _)| *r == robot) {
            Some((_, group)) => group.push(p.clone()),
            None => groups.push((robot, vec![p.clone()])),
        }
    }
    Ok(groups)
}
