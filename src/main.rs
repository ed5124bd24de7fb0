//! `cargo run --release`: reproduces the paper (see `ddfl-sim`).
fn main() -> std::process::ExitCode {
    ddfl_sim::cli::main()
}
