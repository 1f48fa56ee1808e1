//! Analysis of recorded rollouts (IV.C-D, IV.F): the three phases of a recovery and the
//! hardware feasibility of its joint torques, velocities and powers.

use serde::Serialize;

/// The phases of IV.C: (i) self-righting until the base is upright within the success tilt,
/// (ii) standing up until the base first reaches the success height, (iii) stabilisation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Phases {
    /// End of self-righting (s): first time the orientation error is below the tilt limit.
    pub righting_end: Option<f64>,
    /// End of standing up (s): first time after righting that the base height reaches the
    /// success height while upright.
    pub standing_end: Option<f64>,
}

/// The phase a recovery is in (IV.C); it only ever advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Phase {
    SelfRighting,
    StandingUp,
    Stabilising,
}

impl Phase {
    /// The phase after one more sample: upright once the orientation error is below the tilt
    /// limit, up once upright at the success height.
    pub fn next(
        self,
        orientation_error: f64,
        base_height: f64,
        max_tilt: f64,
        success_height: f64,
    ) -> Phase {
        let upright = orientation_error < max_tilt;
        let up = upright && base_height >= success_height;
        match self {
            Phase::SelfRighting | Phase::StandingUp if up => Phase::Stabilising,
            Phase::SelfRighting if upright => Phase::StandingUp,
            p => p,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Phase::SelfRighting => "self-righting",
            Phase::StandingUp => "standing up",
            Phase::Stabilising => "stabilisation",
        }
    }
}

/// Finds the phase boundaries in a trace sampled at `times` (s).
pub fn detect_phases(
    times: &[f64],
    orientation_error: &[f64],
    base_height: &[f64],
    max_tilt: f64,
    success_height: f64,
) -> Phases {
    let mut phases = Phases {
        righting_end: None,
        standing_end: None,
    };
    let mut phase = Phase::SelfRighting;
    for k in 0..times.len() {
        phase = phase.next(
            orientation_error[k],
            base_height[k],
            max_tilt,
            success_height,
        );
        if phase != Phase::SelfRighting && phases.righting_end.is_none() {
            phases.righting_end = Some(times[k]);
        }
        if phase == Phase::Stabilising && phases.standing_end.is_none() {
            phases.standing_end = Some(times[k]);
        }
    }
    phases
}

/// Angle between the base's up axis and the world's (rad), from the gravity vector in the base
/// frame: 0 upright, pi upside down.
pub fn orientation_error(gravity_in_base: [f64; 3]) -> f64 {
    let n = (gravity_in_base.iter().map(|g| g * g).sum::<f64>())
        .sqrt()
        .max(1e-12);
    (-gravity_in_base[2] / n).clamp(-1.0, 1.0).acos()
}

/// The joint type a joint name stands for, with the leg or side removed, so joints of the same
/// kind are pooled as in Tables VI-VII: `FR_thigh_joint` -> `thigh_joint`, `rightHipPitch` ->
/// `HipPitch`, `left_knee` -> `knee`.
pub fn joint_kind(name: &str) -> String {
    for prefix in [
        "FR_", "FL_", "RR_", "RL_", "left_", "right_", "left", "right",
    ] {
        if let Some(rest) = name.strip_prefix(prefix)
            && !rest.is_empty()
        {
            return rest.to_string();
        }
    }
    name.to_string()
}

/// Peak |torque|, |velocity| and |power| of each joint over one run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunPeaks {
    pub torque: Vec<f64>,
    pub velocity: Vec<f64>,
    pub power: Vec<f64>,
    /// The recorded step (from 0) at which each joint's |velocity| peaked.
    pub velocity_step: Vec<usize>,
    /// Whether the joint was at an end of its range (within [`RANGE_END_MARGIN`] or past it) at its
    /// velocity peak: a joint driven into its stop bounces off it faster than any motor turns it.
    pub velocity_at_range_end: Vec<bool>,
    /// Whether the motor was not driving the joint at its velocity peak (its torque against the
    /// motion or none: past the no-load speed a current-driven motor gives nothing): the load
    /// (gravity, the ground, the rest of the body) drove the joint there. The torque is the one
    /// that acted over the step (computed from the speed at its start), the speed the one at its
    /// end: a motor that drives its joint across its no-load speed within one step counts as
    /// driving it.
    pub velocity_load_driven: Vec<bool>,
    steps: usize,
}

