use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = flexlink::cli::Cli::parse();
    match flexlink::cli::run(&cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
