//! `getup experiment --slurm`: the experiment matrix as Slurm jobs, written into `<out>/slurm/`:
//! - `train.sbatch`, a job array with one task per (initialisation, seed) run: each task is
//!   `getup experiment ... --run-index $SLURM_ARRAY_TASK_ID`, which trains that run, resuming it
//!   from its checkpoint when it has one, so a requeued or preempted task continues where it was
//!   (`--requeue`; Slurm's SIGTERM makes `getup train` write its checkpoint first);
//! - `summary.sbatch`, `getup experiment ... --summary-only` (summary.csv, curves.png,
//!   success.csv, comparison.md), to run after every task of the array succeeded (`--dependency=afterok`);
//! - `submit.sh`, which submits the two so; `--submit` runs it.
//!
//! A task that fails or reaches its time limit (told to stop 5 minutes before it, so its
//! checkpoint is written) leaves the summary's dependency unmet: Slurm cancels the summary, and
//! `submit.sh` again continues (finished runs return at once, the others resume).
//!
//! The scripts name the getup binary and the folders by absolute path: on a cluster they must be
//! on a file system the compute nodes share.

use crate::experiment::{ExperimentArgs, Run};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug, Clone)]
pub struct SlurmArgs {
    /// Write the matrix as Slurm jobs into <out>/slurm (a job array, one task per run, then a
    /// summary job after it) instead of training here.
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: also submit them (sbatch).
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    /// Slurm partition of every job (default: the cluster's).
    #[arg(long, requires = "slurm")]
    pub partition: Option<String>,
    /// CPUs of each training task (getup trains on as many threads).
    #[arg(long, requires = "slurm", default_value_t = 2, value_parser = crate::numbers::count)]
    pub cpus_per_task: usize,
    /// Memory of each training task, as sbatch takes it (the replay buffer of 1e6 transitions
    /// of A1 is about 0.5 GB).
    #[arg(long, requires = "slurm", default_value = "4G")]
    pub mem: String,
    /// Time limit of each training task, as sbatch takes it (e.g. 4:00:00); a task that
    /// reaches it stops with its checkpoint written, and a resubmission resumes it.
    #[arg(long, requires = "slurm")]
    pub time: Option<String>,
}

/// The folder of the job scripts.
pub fn jobs_dir(out: &Path) -> PathBuf {
    out.join("slurm")
}

/// `text` as one shell word.
fn quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

fn absolute(path: &Path) -> Result<PathBuf> {
    std::path::absolute(path).with_context(|| format!("{}: no absolute path", path.display()))
}

/// The `getup experiment` arguments that define the matrix, by absolute path (the settings file
/// copied beside the scripts, so the jobs read what was submitted).
fn matrix_args(args: &ExperimentArgs, jobs: &Path) -> Result<Vec<String>> {
    // A robot given as a folder (a user's own robot) must be found from the compute node.
    let robot = match Path::new(&args.robot) {
        p if p.exists() => absolute(p)?.display().to_string(),
        _ => args.robot.clone(),
    };
    let mut words = vec!["experiment".to_string(), "--robot".into(), robot];
    words.push("--inits".into());
    words.extend(args.inits.iter().map(|i| i.to_string()));
    words.push("--seeds".into());
    words.extend(args.seeds.iter().map(|s| s.to_string()));
    words.extend([
        "--episodes".into(),
        args.episodes.to_string(),
        "--eval-runs".into(),
        args.eval_runs.to_string(),
        "--out".into(),
        absolute(&args.out)?.display().to_string(),
    ]);
    if let Some(config) = &args.config {
        let copy = jobs.join("config.toml");
        // Written again from that very copy (a resubmission), it stays as it is.
        let same = std::fs::canonicalize(config).ok() == std::fs::canonicalize(&copy).ok();
        if !same {
            std::fs::copy(config, &copy)
                .with_context(|| format!("copying {} to {}", config.display(), copy.display()))?;
        }
        words.extend(["--config".into(), copy.display().to_string()]);
    }
    Ok(words)
}

