//! The fall-recovery task's part of `getup train`'s loop: the assist level before each episode,
//! the validation after it, the curve row, its line on the terminal and its pictures.

use crate::run_config::{TrainConfig, write_file_atomically};
use crate::run_plots::{plot_curve, plot_postures};
use crate::train::StopWhen;
use getup_rl::runner::Measurement;
use getup_rl::{Learner, RunHooks, Trained, Verdict};
use getup_task::FallRecovery;
use getup_task::curve::{CurveRow, curve_csv, fixed_falls_share, score};
use getup_task::validation::{Measured, Validation};
use indicatif::ProgressBar;
use std::path::Path;

/// best/'s rank of a curve row (None: never best, e.g. trained with the assist on).
pub type Score = (f64, f64, f64);

pub fn best_score(row: &CurveRow) -> Option<Score> {
    let s = score(row);
    s.0.is_finite().then_some(s)
}

pub struct FallRecoveryRun<'a> {
    pub cfg: &'a TrainConfig,
    pub robot: &'a getup_sim::Robot,
    pub out: &'a Path,
    /// The validation's environments; away with a measure while it runs.
    pub validation: Option<Validation>,
    /// The curve so far (the whole run's, across resumes).
    pub rows: Vec<CurveRow>,
    pub stop_when: StopWhen,
    /// The assist's level for the episode in progress (None: no assist).
    pub assist: Option<f64>,
    /// Whether the training environments are in the stance stage (`[task.stance_stage]`).
    pub in_stance_stage: bool,
    pub bar: ProgressBar,
    /// The bar draws only on a terminal: a run's log (nohup, CI) gets a line per episode.
    pub bar_visible: bool,
    /// What the budget had left when the last episode was trained (for its line).
    pub seconds_left: f64,
}

impl RunHooks<FallRecovery> for FallRecoveryRun<'_> {
    type Score = Score;
    type Measured = (Validation, Measured);

    fn before_episode(&mut self, learner: &mut Learner<FallRecovery>, _episode: usize) {
        self.assist = self.assist_level();
        if let Some(level) = self.assist {
            for e in learner.envs_mut().envs_mut() {
                e.set_assist_level(level);
            }
        }
        // The validation's environments keep the first stage's rewards: the curve's test
        // return stays comparable across the switch.
        if !self.in_stance_stage && self.cfg.task.stance_stage.begun(&self.rows) {
            self.in_stance_stage = true;
            for e in learner.envs_mut().envs_mut() {
                e.enter_stance_stage();
            }
            let since = self
                .rows
                .iter()
                .find(|r| r.stance_stage == Some(true))
                .map_or(self.rows.len() + 1, |r| r.episode);
            self.say(&format!(
                "the stance stage from episode {since}: success_bonus {}, success_bonus_test {:?}, stance_reward {}",
                self.cfg.task.stance_stage.success_bonus,
                self.cfg.task.stance_stage.success_bonus_test,
                self.cfg.task.stance_stage.stance_reward
            ));
        }
    }

    fn trained(&mut self, learner: &Learner<FallRecovery>, trained: Trained) {
        let row = self.row(learner, &trained);
        self.seconds_left = trained.seconds_left;
        self.rows.push(row);
    }

    fn measure(
        &mut self,
        learner: &Learner<FallRecovery>,
        best: Option<Score>,
    ) -> Measurement<(Validation, Measured)> {
        let mut validation = self
            .validation
            .take()
            .expect("the validation is back before the next measure");
        let sampler = learner.sac.deployed_sampler();
        let normalizer = learner.normalizer.clone();
        let goal = self.stop_when.success;
        Box::new(move || {
            let policy = || {
                let (mut actor, normalizer) = (sampler.clone(), &normalizer);
                let mut x = Vec::new();
                move |obs: &[f32]| {
                    x.clear();
                    x.extend_from_slice(obs);
                    normalizer.apply(&mut x);
                    actor.act(&x, 1, true)
                }
            };
            let measured = validation.measure(policy, best.map(|b| b.0), goal);
            (validation, measured)
        })
    }

    fn judge(
        &mut self,
        (validation, m): (Validation, Measured),
        wall_seconds: f64,
    ) -> Result<Verdict<Score>, String> {
        self.validation = Some(validation);
        let postures = self
            .validation
            .as_ref()
            .map_or(0, |v| v.posture_names().len());
        let row = self.rows.last_mut().expect("judged after it was trained");
        row.wall_seconds = wall_seconds;
        row.test_return = m.test_return;
        row.test_success = m.test_success;
        row.validation_success = m.falls;
        row.posture_success = m.postures;
        row.stood_from = (postures > 0).then(|| m.stood_from.join(" "));
        row.confirmed_success = m.confirmed;
        row.falls_on_all_feet = m.falls_on_all_feet;
        row.falls_within_limits = m.falls_within_limits;
        let row = row.clone();
        let message = message(&row, postures, self.seconds_left);
        if !self.bar_visible {
            let minutes = row.wall_seconds / 60.0;
            eprintln!("{minutes:.1} min, episode {}: {message}", row.episode);
        }
        self.bar.set_message(message);
        let stop = (self.stop_when.stands && row.test_success)
            || self.stop_when.success.is_some_and(|goal| {
                fixed_falls_share(&row, self.cfg.validation_confirm_falls)
                    .is_some_and(|s| s >= goal)
            });
        let score = best_score(&row);
        self.bar.set_position(self.rows.len() as u64);
        self.record().map_err(|e| format!("{e:#}"))?;
        Ok(Verdict { score, stop })
    }

    fn add_to_policy(&self, dir: &Path) -> Result<(), String> {
        // The robot goes with every policy (see `policy_robot`).
        getup_task::policy_robot::copy_robot(&self.robot.spec_path, dir)
    }

    fn checkpoint_state(&self, learner: &Learner<FallRecovery>) -> serde_json::Value {
        // The failed-from starts each training environment keeps, so `--resume` replays them.
        let kept: Vec<Vec<getup_task::KeptStart>> = learner
            .envs()
            .envs()
            .iter()
            .map(FallRecovery::kept_starts)
            .collect();
        serde_json::json!({ "failed_starts": kept })
    }

    fn say(&self, line: &str) {
        if self.bar_visible {
            self.bar.println(line);
        } else {
            eprintln!("{line}");
        }
    }
}

