//! The `flexlink` command line: parses the arguments, watches for Ctrl-C and termination requests,
//! and turns the outcome into an exit status (0, 1 with one error line, 128 + the signal when
//! interrupted, 141 quietly when standard output's reader went away, as a process that SIGPIPE
//! ends).

use std::process::ExitCode;

use clap::Parser;
use cli::output::{hint, is_closed_pipe, note};
use flexlink::closed_loop::interrupt::{Interrupt, Stop};

mod cli;

/// Ctrl-C and termination requests stop the runs in flight (each removes its partial outputs and
/// keeps what was there before); a second one ends the process at once.
fn watch_signals(interrupt: Interrupt) {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else { return };
    std::thread::spawn(move || {
        for sig in signals.forever() {
            if interrupt.is_requested() {
                std::process::exit(128 + sig);
            }
            if let Some(stop) = Stop::of_signal(sig) {
                interrupt.request(stop);
            }
        }
    });
}

/// The exit status of a process that SIGPIPE ended, which shells report for a writer whose reader
/// closed the pipe.
const CLOSED_PIPE: u8 = 128 + 13;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    let interrupt = Interrupt::new();
    watch_signals(interrupt.clone());
    let result = cli::run(&cli, &interrupt);
    if let Some(stop) = interrupt.requested() {
        let name = if stop == Stop::Terminate { "a termination request" } else { "Ctrl-C" };
        let sig = stop.signal().unwrap_or(signal_hook::consts::SIGINT);
        match result {
            Err(e) => note(format_args!(
                "interrupted by {name}: {e:#}; no partial output was left, earlier files are as they were"
            )),
            Ok(()) => note(format_args!("interrupted by {name}")),
        }
        return ExitCode::from((128 + sig) as u8);
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_closed_pipe(&e) => ExitCode::from(CLOSED_PIPE),
        Err(e) => {
            note(format_args!("error: {e:#}{}", hint(&e)));
            ExitCode::FAILURE
        }
    }
}
