//! Interrupts: a signal (SIGINT, SIGTERM, SIGHUP) in the CLI, or a pending
//! `KeyboardInterrupt` in Python, stops a run between two steps. The run then finishes its
//! log with what was simulated and `/status` = "interrupted" (docs/logs.md), instead of
//! leaving a file that no MCAP reader opens.
//!
//! The run polls an [`Interrupt`] check at most every [`POLL_PERIOD`] of wall time, so the
//! check may be costly (Python takes the GIL for it).

use std::sync::Arc;
#[cfg(unix)]
use std::sync::atomic::AtomicBool;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// How often a run asks its interrupt check (wall time).
pub const POLL_PERIOD: Duration = Duration::from_millis(50);

/// A check that answers `Some(reason)` once the run should stop ("SIGINT", ...).
#[derive(Clone)]
pub struct Interrupt(Arc<dyn Fn() -> Option<String> + Send + Sync>);

impl std::fmt::Debug for Interrupt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Interrupt(..)")
    }
}

impl Interrupt {
    /// Wraps a check.
    pub fn new(check: impl Fn() -> Option<String> + Send + Sync + 'static) -> Self {
        Interrupt(Arc::new(check))
    }

    /// Asks the check.
    pub fn check(&self) -> Option<String> {
        (self.0)()
    }
}

/// Asks an [`Interrupt`] no more often than every [`POLL_PERIOD`].
#[derive(Debug)]
pub struct Poller<'a> {
    interrupt: Option<&'a Interrupt>,
    last: Instant,
}

impl<'a> Poller<'a> {
    /// A poller of `interrupt` (None: never interrupted).
    pub fn new(interrupt: Option<&'a Interrupt>) -> Self {
        Poller {
            interrupt,
            last: Instant::now(),
        }
    }

    /// `Some(reason)` when the interrupt fired (checked at most every [`POLL_PERIOD`]).
    pub fn poll(&mut self) -> Option<String> {
        let i = self.interrupt?;
        if self.last.elapsed() < POLL_PERIOD {
            return None;
        }
        self.last = Instant::now();
        i.check()
    }
}

/// The name of a signal number ("SIGINT", ...).
pub fn signal_name(sig: i32) -> String {
    match sig {
        1 => "SIGHUP".into(),
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}

/// Whether `sig`'s current disposition is SIG_IGN (asked with `sigaction` without changing
/// it).
#[cfg(unix)]
#[allow(unsafe_code)] // sigaction has no safe wrapper in the dependencies; it only reads.
pub fn inherited_ignored(sig: i32) -> bool {
    // SAFETY: sigaction with a null new action only reads the disposition into `old`, a
    // zeroed, properly sized struct.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(sig, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN
    }
}

/// Handlers for SIGINT, SIGTERM and SIGHUP that record the signal instead of killing the
/// process (the CLI installs them). A second SIGINT or SIGTERM while the first is being
/// handled ends the process at once (exit 128 + signal), as users expect of a second Ctrl-C.
/// A signal the process inherited as ignored (SIGHUP under `nohup`, SIGINT of a background
/// job) keeps being ignored: whoever started the run asked for that.
#[derive(Debug, Clone)]
pub struct Signals {
    received: Arc<AtomicUsize>,
}

impl Signals {
    /// Installs the handlers.
    #[cfg(unix)]
    pub fn install() -> std::io::Result<Self> {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let received = Arc::new(AtomicUsize::new(0));
        let twice = Arc::new(AtomicBool::new(false));
        for sig in [SIGINT, SIGTERM, SIGHUP] {
            if inherited_ignored(sig) {
                continue;
            }
            // Order matters: the shutdown only fires when `twice` was set by an earlier signal.
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&twice))?;
            signal_hook::flag::register(sig, Arc::clone(&twice))?;
            signal_hook::flag::register_usize(sig, Arc::clone(&received), sig as usize)?;
        }
        Ok(Signals { received })
    }

    /// Without Unix signals: a flag nothing sets.
    #[cfg(not(unix))]
    pub fn install() -> std::io::Result<Self> {
        Ok(Signals {
            received: Arc::new(AtomicUsize::new(0)),
        })
    }

    /// The signal received, if any.
    pub fn received(&self) -> Option<i32> {
        match self.received.load(Ordering::SeqCst) {
            0 => None,
            s => Some(s as i32),
        }
    }

    /// An [`Interrupt`] that fires once a signal was received.
    pub fn interrupt(&self) -> Interrupt {
        let s = self.clone();
        Interrupt::new(move || s.received().map(signal_name))
    }
}
