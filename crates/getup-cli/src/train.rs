//! `getup train`: SAC on the fall-recovery task with a deterministic test rollout after every
//! training episode, a learning curve (CSV + PNG), and resumable atomic checkpoints.

use crate::load_robot;
use crate::plot::{Series, line_chart, timeline};
use crate::run_folder;
use anyhow::{Context, Result, bail};
use getup_rl::checkpoint::{save_policy, write_atomically};
use getup_rl::{Env, Learner, LearnerConfig, SacConfig, evaluate_many};
use getup_task::{FallRecovery, InitMode, TaskConfig};
use indicatif::{ProgressBar, ProgressStyle};
use plotters::style::RGBColor;
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Everything a training run depends on; written to `<out>/config.toml`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    pub robot: String,
    pub init: InitMode,
    pub seed: u64,
    /// Transitions collected per training episode (Table II's "data samples per episode").
    pub samples_per_episode: usize,
    /// Save a resumable checkpoint every this many episodes.
    pub checkpoint_every: usize,
    /// Deterministic rollouts from this many seeded random falls after every episode, to choose
    /// `best/` by (beyond the paper; 0: by the test rollout alone). One test start picked
    /// policies that stood from it but less often from random falls: B1's best test rollout
    /// stood up from 46 of 60 falls, the run's last policy from 53.
    #[serde(default)]
    pub validation_falls: usize,
    /// This many more seeded random falls (seeds of their own) for a policy whose validation
    /// falls put it level with `best/` or above; `best/` then ranks by the share over all of
    /// them (beyond the paper; 0: off). Eight falls tie: 113 of B1's first 329 episodes stood up
    /// from all eight, and the test return that broke the tie picked a policy that stood from 51
    /// of `eval`'s 60 falls where the last one stood from 55.
    #[serde(default)]
    pub validation_confirm_falls: usize,
    /// Also a deterministic rollout from every key posture of the robot's graph after every
    /// episode (beyond the paper): how far up the graph the policy gets up from, which `best/`
    /// ranks by next. For humanoids, which stand from no random fall for a long time, it is the
    /// measure of progress that the falls are not.
    #[serde(default)]
    pub validation_postures: bool,
    pub task: TaskConfig,
    pub learner: LearnerConfig,
    pub sac: SacConfig,
}

#[derive(Debug, Clone, Copy)]
pub enum Budget {
    Episodes(usize),
    Minutes(f64),
}

/// One row of the learning curve.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CurveRow {
    pub episode: usize,
    pub transitions: u64,
    pub updates: u64,
    pub wall_seconds: f64,
    pub train_return: f64,
    pub train_success: f64,
    pub test_return: f64,
    pub test_success: bool,
    /// Share of the validation falls that ended standing (empty in curves of older runs).
    #[serde(default)]
    pub validation_success: Option<f64>,
    /// Share of the key postures whose rollout ended standing (`validation_postures`; empty
    /// otherwise and in older curves).
    #[serde(default)]
    pub posture_success: Option<f64>,
    /// Those postures' names, separated by spaces.
    #[serde(default)]
    pub stood_from: Option<String>,
    /// Share of the validation and confirmation falls that ended standing, for an episode whose
    /// validation falls called for the confirmation (`validation_confirm_falls`); empty otherwise.
    #[serde(default)]
    pub confirmed_success: Option<f64>,
    /// Share of the same falls (validation, and confirmation where it ran) that also passed
    /// the stance test: every foot down, near the standing posture, still (empty in older
    /// curves).
    #[serde(default)]
    pub falls_on_all_feet: Option<f64>,
    /// Failed-from starts the training environments keep for a replay at the episode's end
    /// (`[task] failed_start_replay`; empty when it is off and in older curves).
    #[serde(default)]
    pub kept_failed_starts: Option<usize>,
    /// Training episodes whose simulation blew up: each was ended there, its last transition
    /// dropped, and the environment reset (empty in older curves).
    #[serde(default)]
    pub unstable_episodes: Option<usize>,
    /// The assist force during the episode's training rollouts, as a share of the robot's
    /// weight (`[task.assist]`; empty when it is off and in older curves).
    #[serde(default)]
    pub assist: Option<f64>,
    pub alpha: f64,
    pub critic_loss: f64,
    pub entropy: f64,
    /// The mean per training step of each reward term (Tables IV-V, weighted), written as
    /// `reward/<term>` columns after the others (absent in older curves).
    #[serde(skip)]
    pub reward_terms: Vec<(String, f64)>,
}

/// Prefix of the reward-term columns of `curve.csv`.
const REWARD_COLUMN: &str = "reward/";

