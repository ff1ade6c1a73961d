//! Long work (a run, a campaign) on its own thread with the GIL released, while the
//! calling thread keeps Python responsive: it checks for signals every 50 ms and reports
//! progress. Ctrl-C (or a progress callback that raises) sets the work's stop flag — the
//! run ends after its period and flushes its outputs, as the command line's does — and
//! the exception is raised once the work has returned.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;

/// How often the waiting thread looks at Python's signals.
const POLL: Duration = Duration::from_millis(50);

/// Progress as the work reports it: units done, and the total.
#[derive(Default)]
pub struct Progress {
    pub done: AtomicUsize,
    pub total: AtomicUsize,
}

/// Runs `work`, stopping it through `stop` on a Python exception (see the module).
pub fn interruptible<T: Send>(
    py: Python<'_>,
    stop: &AtomicBool,
    progress: &Progress,
    on_progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel::<()>();
        let handle = scope.spawn(move || {
            let out = work();
            let _ = tx.send(());
            out
        });
        let mut raised: Option<PyErr> = None;
        let mut rx = Some(rx);
        let mut shown = usize::MAX;
        loop {
            let waiting = rx.take().expect("the receiver comes back every poll");
            let (back, finished) = py.detach(move || {
                let r = waiting.recv_timeout(POLL);
                let finished = !matches!(r, Err(mpsc::RecvTimeoutError::Timeout));
                (waiting, finished)
            });
            rx = Some(back);
            let done = progress.done.load(Ordering::Relaxed);
            if let (Some(f), true, None) = (on_progress, done != shown, &raised) {
                shown = done;
                let total = progress.total.load(Ordering::Relaxed);
                if let Err(e) = f.call1((done, total)) {
                    stop.store(true, Ordering::Relaxed);
                    raised = Some(e);
                }
            }
            if finished {
                break;
            }
            if raised.is_none() {
                if let Err(e) = py.check_signals() {
                    stop.store(true, Ordering::Relaxed);
                    raised = Some(e);
                }
            }
        }
        let out = py.detach(|| handle.join());
        match (raised, out) {
            (Some(e), _) => Err(e),
            (None, Ok(v)) => Ok(v),
            (None, Err(_)) => Err(crate::errors::run_error(py, "the run's thread panicked")),
        }
    })
}
