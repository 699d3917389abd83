//! Stopping runs from outside: an [`Interrupt`] is a handle a caller gives to the runs it starts
//! (a run, a sweep's points, a calibration's evaluations) and sets to stop them. Every running loop
//! sees it at its next control sample; sweeps and calibrations check it between runs.
//!
//! Each caller owns its own: the command line makes one for the process and sets it from its
//! signal handler, a long-lived caller (the Python package, a test) makes one per run, so a stop
//! asked of one run never leaks into the next.

use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Arc;

/// A stop request shared by the runs it was given to; clones share the request.
#[derive(Clone, Debug, Default)]
pub struct Interrupt(Arc<AtomicI32>);

impl Interrupt {
    /// A handle nobody has asked to stop yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks every run holding this handle to stop; `signal` is the signal number that asked (0 for
    /// none). The first request is kept.
    pub fn request(&self, signal: i32) {
        let _ = self.0.compare_exchange(0, signal.max(1), Ordering::SeqCst, Ordering::SeqCst);
    }

    /// The signal that asked for a stop (1 when none was named), if one did.
    pub fn requested(&self) -> Option<i32> {
        match self.0.load(Ordering::Relaxed) {
            0 => None,
            s => Some(s),
        }
    }

    /// Whether a stop was asked for.
    pub fn is_requested(&self) -> bool {
        self.requested().is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_reaches_every_clone_and_not_a_fresh_handle() {
        let a = Interrupt::new();
        let b = a.clone();
        a.request(15);
        a.request(2);
        assert_eq!(b.requested(), Some(15), "the first request is kept");
        assert_eq!(Interrupt::new().requested(), None);
    }
}