pub fn task_header(cfg: &TrainConfig) -> serde_json::Value {
    getup_task::protocol::TrainedTask::new(&cfg.robot, &cfg.init, &cfg.task).to_header()
}

/// Whether a checkpoint's header (from [`task_header`]) names this run's robot, initial states and
/// task. The task is compared as settings, not as text, so a checkpoint written before a task
/// setting existed still matches when this run leaves that setting at its default.
pub fn same_task(saved: &serde_json::Value, cfg: &TrainConfig) -> bool {
    let task = serde_json::from_value::<getup_task::TaskConfig>(saved["task"].clone());
    saved["robot"] == cfg.robot.as_str()
        && saved["init"] == cfg.init.to_string().as_str()
        && task.is_ok_and(|t| t == cfg.task)
}

fn make_env(cfg: &TrainConfig, robot: &std::sync::Arc<getup_sim::Robot>) -> Result<FallRecovery> {
    FallRecovery::new(robot.clone(), cfg.task.clone(), cfg.init.clone()).map_err(anyhow::Error::msg)
}

/// `n` environments for random falls settled as `getup eval` settles them.
fn fall_envs(
    cfg: &TrainConfig,
    robot: &std::sync::Arc<getup_sim::Robot>,
    n: usize,
) -> Result<Vec<FallRecovery>> {
    let task = crate::eval::eval_task(&cfg.task, &InitMode::Rsi);
    (0..n)
        .map(|_| {
            FallRecovery::new(robot.clone(), task.clone(), InitMode::Rsi)
                .map_err(anyhow::Error::msg)
        })
        .collect()
}

/// Seeds of the validation falls: their own range, above `eval::EVAL_SEED_BASE`'s starts.
const VALIDATION_SEED_BASE: u64 = 2_000_000_000;

/// Set by the first SIGINT or SIGTERM: training stops after the episode in progress and writes
/// its checkpoint (nothing is lost); a second signal ends the process at once.
static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
/// The signal that asked for the stop.
static STOP_SIGNAL: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(0);

extern "C" fn request_stop(signal: libc::c_int) {
    STOP_SIGNAL.store(signal, std::sync::atomic::Ordering::SeqCst);
    if STOP.swap(true, std::sync::atomic::Ordering::SeqCst) {
        // Async-signal-safe: no destructors, no locks.
        unsafe { libc::_exit(128 + signal) };
    }
}

/// Training ended by SIGINT or SIGTERM after writing its checkpoint: the process exits with the
/// shell's status for that signal (130, 143), so a scheduler sees the run as interrupted.
#[derive(Debug)]
pub struct Stopped {
    pub signal: i32,
}

impl std::fmt::Display for Stopped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self.signal {
            libc::SIGINT => "SIGINT",
            libc::SIGTERM => "SIGTERM",
            _ => "a signal",
        };
        write!(
            f,
            "stopped by {name}; the checkpoint is written, `--resume` continues"
        )
    }
}

impl std::error::Error for Stopped {}

