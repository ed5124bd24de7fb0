//! The noise study alone (the reproduction runs it too):
//! `cargo run --release --example noise_study [-- --seeds N]`.
use clap::Parser;
use ddfl_sim::noise_study::{study, table};

/// Command line.
#[derive(clap::Parser)]
struct Args {
    /// Seeds 1..=N per cell.
    #[arg(long, default_value_t = 20)]
    seeds: u64,
}

fn main() {
    print!("{}", table(&study(Args::parse().seeds)));
}
