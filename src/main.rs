use std::process::ExitCode;

use clap::Parser;
use flexlink::closed_loop::interrupt::Interrupt;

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
            interrupt.request(sig);
        }
    });
}

fn main() -> ExitCode {
    let cli = flexlink::cli::Cli::parse();
    let interrupt = Interrupt::new();
    watch_signals(interrupt.clone());
    let result = flexlink::cli::run(&cli, &interrupt);
    if let Some(sig) = interrupt.requested() {
        let name = if sig == signal_hook::consts::SIGTERM { "a termination request" } else { "Ctrl-C" };
        match result {
            Err(e) => {
                eprintln!("interrupted by {name}: {e:#}; no partial output was left, earlier files are as they were")
            }
            Ok(()) => eprintln!("interrupted by {name}"),
        }
        return ExitCode::from((128 + sig) as u8);
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
