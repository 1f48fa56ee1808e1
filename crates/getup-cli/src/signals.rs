//! SIGINT and SIGTERM during `getup train`: the first asks the run to stop after the episode in
//! progress (its checkpoint written), a second ends the process at once. `getup experiment`
//! counts them instead ([`count_signals`]) and passes each on to its runs, starting no more: the
//! first lets them write their checkpoints, a second ends them at once.

/// Set by the first SIGINT or SIGTERM: training stops after the episode in progress and writes
/// its checkpoint (nothing is lost); a second signal ends the process at once.
pub(crate) static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
/// The signal that asked for the stop.
pub(crate) static STOP_SIGNAL: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(0);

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

pub(crate) fn stop_on_signals() {
    let handler = request_stop as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only touches an atomic and calls _exit, both async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// Signals received since [`count_signals`] (the last one's number in `STOP_SIGNAL`).
pub(crate) static SIGNALS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

extern "C" fn count_signal(signal: libc::c_int) {
    STOP_SIGNAL.store(signal, std::sync::atomic::Ordering::SeqCst);
    SIGNALS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
}

/// SIGINT and SIGTERM only counted (`SIGNALS`): the process goes on and decides what to do.
pub(crate) fn count_signals() {
    let handler = count_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only touches atomics, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// SIGINT and SIGTERM back to their default action (end the process).
pub(crate) fn default_signals() {
    // SAFETY: restoring the default disposition.
    unsafe {
        libc::signal(libc::SIGINT, libc::SIG_DFL);
        libc::signal(libc::SIGTERM, libc::SIG_DFL);
    }
}
