//! Pictures of training runs: a run's curve (`curve.png`), the key postures it stood up from
//! (`stood-from.png`), and several runs' columns side by side (`getup plot`).

use crate::load_robot;
use crate::plot::{Series, line_chart, timeline};
use crate::run_config::read_run_config;
use anyhow::{Context, Result, bail};
use getup_task::curve::{CurveRow, read_curve};
use plotters::style::RGBColor;
use std::path::{Path, PathBuf};

pub fn plot_curve(path: &Path, robot: &str, rows: &[CurveRow]) -> Result<()> {
    let test: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.episode as f64, r.test_return))
        .collect();
    let train: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.episode as f64, r.train_return))
        .collect();
    let mut series = vec![
        Series {
            name: "deterministic test rollout",
            points: test,
            color: RGBColor(200, 40, 40),
        },
        Series {
            name: "training episodes (mean)",
            points: train,
            color: RGBColor(40, 90, 200),
        },
    ];
    let assist: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| r.assist.map(|a| (r.episode as f64, 100.0 * a)))
        .collect();
    if !assist.is_empty() {
        series.push(Series {
            name: "assist force (% of weight; training only)",
            points: assist,
            color: RGBColor(40, 160, 60),
        });
    }
    let stage: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| {
            r.stance_stage
                .map(|s| (r.episode as f64, if s { 100.0 } else { 0.0 }))
        })
        .collect();
    if !stage.is_empty() {
        series.push(Series {
            name: "stance stage (100: on; training rewards)",
            points: stage,
            color: RGBColor(150, 60, 170),
        });
    }
    line_chart(
        path,
        &format!("{robot}: sum of rewards per episode"),
        "training episode",
        "return (10 s episode)",
        &series,
    )
}

/// The key postures each episode's deterministic policy stood up from (`validation_postures`).
pub fn plot_postures(
    path: &Path,
    robot: &str,
    rows: &[CurveRow],
    postures: &[String],
) -> Result<()> {
    // Rows of episodes with the posture rollouts: their share is there even where no posture was
    // stood from (an empty stood_from cell reads back as None).
    let rows: Vec<&CurveRow> = rows
        .iter()
        .filter(|r| r.posture_success.is_some())
        .collect();
    let episodes: Vec<f64> = rows.iter().map(|r| r.episode as f64).collect();
    let stood: Vec<Vec<bool>> = rows
        .iter()
        .map(|r| {
            let names: Vec<&str> = r
                .stood_from
                .iter()
                .flat_map(|s| s.split_whitespace())
                .collect();
            postures
                .iter()
                .map(|p| names.contains(&p.as_str()))
                .collect()
        })
        .collect();
    timeline(
        path,
        &format!("{robot}: key postures the deterministic policy stood up from"),
        "training episode",
        postures,
        &episodes,
        &stood,
    )
}

/// `getup plot --y stood_from`: the key postures a run's policy stood up from, per episode; the
/// run's folder gives the robot (its `config.toml`) and so the postures' names and order.
fn plot_run_postures(curves: &[PathBuf], out: &Path) -> Result<()> {
    let [run] = curves else {
        bail!("--y stood_from draws one run: give one run folder");
    };
    let cfg =
        read_run_config(&run.join("config.toml")).context("--y stood_from needs a run folder")?;
    let rows = read_curve(&run.join("curve.csv")).map_err(anyhow::Error::msg)?;
    if rows.iter().all(|r| r.posture_success.is_none()) {
        bail!(
            "{}: no stood_from column (a run without validation_postures)",
            run.display()
        );
    }
    let robot = load_robot(&cfg.robot)?;
    let postures: Vec<String> = robot.spec.postures.iter().map(|p| p.name.clone()).collect();
    plot_postures(out, &cfg.robot, &rows, &postures)
}

/// Several runs' curves in one chart (`getup plot`).
/// Each point's y replaced by the mean of it and the `n - 1` points before it (fewer at the
/// start): a per-episode share of 8 falls moves in steps of 1/8 and reads better averaged.
fn trailing_mean(points: &[(f64, f64)], n: usize) -> Vec<(f64, f64)> {
    let n = n.max(1);
    points
        .iter()
        .enumerate()
        .map(|(i, &(x, _))| {
            let window = &points[(i + 1).saturating_sub(n)..=i];
            (
                x,
                window.iter().map(|p| p.1).sum::<f64>() / window.len() as f64,
            )
        })
        .collect()
}