fn stop_on_signals() {
    let handler = request_stop as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only touches an atomic and calls _exit, both async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// How `best/` ranks policies: random falls stood up from (all the confirmation falls too where
/// they ran), those that ended on all feet (the stance test) counted twice, then key postures
/// stood up from, then the test return. Counting the stance alone first would pick an early
/// policy that stood only from the falls that landed on their feet.
fn score(row: &CurveRow) -> (f64, f64, f64) {
    if row.assist.is_some_and(|a| a > 0.0) {
        // Trained with help: not yet a policy to keep.
        return (f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    }
    let falls = row
        .confirmed_success
        .or(row.validation_success)
        .unwrap_or(0.0);
    (
        falls + row.falls_on_all_feet.unwrap_or(0.0),
        row.posture_success.unwrap_or(0.0),
        row.test_return,
    )
}

/// Whether an episode's policy gets the confirmation falls: it stood up from some validation
/// falls, as large a share as `best/`'s.
fn calls_for_confirmation(validation: Option<f64>, best_falls: f64, confirm_falls: usize) -> bool {
    confirm_falls > 0 && validation.is_some_and(|v| v > 0.0 && v >= best_falls)
}

/// A run folder's `config.toml`.
fn read_run_config(path: &Path) -> Result<TrainConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    toml::from_str::<TrainConfig>(&text).with_context(|| format!("parsing {}", path.display()))
}

/// The robot's key postures by name, in its spec's order.
fn posture_names(robot: &getup_sim::Robot) -> Vec<String> {
    robot.spec.postures.iter().map(|p| p.name.clone()).collect()
}

pub fn read_curve(path: &Path) -> Result<Vec<CurveRow>> {
    let parsing = || format!("parsing {}", path.display());
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let headers = r.headers().with_context(parsing)?.clone();
    let terms: Vec<(usize, String)> = headers
        .iter()
        .enumerate()
        .filter_map(|(i, h)| h.strip_prefix(REWARD_COLUMN).map(|t| (i, t.to_string())))
        .collect();
    let mut rows = Vec::new();
    for record in r.records() {
        let record = record.with_context(parsing)?;
        let mut row: CurveRow = record.deserialize(Some(&headers)).with_context(parsing)?;
        row.reward_terms = terms
            .iter()
            .filter_map(|(i, t)| {
                let v = record.get(*i)?.parse::<f64>().ok()?;
                Some((t.clone(), v))
            })
            .collect();
        rows.push(row);
    }
    Ok(rows)
}

/// The curve as CSV: the fields of [`CurveRow`], then one `reward/<term>` column per reward
/// term any row has (empty where a row lacks it).
fn write_curve(path: &Path, rows: &[CurveRow]) -> Result<()> {
    let mut terms: Vec<&str> = Vec::new();
    for (t, _) in rows.iter().flat_map(|r| &r.reward_terms) {
        if !terms.contains(&t.as_str()) {
            terms.push(t);
        }
    }
    let mut out = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let mut w = csv::WriterBuilder::new()
            .has_headers(i == 0)
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        w.serialize(r)?;
        let text = String::from_utf8(w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?)?;
        let mut lines = text.lines();
        if i == 0 {
            let header = lines.next().unwrap_or_default();
            out.push(
                std::iter::once(header.to_string())
                    .chain(terms.iter().map(|t| format!("{REWARD_COLUMN}{t}")))
                    .collect::<Vec<_>>()
                    .join(","),
            );
        }
        let values = terms.iter().map(|t| {
            r.reward_terms
                .iter()
                .find(|(k, _)| k == t)
                .map_or(String::new(), |(_, v)| v.to_string())
        });
        out.push(
            std::iter::once(lines.next().unwrap_or_default().to_string())
                .chain(values)
                .collect::<Vec<_>>()
                .join(","),
        );
    }
    let mut bytes = out.join("\n").into_bytes();
    if !bytes.is_empty() {
        bytes.push(b'\n');
    }
    write_file_atomically(path, &bytes)
}

/// Fills the folder `dir` through `write_atomically` (a kill leaves the old folder or the new
/// one); an error names what failed.
fn write_folder_atomically(dir: &Path, fill: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    write_atomically(dir, |d| {
        fill(d).map_err(|e| getup_rl::checkpoint::CheckpointError::Io {
            path: d.to_path_buf(),
            message: format!("{e:#}"),
        })
    })
    .map_err(anyhow::Error::msg)
}

/// Writes `bytes` to `path` through a temporary file beside it, renamed into place: a kill
/// leaves the old file or the new one. A failed write names the file and leaves no `.tmp`.
pub fn write_file_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let written = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if let Err(e) = written {
        std::fs::remove_file(&tmp).ok();
        return Err(e).with_context(|| format!("writing {}", path.display()));
    }
    Ok(())
}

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

/// Settings a resumed run may not change: the learner's saved state was built for them.
const FIXED_ON_RESUME: [&str; 4] = ["robot", "seed", "learner", "sac"];

/// The run's settings with `changes` (a TOML file, as `--config` takes) laid over them, for a
/// resumed run that goes on with other settings; refuses a change the checkpoint cannot follow.
fn changed_config(run: &TrainConfig, changes: &Path) -> Result<TrainConfig> {
    let changed = crate::config_over(run.clone(), changes)?;
    let (before, after) = (
        toml::Table::try_from(run)?,
        toml::Table::try_from(&changed)?,
    );
    for key in FIXED_ON_RESUME {
        if before.get(key) != after.get(key) {
            bail!(
                "{}: `{key}` cannot change when a run resumes (its checkpoint was made for it); \
                 only the task, init and validation settings can",
                changes.display()
            );
        }
    }
    Ok(changed)
}

/// What differs between two configs, as `key: old -> new` lines (nested keys dotted).
fn config_changes(before: &TrainConfig, after: &TrainConfig) -> Result<Vec<String>> {
    fn walk(prefix: &str, a: &toml::Table, b: &toml::Table, out: &mut Vec<String>) {
        for (key, new) in b {
            let name = format!("{prefix}{key}");
            match (a.get(key), new) {
                (Some(toml::Value::Table(x)), toml::Value::Table(y)) => {
                    walk(&format!("{name}."), x, y, out)
                }
                (old, new) if old != Some(new) => out.push(format!(
                    "{name}: {} -> {new}",
                    old.map_or("(unset)".to_string(), |v| v.to_string())
                )),
                _ => {}
            }
        }
    }
    let mut out = Vec::new();
    walk(
        "",
        &toml::Table::try_from(before)?,
        &toml::Table::try_from(after)?,
        &mut out,
    );
    Ok(out)
}

