//! `getup experiment`: the KSI vs RSI comparison of IV.B (Fig. 5) and the KSI-A / KSI-B ablation:
//! several seeds per initialisation, each a `getup train` run in its own folder, run by child
//! processes a few at a time; runs resume where they stopped, and several `experiment`
//! processes sharing the folder split the runs between them by lock files. On a cluster,
//! `--slurm` hands the matrix to Slurm instead (`slurm.rs`): a job array, one task per run, each
//! task this command with `--run-index`, then a job with `--summary-only`. The curves are
//! averaged per initialisation with a band of one standard deviation.

use crate::eval::{EvalSetup, evaluate_policies, policy_dir};
use crate::plot::{Band, band_chart};
use crate::run_config::TrainConfig;
use anyhow::{Context, Result, bail};
use getup_task::InitMode;
use getup_task::comparison::{Group, RunMeasures, comparison_markdown};
use getup_task::curve::{CurveRow, read_curve};
use std::path::{Path, PathBuf};
use std::process::{Child, Command};

#[derive(clap::Args)]
pub struct ExperimentArgs {
    #[arg(long, default_value = "a1")]
    pub robot: String,
    /// Initialisations to compare.
    #[arg(long, num_args = 1.., default_values = ["ksi", "rsi"])]
    pub inits: Vec<InitMode>,
    /// Seeds per initialisation (the paper: 6).
    #[arg(long, num_args = 1.., default_values_t = vec![0, 1, 2, 3, 4, 5])]
    pub seeds: Vec<u64>,
    /// Training episodes per run.
    #[arg(long, value_parser = crate::numbers::count)]
    pub episodes: usize,
    /// Training settings for every run (robot, init and seed are set per run).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Then the success rate of IV.E: each run's `best/` policy from this many seeded falls
    /// (the same falls for every run; the paper: 6 policies x 10 runs); 0 skips it.
    #[arg(long, default_value_t = 10)]
    pub eval_runs: usize,
    /// Runs trained at the same time by this process.
    #[arg(long, default_value_t = 1, value_parser = crate::numbers::count)]
    pub jobs: usize,
    #[arg(long)]
    pub out: PathBuf,
    /// Train only the run at this place of the matrix (inits x seeds, in that order; 0-based),
    /// resuming it if it has a checkpoint: what each Slurm array task runs.
    #[arg(long, conflicts_with_all = ["summary_only", "slurm"])]
    pub run_index: Option<usize>,
    /// Train nothing: only the summary (summary.csv, curves.png, success.csv, comparison.md) of the runs in
    /// --out: the Slurm job that follows the array.
    #[arg(long, conflicts_with = "slurm")]
    pub summary_only: bool,
    #[command(flatten)]
    pub slurm: crate::slurm::SlurmArgs,
}

pub(crate) struct Run {
    pub(crate) init: InitMode,
    pub(crate) seed: u64,
    dir: PathBuf,
}

impl Run {
    pub(crate) fn name(init: &InitMode, seed: u64) -> String {
        format!("{}-seed{seed}", init.to_string().replace(':', "-"))
    }

    fn episodes_done(&self) -> usize {
        read_curve(&self.dir.join("curve.csv")).map_or(0, |rows| rows.len())
    }

    /// Claims the run for this process; false if a live process holds it.
    fn lock(&self) -> Result<bool> {
        std::fs::create_dir_all(&self.dir)?;
        let lock = self.dir.join("running.lock");
        if let Ok(pid) = std::fs::read_to_string(&lock) {
            let alive = Path::new(&format!("/proc/{}", pid.trim())).exists();
            if alive && pid.trim() != std::process::id().to_string() {
                return Ok(false);
            }
            std::fs::remove_file(&lock).ok();
        }
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&lock)
        {
            Ok(mut f) => {
                use std::io::Write;
                write!(f, "{}", std::process::id())?;
                Ok(true)
            }
            Err(_) => Ok(false),
        }
    }

    fn unlock(&self) {
        std::fs::remove_file(self.dir.join("running.lock")).ok();
    }
}

/// The matrix: the training settings every run shares, and the runs, inits x seeds in order.
fn plan(args: &ExperimentArgs) -> Result<(TrainConfig, Vec<Run>)> {
    if args.inits.is_empty() || args.seeds.is_empty() {
        bail!("give at least one --inits and one --seeds value");
    }
    let defaults = crate::default_train_config(&args.robot, None, 0, false)?;
    let base: TrainConfig = match &args.config {
        Some(path) => crate::config_over(defaults, path)?,
        None => defaults,
    };
    let runs = args
        .inits
        .iter()
        .flat_map(|init| {
            args.seeds.iter().map(move |&seed| Run {
                init: init.clone(),
                seed,
                dir: args.out.join(Run::name(init, seed)),
            })
        })
        .collect();
    Ok((base, runs))
}

