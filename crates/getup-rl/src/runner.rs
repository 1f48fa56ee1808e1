//! The learner's outer loop: episodes until a budget or a stop, the task's measure of each
//! episode's policy, `policy/` and `best/` folders, and resumable checkpoints on a cadence.
//! What a run measures and writes of its curve is the task's: the [`RunHooks`] it implements.

use crate::checkpoint::{save_policy, write_atomically};
use crate::env::Env;
use crate::learner::{CollectStats, Learner};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// How long a run trains in this call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    /// Until the run has this many episodes (counting those before a resume).
    Episodes(usize),
    /// For this many minutes of this call's wall-clock.
    Minutes(f64),
}

/// The runner's settings.
#[derive(Debug, Clone)]
pub struct RunPlan {
    /// Transitions collected per training episode.
    pub samples_per_episode: usize,
    /// A checkpoint every this many episodes (and after the first, so a run killed early is
    /// resumable, and at the end).
    pub checkpoint_every: usize,
    pub budget: Budget,
    /// The run's folder: `checkpoint/`, `policy/` and `best/` go there.
    pub out: PathBuf,
    /// The task header saved with every policy and checkpoint.
    pub header: serde_json::Value,
}

/// Where a run stands when this call begins (all zero for a new run).
#[derive(Debug, Clone, Copy, Default)]
pub struct RunStart<S> {
    pub episodes_done: usize,
    /// Wall-clock seconds of the earlier calls.
    pub wall_offset: f64,
    /// The score of the run's `best/` so far.
    pub best: Option<S>,
}

/// One training episode, done.
#[derive(Debug)]
pub struct Trained {
    /// Its number, from 1 over the whole run.
    pub episode: usize,
    pub stats: CollectStats,
    /// Wall-clock seconds of the whole run so far.
    pub wall_seconds: f64,
    /// What is left of this call's budget at this call's pace, in seconds.
    pub seconds_left: f64,
}

/// What the runner does after an episode, as the task judged it.
#[derive(Debug, Clone, Copy)]
pub struct Verdict<S> {
    /// The episode's policy's score: `best/` keeps the highest (None: never best).
    pub score: Option<S>,
    /// The run has reached what it was run for (e.g. a first stand): stop after this episode.
    pub stop: bool,
}

/// The task's part of a run.
pub trait RunHooks<E: Env> {
    /// What `best/` is ranked by.
    type Score: PartialOrd + Copy;
    /// Before each training episode (e.g. a curriculum's level for it).
    fn before_episode(&mut self, _learner: &mut Learner<E>, _episode: usize) {}
    /// Measures the episode's policy (test rollouts), records it (the curve) and judges it.
    fn after_episode(
        &mut self,
        learner: &mut Learner<E>,
        trained: Trained,
        best: Option<Self::Score>,
    ) -> Result<Verdict<Self::Score>, String>;
    /// Adds the task's own files to a policy folder `dir` the runner has just written (the
    /// learner's actor and the run's header); nothing by default.
    fn add_to_policy(&self, _dir: &Path) -> Result<(), String> {
        Ok(())
    }
    /// The task's own state to keep in each checkpoint beside the run's counters.
    fn checkpoint_state(&self, _learner: &Learner<E>) -> serde_json::Value {
        serde_json::Value::Null
    }
    /// A line for the user (the episode of a new `best/`, a stop).
    fn say(&self, line: &str) {
        eprintln!("{line}");
    }
}

/// How a call of [`run`] ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunEnd {
    /// Episodes of the whole run.
    pub episodes: usize,
    /// Wall-clock seconds of the whole run.
    pub wall_seconds: f64,
    /// `stop` was raised (a signal): the run stopped early, its checkpoint written.
    pub interrupted: bool,
}

/// The checkpoint's own counters (`extra` of [`Learner::save`]): the episode and wall-clock of
/// the run, and the task's state under `task_state`.
pub fn checkpoint_extra(
    episode: usize,
    wall: f64,
    task_state: serde_json::Value,
) -> serde_json::Value {
    serde_json::json!({ "episode": episode, "wall_seconds": wall, "task_state": task_state })
}

