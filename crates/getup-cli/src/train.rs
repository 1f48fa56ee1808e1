//! `getup train`: SAC on the fall-recovery task with a deterministic test rollout after every
//! training episode, a learning curve (CSV + PNG), and resumable atomic checkpoints. The loop is
//! `getup_rl::runner`'s; this file sets a run up (new, resumed, changed) and reports it.

use crate::load_robot;
use crate::run_config::{
    TrainConfig, changed_config, config_changes, read_run_config, same_task, task_header,
    write_file_atomically,
};
use crate::run_folder;
use crate::signals::{STOP, STOP_SIGNAL, Stopped, stop_on_signals};
use crate::train_report::{FallRecoveryRun, best_score};
use anyhow::{Context, Result, bail};
use getup_rl::{Budget, Learner, RunPlan, RunStart};
use getup_task::FallRecovery;
use getup_task::curve::{CurveRow, fixed_falls_share, read_curve};
use getup_task::validation::{Validation, ValidationPlan};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;

/// The policy folder a run starts from, as an absolute path (config.toml is read again from
/// other folders: a restart, a Slurm node): `path` itself, or the `best/` or `policy/` of a run.
fn warm_start_policy(path: &Path, out: &Path, restart: bool) -> Result<std::path::PathBuf> {
    let dir = crate::eval::policy_dir(path);
    if !dir.join(getup_rl::checkpoint::META_FILE).is_file() {
        bail!(
            "[warm_start] policy {}: no policy there (a policy/ or best/ folder, or a run folder \
             holding one)",
            path.display()
        );
    }
    let dir = dir
        .canonicalize()
        .with_context(|| format!("[warm_start] policy {}", dir.display()))?;
    if restart && out.canonicalize().is_ok_and(|out| dir.starts_with(out)) {
        bail!(
            "--restart would delete {}, the policy the run is to start from: copy it out of {} first",
            dir.display(),
            out.display()
        );
    }
    Ok(dir)
}

/// Starts a new run's actor and normaliser from the policy of `warm` (`new`), saying what it
/// is, and holds and anchors the actor as `warm` says (a resumed run too). A policy that did
/// not observe its PD targets goes on in a run that does (B1 stood on all feet once it saw
/// them, docs/stance.md session 29): they are appended, read with weight 0 at first.
fn warm_start(
    learner: &mut Learner<FallRecovery>,
    warm: &crate::run_config::WarmStart,
    cfg: &TrainConfig,
    robot: &getup_sim::Robot,
    new: bool,
) -> Result<()> {
    let now = crate::run_config::actor_checksum(&warm.policy)?;
    if let Some(then) = warm.actor_checksum.as_ref().filter(|then| **then != now) {
        bail!(
            "[warm_start] policy {}: its actor has changed since the run started (checksum {then}, \
             now {now}); the run reads its anchor from it: restore that policy, or start a new run",
            warm.policy.display()
        );
    }
    let saved = getup_rl::checkpoint::read_meta(&warm.policy).map_err(anyhow::Error::msg)?;
    let observed_targets = saved.task["task"]["observe_pd_targets"]
        .as_bool()
        .unwrap_or(false);
    let layout = getup_task::ObsLayout::of(robot, &cfg.task);
    let appended =
        (cfg.task.observe_pd_targets && !observed_targets).then(|| getup_rl::AppendedInputs {
            like: (layout.joint_positions..layout.joint_positions + robot.dof()).collect(),
        });
    if observed_targets && !cfg.task.observe_pd_targets {
        bail!(
            "[warm_start] policy {} observed its PD targets: the run must too ([task] \
             observe_pd_targets = true)",
            warm.policy.display()
        );
    }
    let (actor, normalizer, meta) = learner
        .policy_actor(&warm.policy, appended.as_ref())
        .map_err(anyhow::Error::msg)?;
    // Counted in the learner's updates, which a checkpoint keeps: a resume holds it as long.
    learner.sac.hold_actor_until(warm.critic_updates);
    learner
        .anchor_to(actor.clone(), normalizer.clone(), warm.anchor)
        .map_err(anyhow::Error::msg)?;
    learner.sac.fade_anchor(
        warm.critic_updates,
        warm.anchor_fade_updates,
        warm.anchor_floor,
    );
    if !new {
        return Ok(());
    }
    learner.sac.set_actor(actor).map_err(anyhow::Error::msg)?;
    learner.normalizer = normalizer;
    let trained_on = meta.task["robot"].as_str().unwrap_or("an unnamed robot");
    eprintln!(
        "starting from the policy {} (trained on {trained_on}); the actor is held for the first \
         {} updates while the new critics learn{}{}",
        warm.policy.display(),
        warm.critic_updates,
        if warm.anchor > 0.0 {
            format!(
                ", then kept near the policy (anchor {}{})",
                warm.anchor,
                if warm.anchor_fade_updates > 0 {
                    format!(
                        ", fading to {} over {} updates",
                        warm.anchor_floor, warm.anchor_fade_updates
                    )
                } else {
                    String::new()
                }
            )
        } else {
            String::new()
        },
        if appended.is_some() {
            "; it did not observe its PD targets, this run does: they are appended, weighted 0"
        } else {
            ""
        }
    );
    if trained_on != cfg.robot {
        eprintln!(
            "note: {} was trained on {trained_on}, this run is {}: its observations and actions \
             have the same sizes, not necessarily the same meaning",
            warm.policy.display(),
            cfg.robot
        );
    }
    Ok(())
}

