//! `cargo run --release`: reproduces the paper (see `ddfl-sim`).
#![forbid(unsafe_code)]
fn main() -> std::process::ExitCode {
    ddfl_sim::cli::main()
}