/// Writes the job scripts (and with `--submit` submits them).
pub fn write_jobs(args: &ExperimentArgs, runs: &[Run]) -> Result<()> {
    let s = &args.slurm;
    let jobs = absolute(&jobs_dir(&args.out))?;
    // `#SBATCH` lines take no quoting, and sbatch reads `%` in a file name as a pattern.
    let plain = jobs.display().to_string();
    if plain.chars().any(|c| c.is_whitespace() || c == '%') {
        bail!("--out {plain}: Slurm's #SBATCH --output cannot name a folder with spaces or `%`");
    }
    std::fs::create_dir_all(&jobs).with_context(|| format!("creating {}", jobs.display()))?;
    let exe = std::env::current_exe().context("locating the getup binary")?;
    let getup = quote(&exe.display().to_string());
    let matrix = matrix_args(args, &jobs)?
        .iter()
        .map(|w| quote(w))
        .collect::<Vec<_>>()
        .join(" ");
    let robot = Path::new(&args.robot)
        .file_name()
        .map_or("experiment".into(), |n| n.to_string_lossy());
    let robot: String = robot
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let name = format!("getup-{robot}");
    let mut options = String::new();
    if let Some(p) = &s.partition {
        options += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &s.time {
        options += &format!("#SBATCH --time={t}\n");
    }
    let mut train = format!(
        "#!/bin/bash\n\
         # getup experiment: one array task per (initialisation, seed) run.\n\
         #SBATCH --job-name={name}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --mem={mem}\n\
         #SBATCH --requeue\n\
         #SBATCH --open-mode=append\n\
         #SBATCH --output={out}/train-%a.out\n",
        last = runs.len() - 1,
        cpus = s.cpus_per_task,
        mem = s.mem,
        out = jobs.display(),
    );
    if s.time.is_some() {
        // Five minutes before the limit getup is told to stop: it ends the episode in progress
        // and writes its checkpoint; `submit.sh` again goes on from there.
        train += "#SBATCH --signal=B:TERM@300\n";
    }
    train += &options;
    train += "# Tasks, in order:\n";
    for (i, run) in runs.iter().enumerate() {
        train += &format!("#   {i}: {}\n", Run::name(&run.init, run.seed));
    }
    train += &format!(
        "export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"\n\
         exec {getup} {matrix} --run-index \"$SLURM_ARRAY_TASK_ID\"\n",
        cpus = s.cpus_per_task
    );
    let summary = format!(
        "#!/bin/bash\n\
         # getup experiment: the summary of every run, after the array.\n\
         #SBATCH --job-name={name}-summary\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --mem={mem}\n\
         #SBATCH --output={out}/summary.out\n\
         #SBATCH --kill-on-invalid-dep=yes\n\
         {options}\
         export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"\n\
         exec {getup} {matrix} --summary-only\n",
        cpus = s.cpus_per_task,
        mem = s.mem,
        out = jobs.display(),
    );
    let submit = "#!/bin/bash\n\
         # Submits the training array, then the summary to run once every task succeeded.\n\
         set -euo pipefail\n\
         cd \"$(dirname \"$0\")\"\n\
         train=$(sbatch --parsable train.sbatch)\n\
         train=${train%%;*}\n\
         summary=$(sbatch --parsable --dependency=afterok:\"$train\" summary.sbatch)\n\
         echo \"training array $train, summary $summary\"\n";
    for (file, text) in [
        ("train.sbatch", train.as_str()),
        ("summary.sbatch", summary.as_str()),
        ("submit.sh", submit),
    ] {
        let path = jobs.join(file);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    println!(
        "wrote {0}/train.sbatch ({1} array tasks), {0}/summary.sbatch and {0}/submit.sh",
        jobs.display(),
        runs.len()
    );
    if !s.submit {
        println!("submit with: bash {}/submit.sh", jobs.display());
        return Ok(());
    }
    let out = std::process::Command::new("bash")
        .arg(jobs.join("submit.sh"))
        .output()
        .context("running submit.sh (is sbatch on PATH?)")?;
    if !out.status.success() {
        bail!(
            "{}: {}",
            jobs.join("submit.sh").display(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    print!("submitted: {}", String::from_utf8_lossy(&out.stdout));
    Ok(())
}
