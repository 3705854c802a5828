//! Long calls without the GIL that stop on Ctrl-C.
//!
//! The work runs on a scoped thread with a stop flag; the calling thread, with the GIL
//! released, wakes every 50 ms (or when the work ends) to let Python handle signals. A
//! pending `KeyboardInterrupt` sets the flag, waits for the work to wind down and is
//! raised.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use pyo3::prelude::*;

/// Runs `work(stop)` without the GIL; `stop` is set when Python has a pending signal
/// whose handler raised, and that exception is returned after `work` returns.
pub fn interruptible<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&AtomicBool) -> T + Send,
{
    interruptible_with(py, &AtomicBool::new(false), work)
}

/// [`interruptible`] with the caller's stop flag (which others may also set).
pub fn interruptible_with<T, F>(py: Python<'_>, stop: &AtomicBool, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&AtomicBool) -> T + Send,
{
    let (out, raised) = py.detach(|| {
        std::thread::scope(|s| {
            let caller = std::thread::current();
            let handle = s.spawn(move || {
                let out = work(stop);
                caller.unpark();
                out
            });
            let mut raised = None;
            while !handle.is_finished() {
                std::thread::park_timeout(Duration::from_millis(50));
                if raised.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    stop.store(true, Ordering::Relaxed);
                    raised = Some(e);
                }
            }
            (handle.join(), raised)
        })
    });
    if let Some(e) = raised {
        return Err(e);
    }
    out.map_err(|_| pyo3::exceptions::PyRuntimeError::new_err("the run panicked"))
}
