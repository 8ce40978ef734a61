//! Simulation work with the GIL released: the work runs on a thread of its own while the
//! calling thread waits without the GIL, waking every [`SIGNAL_POLL`] to let Python
//! handle its signals. A KeyboardInterrupt (Ctrl-C, Jupyter's interrupt) sets the
//! work's [`Interrupt`] flag, the work stops at its next sample, and the exception is
//! raised once it has. A panic of the work becomes a `WecError`, never a crash.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use pyo3::prelude::*;
use wec::interrupt::{Interrupt, SIGINT_EXIT_CODE};

use crate::errors::{Failure, Kind};

/// How often the waiting thread lets Python check for signals.
const SIGNAL_POLL: Duration = Duration::from_millis(100);

/// Runs `work(interrupt)` without the GIL on another thread; raises KeyboardInterrupt
/// when Python signalled one while it ran (after the work has stopped), the work's
/// failure as its exception, a panic as `WecError`.
pub(crate) fn detached<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&Interrupt) -> Result<T, Failure> + Send,
{
    let interrupt = Interrupt::never();
    let mut raised: Option<PyErr> = None;
    let outcome = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = mpsc::channel();
            let flag = &interrupt;
            scope.spawn(move || {
                let r = catch_unwind(AssertUnwindSafe(|| work(flag)));
                let _ = tx.send(r);
            });
            loop {
                match rx.recv_timeout(SIGNAL_POLL) {
                    Ok(r) => return r.map_err(panic_failure),
                    Err(RecvTimeoutError::Timeout) => {
                        if raised.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                interrupt.trigger(SIGINT_EXIT_CODE);
                                raised = Some(e);
                            }
                        }
                    }
                    Err(RecvTimeoutError::Disconnected) => {
                        return Err(Failure::new(
                            Kind::Wec,
                            "the simulation thread ended without a result",
                        ))
                    }
                }
            }
        })
    });
    if let Some(e) = raised {
        return Err(e);
    }
    match outcome {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(f)) | Err(f) => Err(f.into_pyerr(py)),
    }
}

fn panic_failure(payload: Box<dyn std::any::Any + Send>) -> Failure {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into());
    Failure::new(
        Kind::Wec,
        format!("internal error of the twin (a bug; please report it): {what}"),
    )
}
