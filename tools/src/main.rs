//! The `dcil` command line tool.
//!
//! Only the help text exists so far: training, evaluation and export arrive with the trainer
//! (issues 3, 4 and 6), and each command says so instead of pretending to work.

use std::process::ExitCode;

const USAGE: &str = "usage: dcil <command>

commands:
  train     train on the Dubins maze, evaluate, export a policy blob (not yet available)
  version   print the tool version and the policy blob format version";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("version") => {
            println!(
                "dcil {} (policy blob format {})",
                env!("CARGO_PKG_VERSION"),
                dcil_core::format::FORMAT_VERSION
            );
            ExitCode::SUCCESS
        }
        Some("train") => {
            eprintln!(
                "dcil train: not yet available. The trainer (SAC + HER + DCIL) is being built; \
                 only the policy core (dcil-core) exists in this version."
            );
            ExitCode::from(2)
        }
        Some("-h" | "--help" | "help") | None => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        Some(other) => {
            eprintln!("dcil: unknown command '{other}'\n\n{USAGE}");
            ExitCode::from(2)
        }
    }
}
