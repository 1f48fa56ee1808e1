//! The learner's outer loop: episodes until a budget or a stop, the task's measure of each
//! episode's policy, `policy/` and `best/` folders, and resumable checkpoints on a cadence.
//! What a run measures and writes of its curve is the task's: the [`RunHooks`] it implements.
//!
//! An episode's measure (the task's test and validation rollouts) runs on a thread of its own
//! while the learner trains the next episode, on the core the collector leaves idle between its
//! rounds. It measures a copy of the policy taken when its episode ended, with the best score
//! judged before it, so every measure, curve row and `best/` is the one a measure-then-train
//! loop gives. Before a checkpoint, at the end and at a stop the measure runs on this thread
//! instead, so a checkpoint never leaves a measure half done.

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
    /// The run has reached what it was run for (e.g. a first stand): stop (the episode
    /// trained beside its measure, if any, is measured and kept too).
    pub stop: bool,
}

/// A measure of one policy, made on another thread while the learner trains on.
pub type Measurement<M> = Box<dyn FnOnce() -> M + Send>;

/// The task's part of a run.
pub trait RunHooks<E: Env> {
    /// What `best/` is ranked by.
    type Score: PartialOrd + Copy;
    /// What a measure of a policy gives.
    type Measured: Send + 'static;
    /// Before each training episode (e.g. a curriculum's level for it). The episodes before
    /// it have been through [`Self::trained`]; the last of them may not be judged yet.
    fn before_episode(&mut self, _learner: &mut Learner<E>, _episode: usize) {}
    /// Records what training gave in an episode (e.g. its curve row, short of its measure).
    fn trained(&mut self, learner: &Learner<E>, trained: Trained);
    /// A measure of the learner's policy as it is now (a copy: it may run while the learner
    /// trains on), given `best/`'s score so far.
    fn measure(
        &mut self,
        learner: &Learner<E>,
        best: Option<Self::Score>,
    ) -> Measurement<Self::Measured>;
    /// Completes the record of the last trained episode with its measure, known at
    /// `wall_seconds` of the run, and judges it.
    fn judge(
        &mut self,
        measured: Self::Measured,
        wall_seconds: f64,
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
    // One thread for the measures beside training: their rollouts then never queue ahead of
    // the collector's in the shared pool.
    let beside = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .thread_name(|_| "getup-measure".into())
        .build()
        .map_err(|e| format!("the measuring thread: {e}"))?;
    // Judges episode `episode`'s measure; `policy/` holds that episode's policy.
    let judge = |hooks: &mut H,
                 best: &mut Option<H::Score>,
                 measured: H::Measured,
                 episode: usize|
     -> Result<bool, String> {
        let verdict = hooks.judge(measured, wall(&clock))?;
        if let Some(score) = verdict.score
            && best.is_none_or(|b| score > b)
        {
            *best = Some(score);
            let policy = plan.out.join("policy");
            write_atomically(&plan.out.join("best"), |d| copy_folder(&policy, d))
                .map_err(|e| e.to_string())?;
            hooks.say(&format!("best/ is now episode {episode}'s policy"));
        }
        Ok(verdict.stop)
    };
    let mut pending: Option<Measurement<H::Measured>> = None;
    let mut interrupted = false;
    let mut stopping = false;
    loop {
        let spent = match plan.budget {
            Budget::Episodes(n) => episodes >= n,
            Budget::Minutes(m) => clock.elapsed().as_secs_f64() >= m * 60.0,
        };
        if spent || stopping {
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
        let (stats, measured) = match pending.take() {
            Some(job) => std::thread::scope(|scope| {
                let pool = &beside;
                let measuring = scope.spawn(move || pool.install(job));
                let stats = learner.run(plan.samples_per_episode);
                (stats, Some(measuring.join().expect("measuring thread")))
            }),
            None => (learner.run(plan.samples_per_episode), None),
        };
        if let Some(fault) = learner.sac.fault() {
            return Err(format!(
                "episode {}: training stopped, {fault}; nothing of this episode was written \
                 ({} holds the last good checkpoint)",
                episodes + 1,
                checkpoint.display()
            ));
        }
        if let Some(m) = measured {
            stopping |= judge(hooks, &mut best, m, episodes)?;
        }
        episodes += 1;
        let done_here = (episodes - start.episodes_done) as f64;
        let seconds_left = match plan.budget {
            Budget::Minutes(m) => m * 60.0 - clock.elapsed().as_secs_f64(),
            Budget::Episodes(n) => {
                clock.elapsed().as_secs_f64() / done_here * n.saturating_sub(episodes) as f64
            }
        };
        hooks.trained(
            learner,
            Trained {
                episode: episodes,
                stats,
                wall_seconds: wall(&clock),
                seconds_left: seconds_left.max(0.0),
            },
        );
        let meta = learner.policy_meta(plan.header.clone());
        write_atomically(&plan.out.join("policy"), |d| {
            save_policy(d, &learner.sac, &meta)?;
            hooks
                .add_to_policy(d)
                .map_err(|message| crate::CheckpointError::Io {
                    path: d.to_path_buf(),
                    message,
                })
        })
        .map_err(|e| e.to_string())?;
        let job = hooks.measure(learner, best);
        let checkpoint_due = episodes % plan.checkpoint_every.max(1) == 0 || episodes == 1;
        let last = stopping || matches!(plan.budget, Budget::Episodes(n) if episodes >= n);
        if checkpoint_due || last {
            stopping |= judge(hooks, &mut best, job(), episodes)?;
            if checkpoint_due {
                save_checkpoint(learner, hooks, episodes, wall(&clock))?;
                saved_at = Some(episodes);
            }
        } else {
            pending = Some(job);
        }
    }
    if let Some(job) = pending.take() {
        judge(hooks, &mut best, job(), episodes)?;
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

/// Copies the folder `from` (files and folders in it, recursively) into the empty folder `to`.
fn copy_folder(from: &Path, to: &Path) -> Result<(), crate::CheckpointError> {
    let io = |path: &Path, e: std::io::Error| crate::CheckpointError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(to).map_err(|e| io(to, e))?;
    for entry in std::fs::read_dir(from).map_err(|e| io(from, e))? {
        let entry = entry.map_err(|e| io(from, e))?;
        let (src, dst) = (entry.path(), to.join(entry.file_name()));
        if entry.file_type().map_err(|e| io(&src, e))?.is_dir() {
            copy_folder(&src, &dst)?;
        } else {
            std::fs::copy(&src, &dst).map_err(|e| io(&src, e))?;
        }
    }
    Ok(())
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
        /// Episodes recorded as trained, and judged.
        trained: Vec<usize>,
        seen: Vec<usize>,
        /// The policy each measure was given.
        params: Vec<Vec<f32>>,
    }

    impl RunHooks<PointMass> for Scripted {
        type Score = f64;
        type Measured = usize;
        fn trained(&mut self, _learner: &Learner<PointMass>, trained: Trained) {
            self.trained.push(trained.episode);
        }
        fn measure(
            &mut self,
            learner: &Learner<PointMass>,
            _best: Option<f64>,
        ) -> Measurement<usize> {
            // A measure sees the policy as it was when taken, whatever trains beside it.
            let episode = *self.trained.last().unwrap();
            self.params.push(learner.sac.deployed_params().to_vec());
            Box::new(move || {
                std::thread::sleep(std::time::Duration::from_millis(5));
                episode
            })
        }
        fn judge(&mut self, episode: usize, _wall: f64) -> Result<Verdict<f64>, String> {
            // Judged in order, each before the next episode is recorded.
            assert_eq!(Some(&episode), self.trained.last());
            self.seen.push(episode);
            Ok(Verdict {
                score: self.scores[episode - 1],
                stop: episode == self.stop_at,
            })
        }
        fn add_to_policy(&self, dir: &Path) -> Result<(), String> {
            let n = self.trained.last().copied().unwrap_or(0);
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
            trained: Vec::new(),
            seen: Vec::new(),
            params: Vec::new(),
        };
        let mut l = learner();
        let stop = AtomicBool::new(false);
        let end = run(&mut l, &plan, RunStart::default(), &mut hooks, &stop).unwrap();
        // Episode 5 said stop while episode 6 trained beside its measure: 6 is measured and
        // kept too.
        assert_eq!((end.episodes, end.interrupted), (6, false));
        assert_eq!(hooks.seen, [1, 2, 3, 4, 5, 6]);
        // Episode 3 scored 3; episode 5's equal score does not replace it.
        assert_eq!(read(&out.join("best")), "3");
        assert_eq!(read(&out.join("policy")), "6");
        // The end wrote a checkpoint of episode 6.
        let (_, extra) = learner().resume(&out.join("checkpoint")).unwrap();
        assert_eq!(extra["episode"], 6);
        assert_eq!(extra["task_state"], 6);

        // Resumed with a budget of 7 episodes and best/ at 3: episode 7 (4) is.
        let mut l = learner();
        l.resume(&out.join("checkpoint")).unwrap();
        let resumed = RunStart {
            episodes_done: 6,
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

    #[test]
    fn measures_beside_training_are_the_measures_of_a_measure_then_train_loop() {
        let run_with = |checkpoint_every: usize| {
            let out = std::env::temp_dir().join(format!(
                "getup-runner-beside-{checkpoint_every}-{}",
                std::process::id()
            ));
            std::fs::remove_dir_all(&out).ok();
            std::fs::create_dir_all(&out).unwrap();
            let plan = RunPlan {
                samples_per_episode: 16,
                checkpoint_every,
                budget: Budget::Episodes(8),
                out: out.clone(),
                header: serde_json::json!({"task": "reach"}),
            };
            let mut hooks = Scripted {
                scores: (1..=8).map(|e| Some((e % 3) as f64)).collect(),
                stop_at: 0,
                trained: Vec::new(),
                seen: Vec::new(),
                params: Vec::new(),
            };
            let mut l = learner();
            let never = AtomicBool::new(false);
            run(&mut l, &plan, RunStart::default(), &mut hooks, &never).unwrap();
            let best = read(&out.join("best"));
            std::fs::remove_dir_all(&out).ok();
            (
                hooks.seen,
                hooks.params,
                best,
                l.sac.deployed_params().to_vec(),
            )
        };
        // A checkpoint after every episode measures each on the runner's thread; one every
        // 100 episodes measures episodes 2..7 beside the training of the next.
        let (every, beside) = (run_with(1), run_with(100));
        assert_eq!(every.0, (1..=8).collect::<Vec<_>>());
        assert_eq!(every, beside);
        // The measures saw eight different policies (learning went on between them).
        assert!(every.1.windows(2).all(|w| w[0] != w[1]));
        // best/: the first episode scoring 2 (episode 2).
        assert_eq!(every.2, "2");
    }
}
