//! The `foldmat` command line.

mod cli;

use clap::Parser;

/// The error and its causes as one line, each cause once: a cause whose text the message
/// already holds (thiserror variants that print their source, anyhow contexts that repeat
/// it) is not repeated.
fn message(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if msg.contains(&c) {
            continue;
        }
        if !msg.is_empty() {
            msg += ": ";
        }
        msg += &c;
    }
    msg
}

fn main() -> std::process::ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        // The reader went away (`foldmat pattern --list | head -1`): stop quietly, as Unix
        // tools do.
        Err(e) if e.downcast_ref::<cli::out::StdoutClosed>().is_some() => {
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {}", message(&e));
            std::process::ExitCode::FAILURE
        }
    }
}
