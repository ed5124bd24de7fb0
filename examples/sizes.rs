//! Prints the RAM footprint (size_of) of the controller.
//!
//! `cargo run --release --example sizes`
use ddfl::core_ctl::{ControllerR2M3, ControllerR4M5};
use std::mem::size_of;

fn main() {
    println!("| controller | f32 bytes | f64 bytes |");
    println!("|---|---|---|");
    println!(
        "| ρ = 2, m = 3 (any l) | {} | {} |",
        size_of::<ControllerR2M3<f32>>(),
        size_of::<ControllerR2M3<f64>>()
    );
    println!(
        "| ρ = 4, m = 5 (any l) | {} | {} |",
        size_of::<ControllerR4M5<f32>>(),
        size_of::<ControllerR4M5<f64>>()
    );
}
