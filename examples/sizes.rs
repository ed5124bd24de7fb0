//! Prints the RAM footprint (size_of) of the controller.
//!
//! `cargo run --release --example sizes`
use ddfl::core_ctl::Controller;
use std::mem::size_of;

fn main() {
    println!("| controller | f32 bytes | f64 bytes |");
    println!("|---|---|---|");
    println!(
        "| ρ = 2, m = 3, l = 8 | {} | {} |",
        size_of::<Controller<f32, 2, 3, 3, 8>>(),
        size_of::<Controller<f64, 2, 3, 3, 8>>()
    );
    println!(
        "| ρ = 4, m = 5, l = 10 | {} | {} |",
        size_of::<Controller<f32, 4, 5, 5, 10>>(),
        size_of::<Controller<f64, 4, 5, 5, 10>>()
    );
}