/// The `getup train` of one run: its settings written to `experiment.toml`, always with
/// `--resume` (train starts a run that is not there yet, starts again one that died before its
/// first checkpoint, recovers a checkpoint a kill left half-renamed, and holds the run's lock).
fn train_command(
    exe: &Path,
    run: &Run,
    base: &TrainConfig,
    args: &ExperimentArgs,
) -> Result<Command> {
    let name = Run::name(&run.init, run.seed);
    let mut cfg = base.clone();
    cfg.robot = args.robot.clone();
    cfg.init = run.init.clone();
    cfg.seed = run.seed;
    std::fs::create_dir_all(&run.dir)?;
    let cfg_path = run.dir.join("experiment.toml");
    std::fs::write(&cfg_path, toml::to_string_pretty(&cfg)?)?;
    let mut cmd = Command::new(exe);
    cmd.arg("train")
        .arg("--config")
        .arg(&cfg_path)
        .arg("--out")
        .arg(&run.dir)
        .arg("--episodes")
        .arg(args.episodes.to_string())
        .arg("--resume");
    let ckpt = run.dir.join("checkpoint");
    if ckpt.is_dir() || ckpt.with_extension("old").is_dir() {
        println!("{name}: resuming at episode {}", run.episodes_done());
    } else {
        println!("{name}: training");
    }
    Ok(cmd)
}