/// Trains `learner` episode by episode until the budget is spent, `hooks` says stop, or `stop`
/// is raised (checked between episodes). After each episode the learner's policy is written to
/// `policy/`, and to `best/` when its score beats the best so far; a checkpoint is written
/// every `checkpoint_every` episodes, after the first and at the end. A numerical fault of the
/// learner ends the run with an error, writing nothing of that episode.
pub fn run<E: Env, H: RunHooks<E>>(
    learner: &mut Learner<E>,
    plan: &RunPlan,
    start: RunStart<H::Score>,
    hooks: &mut H,
    stop: &AtomicBool,
) -> Result<RunEnd, String> {
    let clock = Instant::now();
    let wall = |c: &Instant| start.wall_offset + c.elapsed().as_secs_f64();
    let checkpoint = plan.out.join("checkpoint");
    let mut episodes = start.episodes_done;
    let mut best = start.best;
    let mut saved_at = (start.episodes_done > 0).then_some(start.episodes_done);
    let save_checkpoint = |learner: &Learner<E>, hooks: &H, episodes: usize, wall: f64| {
        let extra = checkpoint_extra(episodes, wall, hooks.checkpoint_state(learner));
        learner
            .save(&checkpoint, plan.header.clone(), extra)
            .map_err(|e| e.to_string())
    };
    let mut interrupted = false;
    loop {
        let spent = match plan.budget {
            Budget::Episodes(n) => episodes >= n,
            Budget::Minutes(m) => clock.elapsed().as_secs_f64() >= m * 60.0,
        };
        if spent {
            break;
        }
        if stop.load(Ordering::SeqCst) {
            hooks.say(&format!(
                "stopping after episode {episodes} (signal): writing the checkpoint"
            ));
            interrupted = true;
            break;
        }
        hooks.before_episode(learner, episodes + 1);
        let stats = learner.run(plan.samples_per_episode);
        if let Some(fault) = learner.sac.fault() {
            return Err(format!(
                "episode {}: training stopped, {fault}; nothing of this episode was written \
                 ({} holds the last good checkpoint)",
                episodes + 1,
                checkpoint.display()
            ));
        }
        episodes += 1;
        let done_here = (episodes - start.episodes_done) as f64;
        let seconds_left = match plan.budget {
            Budget::Minutes(m) => m * 60.0 - clock.elapsed().as_secs_f64(),
            Budget::Episodes(n) => {
                clock.elapsed().as_secs_f64() / done_here * n.saturating_sub(episodes) as f64
            }
        };
        let trained = Trained {
            episode: episodes,
            stats,
            wall_seconds: wall(&clock),
            seconds_left: seconds_left.max(0.0),
        };
        let verdict = hooks.after_episode(learner, trained, best)?;
        let meta = learner.policy_meta(plan.header.clone());
        let save = |d: &Path| {
            save_policy(d, &learner.sac, &meta)?;
            hooks
                .add_to_policy(d)
                .map_err(|message| crate::CheckpointError::Io {
                    path: d.to_path_buf(),
                    message,
                })
        };
        write_atomically(&plan.out.join("policy"), save).map_err(|e| e.to_string())?;
        if let Some(score) = verdict.score
            && best.is_none_or(|b| score > b)
        {
            best = Some(score);
            write_atomically(&plan.out.join("best"), save).map_err(|e| e.to_string())?;
            hooks.say(&format!("best/ is now episode {episodes}'s policy"));
        }
        if episodes % plan.checkpoint_every.max(1) == 0 || episodes == 1 {
            save_checkpoint(learner, hooks, episodes, wall(&clock))?;
            saved_at = Some(episodes);
        }
        if verdict.stop {
            break;
        }
    }
    if saved_at != Some(episodes) {
        save_checkpoint(learner, hooks, episodes, wall(&clock))?;
    }
    Ok(RunEnd {
        episodes,
        wall_seconds: wall(&clock),
        interrupted,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::toy::PointMass;
    use crate::{LearnerConfig, SacConfig};

    /// Scores each episode by the number given for it; stops at `stop_at`.
    struct Scripted {
        scores: Vec<Option<f64>>,
        stop_at: usize,
        seen: Vec<usize>,
    }

    impl RunHooks<PointMass> for Scripted {
        type Score = f64;
        fn after_episode(
            &mut self,
            _learner: &mut Learner<PointMass>,
            trained: Trained,
            _best: Option<f64>,
        ) -> Result<Verdict<f64>, String> {
            self.seen.push(trained.episode);
            Ok(Verdict {
                score: self.scores[trained.episode - 1],
                stop: trained.episode == self.stop_at,
            })
        }
        fn add_to_policy(&self, dir: &Path) -> Result<(), String> {
            let n = self.seen.last().copied().unwrap_or(0);
            std::fs::write(dir.join("episode"), n.to_string()).map_err(|e| e.to_string())
        }
        fn checkpoint_state(&self, _learner: &Learner<PointMass>) -> serde_json::Value {
            serde_json::json!(self.seen.len())
        }
        fn say(&self, _line: &str) {}
    }

    fn learner() -> Learner<PointMass> {
        let cfg = LearnerConfig {
            num_envs: 2,
            warmup_steps: 16,
            round_steps: 4,
            ..Default::default()
        };
        let sac = SacConfig {
            hidden: vec![8],
            batch_size: 8,
            ..Default::default()
        };
        Learner::new(cfg, sac, vec![PointMass::new(), PointMass::new()])
    }

    fn read(dir: &Path) -> String {
        std::fs::read_to_string(dir.join("episode")).unwrap()
    }

    #[test]
    fn best_keeps_the_highest_score_and_the_run_stops_where_told() {
        let out = std::env::temp_dir().join(format!("getup-runner-{}", std::process::id()));
        std::fs::remove_dir_all(&out).ok();
        std::fs::create_dir_all(&out).unwrap();
        let plan = RunPlan {
            samples_per_episode: 16,
            checkpoint_every: 2,
            budget: Budget::Episodes(10),
            out: out.clone(),
            header: serde_json::json!({"task": "reach"}),
        };
        let mut hooks = Scripted {
            scores: vec![Some(1.0), None, Some(3.0), Some(2.0), Some(3.0), Some(0.5)],
            stop_at: 5,
            seen: Vec::new(),
        };
        let mut l = learner();
        let stop = AtomicBool::new(false);
        let end = run(&mut l, &plan, RunStart::default(), &mut hooks, &stop).unwrap();
        assert_eq!((end.episodes, end.interrupted), (5, false));
        assert_eq!(hooks.seen, [1, 2, 3, 4, 5]);
        // Episode 3 scored 3; episode 5's equal score does not replace it.
        assert_eq!(read(&out.join("best")), "3");
        assert_eq!(read(&out.join("policy")), "5");
        // Stopped at 5, between cadence points: the end wrote a checkpoint of episode 5.
        let (_, extra) = learner().resume(&out.join("checkpoint")).unwrap();
        assert_eq!(extra["episode"], 5);
        assert_eq!(extra["task_state"], 5);

        // Resumed with a budget of 7 episodes and best/ at 3: episode 6 (0.5) is not best.
        let mut l = learner();
        l.resume(&out.join("checkpoint")).unwrap();
        let resumed = RunStart {
            episodes_done: 5,
            wall_offset: 1.0,
            best: Some(3.0),
        };
        hooks.stop_at = 0;
        hooks.scores.extend([Some(4.0)]);
        let plan = RunPlan {
            budget: Budget::Episodes(7),
            ..plan
        };
        let end = run(&mut l, &plan, resumed, &mut hooks, &stop).unwrap();
        assert_eq!(end.episodes, 7);
        assert!(end.wall_seconds >= 1.0);
        assert_eq!(read(&out.join("best")), "7");

        // A raised stop ends the run before another episode, with a checkpoint.
        stop.store(true, Ordering::SeqCst);
        let plan = RunPlan {
            budget: Budget::Episodes(9),
            ..plan
        };
        let start = RunStart {
            episodes_done: 7,
            wall_offset: 0.0,
            best: Some(4.0),
        };
        let end = run(&mut l, &plan, start, &mut hooks, &stop).unwrap();
        assert_eq!((end.episodes, end.interrupted), (7, true));
        assert_eq!(hooks.seen.len(), 7);
        std::fs::remove_dir_all(&out).ok();
    }
}
