//! Comparing initialisations over seeds, as IV.B and Fig. 5 do: for each initialisation the mean
//! and sample standard deviation over its seeds of what each run measured (episodes to the first
//! successful test rollout, the mean test return, its policy's success rates: IV.E, the
//! stance test, the stance inside the velocity limits), and Welch's t-test of each
//! initialisation against the first one (the paper's claims are "faster", "no
//! significant difference": with 3-6 seeds only a large gap is significant, which the table says).

use crate::curve::CurveRow;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// What one run (one initialisation, one seed) measured.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMeasures {
    pub seed: u64,
    /// Training episodes in its curve.
    pub episodes: usize,
    /// The first episode whose deterministic test rollout stood up (1-based); None if none did.
    pub first_test_success: Option<usize>,
    /// Mean test return over the first `common` episodes (those every compared run reached): the
    /// area under the learning curve, so a faster learner scores higher.
    pub mean_test_return: f64,
    /// IV.E's success rate of its evaluated policy over the seeded falls, and the stance test's.
    pub success_rate: Option<f64>,
    pub on_all_feet_rate: Option<f64>,
    /// The share on all feet with no joint past its velocity limit at any PD step.
    pub on_all_feet_within_limits_rate: Option<f64>,
}

impl RunMeasures {
    /// The curve's measures; `common` is the episode count every compared run reached.
    pub fn from_curve(seed: u64, rows: &[CurveRow], common: usize) -> Self {
        let first = rows.iter().position(|r| r.test_success).map(|i| i + 1);
        let window = &rows[..common.min(rows.len())];
        let mean_test_return =
            window.iter().map(|r| r.test_return).sum::<f64>() / window.len().max(1) as f64;
        RunMeasures {
            seed,
            episodes: rows.len(),
            first_test_success: first,
            mean_test_return,
            success_rate: None,
            on_all_feet_rate: None,
            on_all_feet_within_limits_rate: None,
        }
    }

    /// Episodes to the first test success, a run that never stood counted at its length + 1
    /// (a lower bound: it biases its initialisation's mean toward faster, and Welch's p is then
    /// only approximate; the table says when it happened).
    fn episodes_to_first_success(&self) -> f64 {
        self.first_test_success.unwrap_or(self.episodes + 1) as f64
    }
}

/// Mean, sample standard deviation (n - 1; 0 for one value) and count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    pub mean: f64,
    pub std: f64,
    pub n: usize,
}

pub fn spread(values: &[f64]) -> Option<Spread> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let var = if n > 1 {
        values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        0.0
    };
    Some(Spread {
        mean,
        std: var.sqrt(),
        n,
    })
}

/// Welch's two-sample t-test (unequal variances): t, its degrees of freedom, two-sided p.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Welch {
    pub t: f64,
    pub df: f64,
    pub p: f64,
}

/// None when either sample has fewer than 2 values, or when neither has any spread: the t
/// statistic is then undefined, and with a handful of seeds two constant samples say nothing
/// about significance.
pub fn welch(a: &[f64], b: &[f64]) -> Option<Welch> {
    let (sa, sb) = (spread(a)?, spread(b)?);
    if sa.n < 2 || sb.n < 2 {
        return None;
    }
    let (ea, eb) = (sa.std.powi(2) / sa.n as f64, sb.std.powi(2) / sb.n as f64);
    let se2 = ea + eb;
    // Constant samples of non-integers leave rounding noise (1e-34 for [0.1; 3]), not spread.
    if se2 <= f64::EPSILON * (sa.mean.powi(2) + sb.mean.powi(2)) {
        return None;
    }
    let diff = sa.mean - sb.mean;
    let t = diff / se2.sqrt();
    let df = se2.powi(2) / (ea.powi(2) / (sa.n - 1) as f64 + eb.powi(2) / (sb.n - 1) as f64);
    let dist = StudentsT::new(0.0, 1.0, df).ok()?;
    let p = (2.0 * (1.0 - dist.cdf(t.abs()))).clamp(0.0, 1.0);
    Some(Welch { t, df, p })
}

/// The significance level the comparison table marks.
pub const SIGNIFICANCE: f64 = 0.05;

/// One initialisation's runs.
pub struct Group {
    pub init: String,
    pub runs: Vec<RunMeasures>,
}

