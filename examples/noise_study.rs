//! The noise study alone (the reproduction runs it too):
//! `cargo run --release --example noise_study [SEEDS]`.
use ddfl_sim::noise_study::{study, table};

fn main() {
    let seeds = std::env::args()
        .nth(1)
        .map_or(20, |s| s.parse().expect("SEEDS: a positive integer"));
    print!("{}", table(&study(seeds)));
}