/// How near a range end (rad) a joint counts as at its stop.
pub const RANGE_END_MARGIN: f64 = 0.05;

impl RunPeaks {
    pub fn new(joints: usize) -> RunPeaks {
        RunPeaks {
            torque: vec![0.0; joints],
            velocity: vec![0.0; joints],
            power: vec![0.0; joints],
            velocity_step: vec![0; joints],
            velocity_at_range_end: vec![false; joints],
            velocity_load_driven: vec![false; joints],
            steps: 0,
        }
    }

    /// Folds in one physics step; `at_range_end[k]`: joint k is at an end of its range.
    pub fn record(&mut self, torque: &[f64], velocity: &[f64], at_range_end: &[bool]) {
        for k in 0..self.torque.len() {
            self.torque[k] = self.torque[k].max(torque[k].abs());
            if velocity[k].abs() > self.velocity[k] {
                self.velocity[k] = velocity[k].abs();
                self.velocity_step[k] = self.steps;
                self.velocity_at_range_end[k] = at_range_end[k];
                self.velocity_load_driven[k] = torque[k] * velocity[k] <= 0.0;
            }
            self.power[k] = self.power[k].max((torque[k] * velocity[k]).abs());
        }
        self.steps += 1;
    }

    /// When joint `k` peaked (s from the first recorded step), `dt` apart per recorded step.
    pub fn velocity_peak_time(&self, k: usize, dt: f64) -> f64 {
        (self.velocity_step[k] + 1) as f64 * dt
    }

    /// Whether no joint's |velocity| passed its limit (`limits`, per joint, rad/s).
    pub fn within_velocity_limits(&self, limits: &[f64]) -> bool {
        debug_assert_eq!(self.velocity.len(), limits.len(), "a limit per joint");
        self.velocity.iter().zip(limits).all(|(v, l)| *v <= *l)
    }
}

/// In which phase of the recovery (IV.C) a joint kind's fastest moment came, counted over runs:
/// where a policy passes its velocity limits (the legs swinging while righting, or jitter while
/// standing) says what to change.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct VelocityPeakPhases {
    pub joint: String,
    pub self_righting: usize,
    pub standing_up: usize,
    pub stabilisation: usize,
    /// Of those peaks, the ones that came with the joint at an end of its range.
    pub at_range_end: usize,
    /// Of those peaks, the ones past the joint's velocity limit, and of these the ones the
    /// motor did not drive (braking or without torque): the load did. (Below the limit the PD
    /// damping and a servo's back-EMF brake most peaks, which says nothing about the limits.)
    pub past_limit: usize,
    pub past_limit_load_driven: usize,
}

/// Per joint kind (pooled as in [`feasibility`]), the phase of each run's velocity peak; `dt` is
/// the time between recorded steps (s), `phases[i]` run `i`'s phase boundaries and `limits` each
/// joint's velocity limit (rad/s).
pub fn velocity_peak_phases(
    names: &[String],
    limits: &[f64],
    runs: &[RunPeaks],
    phases: &[Phases],
    dt: f64,
) -> Vec<VelocityPeakPhases> {
    joint_kinds(names)
        .into_iter()
        .map(|kind| {
            let mut row = VelocityPeakPhases {
                joint: kind.clone(),
                self_righting: 0,
                standing_up: 0,
                stabilisation: 0,
                at_range_end: 0,
                past_limit: 0,
                past_limit_load_driven: 0,
            };
            for (run, p) in runs.iter().zip(phases) {
                let fastest = (0..names.len())
                    .filter(|&j| joint_kind(&names[j]) == kind)
                    .max_by(|&a, &b| run.velocity[a].total_cmp(&run.velocity[b]));
                let Some(j) = fastest else { continue };
                row.at_range_end += usize::from(run.velocity_at_range_end[j]);
                if run.velocity[j] > limits[j] {
                    row.past_limit += 1;
                    row.past_limit_load_driven += usize::from(run.velocity_load_driven[j]);
                }
                let t = run.velocity_peak_time(j, dt);
                match (p.righting_end, p.standing_end) {
                    (Some(_), Some(up)) if t >= up => row.stabilisation += 1,
                    (Some(righted), _) if t >= righted => row.standing_up += 1,
                    _ => row.self_righting += 1,
                }
            }
            row
        })
        .collect()
}

