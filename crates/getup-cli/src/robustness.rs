//! `getup robustness`: success rate against one changed condition (IV.E.1-3, Fig. 10): uneven
//! terrain, low friction or sideways pushes, each value evaluated as `getup eval` does.

use crate::eval::{Conditions, EvalSetup, EvalSummary, evaluate_policies};
use crate::plot::{Series, rate_chart};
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
    pub value: f64,
    pub success_rate: f64,
    pub fall_rate: Option<f64>,
    pub runs: usize,
}

/// Evaluates every value; writes `<sweep>.csv`, `<sweep>.json` and `<sweep>.png` into `out`.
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
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let bar = indicatif::ProgressBar::new(values.len() as u64).with_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} values, {elapsed}")
            .expect("template"),
    );
    bar.set_message(format!("{sweep:?}"));
    let mut points = Vec::new();
    let mut summaries: Vec<EvalSummary> = Vec::new();
    for &v in values {
        let setup = EvalSetup {
            init: init.clone(),
            conditions: sweep.conditions(v),
            randomize: None,
        };
        let s = evaluate_policies(policies, runs, &setup)?;
        points.push(SweepPoint {
            value: v,
            success_rate: s.success_rate,
            fall_rate: s.fall_rate,
            runs: s.runs,
        });
        summaries.push(s);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let name = format!("{sweep:?}").to_lowercase();
    let mut csv = String::from("value,success_rate,fall_rate,runs\n");
    for p in &points {
        csv += &format!(
            "{},{},{},{}\n",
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
    let mut series = vec![Series {
        name: "success rate",
        points: points.iter().map(|p| (p.value, p.success_rate)).collect(),
        color: RGBColor(31, 119, 180),
    }];
    if sweep == Sweep::Push {
        series.push(Series {
            name: "fell after the push",
            points: points
                .iter()
                .map(|p| (p.value, p.fall_rate.unwrap_or(0.0)))
                .collect(),
            color: RGBColor(214, 39, 40),
        });
    }
    let robot = summaries.first().map_or("", |s| s.robot.as_str());
    rate_chart(
        &out.join(format!("{name}.png")),
        &format!(
            "{robot}: {name} ({} policies x {runs} runs)",
            policies.len()
        ),
        sweep.axis(),
        &series,
    )?;
    Ok(points)
}
