//! The simulator CLI.
#![forbid(unsafe_code)]
fn main() -> std::process::ExitCode {
    ddfl_sim::cli::main()
}
