//! The simulator CLI.
fn main() -> std::process::ExitCode {
    ddfl_sim::cli::main()
}
