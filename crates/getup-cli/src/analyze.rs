//! `getup analyze`: what a policy does while it recovers (IV.C-D, IV.F): the contact sequence of
//! each body segment, orientation error and base height with the three phases marked, and the
//! hardware feasibility of joint torques, velocities and powers over several runs.

use crate::analysis_charts::{feasibility_chart, phase_chart};
use crate::eval::{EVAL_SEED_BASE, PolicyEnv, policy_env};
use crate::plot::timeline;
use anyhow::{Context, Result};
use getup_rl::{Env, Policy, run_episode};
use getup_task::analysis::{
    FeasibilityRow, Phases, RunPeaks, VelocityPeakPhases, detect_phases, feasibility,
    feasibility_markdown, orientation_error, velocity_peak_phases, velocity_peak_phases_markdown,
};
use getup_task::{FallRecovery, InitMode};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One recorded run at the policy rate, with peaks at the physics rate.
struct Recording {
    start: String,
    times: Vec<f64>,
    orientation_error: Vec<f64>,
    base_height: Vec<f64>,
    /// Per step, per recorded body: touches the ground.
    contacts: Vec<Vec<bool>>,
    peaks: RunPeaks,
    success: bool,
    on_all_feet: bool,
    unstable: bool,
}

#[derive(Serialize)]
struct RunSummary {
    start_seed: u64,
    start: String,
    success: bool,
    /// The stance test too (every foot down, near standing, still over the last 2 s).
    on_all_feet: bool,
    /// The simulation blew up: the run was ended and left out of the feasibility table.
    unstable: bool,
    phases: Phases,
    /// Each joint's peak |velocity| (rad/s, joint order) and whether the load drove it there
    /// (`RunPeaks::velocity_load_driven`: the motor braking or giving no torque).
    peak_velocity: Vec<f64>,
    peak_velocity_load_driven: Vec<bool>,
    /// When each joint peaked (s from the policy's first step).
    peak_velocity_time: Vec<f64>,
}

#[derive(Serialize)]
pub struct Analysis {
    robot: String,
    policy: String,
    init: String,
    runs: Vec<RunSummary>,
    feasibility: Vec<FeasibilityRow>,
    velocity_peak_phases: Vec<VelocityPeakPhases>,
}

