//! A training run's folder: one process at a time (an exclusive lock), and always either
//! resumable or restartable.

use anyhow::{Context, Result, bail};
use std::io::{Read, Seek, Write};
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};

/// The lock file inside a run folder; it holds the PID of the process training there.
pub const LOCK_FILE: &str = ".lock";

/// An exclusive lock on a run folder, held while the value lives (the kernel drops it when the
/// process ends, however it ends, so a killed run leaves no stale lock).
pub struct RunLock {
    _file: std::fs::File,
}

impl RunLock {
    /// Locks `dir` (creating it), or says which process holds it.
    pub fn acquire(dir: &Path) -> Result<RunLock> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join(LOCK_FILE);
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .with_context(|| format!("opening {}", path.display()))?;
        // SAFETY: flock on a file descriptor this function owns.
        let locked = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0;
        if !locked {
            let mut holder = String::new();
            file.read_to_string(&mut holder).ok();
            bail!(
                "{} is in use by another getup process (PID {}); wait for it to end, or choose \
                 another --out",
                dir.display(),
                holder.trim()
            );
        }
        file.set_len(0)?;
        file.rewind()?;
        write!(file, "{}", std::process::id())?;
        file.flush()?;
        Ok(RunLock { _file: file })
    }
}

/// Files a run writes into its folder (besides the lock): what `--restart` removes.
fn run_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let path = entry?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let ours = matches!(
            name,
            "config.toml" | "curve.csv" | "curve.png" | "stood-from.png"
        ) || ["checkpoint", "policy", "best"]
            .iter()
            .any(|d| name == *d || name.starts_with(&format!("{d}.")))
            || (name.starts_with("config-to-episode-") && name.ends_with(".toml"))
            || name.ends_with(".tmp");
        if ours {
            files.push(path);
        }
    }
    Ok(files)
}

/// Removes the run in `dir` (for `train --restart`); other files there are left alone.
pub fn remove_run(dir: &Path) -> Result<()> {
    if !dir.is_dir() {
        return Ok(());
    }
    for path in run_files(dir)? {
        let removed = if path.is_dir() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        removed.with_context(|| format!("removing {}", path.display()))?;
    }
    Ok(())
}

/// Puts back a checkpoint that a kill between the two renames of an atomic write left only as
/// `checkpoint.old`, and removes a half-written `checkpoint.tmp`. Returns whether a checkpoint
/// is there.
pub fn recover_checkpoint(ckpt: &Path) -> Result<bool> {
    let (old, tmp) = (ckpt.with_extension("old"), ckpt.with_extension("tmp"));
    if !ckpt.is_dir() && old.is_dir() {
        std::fs::rename(&old, ckpt)
            .with_context(|| format!("recovering {} from {}", ckpt.display(), old.display()))?;
        eprintln!(
            "recovered {} from {} (a write was cut short)",
            ckpt.display(),
            old.display()
        );
    }
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).with_context(|| format!("removing {}", tmp.display()))?;
    }
    Ok(ckpt.is_dir())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("getup-run-{name}-{}", std::process::id()));
        std::fs::remove_dir_all(&d).ok();
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_checkpoint_left_only_as_old_is_recovered() {
        let d = folder("recover");
        let ckpt = d.join("checkpoint");
        std::fs::create_dir_all(ckpt.with_extension("old")).unwrap();
        std::fs::write(ckpt.with_extension("old").join("trainer.json"), "{}").unwrap();
        std::fs::create_dir_all(ckpt.with_extension("tmp")).unwrap();
        assert!(recover_checkpoint(&ckpt).unwrap());
        assert!(ckpt.join("trainer.json").is_file());
        assert!(!ckpt.with_extension("old").exists() && !ckpt.with_extension("tmp").exists());
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn restart_removes_the_run_and_nothing_else() {
        let d = folder("restart");
        for f in [
            "config.toml",
            "curve.csv",
            "notes.txt",
            "config-to-episode-5.toml",
        ] {
            std::fs::write(d.join(f), "x").unwrap();
        }
        for sub in ["checkpoint", "best", "policy.tmp", "analysis"] {
            std::fs::create_dir_all(d.join(sub)).unwrap();
        }
        remove_run(&d).unwrap();
        let mut left: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        left.sort();
        assert_eq!(left, ["analysis", "notes.txt"]);
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn a_second_lock_on_a_folder_is_refused_with_the_holders_pid() {
        let d = folder("lock");
        let first = RunLock::acquire(&d).unwrap();
        let err = RunLock::acquire(&d).err().unwrap().to_string();
        assert!(
            err.contains(&format!("PID {}", std::process::id())),
            "{err}"
        );
        drop(first);
        RunLock::acquire(&d).unwrap();
        std::fs::remove_dir_all(&d).ok();
    }
}
