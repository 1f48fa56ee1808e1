//! The charts of `getup analyze`: the recovery phases over time (Fig. 6 A3 / 7 A3) and the
//! hardware-feasibility bars of Table VI (peak torque, velocity and power against each limit).

use crate::plot::{err, register_font};
use anyhow::{Result, anyhow};
use plotters::prelude::*;
use std::path::Path;

/// Orientation error and base height over time (Fig. 6 A3), with the phase boundaries drawn.
#[allow(clippy::too_many_arguments)]
pub fn phase_chart(
    path: &Path,
    title: &str,
    times: &[f64],
    orientation_error: &[f64],
    base_height: &[f64],
    boundaries: &[(f64, &str)],
    max_tilt: f64,
    success_height: f64,
) -> Result<()> {
    register_font();
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (top, bottom) = root
        .titled(title, ("sans-serif", 20))
        .map_err(err)?
        .split_vertically(250);
    let t_end = times.last().copied().unwrap_or(1.0).max(1e-3);
    let panels: [(&_, &[f64], &str, f64, f64); 2] = [
        (
            &top,
            orientation_error,
            "orientation error (rad)",
            std::f64::consts::PI,
            max_tilt,
        ),
        (
            &bottom,
            base_height,
            "base height (m)",
            base_height.iter().cloned().fold(success_height, f64::max) * 1.1,
            success_height,
        ),
    ];
    for (area, ys, label, y_max, threshold) in panels {
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_end, 0.0..y_max)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(label)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                times.iter().copied().zip(ys.iter().copied()),
                BLUE.stroke_width(2),
            ))
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                [(0.0, threshold), (t_end, threshold)],
                BLACK.mix(0.4).stroke_width(1),
            ))
            .map_err(err)?;
        for &(t, name) in boundaries {
            chart
                .draw_series(LineSeries::new([(t, 0.0), (t, y_max)], RED.stroke_width(2)))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    name.to_string(),
                    (t, y_max * 0.92),
                    ("sans-serif", 14).into_font().color(&RED),
                )))
                .map_err(err)?;
        }
    }
    root.present()
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    Ok(())
}

/// Peak torque, velocity and power of each joint kind as a share of its limit, mean +/- std.
pub fn feasibility_chart(
    path: &Path,
    title: &str,
    rows: &[getup_task::analysis::FeasibilityRow],
) -> Result<()> {
    register_font();
    let root = BitMapBackend::new(path, (900, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let n = rows.len().max(1);
    let y_max = rows
        .iter()
        .flat_map(|r| {
            [
                (r.torque_mean + r.torque_std) / r.torque_limit,
                (r.velocity_mean + r.velocity_std) / r.velocity_limit,
                (r.power_mean + r.power_std) / r.power_limit,
            ]
        })
        .fold(1.05, f64::max)
        * 1.08;
    let labels: Vec<String> = rows.iter().map(|r| r.joint.clone()).collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..n as f64, 0.0..y_max)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_label_formatter(&|_| String::new())
        .y_desc("peak / limit")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    let kinds = [
        ("torque", RGBColor(31, 119, 180)),
        ("velocity", RGBColor(255, 127, 14)),
        ("power", RGBColor(44, 160, 44)),
    ];
    for (k, (name, color)) in kinds.iter().enumerate() {
        let color = *color;
        let bars: Vec<(f64, f64, f64)> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let (m, s, l) = match k {
                    0 => (r.torque_mean, r.torque_std, r.torque_limit),
                    1 => (r.velocity_mean, r.velocity_std, r.velocity_limit),
                    _ => (r.power_mean, r.power_std, r.power_limit),
                };
                (i as f64 + 0.2 + 0.2 * k as f64, m / l, s / l)
            })
            .collect();
        chart
            .draw_series(
                bars.iter().map(|&(x, m, _)| {
                    Rectangle::new([(x - 0.09, 0.0), (x + 0.09, m)], color.filled())
                }),
            )
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled()));
        chart
            .draw_series(bars.iter().map(|&(x, m, s)| {
                PathElement::new(
                    vec![(x, (m - s).max(0.0)), (x, m + s)],
                    BLACK.stroke_width(1),
                )
            }))
            .map_err(err)?;
    }
    chart
        .draw_series(LineSeries::new(
            [(0.0, 1.0), (n as f64, 1.0)],
            RED.stroke_width(1),
        ))
        .map_err(err)?;
    chart
        .draw_series(labels.iter().enumerate().map(|(i, l)| {
            Text::new(
                l.clone(),
                (i as f64 + 0.1, y_max * 0.97),
                ("sans-serif", 15).into_font(),
            )
        }))
        .map_err(err)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::MiddleRight)
        .draw()
        .map_err(err)?;
    root.present()
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    Ok(())
}
