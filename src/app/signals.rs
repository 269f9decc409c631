//! Stopping a render by a signal. Ctrl-C (SIGINT) and `kill` (SIGTERM) set a flag that the
//! render loops check between samples; the run then writes what it has and exits with the
//! shell's status for that signal, `128 + number` (130, 143). A second signal ends the
//! process at once.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use signal_hook::consts::{SIGINT, SIGTERM};

/// The flag the signals set, and which signal it was.
#[derive(Clone, Debug, Default)]
pub struct Interrupt {
    cancel: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

impl Interrupt {
    /// Catches SIGINT and SIGTERM from now on.
    pub fn install() -> std::io::Result<Interrupt> {
        let i = Interrupt::default();
        for sig in [SIGINT, SIGTERM] {
            // Registered first, so it sees the flag as it was before this signal: set by
            // an earlier one, it ends the process
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, i.cancel.clone())?;
            signal_hook::flag::register_usize(sig, i.signal.clone(), sig as usize)?;
            signal_hook::flag::register(sig, i.cancel.clone())?;
        }
        Ok(i)
    }

    /// The flag the renderers check: true once a signal came.
    pub fn flag(&self) -> &AtomicBool {
        &self.cancel
    }

    /// The exit status for the signal that came (`128 + number`), if one did.
    pub fn exit_status(&self) -> Option<i32> {
        match self.signal.load(Ordering::Relaxed) {
            0 => None,
            sig => Some(128 + sig as i32),
        }
    }
}