/// The markdown table of [`velocity_peak_phases`].
pub fn velocity_peak_phases_markdown(rows: &[VelocityPeakPhases]) -> String {
    let mut s = format!(
        "In which phase each joint kind's velocity peaked (runs), and how many of those peaks \
         came at an end of the joint's range (within {RANGE_END_MARGIN} rad or past it: the \
         joint hit its stop) and past the joint's velocity limit, with how many of these the \
         load drove (the motor's torque against the motion or none, as past a current-driven \
         motor's no-load speed):\n\n\
         | joint | self-righting | standing up | stabilisation | at a range end | past the limit (load-driven) |\n\
         |---|---|---|---|---|---|\n",
    );
    for r in rows {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} ({}) |\n",
            r.joint,
            r.self_righting,
            r.standing_up,
            r.stabilisation,
            r.at_range_end,
            r.past_limit,
            r.past_limit_load_driven
        );
    }
    s
}

/// The joint kinds of `names`, in order of first appearance.
fn joint_kinds(names: &[String]) -> Vec<String> {
    let mut kinds: Vec<String> = Vec::new();
    for n in names {
        let k = joint_kind(n);
        if !kinds.contains(&k) {
            kinds.push(k);
        }
    }
    kinds
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeasibilityRow {
    pub joint: String,
    pub torque_mean: f64,
    pub torque_std: f64,
    /// The largest peak torque of any run.
    pub torque_max: f64,
    pub torque_limit: f64,
    pub velocity_mean: f64,
    pub velocity_std: f64,
    pub velocity_limit: f64,
    pub power_mean: f64,
    pub power_std: f64,
    /// Torque limit x velocity limit: a reference, not the motor's real power limit (IV.F).
    pub power_limit: f64,
}

impl FeasibilityRow {
    /// Every run's peak torque at or below the limit, and the peak velocity's mean + std over
    /// the runs at or below its limit (the power limit is a reference only, IV.F).
    pub fn within_limits(&self) -> bool {
        self.torque_max <= self.torque_limit + 1e-9
            && self.velocity_mean + self.velocity_std <= self.velocity_limit + 1e-9
    }
}

/// Table VI/VII: per joint kind, the maximum over the joints of that kind in each run, then its
/// mean and standard deviation over runs, beside the limits.
pub fn feasibility(
    names: &[String],
    torque_limits: &[f64],
    velocity_limits: &[f64],
    runs: &[RunPeaks],
) -> Vec<FeasibilityRow> {
    let kinds = joint_kinds(names);
    let stats = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len().max(1) as f64;
        (m, var.sqrt())
    };
    kinds
        .into_iter()
        .map(|kind| {
            let members: Vec<usize> = (0..names.len())
                .filter(|&j| joint_kind(&names[j]) == kind)
                .collect();
            let per_run = |pick: &dyn Fn(&RunPeaks) -> &Vec<f64>| -> Vec<f64> {
                runs.iter()
                    .map(|r| members.iter().map(|&j| pick(r)[j]).fold(0.0, f64::max))
                    .collect()
            };
            let torques = per_run(&|r| &r.torque);
            let (tm, ts) = stats(&torques);
            let torque_max = torques.iter().copied().fold(0.0, f64::max);
            let (vm, vs) = stats(&per_run(&|r| &r.velocity));
            let (pm, ps) = stats(&per_run(&|r| &r.power));
            let tl = members
                .iter()
                .map(|&j| torque_limits[j])
                .fold(0.0, f64::max);
            let vl = members
                .iter()
                .map(|&j| velocity_limits[j])
                .fold(0.0, f64::max);
            FeasibilityRow {
                joint: kind,
                torque_mean: tm,
                torque_std: ts,
                torque_max,
                torque_limit: tl,
                velocity_mean: vm,
                velocity_std: vs,
                velocity_limit: vl,
                power_mean: pm,
                power_std: ps,
                power_limit: tl * vl,
            }
        })
        .collect()
}