/// A curve file's header and rows, as text.
fn read_columns(file: &Path) -> Result<(Vec<String>, Vec<csv::StringRecord>)> {
    let mut r =
        csv::Reader::from_path(file).with_context(|| format!("reading {}", file.display()))?;
    let headers = r
        .headers()
        .with_context(|| format!("parsing {}", file.display()))?
        .iter()
        .map(str::to_string)
        .collect();
    let records = r
        .records()
        .collect::<Result<Vec<_>, _>>()
        .with_context(|| format!("parsing {}", file.display()))?;
    Ok((headers, records))
}

/// A cell as a number: numbers as written, true/false as 1/0, empty or other text as none.
fn cell(record: &csv::StringRecord, i: usize) -> Option<f64> {
    match record.get(i)?.trim() {
        "true" => Some(1.0),
        "false" => Some(0.0),
        v => v.parse().ok().filter(|v: &f64| v.is_finite()),
    }
}

pub fn plot_runs(
    curves: &[PathBuf],
    labels: &[String],
    x: &str,
    y: &str,
    smooth: usize,
    out: &Path,
    title: &str,
) -> Result<()> {
    if y == "stood_from" {
        return plot_run_postures(curves, out);
    }
    let mut names = Vec::new();
    let mut points = Vec::new();
    for (i, c) in curves.iter().enumerate() {
        let file = if c.is_dir() {
            c.join("curve.csv")
        } else {
            c.clone()
        };
        let (headers, records) = read_columns(&file)?;
        let column = |name: &str| {
            headers.iter().position(|h| h == name).ok_or_else(|| {
                anyhow::anyhow!(
                    "{}: no column `{name}` (it has: {})",
                    file.display(),
                    headers.join(", ")
                )
            })
        };
        // The x axis: minutes from wall_seconds, episodes, samples, or any column.
        let (xi, x_scale) = match x {
            "minutes" => (column("wall_seconds")?, 1.0 / 60.0),
            "episodes" => (column("episode")?, 1.0),
            "samples" => (column("transitions")?, 1.0),
            other => (column(other)?, 1.0),
        };
        let yi = column(y)?;
        let mut curve = Vec::new();
        for r in &records {
            if let (Some(px), Some(py)) = (cell(r, xi), cell(r, yi)) {
                curve.push((px * x_scale, py));
            }
        }
        if curve.is_empty() && !records.is_empty() {
            bail!(
                "{}: the {y} column is empty (a run without validation falls, postures or failed-start replay)",
                file.display()
            );
        }
        points.push(trailing_mean(&curve, smooth));
        names.push(labels.get(i).cloned().unwrap_or_else(|| {
            let stem = if c.is_dir() {
                c.file_name()
            } else {
                c.file_stem()
            };
            stem.map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        }));
    }
    let series: Vec<Series> = names
        .iter()
        .zip(points)
        .enumerate()
        .map(|(i, (n, p))| Series {
            name: n,
            points: p,
            color: crate::plot::PALETTE[i % crate::plot::PALETTE.len()],
        })
        .collect();
    let x_label = match x {
        "minutes" => "wall-clock minutes",
        "episodes" => "training episode",
        _ => "transitions",
    };
    let y_label = if smooth > 1 {
        format!("{y} (mean of {smooth} episodes)")
    } else {
        y.to_string()
    };
    line_chart(out, title, x_label, &y_label, &series)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothing_averages_each_point_with_those_before_it() {
        let p = [(1.0, 0.0), (2.0, 1.0), (3.0, 0.5), (4.0, 1.0)];
        assert_eq!(trailing_mean(&p, 1), p.to_vec());
        assert_eq!(
            trailing_mean(&p, 2),
            vec![(1.0, 0.0), (2.0, 0.5), (3.0, 0.75), (4.0, 0.75)]
        );
        assert_eq!(trailing_mean(&p, 10)[3], (4.0, 0.625));
    }

    #[test]
    fn getup_plot_reads_any_column_the_reward_terms_included() {
        let dir = std::env::temp_dir().join(format!("getup-plot-terms-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("curve.csv");
        std::fs::write(
            &path,
            "episode,transitions,test_return,reward/base_pose\n1,5120,80.5,0.25\n2,10240,90.0,0.5\n",
        )
        .unwrap();
        let out = dir.join("terms.png");
        plot_runs(
            std::slice::from_ref(&path),
            &[],
            "episodes",
            "reward/base_pose",
            1,
            &out,
            "t",
        )
        .unwrap();
        assert!(out.is_file());
        let err = plot_runs(
            std::slice::from_ref(&path),
            &[],
            "episodes",
            "reward/nope",
            1,
            &out,
            "t",
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("no column `reward/nope`") && err.contains("reward/base_pose"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