/// The share of the whole fixed set of seeded validation falls an episode's policy stood from:
/// the confirmed share where the confirmation ran; without confirmation falls, the validation
/// share; otherwise (the validation falls did not call for it) unknown.
pub fn fixed_falls_share(row: &CurveRow, confirm_falls: usize) -> Option<f64> {
    match confirm_falls {
        0 => row.validation_success,
        _ => row.confirmed_success,
    }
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
    if restart {
        run_folder::remove_run(out)?;
    }
    let has_checkpoint = run_folder::recover_checkpoint(&ckpt)?;
    let mut resume = resume;
    let mut cfg = cfg;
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
        .map(|_| make_env(&cfg, &robot))
        .collect::<Result<Vec<_>>>()?;
    let mut learner = Learner::new(cfg.learner.clone(), cfg.sac.clone(), envs);
    // After each episode: the test rollout (environment 0), the validation falls (settled as
    // `getup eval` settles them) and the key postures, all at once, one task each.
    let mut eval_envs = vec![make_env(&cfg, &robot)?];
    eval_envs.extend(fall_envs(&cfg, &robot, cfg.validation_falls)?);
    let postures = if cfg.validation_postures {
        posture_names(&robot)
    } else {
        Vec::new()
    };
    for _ in &postures {
        eval_envs.push(make_env(&cfg, &robot)?);
    }
    let falls = 1..1 + cfg.validation_falls;
    let mut confirm_envs = fall_envs(&cfg, &robot, cfg.validation_confirm_falls)?;
    // Past the validation falls' seeds.
    let confirm_seed_base = VALIDATION_SEED_BASE + cfg.validation_falls as u64;
    let test_posture = robot.spec.initial_states.test_posture.clone();
    let header = task_header(&cfg);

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
        if let Some(run) = &saved_cfg {
            let before = kept_cfg.as_ref().unwrap_or(run);
            if kept_cfg.is_none() {
                std::fs::write(&kept, toml::to_string_pretty(before)?)
                    .with_context(|| format!("writing {}", kept.display()))?;
            }
            write_file_atomically(&config_path, toml::to_string_pretty(&cfg)?.as_bytes())?;
            for line in config_changes(before, &cfg)? {
                eprintln!("from episode {}: {line}", saved_episodes + 1);
            }
            eprintln!("earlier settings kept in {}", kept.display());
        }
        rows = read_curve(&curve_path)?;
        rows.truncate(saved_episodes);
        eprintln!(
            "resumed {} ({}) at episode {saved_episodes}, {} transitions",
            out.display(),
            robot.name(),
            learner.transitions
        );
    }

    let target_episodes = match budget {
        Budget::Episodes(n) => Some(n),
        Budget::Minutes(_) => None,
    };
    let bar = match target_episodes {
        Some(n) => ProgressBar::new(n as u64),
        None => ProgressBar::new_spinner(),
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] ep {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_position(rows.len() as u64);
    let bar_visible = std::io::stderr().is_terminal();
    let start = Instant::now();
    let rows_at_start = rows.len();
    let elapsed = |s: &Instant| wall_offset + s.elapsed().as_secs_f64();
    // The best score so far, also across a resume: `best/` only ever gets better.
    let mut best = rows.iter().map(score).fold(
        (f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
        |a, b| {
            if b > a { b } else { a }
        },
    );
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
    // The assist's level for the next episode: from the curve, so a resume continues it.
    let assist_level = |rows: &[CurveRow]| {
        let history: Vec<(f64, f64)> = rows
            .iter()
            .filter_map(|r| r.assist.map(|a| (a, r.train_success)))
            .collect();
        cfg.task.assist.next_level(&history)
    };
    // The episode of the checkpoint on disk (None: none written by this process yet).
    let mut saved_at = if resume { rows.len() } else { usize::MAX };
    stop_on_signals();
    loop {
        let done = match budget {
            Budget::Episodes(n) => rows.len() >= n,
            Budget::Minutes(m) => start.elapsed().as_secs_f64() >= m * 60.0,
        };
        if done {
            break;
        }
        if STOP.load(std::sync::atomic::Ordering::SeqCst) {
            bar.suspend(|| {
                eprintln!(
                    "stopping after episode {} (signal): writing the checkpoint",
                    rows.len()
                )
            });
            break;
        }
        let assist = cfg.task.assist.is_on().then(|| assist_level(&rows));
        if let Some(level) = assist {
            for e in learner.envs_mut().envs_mut() {
                e.set_assist_level(level);
            }
        }
        let stats = learner.run(cfg.samples_per_episode);
        if let Some(fault) = learner.sac.fault() {
            bail!(
                "episode {}: training stopped, {fault}; nothing of this episode was written \
                 ({} holds the last good checkpoint)",
                rows.len() + 1,
                ckpt.display()
            );
        }
        let sampler = learner.sac.deployed_sampler();
        let results = evaluate_many(
            &mut eval_envs,
            &sampler,
            &learner.normalizer,
            // A posture that blows up (checked at load, so rare) gives an unstable rollout,
            // which counts as a failure.
            |i, e: &mut FallRecovery, o: &mut [f32]| match i {
                0 => e.reset_to_posture(&test_posture, o).unwrap_or(()),
                k if falls.contains(&k) => e.reset(VALIDATION_SEED_BASE + k as u64 - 1, o),
                k => e
                    .reset_to_posture(&postures[k - falls.end], o)
                    .unwrap_or(()),
            },
        );
        let (test_return, test_success, _) = results[0];
        let validation_stood = results[falls.clone()].iter().filter(|r| r.1).count();
        let on_all_feet = |results: &[(f64, bool, usize)], envs: &[FallRecovery]| {
            results
                .iter()
                .zip(envs)
                .filter(|(r, e)| r.1 && e.stance_held())
                .count()
        };
        let validation_on_feet = on_all_feet(&results[falls.clone()], &eval_envs[falls.clone()]);
        let validation_success = (cfg.validation_falls > 0)
            .then(|| validation_stood as f64 / cfg.validation_falls as f64);
        // Level with best/ on best/'s own measure: falls stood from, those on all feet twice.
        let validation_score =
            validation_success.map(|v| v + validation_on_feet as f64 / cfg.validation_falls as f64);
        // --until-success also asks for the whole fixed set once the validation falls reach it.
        let goal_in_sight = stop_when
            .success
            .is_some_and(|g| validation_success.is_some_and(|v| v >= g))
            && cfg.validation_confirm_falls > 0;
        let confirmed_success =
            (calls_for_confirmation(validation_score, best.0, cfg.validation_confirm_falls)
                || goal_in_sight)
                .then(|| {
                    let confirmations = evaluate_many(
                        &mut confirm_envs,
                        &sampler,
                        &learner.normalizer,
                        |j, e: &mut FallRecovery, o: &mut [f32]| {
                            e.reset(confirm_seed_base + j as u64, o)
                        },
                    );
                    let all = (cfg.validation_falls + cfg.validation_confirm_falls) as f64;
                    let stood = validation_stood + confirmations.iter().filter(|r| r.1).count();
                    let on_feet = validation_on_feet + on_all_feet(&confirmations, &confirm_envs);
                    (stood as f64 / all, on_feet as f64 / all)
                });
        let falls_on_all_feet = match confirmed_success {
            Some((_, on_feet)) => Some(on_feet),
            None => (cfg.validation_falls > 0)
                .then(|| validation_on_feet as f64 / cfg.validation_falls as f64),
        };
        let confirmed_success = confirmed_success.map(|(stood, _)| stood);
        let stood_from: Vec<&str> = postures
            .iter()
            .zip(&results[falls.end..])
            .filter(|(_, r)| r.1)
            .map(|(name, _)| name.as_str())
            .collect();
        let posture_success =
            (!postures.is_empty()).then(|| stood_from.len() as f64 / postures.len() as f64);
        let n = stats.episode_returns.len().max(1) as f64;
        let u = stats.last_update.unwrap_or_default();
        let row = CurveRow {
            episode: rows.len() + 1,
            transitions: learner.transitions,
            updates: learner.sac.updates,
            wall_seconds: elapsed(&start),
            train_return: stats.episode_returns.iter().sum::<f64>() / n,
            train_success: stats.episode_successes.iter().filter(|s| **s).count() as f64 / n,
            test_return,
            test_success,
            validation_success,
            posture_success,
            stood_from: (!postures.is_empty()).then(|| stood_from.join(" ")),
            confirmed_success,
            falls_on_all_feet,
            unstable_episodes: Some(stats.unstable),
            assist,
            kept_failed_starts: (cfg.task.failed_start_replay > 0.0).then(|| {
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
        };
        // What is left of the budget at this session's pace.
        let done_here = rows.len() + 1 - rows_at_start;
        let left_seconds = match budget {
            Budget::Minutes(m) => m * 60.0 - start.elapsed().as_secs_f64(),
            Budget::Episodes(n) => {
                let per_episode = start.elapsed().as_secs_f64() / done_here as f64;
                per_episode * n.saturating_sub(rows.len() + 1) as f64
            }
        };
        let message = format!(
            "samples {} updates {} test {:.1}{}{}{} train {:.1} ({:.0}% ok){}{} alpha {:.3}, {:.0} min left",
            row.transitions,
            row.updates,
            row.test_return,
            if row.test_success { " STANDS" } else { "" },
            match (row.validation_success, row.confirmed_success) {
                (Some(v), Some(c)) =>
                    format!(" falls {:.0}% (confirmed {:.0}%)", 100.0 * v, 100.0 * c),
                (Some(v), None) => format!(" falls {:.0}%", 100.0 * v),
                _ => String::new(),
            } + &row
                .falls_on_all_feet
                .map_or(String::new(), |f| format!(" on all feet {:.0}%", 100.0 * f)),
            if postures.is_empty() {
                String::new()
            } else {
                format!(" postures {}/{}", stood_from.len(), postures.len())
            },
            row.train_return,
            100.0 * row.train_success,
            match row.kept_failed_starts {
                Some(k) => format!(" kept {k}"),
                None => String::new(),
            },
            row.assist
                .map_or(String::new(), |a| format!(" assist {:.0}%", 100.0 * a)),
            row.alpha,
            (left_seconds / 60.0).max(0.0)
        );
        // The bar draws only on a terminal: a run's log (nohup, CI) gets a line per episode.
        if !bar_visible {
            let minutes = row.wall_seconds / 60.0;
            eprintln!("{minutes:.1} min, episode {}: {message}", row.episode);
        }
        bar.set_message(message);
        rows.push(row);
        bar.set_position(rows.len() as u64);
        write_curve(&curve_path, &rows)?;
        plot_curve(&out.join("curve.png"), &cfg.robot, &rows)?;
        if !postures.is_empty() {
            plot_postures(&out.join("stood-from.png"), &cfg.robot, &rows, &postures)?;
        }
        let meta = learner.policy_meta(header.clone());
        let save = |d: &Path| -> Result<()> {
            // The robot goes with every policy (see `policy_robot`).
            save_policy(d, &learner.sac, &meta).map_err(anyhow::Error::msg)?;
            crate::policy_robot::copy_robot(&robot.spec_path, d)
        };
        write_folder_atomically(&out.join("policy"), save)?;
        let row_score = score(rows.last().expect("just pushed"));
        if row_score > best {
            best = row_score;
            write_folder_atomically(&out.join("best"), save)?;
            let line = format!("best/ is now episode {}'s policy", rows.len());
            if bar_visible {
                bar.println(line);
            } else {
                eprintln!("{line}");
            }
        }
        // After the first episode too, so that a run killed early is resumable.
        if rows.len() % cfg.checkpoint_every == 0 || rows.len() == 1 {
            save_checkpoint(&mut learner, &ckpt, &header, rows.len(), elapsed(&start))?;
            saved_at = rows.len();
        }
        if stop_when.stands && test_success {
            break;
        }
        if let Some(goal) = stop_when.success
            && fixed_falls_share(
                rows.last().expect("just pushed"),
                cfg.validation_confirm_falls,
            )
            .is_some_and(|s| s >= goal)
        {
            break;
        }
    }
    if saved_at != rows.len() {
        save_checkpoint(&mut learner, &ckpt, &header, rows.len(), elapsed(&start))?;
    }
    if STOP.load(std::sync::atomic::Ordering::SeqCst) {
        bar.finish_and_clear();
        let signal = STOP_SIGNAL.load(std::sync::atomic::Ordering::SeqCst);
        return Err(Stopped { signal }.into());
    }
    bar.finish();
    let first_stand = rows.iter().find(|r| r.test_success);
    println!(
        "{}: {} episodes, {} transitions, {:.1} min; {}",
        out.display(),
        rows.len(),
        learner.transitions,
        elapsed(&start) / 60.0,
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
    Ok(())
}

/// Saves the learner with the run's counters and the failed-from starts each training
/// environment keeps, so that `--resume` replays them too.
fn save_checkpoint(
    learner: &mut Learner<FallRecovery>,
    dir: &Path,
    header: &serde_json::Value,
    episode: usize,
    wall: f64,
) -> Result<()> {
    let kept: Vec<Vec<getup_task::KeptStart>> = learner
        .envs()
        .envs()
        .iter()
        .map(FallRecovery::kept_starts)
        .collect();
    learner
        .save(
            dir,
            header.clone(),
            serde_json::json!({ "episode": episode, "wall_seconds": wall, "failed_starts": kept }),
        )
        .map_err(anyhow::Error::msg)
}

/// Gives each training environment back the failed-from starts a checkpoint saved (none in
/// checkpoints from before the replay, or of runs without it).
fn restore_kept_starts(
    learner: &mut Learner<FallRecovery>,
    extra: &serde_json::Value,
) -> Result<()> {
    let Some(saved) = extra.get("failed_starts") else {
        return Ok(());
    };
    let kept: Vec<Vec<getup_task::KeptStart>> =
        serde_json::from_value(saved.clone()).context("checkpoint: failed_starts")?;
    for (env, starts) in learner.envs_mut().envs_mut().iter_mut().zip(kept) {
        env.set_kept_starts(starts);
    }
    Ok(())
}

/// `getup plot --y stood_from`: the key postures a run's policy stood up from, per episode; the
/// run's folder gives the robot (its `config.toml`) and so the postures' names and order.
fn plot_run_postures(curves: &[PathBuf], out: &Path) -> Result<()> {
    let [run] = curves else {
        bail!("--y stood_from draws one run: give one run folder");
    };
    let cfg =
        read_run_config(&run.join("config.toml")).context("--y stood_from needs a run folder")?;
    let rows = read_curve(&run.join("curve.csv"))?;
    if rows.iter().all(|r| r.posture_success.is_none()) {
        bail!(
            "{}: no stood_from column (a run without validation_postures)",
            run.display()
        );
    }
    let postures = posture_names(&*load_robot(&cfg.robot)?);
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
    const COLORS: [RGBColor; 6] = [
        RGBColor(200, 40, 40),
        RGBColor(40, 90, 200),
        RGBColor(30, 150, 60),
        RGBColor(220, 140, 20),
        RGBColor(130, 60, 170),
        RGBColor(90, 90, 90),
    ];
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
            color: COLORS[i % COLORS.len()],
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

    fn row(validation: Option<f64>, postures: Option<f64>, test_return: f64) -> CurveRow {
        CurveRow {
            episode: 1,
            transitions: 0,
            updates: 0,
            wall_seconds: 0.0,
            train_return: 0.0,
            train_success: 0.0,
            test_return,
            test_success: false,
            validation_success: validation,
            posture_success: postures,
            stood_from: None,
            confirmed_success: None,
            falls_on_all_feet: None,
            unstable_episodes: None,
            assist: None,
            kept_failed_starts: None,
            alpha: 0.0,
            critic_loss: 0.0,
            entropy: 0.0,
            reward_terms: Vec::new(),
        }
    }

    #[test]
    fn reward_terms_round_trip_through_curve_csv_and_older_curves_still_read() {
        let dir = std::env::temp_dir().join(format!("getup-curve-terms-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("curve.csv");
        let mut a = row(Some(0.5), None, 100.0);
        a.reward_terms = vec![("base_pose".into(), 0.25), ("base_height".into(), 0.125)];
        let mut b = row(None, None, 120.0);
        b.episode = 2;
        b.stood_from = Some("standing sitting".into());
        b.reward_terms = vec![("base_pose".into(), 0.5)];
        write_curve(&path, &[a.clone(), b.clone()]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let header = text.lines().next().unwrap();
        assert!(header.starts_with("episode,transitions,"), "{header}");
        assert!(
            header.ends_with(",entropy,reward/base_pose,reward/base_height"),
            "{header}"
        );
        // The second row has no base_height: an empty cell.
        assert!(text.lines().nth(2).unwrap().ends_with(",0.5,"), "{text}");
        let back = read_curve(&path).unwrap();
        assert_eq!(back[0].reward_terms, a.reward_terms);
        assert_eq!(back[1].reward_terms, b.reward_terms);
        assert_eq!(back[1].stood_from, b.stood_from);
        // A curve from before the columns existed reads, with no terms.
        let old: Vec<&str> = text
            .lines()
            .map(|l| l.rsplitn(3, ',').nth(2).unwrap())
            .collect();
        std::fs::write(&path, old.join("\n") + "\n").unwrap();
        let back = read_curve(&path).unwrap();
        assert_eq!(back.len(), 2);
        assert!(back[0].reward_terms.is_empty());
        // `getup plot` reads any column, the reward terms included.
        let out = dir.join("terms.png");
        write_curve(&path, &[a, b]).unwrap();
        plot_runs(
            &[path.clone()],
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
            &[path.clone()],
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

    #[test]
    fn best_ranks_falls_then_key_postures_then_the_test_return() {
        // A humanoid that stands from no fall: getting up from more key postures beats a
        // higher test return (a steadier kneel from supine).
        assert!(
            score(&row(Some(0.0), Some(2.0 / 9.0), 130.0))
                > score(&row(Some(0.0), Some(1.0 / 9.0), 190.0))
        );
        // Random falls still come first.
        assert!(
            score(&row(Some(0.125), Some(0.0), 100.0)) > score(&row(Some(0.0), Some(1.0), 300.0))
        );
        // Curves without the column rank as before.
        assert!(score(&row(Some(0.0), None, 140.0)) > score(&row(Some(0.0), None, 130.0)));
        // Falls ended on all feet come before falls stood up from on three legs.
        let on_feet = |v: f64, feet: f64| CurveRow {
            falls_on_all_feet: Some(feet),
            ..row(Some(v), None, 100.0)
        };
        assert!(score(&on_feet(0.875, 0.875)) > score(&on_feet(1.0, 0.5)));
        assert!(score(&on_feet(1.0, 0.875)) > score(&on_feet(0.875, 0.875)));
        // ... but a policy that stands from most falls on three legs beats one that stands
        // only from the few falls that land on their feet.
        assert!(score(&on_feet(1.0, 0.0)) > score(&on_feet(0.125, 0.125)));
        // Old rows (no postures column) lose to a new row that stands from a posture.
        assert!(
            score(&row(Some(0.0), Some(1.0 / 9.0), 100.0)) > score(&row(Some(0.0), None, 197.0))
        );
    }

    #[test]
    fn a_policy_trained_with_the_assist_on_is_never_best() {
        let helped = CurveRow {
            assist: Some(0.1),
            ..row(Some(1.0), Some(1.0), 300.0)
        };
        let alone = CurveRow {
            assist: Some(0.0),
            ..row(Some(0.0), Some(0.0), 10.0)
        };
        assert!(score(&alone) > score(&helped));
    }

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
    fn confirmation_falls_decide_between_policies_the_validation_falls_tie() {
        // Level with best/ (or above) and standing from some: confirmed.
        assert!(calls_for_confirmation(Some(1.0), 1.0, 24));
        assert!(calls_for_confirmation(Some(0.875), 0.85, 24));
        // Below best/, standing from none, without validation falls, or switched off: not.
        assert!(!calls_for_confirmation(Some(0.75), 0.9, 24));
        assert!(!calls_for_confirmation(Some(0.0), 0.0, 24));
        assert!(!calls_for_confirmation(None, 0.0, 24));
        assert!(!calls_for_confirmation(Some(1.0), 0.9, 0));
        // All 8 validation falls but 28 of 32 in all loses to 7 of 8 and 31 of 32.
        let confirmed = |v: f64, c: f64, ret: f64| CurveRow {
            confirmed_success: Some(c),
            ..row(Some(v), None, ret)
        };
        assert!(
            score(&confirmed(0.875, 31.0 / 32.0, 150.0)) > score(&confirmed(1.0, 0.875, 220.0))
        );
        // Without the confirmation the validation share counts, as before.
        assert!(score(&row(Some(1.0), None, 150.0)) > score(&confirmed(0.875, 0.9, 220.0)));
    }

    #[test]
    fn until_success_reads_the_whole_fixed_set_of_falls() {
        let mut r = row(Some(1.0), None, 200.0);
        // 8/8 validation falls without the confirmation is not yet 90 % of all 32.
        assert_eq!(fixed_falls_share(&r, 24), None);
        r.confirmed_success = Some(0.875);
        assert_eq!(fixed_falls_share(&r, 24), Some(0.875));
        // Without confirmation falls the validation falls are the whole set.
        assert_eq!(fixed_falls_share(&r, 0), Some(1.0));
    }

    #[test]
    fn a_checkpoint_from_before_a_task_setting_existed_still_resumes() {
        let cfg = crate::default_train_config("sigmaban", InitMode::Ksi, 0, false);
        let mut old = task_header(&cfg);
        // Written by a build that did not know `balance_reflex` yet.
        old["task"]
            .as_object_mut()
            .unwrap()
            .remove("balance_reflex");
        assert!(same_task(&old, &cfg));
        let mut other = cfg.clone();
        other.task.balance_reflex = false;
        assert!(!same_task(&old, &other), "the default was on");
        other.task.balance_reflex = true;
        other.task.success_bonus = 1.0;
        assert!(!same_task(&old, &other));
        let mut a1 = cfg.clone();
        a1.robot = "a1".into();
        assert!(!same_task(&old, &a1));
    }
}