/// The rows as a markdown table in the layout of Table VI.
pub fn feasibility_markdown(robot: &str, rows: &[FeasibilityRow], runs: usize) -> String {
    let mut s = format!(
        "{robot}: maximum joint torque, velocity and power per run, mean +/- std over {runs} runs\n\n\
         | joint | torque [N m] | limit | velocity [rad/s] | limit | power [W] | limit | within limits |\n\
         |---|---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        s += &format!(
            "| {} | {:.2} +/- {:.2} | {:.1} | {:.2} +/- {:.2} | {:.1} | {:.1} +/- {:.1} | {:.0} | {} |\n",
            r.joint,
            r.torque_mean,
            r.torque_std,
            r.torque_limit,
            r.velocity_mean,
            r.velocity_std,
            r.velocity_limit,
            r.power_mean,
            r.power_std,
            r.power_limit,
            if r.within_limits() { "yes" } else { "NO" }
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_of_a_synthetic_recovery() {
        // Upside down for 1 s, rolling upright by 2 s, rising by 3 s, then standing.
        let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.05).collect();
        let err: Vec<f64> = times
            .iter()
            .map(|&t| {
                if t < 1.0 {
                    3.0
                } else if t < 2.0 {
                    3.0 * (2.0 - t)
                } else {
                    0.05
                }
            })
            .collect();
        let height: Vec<f64> = times
            .iter()
            .map(|&t| {
                if t < 2.0 {
                    0.06
                } else if t < 3.0 {
                    0.06 + 0.23 * (t - 2.0)
                } else {
                    0.29
                }
            })
            .collect();
        let p = detect_phases(&times, &err, &height, std::f64::consts::FRAC_PI_4, 0.25);
        let righting = p.righting_end.unwrap();
        // 3 (2 - t) < pi/4 from t = 1.74 s.
        assert!((righting - 1.75).abs() < 0.051, "{righting}");
        // 0.06 + 0.23 (t - 2) >= 0.25 from t = 2.83 s.
        assert!((p.standing_end.unwrap() - 2.85).abs() < 0.051, "{p:?}");
        // Never upright: no phase ends.
        let p = detect_phases(&times, &vec![3.0; times.len()], &height, 0.78, 0.25);
        assert_eq!(p.righting_end, None);
        assert_eq!(p.standing_end, None);
    }

    #[test]
    fn orientation_error_is_the_tilt_angle() {
        assert!(orientation_error([0.0, 0.0, -1.0]).abs() < 1e-12);
        assert!((orientation_error([0.0, 0.0, 1.0]) - std::f64::consts::PI).abs() < 1e-12);
        assert!((orientation_error([1.0, 0.0, 0.0]) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn joint_kinds_pool_legs_and_sides() {
        assert_eq!(joint_kind("FR_thigh_joint"), "thigh_joint");
        assert_eq!(joint_kind("RL_calf_joint"), "calf_joint");
        assert_eq!(joint_kind("rightHipPitch"), "HipPitch");
        assert_eq!(joint_kind("left_knee"), "knee");
        assert_eq!(joint_kind("torsoYaw"), "torsoYaw");
    }

    #[test]
    fn feasibility_of_a_recorded_trace_with_known_maxima() {
        let names: Vec<String> = ["FR_hip", "FL_hip", "FR_knee"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut a = RunPeaks::new(3);
        // Run a: hip peaks 3 N m (FL), knee torque 2 at velocity 4 -> power 8.
        a.record(&[1.0, -3.0, 2.0], &[0.5, 1.0, 4.0], &[false; 3]);
        a.record(&[0.5, 0.5, -1.0], &[-2.0, 0.0, -1.0], &[false; 3]);
        let mut b = RunPeaks::new(3);
        b.record(&[5.0, 0.0, 1.0], &[1.0, 0.0, 2.0], &[false; 3]);
        // Each joint's |velocity| against its own limit: run a's FR hip peaked at 2 (as -2).
        assert!(a.within_velocity_limits(&[2.0, 1.0, 4.0]));
        assert!(!a.within_velocity_limits(&[1.9, 1.0, 4.0]));
        assert!(!a.within_velocity_limits(&[2.0, 1.0, 3.9]));
        let rows = feasibility(&names, &[10.0, 10.0, 20.0], &[8.0, 8.0, 6.0], &[a, b]);
        assert_eq!(rows.len(), 2);
        let hip = &rows[0];
        assert_eq!(hip.joint, "hip");
        // Per-run maxima over both hips: 3 and 5 -> mean 4, std 1.
        assert!((hip.torque_mean - 4.0).abs() < 1e-12 && (hip.torque_std - 1.0).abs() < 1e-12);
        // Velocities: run a max(|0.5|, |1|, |-2|, 0) = 2, run b 1 -> 1.5.
        assert!((hip.velocity_mean - 1.5).abs() < 1e-12);
        // Power: run a max(0.5, 3, 1, 0) = 3, run b 5 -> 4.
        assert!((hip.power_mean - 4.0).abs() < 1e-12);
        assert_eq!(hip.power_limit, 80.0);
        let knee = &rows[1];
        assert!((knee.torque_mean - 1.5).abs() < 1e-12);
        assert!((knee.power_mean - 5.0).abs() < 1e-12, "{knee:?}");
        let md = feasibility_markdown("test", &rows, 2);
        assert!(md.contains("| hip | 4.00 +/- 1.00 | 10.0 |"), "{md}");
        // Within limits: every peak torque at most the limit, velocity mean + std too.
        assert_eq!(hip.torque_max, 5.0);
        assert!(hip.within_limits() && md.contains("| yes |"));
        let over = FeasibilityRow {
            velocity_std: 7.0,
            ..hip.clone()
        };
        assert!(!over.within_limits(), "1.5 + 7 > 8 rad/s");
        let strained = FeasibilityRow {
            torque_max: 10.5,
            ..hip.clone()
        };
        assert!(!strained.within_limits());
    }

    #[test]
    fn velocity_peaks_are_placed_in_their_phase() {
        let names: Vec<String> = ["FR_hip", "FL_hip", "FR_knee"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        // Steps 0.1 s apart. Run a: the FL hip peaks at step 2 (t = 0.3 s, righting ends at
        // 0.5), the knee at step 5 (0.6 s, before the base is up at 1.0).
        let mut a = RunPeaks::new(3);
        for k in 0..8 {
            let hip = if k == 2 { 9.0 } else { 1.0 };
            let knee = if k == 5 { 7.0 } else { 0.5 };
            // The FL hip is at its stop at its peak, the knee at a later slower step only.
            let stop = [false, k == 2, k == 6];
            // The FL hip's motor drives it (torque along the motion) but brakes at its peak;
            // the knee's drives it throughout; the FR hip's gives no torque (load-driven).
            let hip_torque = if k == 2 { 2.0 } else { -1.0 };
            a.record(&[0.0, hip_torque, 1.0], &[0.5, -hip, knee], &stop);
        }
        assert_eq!(a.velocity_step, vec![0, 2, 5]);
        assert_eq!(a.velocity_at_range_end, vec![false, true, false]);
        assert_eq!(a.velocity_load_driven, vec![true, true, false]);
        // Run b: the FR hip peaks last (t = 0.8 s), after the base is up at 0.7 s; the knee
        // first (0.1 s, before righting at 0.2).
        let mut b = RunPeaks::new(3);
        for k in 0..8 {
            let v = 1.0 + k as f64;
            b.record(&[1.0, 0.0, 1.0], &[v, 0.0, 0.1], &[false; 3]);
        }
        let phases = [
            Phases {
                righting_end: Some(0.5),
                standing_end: Some(1.0),
            },
            Phases {
                righting_end: Some(0.2),
                standing_end: Some(0.7),
            },
        ];
        // Limits: the FL hip's 9 rad/s (load-driven) and the knee's 7 (motor-driven) pass theirs,
        // the FR hip's 8 in run b does not.
        let limits = [8.5, 8.5, 6.0];
        let rows = velocity_peak_phases(&names, &limits, &[a, b.clone()], &phases, 0.1);
        assert_eq!(
            rows[0],
            VelocityPeakPhases {
                joint: "hip".into(),
                self_righting: 1,
                standing_up: 0,
                stabilisation: 1,
                at_range_end: 1,
                past_limit: 1,
                past_limit_load_driven: 1,
            }
        );
        assert_eq!((rows[1].self_righting, rows[1].standing_up), (1, 1));
        assert_eq!(rows[1].at_range_end, 0);
        assert_eq!(
            (rows[1].past_limit, rows[1].past_limit_load_driven),
            (1, 0),
            "the knee's motor drove it past its limit"
        );
        // A run that never rights: every peak is a self-righting one.
        let never = Phases {
            righting_end: None,
            standing_end: None,
        };
        let rows = velocity_peak_phases(&names, &limits, &[b], &[never], 0.1);
        assert_eq!(rows[0].self_righting, 1);
        let md = velocity_peak_phases_markdown(&rows);
        assert!(
            md.contains("| at a range end | past the limit (load-driven) |"),
            "{md}"
        );
        assert!(md.contains("| hip | 1 | 0 | 0 | 0 | 0 (0) |"), "{md}");
        assert!(md.contains("| knee | 1 | 0 | 0 | 0 | 0 (0) |"), "{md}");
    }
}