impl FallRecoveryRun<'_> {
    /// The assist's level for the next episode, from the curve so a resume continues it
    /// (None: no assist).
    fn assist_level(&self) -> Option<f64> {
        let assist = &self.cfg.task.assist;
        assist.is_on().then(|| {
            let history: Vec<(f64, f64)> = self
                .rows
                .iter()
                .filter_map(|r| r.assist.map(|a| (a, r.train_success)))
                .collect();
            assist.next_level(&history)
        })
    }

    /// An episode's row from its training; the measure's columns are filled by `judge`.
    fn row(&self, learner: &Learner<FallRecovery>, trained: &Trained) -> CurveRow {
        let stats = &trained.stats;
        let n = stats.episode_returns.len().max(1) as f64;
        let u = stats.last_update.unwrap_or_default();
        CurveRow {
            episode: trained.episode,
            transitions: learner.transitions,
            updates: learner.sac.updates,
            wall_seconds: trained.wall_seconds,
            train_return: stats.episode_returns.iter().sum::<f64>() / n,
            train_success: stats.episode_successes.iter().filter(|s| **s).count() as f64 / n,
            test_return: f64::NAN,
            test_success: false,
            validation_success: None,
            posture_success: None,
            stood_from: None,
            confirmed_success: None,
            falls_on_all_feet: None,
            falls_within_limits: None,
            unstable_episodes: Some(stats.unstable),
            assist: self.assist,
            stance_stage: self
                .cfg
                .task
                .stance_stage
                .is_on()
                .then_some(self.in_stance_stage),
            kept_failed_starts: (self.cfg.task.failed_start_replay > 0.0).then(|| {
                let envs = learner.envs().envs();
                envs.iter().map(FallRecovery::failed_starts_kept).sum()
            }),
            alpha: learner.sac.alpha(),
            critic_loss: u.critic_loss,
            entropy: u.entropy,
            reward_terms: stats
                .metric_means()
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
        }
    }

    /// The curve and its pictures, rewritten after every episode.
    fn record(&self) -> anyhow::Result<()> {
        let csv = curve_csv(&self.rows).map_err(anyhow::Error::msg)?;
        write_file_atomically(&self.out.join("curve.csv"), &csv)?;
        plot_curve(&self.out.join("curve.png"), &self.cfg.robot, &self.rows)?;
        let postures = self
            .validation
            .as_ref()
            .map_or(&[][..], |v| v.posture_names());
        if !postures.is_empty() {
            plot_postures(
                &self.out.join("stood-from.png"),
                &self.cfg.robot,
                &self.rows,
                postures,
            )?;
        }
        Ok(())
    }
}

/// An episode's line: samples, updates, the test rollout, the validation, the training
/// rollouts, the replay's kept starts, the assist and what is left of the budget.
fn message(row: &CurveRow, postures: usize, seconds_left: f64) -> String {
    let falls = match (row.validation_success, row.confirmed_success) {
        (Some(v), Some(c)) => format!(" falls {:.0}% (confirmed {:.0}%)", 100.0 * v, 100.0 * c),
        (Some(v), None) => format!(" falls {:.0}%", 100.0 * v),
        _ => String::new(),
    };
    let on_feet = row
        .falls_on_all_feet
        .map_or(String::new(), |f| format!(" on all feet {:.0}%", 100.0 * f));
    let within = row.falls_within_limits.map_or(String::new(), |f| {
        format!(" within limits {:.0}%", 100.0 * f)
    });
    let stood = row
        .stood_from
        .as_deref()
        .map_or(0, |s| s.split_whitespace().count());
    let postures = if postures == 0 {
        String::new()
    } else {
        format!(" postures {stood}/{postures}")
    };
    format!(
        "samples {} updates {} test {:.1}{}{falls}{on_feet}{within}{postures} train {:.1} ({:.0}% ok){}{} alpha {:.3}, {:.0} min left",
        row.transitions,
        row.updates,
        row.test_return,
        if row.test_success { " STANDS" } else { "" },
        row.train_return,
        100.0 * row.train_success,
        row.kept_failed_starts
            .map_or(String::new(), |k| format!(" kept {k}")),
        row.assist
            .map_or(String::new(), |a| format!(" assist {:.0}%", 100.0 * a)),
        row.alpha,
        seconds_left / 60.0
    )
}
