//! Long work with the GIL released, stoppable by Ctrl-C: the work runs on a thread of its own
//! while the calling thread, detached from Python, waits for it; every [`SIGNAL_POLL`] it
//! attaches to look for a pending signal and, if there is one, sets the work's stop flag (the
//! run or the cell stops after its current step; other work in the process goes on). The
//! signal's exception is raised again by `check_signals` when the binding returns to Python.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use pyo3::prelude::*;

/// How often the waiting thread looks for a pending signal.
pub const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// `work` done on a thread of its own, `stop` set when Python has a signal pending; called
/// with the GIL released (inside `py.detach`).
pub fn watched<T: Send>(stop: &AtomicBool, work: impl FnOnce() -> T + Send) -> T {
    let waiter = std::thread::current();
    std::thread::scope(|s| {
        let worker = s.spawn(move || {
            let r = work();
            waiter.unpark();
            r
        });
        while !worker.is_finished() {
            std::thread::park_timeout(SIGNAL_POLL);
            if !stop.load(Ordering::Relaxed) && Python::attach(|py| py.check_signals().is_err()) {
                stop.store(true, Ordering::Relaxed);
            }
        }
        worker.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    })
}
