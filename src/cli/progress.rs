//! Progress on standard error, as a person or a log file wants it: a bar with a time left computed
//! from the elapsed time and the fraction done on a terminal; plain lines every few seconds (and at
//! each finished sweep point) when standard error is a file or a pipe, so the log of a long batch
//! job shows where it is; nothing with `--quiet`.

use std::io::IsTerminal as _;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How much a command says on standard error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Verbosity {
    /// Progress and notes.
    #[default]
    Normal,
    /// Errors only (`--quiet`).
    Quiet,
}

enum Sink {
    Quiet,
    /// A bar, shown once the work has taken a second.
    Terminal(Option<indicatif::ProgressBar>),
    /// A line every `every`.
    Lines {
        last: Instant,
    },
}

struct State {
    sink: Sink,
    started: Instant,
}

/// A progress reporter for one piece of work (a run, a sweep, a calibration); shared by threads.
pub struct Progress {
    what: String,
    every: Duration,
    state: Mutex<State>,
}

/// Seconds as a person reads them.
fn secs(d: f64) -> String {
    if d < 60.0 {
        format!("{d:.0} s")
    } else if d < 3600.0 {
        format!("{}:{:02} min", (d / 60.0) as u64, (d % 60.0) as u64)
    } else {
        format!("{:.1} h", d / 3600.0)
    }
}

impl Progress {
    /// Progress of `what` (e.g. `run scenarios/x.toml`): a bar on a terminal, lines in a log.
    pub fn new(what: impl Into<String>, verbosity: Verbosity) -> Self {
        let sink = match verbosity {
            Verbosity::Quiet => Sink::Quiet,
            Verbosity::Normal if std::io::stderr().is_terminal() => Sink::Terminal(None),
            Verbosity::Normal => Sink::Lines { last: Instant::now() },
        };
        Self {
            what: what.into(),
            every: Duration::from_secs(5),
            state: Mutex::new(State { sink, started: Instant::now() }),
        }
    }

    /// The time left, estimated from the time taken so far and the fraction done.
    fn left(elapsed: f64, fraction: f64) -> Option<f64> {
        (fraction > 0.01 && elapsed > 0.2).then(|| elapsed * (1.0 - fraction) / fraction)
    }

    /// `fraction` of the work is done; `detail` says it in the work's own terms (called only when
    /// a line is printed). With `milestone`, a log gets a line now (a finished sweep point).
    pub fn update(&self, fraction: f64, milestone: Milestone, detail: impl FnOnce() -> String) {
        let Ok(mut st) = self.state.lock() else { return };
        let elapsed = st.started.elapsed().as_secs_f64();
        let fraction = fraction.clamp(0.0, 1.0);
        let left = Self::left(elapsed, fraction).map_or("-".to_string(), secs);
        match &mut st.sink {
            Sink::Quiet => {}
            Sink::Terminal(bar) => {
                if bar.is_none() && elapsed > 1.0 {
                    let b = indicatif::ProgressBar::new(1000);
                    b.set_style(
                        indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% {msg}")
                            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                    );
                    *bar = Some(b);
                }
                if let Some(b) = bar {
                    b.set_position((fraction * 1000.0) as u64);
                    b.set_message(format!("{}, {} left", detail(), left));
                }
            }
            Sink::Lines { last } => {
                if milestone == Milestone::Yes || last.elapsed() >= self.every {
                    *last = Instant::now();
                    super::output::note(format_args!(
                        "{}: {:.0}% ({}), {} elapsed, about {} left",
                        self.what,
                        100.0 * fraction,
                        detail(),
                        secs(elapsed),
                        left
                    ));
                }
            }
        }
    }

    /// The work is over: the bar goes.
    pub fn finish(&self) {
        if let Ok(mut st) = self.state.lock() {
            if let Sink::Terminal(Some(b)) = &mut st.sink {
                b.finish_and_clear();
            }
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

/// Whether an update marks a step a log should show at once.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Milestone {
    /// A finished piece (a sweep point).
    Yes,
    /// Progress within a piece.
    No,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_left_is_the_elapsed_time_scaled_by_what_remains() {
        // A third done in 2 s: 4 s left; nothing said before there is enough to go on.
        assert_eq!(Progress::left(2.0, 1.0 / 3.0).map(|v| (v * 1e9).round() / 1e9), Some(4.0));
        assert_eq!(Progress::left(0.1, 0.5), None);
        assert_eq!(secs(75.0), "1:15 min");
    }
}