type Measure = (&'static str, fn(&RunMeasures) -> Option<f64>, usize);

const MEASURES: [Measure; 5] = [
    (
        "episodes to the first successful test rollout",
        |r| Some(r.episodes_to_first_success()),
        0,
    ),
    ("mean test return", |r| Some(r.mean_test_return), 1),
    (
        "IV.E success rate (best/ policy)",
        |r| r.success_rate.map(|v| 100.0 * v),
        1,
    ),
    (
        "on all feet (stance test)",
        |r| r.on_all_feet_rate.map(|v| 100.0 * v),
        1,
    ),
    (
        "on all feet, inside the velocity limits",
        |r| r.on_all_feet_within_limits_rate.map(|v| 100.0 * v),
        1,
    ),
];

/// The comparison as a Markdown table: a row per measure, a column per initialisation (mean +/-
/// sample std over its seeds), and for each initialisation after the first Welch's p against it.
pub fn comparison_markdown(groups: &[Group], common_episodes: usize) -> String {
    let mut out = String::new();
    let mut header = String::from("| measure |");
    let mut rule = String::from("| --- |");
    for (k, g) in groups.iter().enumerate() {
        let n = g.runs.len();
        header += &format!(" {} ({n} seed{}) |", g.init, if n == 1 { "" } else { "s" });
        rule += " --- |";
        if k > 0 {
            header += &format!(" p, {} vs {} |", g.init, groups[0].init);
            rule += " --- |";
        }
    }
    out += &format!("{header}\n{rule}\n");
    for (name, measure, decimals) in MEASURES {
        let values: Vec<Vec<f64>> = groups
            .iter()
            .map(|g| g.runs.iter().filter_map(measure).collect())
            .collect();
        if values.iter().all(|v| v.is_empty()) {
            continue;
        }
        let mut row = format!("| {name} |");
        for (k, v) in values.iter().enumerate() {
            // One value has no spread; fewer values than seeds (a run not evaluated) are counted.
            let of = if v.len() < groups[k].runs.len() {
                format!(" ({} of {})", v.len(), groups[k].runs.len())
            } else {
                String::new()
            };
            row += &match spread(v) {
                Some(s) if s.n > 1 => {
                    format!(" {:.d$} +/- {:.d$}{of} |", s.mean, s.std, d = decimals)
                }
                Some(s) => format!(" {:.d$}{of} |", s.mean, d = decimals),
                None => " - |".to_string(),
            };
            if k > 0 {
                row += &match welch(v, &values[0]) {
                    Some(w) if w.p < SIGNIFICANCE => format!(" **{:.3}** |", w.p),
                    Some(w) => format!(" {:.3} |", w.p),
                    None => " - |".to_string(),
                };
            }
        }
        out += &format!("{row}\n");
    }
    let never: Vec<String> = groups
        .iter()
        .filter_map(|g| {
            let n = g
                .runs
                .iter()
                .filter(|r| r.first_test_success.is_none())
                .count();
            (n > 0).then(|| format!("{} of {}'s {} seeds", n, g.init, g.runs.len()))
        })
        .collect();
    out += &format!(
        "\nMean +/- sample standard deviation over seeds; p: Welch's two-sided t-test against {} \
         (bold below {SIGNIFICANCE}; - where a group has fewer than 2 runs or neither has any \
         spread). Mean test return over the first {common_episodes} episodes \
         (every run's). Rates in %.",
        groups.first().map_or("-", |g| g.init.as_str())
    );
    if !never.is_empty() {
        out += &format!(
            " Never a successful test rollout: {}; counted at their run's length + 1 (a lower \
             bound).",
            never.join(", ")
        );
    }
    out + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Wikipedia's first Welch example; the reference p (0.021378) from integrating Student's t
    /// density numerically (Python, math only), t and df from the formulas by hand.
    #[test]
    fn welch_matches_the_worked_example() {
        let a = [
            27.5, 21.0, 19.0, 23.6, 17.0, 17.9, 16.9, 20.1, 21.9, 22.6, 23.1, 19.6, 19.0, 21.7,
            21.4,
        ];
        let b = [
            27.1, 22.0, 20.8, 23.4, 23.4, 23.5, 25.8, 22.0, 24.8, 20.2, 21.9, 22.1, 22.9, 20.5,
            24.4,
        ];
        let w = welch(&a, &b).unwrap();
        assert!((w.t + 2.455356).abs() < 1e-5, "{w:?}");
        assert!((w.df - 24.988529).abs() < 1e-5, "{w:?}");
        assert!((w.p - 0.021378).abs() < 1e-5, "{w:?}");
        let small = welch(&[0.9, 1.0, 0.8], &[0.2, 0.5, 0.1, 0.4]).unwrap();
        assert!((small.p - 0.0030691).abs() < 1e-6, "{small:?}");
        // Symmetric in its samples but for the sign of t.
        let back = welch(&b, &a).unwrap();
        assert!((back.t - 2.455356).abs() < 1e-5 && (back.p - w.p).abs() < 1e-12);
    }

    #[test]
    fn welch_edge_cases() {
        assert!(welch(&[1.0], &[2.0, 3.0]).is_none());
        assert!(welch(&[1.0, 1.0], &[1.0, 1.0]).is_none());
        assert!(welch(&[1.0, 1.0], &[0.0, 0.0]).is_none());
        assert!(welch(&[0.1, 0.1, 0.1], &[0.3, 0.3, 0.3]).is_none());
        // One sample with spread is enough for a defined test.
        assert!(welch(&[1.0, 1.0], &[0.0, 0.5]).unwrap().p > 0.0);
        let s = spread(&[1.0, 2.0, 3.0]).unwrap();
        assert_eq!((s.mean, s.std, s.n), (2.0, 1.0, 3));
    }

    fn curve(successes_from: Option<usize>, returns: &[f64]) -> Vec<CurveRow> {
        returns
            .iter()
            .enumerate()
            .map(|(i, &r)| CurveRow {
                episode: i + 1,
                test_return: r,
                test_success: successes_from.is_some_and(|s| i + 1 >= s),
                ..CurveRow::default()
            })
            .collect()
    }

    #[test]
    fn run_measures_read_the_curve() {
        let rows = curve(Some(3), &[10.0, 20.0, 30.0, 40.0]);
        let m = RunMeasures::from_curve(7, &rows, 2);
        assert_eq!((m.seed, m.episodes, m.first_test_success), (7, 4, Some(3)));
        assert_eq!(m.mean_test_return, 15.0);
        let never = RunMeasures::from_curve(0, &curve(None, &[1.0; 5]), 5);
        assert_eq!(never.first_test_success, None);
        assert_eq!(never.episodes_to_first_success(), 6.0);
    }

    #[test]
    fn the_table_marks_a_clear_gap_and_counts_runs_that_never_stood() {
        let group = |init: &str, firsts: &[Option<usize>], rates: &[f64]| Group {
            init: init.into(),
            runs: firsts
                .iter()
                .zip(rates)
                .enumerate()
                .map(|(s, (&f, &rate))| RunMeasures {
                    success_rate: Some(rate),
                    ..RunMeasures::from_curve(s as u64, &curve(f, &[100.0; 50]), 50)
                })
                .collect(),
        };
        let groups = [
            group("ksi", &[Some(10), Some(12), Some(11)], &[1.0, 0.9, 0.95]),
            group("rsi", &[Some(40), None, Some(45)], &[0.2, 0.1, 0.3]),
        ];
        let md = comparison_markdown(&groups, 50);
        assert!(md.contains("| measure | ksi (3 seeds) | rsi (3 seeds) | p, rsi vs ksi |"));
        assert!(md.contains("| episodes to the first successful test rollout | 11 +/- 1 |"));
        // rsi: 40, 51 (never, counted at 50 + 1), 45.
        assert!(md.contains("45 +/- 6 |"), "{md}");
        assert!(
            md.contains("| IV.E success rate (best/ policy) | 95.0 +/- 5.0 | 20.0 +/- 10.0 | **")
        );
        assert!(md.contains("1 of rsi's 3 seeds"));
        assert!(!md.contains("on all feet"), "no stance rates given: {md}");
        // A run without an evaluation is counted out of its seeds; one value has no spread.
        let mut partial = groups;
        partial[1].runs[2].success_rate = None;
        partial[1].runs[1].success_rate = None;
        let md = comparison_markdown(&partial, 50);
        assert!(md.contains("| 20.0 (1 of 3) | - |"), "{md}");
    }

    #[test]
    fn the_stance_rows_read_their_own_rates() {
        let run = |seed: u64, feet: f64, inside: f64| RunMeasures {
            success_rate: Some(1.0),
            on_all_feet_rate: Some(feet),
            on_all_feet_within_limits_rate: Some(inside),
            ..RunMeasures::from_curve(seed, &curve(Some(3), &[100.0; 10]), 10)
        };
        let groups = [Group {
            init: "ksi".into(),
            runs: vec![run(0, 0.8, 0.2), run(1, 0.6, 0.4)],
        }];
        let md = comparison_markdown(&groups, 10);
        assert!(
            md.contains("| on all feet (stance test) | 70.0 +/- 14.1 |"),
            "{md}"
        );
        assert!(
            md.contains("| on all feet, inside the velocity limits | 30.0 +/- 14.1 |"),
            "{md}"
        );
    }
}
