//! Ctrl-C (SIGINT) and SIGTERM as a flag a run polls, so that an interrupted run stops at
//! its next sample and finishes its files. A second signal while the first is being
//! handled ends the process at once (exit 130 / 143).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

/// The exit code of a run stopped by SIGINT (128 + 2).
pub const SIGINT_EXIT_CODE: u8 = 130;
/// The exit code of a run stopped by SIGTERM (128 + 15).
pub const SIGTERM_EXIT_CODE: u8 = 143;

/// The process's interrupt flag: 0 while no signal came, else the exit code to use.
#[derive(Debug, Clone)]
pub struct Interrupt {
    code: Arc<AtomicUsize>,
}

static INSTALLED: OnceLock<Result<Interrupt, String>> = OnceLock::new();

impl Interrupt {
    /// Installs the handlers (once per process) and returns the flag.
    pub fn install() -> Result<Interrupt, String> {
        INSTALLED.get_or_init(install_handlers).clone()
    }

    /// A flag no signal sets (for tests and embedding).
    pub fn never() -> Interrupt {
        Interrupt {
            code: Arc::new(AtomicUsize::new(0)),
        }
    }

    /// Sets the flag as the signal with this exit code would (an embedding that handles
    /// its own signals, e.g. the Python package on KeyboardInterrupt).
    pub fn trigger(&self, code: u8) {
        self.code.store(usize::from(code.max(1)), Ordering::Relaxed);
    }

    /// The exit code of the signal received, if one came.
    pub fn received(&self) -> Option<u8> {
        match self.code.load(Ordering::Relaxed) {
            0 => None,
            c => Some(u8::try_from(c).unwrap_or(1)),
        }
    }

    /// The signal's name, for messages.
    pub fn name(&self) -> &'static str {
        match self.received() {
            Some(SIGTERM_EXIT_CODE) => "SIGTERM",
            Some(_) => "SIGINT (Ctrl-C)",
            None => "no signal",
        }
    }
}

fn install_handlers() -> Result<Interrupt, String> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    use signal_hook::flag;
    let code = Arc::new(AtomicUsize::new(0));
    let seen = Arc::new(AtomicBool::new(false));
    for (signal, exit) in [(SIGINT, SIGINT_EXIT_CODE), (SIGTERM, SIGTERM_EXIT_CODE)] {
        // Order matters: the shutdown check runs before the flag is set, so only a second
        // signal exits at once.
        flag::register_conditional_shutdown(signal, i32::from(exit), Arc::clone(&seen))
            .and_then(|_| flag::register(signal, Arc::clone(&seen)))
            .and_then(|_| flag::register_usize(signal, Arc::clone(&code), usize::from(exit)))
            .map_err(|e| format!("cannot install the signal handlers: {e}"))?;
    }
    Ok(Interrupt { code })
}
