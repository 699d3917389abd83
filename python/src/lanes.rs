//! Work split over a fixed set of threads, each owning its share of the state for good: the
//! calling thread runs the first share, one worker thread each of the others.
//!
//! The vector environment's steps are short (tens of microseconds) and come back to back from a
//! Python loop, where a thread pool's wake-up (a futex, tens of microseconds on a loaded VM) would
//! cost as much as the step: measured with rayon, 64 copies on 2 threads stepped no faster than on
//! one. So a worker that has finished waits for the next command spinning (`spin_loop`) for up to
//! [`SPIN`], then parks until woken: OpenMP's spin-then-sleep wait policy. While a learning loop
//! runs, each worker keeps its core busy between steps; once the loop stops, it sleeps.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a worker spins for its next command before it parks.
pub(crate) const SPIN: Duration = Duration::from_millis(2);

/// The exchange between the caller and one worker.
struct Exchange<C, O> {
    command: Mutex<Option<C>>,
    output: Mutex<Option<Result<O, String>>>,
    /// Commands posted, and commands done: the worker works while `done < posted`.
    posted: AtomicU64,
    done: AtomicU64,
    quit: AtomicBool,
}

struct Worker<C, O> {
    ex: Arc<Exchange<C, O>>,
    thread: Option<JoinHandle<()>>,
}

/// The first share (run by the caller) and the workers that own the others.
pub(crate) struct Lanes<S, C, O> {
    first: S,
    work: fn(&mut S, C) -> O,
    workers: Vec<Worker<C, O>>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A panic inside the work is caught before it can poison these.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Waits for `ready()`: spinning for up to [`SPIN`], then `idle()` between checks.
fn wait(ready: impl Fn() -> bool, idle: impl Fn()) {
    let start = Instant::now();
    let mut spins = 0u32;
    while !ready() {
        spins = spins.wrapping_add(1);
        if !spins.is_multiple_of(64) || start.elapsed() < SPIN {
            std::hint::spin_loop();
        } else {
            idle();
        }
    }
}

impl<S: Send + 'static, C: Send + 'static, O: Send + 'static> Lanes<S, C, O> {
    /// The shares: the first run by the caller, each of the others by a thread of its own;
    /// `work(share, command)` does one command on a share.
    pub(crate) fn new(mut shares: Vec<S>, work: fn(&mut S, C) -> O) -> std::io::Result<Self> {
        let rest = shares.split_off(1);
        let first = shares.pop().expect("at least one share");
        let mut workers = Vec::with_capacity(rest.len());
        for (i, mut share) in rest.into_iter().enumerate() {
            let ex = Arc::new(Exchange {
                command: Mutex::new(None),
                output: Mutex::new(None),
                posted: AtomicU64::new(0),
                done: AtomicU64::new(0),
                quit: AtomicBool::new(false),
            });
            let theirs = ex.clone();
            let thread = std::thread::Builder::new().name(format!("flexlink-lane-{}", i + 1)).spawn(move || {
                let ex = theirs;
                loop {
                    let seen = ex.done.load(Ordering::Acquire);
                    wait(
                        || ex.posted.load(Ordering::Acquire) > seen || ex.quit.load(Ordering::Acquire),
                        || std::thread::park_timeout(Duration::from_millis(100)),
                    );
                    if ex.quit.load(Ordering::Acquire) {
                        return;
                    }
                    let Some(command) = lock(&ex.command).take() else { continue };
                    let out = catch_unwind(AssertUnwindSafe(|| work(&mut share, command)))
                        .map_err(|p| panic_message(p.as_ref()));
                    *lock(&ex.output) = Some(out);
                    ex.done.store(seen + 1, Ordering::Release);
                }
            })?;
            workers.push(Worker { ex, thread: Some(thread) });
        }
        Ok(Self { first, work, workers })
    }

    /// Number of shares (threads).
    pub(crate) fn len(&self) -> usize {
        1 + self.workers.len()
    }

    /// The first share, run by the caller.
    pub(crate) fn first_mut(&mut self) -> &mut S {
        &mut self.first
    }

    /// Runs `commands[i]` on share `i`, all at once; the outputs in order, or the first share's
    /// panic.
    pub(crate) fn run(&mut self, mut commands: Vec<C>) -> Result<Vec<O>, String> {
        assert_eq!(commands.len(), self.len(), "one command per share");
        let rest = commands.split_off(1);
        for (w, c) in self.workers.iter().zip(rest) {
            *lock(&w.ex.command) = Some(c);
            w.ex.posted.fetch_add(1, Ordering::AcqRel);
            if let Some(t) = &w.thread {
                t.thread().unpark();
            }
        }
        let first = commands.pop().expect("one command per share");
        let work = self.work;
        let mut out = Vec::with_capacity(self.len());
        let mine = catch_unwind(AssertUnwindSafe(|| work(&mut self.first, first)));
        let mut failed = None;
        match mine {
            Ok(o) => out.push(o),
            Err(p) => failed = Some(panic_message(p.as_ref())),
        }
        for w in &self.workers {
            let target = w.ex.posted.load(Ordering::Acquire);
            wait(|| w.ex.done.load(Ordering::Acquire) >= target, std::thread::yield_now);
            match lock(&w.ex.output).take() {
                Some(Ok(o)) => out.push(o),
                Some(Err(e)) => failed = failed.or(Some(e)),
                None => failed = failed.or(Some("a worker gave no output".into())),
            }
        }
        match failed {
            Some(e) => Err(e),
            None => Ok(out),
        }
    }
}

impl<S, C, O> Drop for Lanes<S, C, O> {
    fn drop(&mut self) {
        for w in &mut self.workers {
            w.ex.quit.store(true, Ordering::Release);
            if let Some(t) = w.thread.take() {
                t.thread().unpark();
                // A worker that panicked outside its work has nothing more to say.
                let _ = t.join();
            }
        }
    }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    let what = p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned());
    format!("a panic while stepping: {}", what.unwrap_or_else(|| "(no message)".into()))
}