/// When a run stops before its budget.
#[derive(Debug, Clone, Copy, Default)]
pub struct StopWhen {
    /// At the first successful deterministic test rollout.
    pub stands: bool,
    /// At the first episode whose policy stands from at least this share of the fixed seeded
    /// falls of the validation (`validation_falls` + `validation_confirm_falls`).
    pub success: Option<f64>,
}

/// Trains into `out`. With `resume`, continues the run there; `changes` (resume only) then
/// changes its task, init or validation settings from this episode on, keeping the old
/// settings as `config-to-episode-<n>.toml`.
pub fn train(
    cfg: TrainConfig,
    out: &Path,
    budget: Budget,
    resume: bool,
    changes: Option<&Path>,
    stop_when: StopWhen,
    restart: bool,
) -> Result<()> {
    let ckpt = out.join("checkpoint");
    let config_path = out.join("config.toml");
    let curve_path = out.join("curve.csv");
    // One process per run folder, held to the end.
    let _lock = run_folder::RunLock::acquire(out)?;
    let mut cfg = cfg;
    if let Some(warm) = cfg.warm_start.as_mut() {
        warm.policy = warm_start_policy(&warm.policy, out, restart)?;
        warm.actor_checksum = Some(crate::run_config::actor_checksum(&warm.policy)?);
    }
    if restart {
        run_folder::remove_run(out)?;
    }
    let has_checkpoint = run_folder::recover_checkpoint(&ckpt)?;
    let mut resume = resume;
    // On resume with changes: the settings the checkpoint was made with.
    let mut saved_cfg = None;
    if resume && !config_path.is_file() {
        // Nothing there yet (a scheduler's first try, or a kill before the run began):
        // `--resume` starts the run, so one command line serves every try.
        eprintln!("{}: no run to resume yet: starting one", out.display());
        run_folder::remove_run(out)?;
        resume = false;
    } else if resume {
        let run = read_run_config(&config_path)?;
        if let Some(asked) = &cfg.warm_start
            && run.warm_start.as_ref().map(|w| &w.policy) != Some(&asked.policy)
        {
            bail!(
                "{}: the run did not start from {} (its [warm_start]: {}); a resumed run keeps \
                 the actor of its checkpoint",
                config_path.display(),
                asked.policy.display(),
                run.warm_start
                    .as_ref()
                    .map_or("none".into(), |w| w.policy.display().to_string())
            );
        }
        cfg = match changes {
            Some(file) => {
                let changed = changed_config(&run, file)?;
                saved_cfg = Some(run);
                changed
            }
            None => run,
        };
        cfg.sac
            .check()
            .map_err(|e| anyhow::anyhow!("{}: [sac] {e}", config_path.display()))?;
        if !has_checkpoint {
            // Killed before its first checkpoint: started again, with its own settings.
            eprintln!(
                "{}: no checkpoint yet (the run stopped before its first one): starting it \
                 again from its config.toml",
                out.display()
            );
            run_folder::remove_run(out)?;
            resume = false;
            saved_cfg = None;
        }
    }
    if !resume {
        if has_checkpoint || curve_path.exists() {
            bail!(
                "{} already holds a run: pass --resume to continue it, --restart to start it \
                 again (deleting it), or choose another --out",
                out.display()
            );
        }
        write_file_atomically(&config_path, toml::to_string_pretty(&cfg)?.as_bytes())?;
    }
    let cfg = cfg;
    if stop_when.success.is_some() && cfg.validation_falls == 0 {
        bail!(
            "--until-success judges the policy on the validation falls: set validation_falls > 0"
        );
    }
    // The robot of the run itself: on --resume, the one its config.toml names.
    let robot = load_robot(&cfg.robot)?;
    let envs = (0..cfg.learner.num_envs)
        .map(|_| FallRecovery::new(robot.clone(), cfg.task.clone(), cfg.init.clone()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(anyhow::Error::msg)?;
    let mut learner = Learner::new(cfg.learner_config(), cfg.sac.clone(), envs);
    let header = task_header(&cfg);
    if let Some(warm) = &cfg.warm_start {
        warm_start(&mut learner, warm, &cfg, &robot, !resume)?;
    }

    let mut rows = Vec::new();
    let mut wall_offset = 0.0;
    if resume {
        let (task, extra) = learner.resume(&ckpt).map_err(anyhow::Error::msg)?;
        let saved_episodes = extra["episode"].as_u64().unwrap_or(0) as usize;
        // A change of settings is written to config.toml before the next checkpoint: if that
        // checkpoint never came, the kept earlier settings are the checkpoint's.
        let kept = out.join(format!("config-to-episode-{saved_episodes}.toml"));
        let kept_cfg = kept.is_file().then(|| read_run_config(&kept)).transpose()?;
        let made_with = saved_cfg.as_ref().unwrap_or(&cfg);
        if !same_task(&task, made_with) && !kept_cfg.as_ref().is_some_and(|c| same_task(&task, c)) {
            bail!(
                "{}: checkpoint was made for another robot or task (to go on with other \
                 settings, leave config.toml as it was and pass the changes with --config): {task}",
                ckpt.display()
            );
        }
        wall_offset = extra["wall_seconds"].as_f64().unwrap_or(0.0);
        restore_kept_starts(&mut learner, &extra)?;
        // Changes passed with --config (the same settings again, as a scheduler's retry
        // passes them, change nothing and keep nothing).
        let before = saved_cfg
            .as_ref()
            .map(|run| kept_cfg.as_ref().unwrap_or(run));
        let changes = match before {
            Some(b) => config_changes(b, &cfg)?,
            None => Vec::new(),
        };
        if let Some(before) = before.filter(|_| !changes.is_empty() || kept_cfg.is_some()) {
            if kept_cfg.is_none() {
                std::fs::write(&kept, toml::to_string_pretty(before)?)
                    .with_context(|| format!("writing {}", kept.display()))?;
            }
            write_file_atomically(&config_path, toml::to_string_pretty(&cfg)?.as_bytes())?;
            for line in &changes {
                eprintln!("from episode {}: {line}", saved_episodes + 1);
            }
            eprintln!("earlier settings kept in {}", kept.display());
        }
        rows = read_curve(&curve_path).map_err(anyhow::Error::msg)?;
        rows.truncate(saved_episodes);
        eprintln!(
            "resumed {} ({}) at episode {saved_episodes}, {} transitions",
            out.display(),
            robot.name(),
            learner.transitions
        );
        if learner.refilling() > 0 {
            eprintln!(
                "{}: no {} (a checkpoint carried without its replay buffer): the buffer starts \
                 empty and the policy refills it with {} transitions before updates go on",
                ckpt.display(),
                getup_rl::checkpoint::REPLAY_FILE,
                learner.refilling()
            );
        }
    }
    let bar_visible = std::io::stderr().is_terminal();
    let bar = match budget {
        Budget::Episodes(n) => ProgressBar::new(n as u64),
        Budget::Minutes(_) => ProgressBar::new_spinner(),
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] ep {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_position(rows.len() as u64);
    eprintln!(
        "{}: training {} ({}), {} environments, {} samples per episode{}",
        out.display(),
        robot.name(),
        cfg.init,
        cfg.learner.num_envs,
        cfg.samples_per_episode,
        if learner.transitions < cfg.learner.warmup_steps as u64 {
            format!(
                "; the first {} samples are the warm-up, before any update",
                cfg.learner.warmup_steps
            )
        } else {
            String::new()
        }
    );
    let plan = RunPlan {
        samples_per_episode: cfg.samples_per_episode,
        checkpoint_every: cfg.checkpoint_every,
        budget,
        out: out.to_path_buf(),
        header,
    };
    let validation = Validation::new(
        &robot,
        &cfg.task,
        &cfg.init,
        ValidationPlan {
            falls: cfg.validation_falls,
            confirm_falls: cfg.validation_confirm_falls,
            postures: cfg.validation_postures,
        },
    )
    .map_err(anyhow::Error::msg)?;
    // The best score so far, also across a resume: `best/` only ever gets better.
    let best = rows
        .iter()
        .filter_map(best_score)
        .reduce(|a, b| if b > a { b } else { a });
    let start = RunStart {
        episodes_done: rows.len(),
        wall_offset,
        best,
    };
    let mut hooks = FallRecoveryRun {
        cfg: &cfg,
        robot: &robot,
        out,
        validation: Some(validation),
        rows,
        stop_when,
        assist: None,
        in_stance_stage: false,
        bar,
        bar_visible,
        seconds_left: 0.0,
    };
    stop_on_signals();
    let end = getup_rl::runner::run(&mut learner, &plan, start, &mut hooks, &STOP)
        .map_err(anyhow::Error::msg)?;
    let rows = hooks.rows;
    if end.interrupted {
        hooks.bar.finish_and_clear();
        let signal = STOP_SIGNAL.load(std::sync::atomic::Ordering::SeqCst);
        return Err(Stopped { signal }.into());
    }
    hooks.bar.finish();
    print_summary(
        out,
        &cfg,
        &rows,
        learner.transitions,
        end.wall_seconds,
        stop_when,
    );
    Ok(())
}

/// The run's last lines: its size, the first stand, and for `--until-success` whether and when
/// the goal was reached.
fn print_summary(
    out: &Path,
    cfg: &TrainConfig,
    rows: &[CurveRow],
    transitions: u64,
    wall_seconds: f64,
    stop_when: StopWhen,
) {
    let first_stand = rows.iter().find(|r| r.test_success);
    println!(
        "{}: {} episodes, {} transitions, {:.1} min; {}",
        out.display(),
        rows.len(),
        transitions,
        wall_seconds / 60.0,
        match first_stand {
            Some(r) => format!(
                "first successful test rollout at episode {} ({:.1} min)",
                r.episode,
                r.wall_seconds / 60.0
            ),
            None => "no successful test rollout yet".into(),
        }
    );
    if let Some(goal) = stop_when.success {
        let falls = cfg.validation_falls + cfg.validation_confirm_falls;
        let share = |r: &CurveRow| fixed_falls_share(r, cfg.validation_confirm_falls);
        match rows.iter().find(|r| share(r).is_some_and(|s| s >= goal)) {
            Some(r) => println!(
                "reached {:.0} % of the {falls} fixed validation falls ({:.0} %) at episode {}: \
                 {:.1} min, {} samples, {} updates",
                100.0 * goal,
                100.0 * share(r).unwrap_or_default(),
                r.episode,
                r.wall_seconds / 60.0,
                r.transitions,
                r.updates
            ),
            None => println!(
                "did not reach {:.0} % of the {falls} fixed validation falls within the budget \
                 (best: {:.0} %)",
                100.0 * goal,
                100.0 * rows.iter().filter_map(share).fold(0.0, f64::max)
            ),
        }
    }
}

/// Gives each training environment back the failed-from starts a checkpoint saved (none in
/// checkpoints from before the replay, or of runs without it).
fn restore_kept_starts(
    learner: &mut Learner<FallRecovery>,
    extra: &serde_json::Value,
) -> Result<()> {
    // Older checkpoints kept them beside the run's counters.
    let state = extra
        .get("task_state")
        .filter(|s| !s.is_null())
        .unwrap_or(extra);
    let Some(saved) = state.get("failed_starts") else {
        return Ok(());
    };
    let kept: Vec<Vec<getup_task::KeptStart>> =
        serde_json::from_value(saved.clone()).context("checkpoint: failed_starts")?;
    for (env, starts) in learner.envs_mut().envs_mut().iter_mut().zip(kept) {
        env.set_kept_starts(starts);
    }
    Ok(())
}