/// Records `runs` episodes from seeded starts and writes the analysis into `out`.
pub fn analyze(policy: &Path, init: &InitMode, runs: usize, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let PolicyEnv {
        robot,
        task,
        mut env,
        policy: mut pol,
        ..
    } = policy_env(policy, init)?;
    // Every body that can touch the ground, feet last, in model order.
    let mut bodies: Vec<usize> = robot.upper_body.clone();
    for &f in &robot.feet {
        if !bodies.contains(&f) {
            bodies.push(f);
        }
    }
    let body_names: Vec<String> = bodies
        .iter()
        .map(|&b| robot.body_name(b).to_string())
        .collect();
    let bar = indicatif::ProgressBar::new(runs as u64).with_style(
        indicatif::ProgressStyle::with_template("analyze [{bar:30}] {pos}/{len} runs, {elapsed}")
            .expect("template"),
    );
    let mut recordings = Vec::new();
    for i in 0..runs {
        recordings.push(record(
            &mut env,
            &mut pol,
            EVAL_SEED_BASE + i as u64,
            &bodies,
        ));
        bar.inc(1);
    }
    bar.finish_and_clear();

    let spec = &robot.spec;
    let tilt = task.success_max_tilt;
    let summaries: Vec<RunSummary> = recordings
        .iter()
        .enumerate()
        .map(|(i, r)| RunSummary {
            start_seed: EVAL_SEED_BASE + i as u64,
            start: r.start.clone(),
            success: r.success,
            on_all_feet: r.on_all_feet,
            unstable: r.unstable,
            phases: detect_phases(
                &r.times,
                &r.orientation_error,
                &r.base_height,
                tilt,
                spec.base.success_height,
            ),
            peak_velocity: r.peaks.velocity.clone(),
            peak_velocity_load_driven: r.peaks.velocity_load_driven.clone(),
            peak_velocity_time: (0..r.peaks.velocity.len())
                .map(|k| r.peaks.velocity_peak_time(k, task.timestep()))
                .collect(),
        })
        .collect();

    // The first run in pictures and as CSV.
    let first = &recordings[0];
    let phases = summaries[0].phases;
    timeline(
        &out.join("contacts.png"),
        &format!(
            "{}: ground contact by body, run 0 ({})",
            spec.name, first.start
        ),
        "time (s)",
        &body_names,
        &first.times,
        &first.contacts,
    )?;
    let mut boundaries = Vec::new();
    if let Some(t) = phases.righting_end {
        boundaries.push((t, " righted"));
    }
    if let Some(t) = phases.standing_end {
        boundaries.push((t, " up"));
    }
    phase_chart(
        &out.join("phases.png"),
        &format!(
            "{}: self-righting | standing up | stabilisation, run 0 ({})",
            spec.name, first.start
        ),
        &first.times,
        &first.orientation_error,
        &first.base_height,
        &boundaries,
        tilt,
        spec.base.success_height,
    )?;
    let mut csv = String::from("time,orientation_error,base_height");
    for n in &body_names {
        csv += &format!(",contact_{n}");
    }
    csv += "\n";
    for k in 0..first.times.len() {
        csv += &format!(
            "{:.3},{:.5},{:.5}",
            first.times[k], first.orientation_error[k], first.base_height[k]
        );
        for &c in &first.contacts[k] {
            csv += if c { ",1" } else { ",0" };
        }
        csv += "\n";
    }
    std::fs::write(out.join("trace.csv"), csv)?;

    // Hardware feasibility over all runs.
    let names: Vec<String> = spec.joints.iter().map(|j| j.name.clone()).collect();
    let torque_limits: Vec<f64> = spec.joints.iter().map(|j| j.torque_limit).collect();
    let velocity_limits = spec.velocity_limits();
    let unstable: Vec<String> = summaries
        .iter()
        .filter(|r| r.unstable)
        .map(|r| r.start_seed.to_string())
        .collect();
    if !unstable.is_empty() {
        eprintln!(
            "analyze: {} of {runs} runs went unstable in simulation (starts {}): ended there and \
             left out of the feasibility table",
            unstable.len(),
            unstable.join(", ")
        );
    }
    let peaks: Vec<RunPeaks> = recordings
        .iter()
        .filter(|r| !r.unstable)
        .map(|r| r.peaks.clone())
        .collect();
    let peak_run_phases: Vec<Phases> = recordings
        .iter()
        .zip(&summaries)
        .filter(|(r, _)| !r.unstable)
        .map(|(_, s)| s.phases)
        .collect();
    if peaks.is_empty() {
        anyhow::bail!("analyze: every run went unstable in simulation; no feasibility table");
    }
    let rows = feasibility(&names, &torque_limits, &velocity_limits, &peaks);
    let peak_phases = velocity_peak_phases(
        &names,
        &velocity_limits,
        &peaks,
        &peak_run_phases,
        task.timestep(),
    );
    let md = format!(
        "{}\n{}",
        feasibility_markdown(&spec.name, &rows, peaks.len()),
        velocity_peak_phases_markdown(&peak_phases)
    );
    std::fs::write(out.join("feasibility.md"), &md)?;
    let mut w = csv::Writer::from_path(out.join("feasibility.csv"))?;
    for r in &rows {
        w.serialize(r)?;
    }
    w.flush()?;
    feasibility_chart(
        &out.join("feasibility.png"),
        &format!(
            "{}: peak joint load per run / limit ({runs} runs)",
            spec.name
        ),
        &rows,
    )?;
    let analysis = Analysis {
        robot: spec.name.clone(),
        policy: policy.display().to_string(),
        init: init.to_string(),
        runs: summaries,
        feasibility: rows,
        velocity_peak_phases: peak_phases,
    };
    std::fs::write(
        out.join("analysis.json"),
        serde_json::to_string_pretty(&analysis)?,
    )?;
    print!("{md}");
    let ok = analysis.runs.iter().filter(|r| r.success).count();
    println!(
        "\n{ok}/{runs} runs stand at the end; wrote {}",
        out.display()
    );
    Ok(())
}

fn record(env: &mut FallRecovery, policy: &mut Policy, seed: u64, bodies: &[usize]) -> Recording {
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.reset(seed, &mut obs);
    let dt = 1.0 / env.config().policy_hz;
    let mut r = Recording {
        start: env.start_posture().unwrap_or("random fall").to_string(),
        times: Vec::new(),
        orientation_error: Vec::new(),
        base_height: Vec::new(),
        contacts: Vec::new(),
        peaks: RunPeaks::new(env.act_dim()),
        success: false,
        on_all_feet: false,
        unstable: false,
    };
    // Torques and velocities peak between policy steps: the environment records them at the
    // PD rate.
    env.record_motor_peaks();
    let episode = run_episode(
        env,
        &mut obs,
        |o| policy.act(o),
        |env, k, _| {
            let w = env.world();
            r.times.push(k as f64 * dt);
            r.orientation_error
                .push(orientation_error(w.gravity_in_base()));
            r.base_height.push(w.base_position()[2]);
            let c = w.ground_contacts();
            r.contacts.push(bodies.iter().map(|&b| c[b]).collect());
            true
        },
    );
    r.peaks = env.take_motor_peaks().expect("recording");
    let s = episode.last;
    r.success = s.success && !s.unstable;
    r.on_all_feet = r.success && env.stance_held();
    r.unstable = s.unstable;
    r
}

/// The default output folder for a policy's analysis.
pub fn default_out(policy: &Path) -> PathBuf {
    policy.parent().unwrap_or(Path::new(".")).join("analysis")
}
