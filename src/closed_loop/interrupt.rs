//! Stopping runs from outside: an [`Interrupt`] is a handle a caller gives to the runs it starts
//! (a run, a sweep's points, a calibration's evaluations) and sets to stop them. Every running loop
//! sees it at its next control sample; sweeps and calibrations check it between runs.
//!
//! Each caller owns its own: the command line makes one for the process and sets it from its
//! signal handler, a long-lived caller (the Python package, a test) makes one per run, so a stop
//! asked of one run never leaks into the next.

use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Arc;

/// Who asked for a stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The caller, for a reason of its own (a Python controller that failed): no signal.
    Caller,
    /// Ctrl-C: SIGINT, or Python's `KeyboardInterrupt`.
    Interrupt,
    /// A termination request: SIGTERM.
    Terminate,
}

impl Stop {
    /// SIGINT's number.
    const SIGINT: i32 = 2;
    /// SIGTERM's number.
    const SIGTERM: i32 = 15;

    /// The stop a signal asks for: SIGINT and SIGTERM, the two the command line watches.
    pub fn of_signal(signal: i32) -> Option<Stop> {
        match signal {
            Self::SIGINT => Some(Stop::Interrupt),
            Self::SIGTERM => Some(Stop::Terminate),
            _ => None,
        }
    }

    /// The signal's number, for the conventional exit status `128 + signal`.
    pub fn signal(self) -> Option<i32> {
        match self {
            Stop::Caller => None,
            Stop::Interrupt => Some(Self::SIGINT),
            Stop::Terminate => Some(Self::SIGTERM),
        }
    }

    fn code(self) -> i32 {
        self.signal().unwrap_or(1)
    }
}

/// A stop request shared by the runs it was given to; clones share the request.
#[derive(Clone, Debug, Default)]
pub struct Interrupt(Arc<AtomicI32>);

impl Interrupt {
    /// A handle nobody has asked to stop yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks every run holding this handle to stop. The first request is kept.
    pub fn request(&self, why: Stop) {
        let _ = self.0.compare_exchange(0, why.code(), Ordering::SeqCst, Ordering::SeqCst);
    }

    /// Who asked for a stop, if anyone did.
    pub fn requested(&self) -> Option<Stop> {
        match self.0.load(Ordering::Relaxed) {
            0 => None,
            s => Some(Stop::of_signal(s).unwrap_or(Stop::Caller)),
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
        a.request(Stop::Terminate);
        a.request(Stop::Interrupt);
        assert_eq!(b.requested(), Some(Stop::Terminate), "the first request is kept");
        let c = Interrupt::new();
        c.request(Stop::Caller);
        assert_eq!(c.requested(), Some(Stop::Caller));
        assert_eq!(Stop::of_signal(2).and_then(Stop::signal), Some(2));
        assert_eq!(Interrupt::new().requested(), None);
    }
}
