//! Ctrl-C (SIGINT), SIGTERM and SIGHUP: the first sets a flag that the running command
//! checks between steps and trials, so it stops and writes what it has finished; the
//! second exits at once with 130 (every file antcov writes is renamed into place only when
//! complete, so that leaves no truncated file behind).

use std::sync::atomic::{AtomicBool, Ordering};

/// Sets `stop` on the first signal (saying `what` on stderr: what happens next); a second
/// signal exits with 130.
pub fn install(stop: &'static AtomicBool, what: &'static str) {
    let installed = ctrlc::set_handler(move || {
        if stop.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        crate::error::warn(format_args!(
            "\nantcov: stopping: {what} (Ctrl-C again to quit at once)"
        ));
    });
    if let Err(e) = installed {
        crate::error::warn(format_args!("antcov: Ctrl-C will not stop cleanly: {e}"));
    }
}