pub fn experiment(args: &ExperimentArgs) -> Result<()> {
    let (base, runs) = plan(args)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    if args.summary_only {
        return summarise(args, &runs);
    }
    if args.slurm.slurm {
        return crate::slurm::write_jobs(args, &runs);
    }
    let exe = std::env::current_exe().context("locating the getup binary")?;
    if let Some(i) = args.run_index {
        return run_one(&exe, &runs, i, &base, args);
    }
    // The runs train in process groups of their own, so a Ctrl-C reaches this process only: it
    // passes each signal on to each run once (the first lets a run write its checkpoint, a
    // second ends it at once) and starts no more runs.
    crate::signals::count_signals();
    let mut running: Vec<(usize, Child)> = Vec::new();
    let mut next = 0;
    let mut passed_on = 0;
    loop {
        let signals = crate::signals::SIGNALS.load(std::sync::atomic::Ordering::SeqCst);
        if signals > passed_on {
            let signal = crate::signals::STOP_SIGNAL.load(std::sync::atomic::Ordering::SeqCst);
            for (_, child) in &running {
                // SAFETY: a signal to a child process of ours that has not been reaped yet.
                unsafe { libc::kill(child.id() as libc::pid_t, signal) };
            }
            if passed_on == 0 {
                println!(
                    "stopping: each running run writes its checkpoint; rerun the command to \
                     resume (a second Ctrl-C ends them at once)"
                );
            }
            passed_on = signals;
        }
        let stopping = passed_on > 0;
        // Reap finished children.
        let mut k = 0;
        while k < running.len() {
            if let Some(status) = running[k].1.try_wait()? {
                let (i, _) = running.remove(k);
                runs[i].unlock();
                let done = runs[i].episodes_done();
                println!(
                    "{}: {} ({done}/{} episodes)",
                    Run::name(&runs[i].init, runs[i].seed),
                    if status.success() {
                        "finished"
                    } else if stopping && matches!(status.code(), Some(130 | 143)) {
                        "stopped, its checkpoint written"
                    } else {
                        "stopped with an error, see train.log"
                    },
                    args.episodes
                );
            } else {
                k += 1;
            }
        }
        while !stopping && running.len() < args.jobs.max(1) && next < runs.len() {
            let i = next;
            next += 1;
            let run = &runs[i];
            let name = Run::name(&run.init, run.seed);
            if run.episodes_done() >= args.episodes {
                println!("{name}: done already");
                continue;
            }
            if !run.lock()? {
                println!("{name}: another process is training it");
                continue;
            }
            let mut cmd = train_command(&exe, run, &base, args)?;
            let log = std::fs::File::create(run.dir.join("train.log"))?;
            cmd.stdout(log.try_clone()?).stderr(log);
            std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
            running.push((i, cmd.spawn().context("starting getup train")?));
        }
        if stopping && running.is_empty() {
            let signal = crate::signals::STOP_SIGNAL.load(std::sync::atomic::Ordering::SeqCst);
            return Err(crate::signals::Stopped { signal }.into());
        }
        if running.is_empty() && next >= runs.len() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
    // Nothing left to pass a signal on to: a Ctrl-C during the summary ends it.
    crate::signals::default_signals();
    summarise(args, &runs)
}

/// One run of the matrix in this process's place (`exec`, so that a scheduler's SIGTERM reaches
/// `getup train`, which writes its checkpoint): a Slurm array task. Its log goes on after the
/// log of an earlier attempt (a requeued task).
fn run_one(
    exe: &Path,
    runs: &[Run],
    i: usize,
    base: &TrainConfig,
    args: &ExperimentArgs,
) -> Result<()> {
    use std::os::unix::process::CommandExt;
    let Some(run) = runs.get(i) else {
        bail!(
            "--run-index {i}: the matrix has {} runs (0 to {})",
            runs.len(),
            runs.len() - 1
        );
    };
    let name = Run::name(&run.init, run.seed);
    if run.episodes_done() >= args.episodes {
        println!("{name}: done already");
        return Ok(());
    }
    let mut cmd = train_command(exe, run, base, args)?;
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(run.dir.join("train.log"))?;
    cmd.stdout(log.try_clone()?).stderr(log);
    Err(anyhow::Error::new(cmd.exec()).context("starting getup train"))
}

/// The runs with a curve, split once for every measure: while any run has finished its
/// episodes, an unfinished run is left out of success.csv and comparison.md (its episodes would
/// cut every run's common window and its first stand short, and its `best/` is not yet its
/// result); while none has, all are measured. The bands of curves.png show every run.
struct Measured<'a> {
    runs: Vec<(&'a Run, Vec<CurveRow>)>,
    /// Every unfinished run, by name and episodes so far.
    unfinished: Vec<String>,
    /// No run has finished: `runs` are the unfinished ones.
    none_finished: bool,
}

impl<'a> Measured<'a> {
    fn split(curves: Vec<(&'a Run, Vec<CurveRow>)>, episodes: usize) -> Self {
        let (finished, unfinished): (Vec<_>, Vec<_>) =
            curves.into_iter().partition(|(_, c)| c.len() >= episodes);
        let names = unfinished
            .iter()
            .map(|(r, c)| format!("{} ({} episodes)", Run::name(&r.init, r.seed), c.len()))
            .collect();
        let none_finished = finished.is_empty();
        Self {
            runs: if none_finished { unfinished } else { finished },
            unfinished: names,
            none_finished,
        }
    }
}

/// Mean and standard deviation of the test return per initialisation and episode, over the
/// seeds that reached that episode; written as CSV and drawn with a band.
fn summarise(args: &ExperimentArgs, runs: &[Run]) -> Result<()> {
    let curves: Vec<(&Run, Vec<CurveRow>)> = runs
        .iter()
        .filter_map(|r| Some((r, read_curve(&r.dir.join("curve.csv")).ok()?)))
        .filter(|(_, c)| !c.is_empty())
        .collect();
    let mut csv =
        String::from("init,episode,mean_test_return,std_test_return,seeds,test_success_rate\n");
    let mut bands = Vec::new();
    for (k, init) in args.inits.iter().enumerate() {
        let mine: Vec<&Vec<CurveRow>> = curves
            .iter()
            .filter(|(r, _)| &r.init == init)
            .map(|(_, c)| c)
            .collect();
        let longest = mine.iter().map(|c| c.len()).max().unwrap_or(0);
        let mut points = Vec::new();
        for e in 0..longest {
            let at: Vec<&CurveRow> = mine.iter().filter_map(|c| c.get(e)).collect();
            let n = at.len() as f64;
            let mean = at.iter().map(|r| r.test_return).sum::<f64>() / n;
            let std = (at
                .iter()
                .map(|r| (r.test_return - mean).powi(2))
                .sum::<f64>()
                / n)
                .sqrt();
            let success = at.iter().filter(|r| r.test_success).count() as f64 / n;
            csv += &format!("{init},{},{mean},{std},{},{success}\n", e + 1, at.len());
            points.push(((e + 1) as f64, mean, std));
        }
        bands.push(Band {
            name: format!(
                "{init} ({} seed{})",
                mine.len(),
                if mine.len() == 1 { "" } else { "s" }
            ),
            color: crate::plot::PALETTE[k % crate::plot::PALETTE.len()],
            points,
        });
    }
    std::fs::write(args.out.join("summary.csv"), csv)?;
    band_chart(
        &args.out.join("curves.png"),
        &format!(
            "{}: deterministic test rollout, mean +/- std over seeds",
            args.robot
        ),
        "training episode",
        "return (10 s episode)",
        &bands,
    )?;
    println!(
        "wrote {} and {}",
        args.out.join("curves.png").display(),
        args.out.join("summary.csv").display()
    );
    let measured = Measured::split(curves, args.episodes);
    let rates = if args.eval_runs > 0 {
        let evaluated: Vec<&Run> = measured.runs.iter().map(|(r, _)| *r).collect();
        success_rates(args, &evaluated)?
    } else {
        Vec::new()
    };
    compare(args, &measured, &rates)
}

/// `comparison.md`: each init's measures over its seeds (mean +/- std) and Welch's p of each
/// init against the first (`getup_task::comparison`), printed too.
fn compare(args: &ExperimentArgs, measured: &Measured, rates: &[SeedRates]) -> Result<()> {
    let Some(common) = measured.runs.iter().map(|(_, c)| c.len()).min() else {
        return Ok(());
    };
    let groups: Vec<Group> = args
        .inits
        .iter()
        .map(|init| Group {
            init: init.to_string(),
            runs: measured
                .runs
                .iter()
                .filter(|(r, _)| &r.init == init)
                .map(|(r, c)| {
                    let rate = rates.iter().find(|x| &x.init == init && x.seed == r.seed);
                    RunMeasures {
                        success_rate: rate.map(|x| x.success_rate),
                        on_all_feet_rate: rate.map(|x| x.on_all_feet_rate),
                        on_all_feet_within_limits_rate: rate
                            .map(|x| x.on_all_feet_within_limits_rate),
                        ..RunMeasures::from_curve(r.seed, c, common)
                    }
                })
                .collect(),
        })
        .filter(|g| !g.runs.is_empty())
        .collect();
    let mut table = comparison_markdown(&groups, common);
    if !measured.unfinished.is_empty() {
        let (n, named) = (args.episodes, measured.unfinished.join(", "));
        table += &if measured.none_finished {
            format!(
                "\nNo run has finished its {n} episodes; the table is over all of them: {named}.\n"
            )
        } else {
            format!("\nUnfinished runs, of {n} episodes, left out of the table: {named}.\n")
        };
    }
    let path = args.out.join("comparison.md");
    std::fs::write(
        &path,
        format!("# {}: initialisations compared\n\n{table}", args.robot),
    )?;
    println!("{table}wrote {}", path.display());
    Ok(())
}

/// One run's evaluated rates (IV.E and the stance test) over the experiment's seeded falls.
struct SeedRates {
    init: InitMode,
    seed: u64,
    success_rate: f64,
    on_all_feet_rate: f64,
    on_all_feet_within_limits_rate: f64,
}

/// Each init's success rate over its runs' `best/` policies (else `policy/`) and the same seeded
/// falls, per seed and in all: `success.csv`, and `success.json` with every run.
fn success_rates(args: &ExperimentArgs, runs: &[&Run]) -> Result<Vec<SeedRates>> {
    let setup = EvalSetup {
        init: InitMode::Rsi,
        conditions: Default::default(),
        randomize: None,
    };
    let mut csv = String::from(
        "init,seed,successes,runs,success_rate,on_all_feet,within_limits,on_all_feet_within_limits\n",
    );
    let mut summaries = Vec::new();
    let mut rates = Vec::new();
    for init in &args.inits {
        let trained: Vec<&Run> = runs
            .iter()
            .copied()
            .filter(|r| &r.init == init && policy_dir(&r.dir).join("policy.json").is_file())
            .collect();
        if trained.is_empty() {
            continue;
        }
        let dirs: Vec<PathBuf> = trained.iter().map(|r| r.dir.clone()).collect();
        let summary = evaluate_policies(&dirs, args.eval_runs, &setup)?;
        for run in &trained {
            let policy = policy_dir(&run.dir).display().to_string();
            let mine: Vec<_> = summary
                .results
                .iter()
                .filter(|r| r.policy == policy)
                .collect();
            let stood = mine.iter().filter(|r| r.success).count();
            let on_all_feet = mine.iter().filter(|r| r.on_all_feet).count();
            let within = mine.iter().filter(|r| r.within_limits).count();
            let both = mine
                .iter()
                .filter(|r| r.on_all_feet && r.within_limits)
                .count();
            let share = |k: usize| k as f64 / mine.len().max(1) as f64;
            csv += &format!(
                "{init},{},{stood},{},{},{on_all_feet},{within},{both}\n",
                run.seed,
                mine.len(),
                share(stood)
            );
            rates.push(SeedRates {
                init: init.clone(),
                seed: run.seed,
                success_rate: share(stood),
                on_all_feet_rate: share(on_all_feet),
                on_all_feet_within_limits_rate: share(both),
            });
        }
        csv += &format!(
            "{init},all,{},{},{},{},{},{}\n",
            summary.successes,
            summary.runs,
            summary.success_rate,
            summary.on_all_feet,
            summary.within_limits,
            summary.on_all_feet_within_limits
        );
        println!(
            "{init}: {}/{} random falls stood up ({} policies x {} runs, success rate {:.3})",
            summary.successes,
            summary.runs,
            trained.len(),
            args.eval_runs,
            summary.success_rate
        );
        summaries.push(summary);
    }
    std::fs::write(args.out.join("success.csv"), csv)?;
    std::fs::write(
        args.out.join("success.json"),
        serde_json::to_string_pretty(&summaries)?,
    )?;
    println!("wrote {}", args.out.join("success.csv").display());
    Ok(rates)
}
