//! The README's sensitivity of the exactness to l at ρ = 4 (f64, T = 0.02,
//! exact discrete chain of integrators): relative errors of β̂ and of the
//! extended state for excitation seeds 1…8 at the minimum l = 2ρ + 2 = 10
//! (a square regression) and at l = 16.
//!
//! `cargo run --release --example l_sensitivity`
#[path = "../tests/common/mod.rs"]
mod common;
use common::*;

fn main() {
    let x0 = [0.5, -0.3, 0.2, -0.1, 1.3];
    println!("| l | seed | β̂ rel. err | x̄̂ rel. err | certificate bound |");
    println!("|---|---|---|---|---|");
    for l in [10usize, 16] {
        for seed in 1..=8u64 {
            let r = if l == 10 {
                exactness_seeded::<f64, 4, 5, 5, 10>(0.02, x0, 2.0, 50, seed)
            } else {
                exactness_seeded::<f64, 4, 5, 5, 16>(0.02, x0, 2.0, 50, seed)
            };
            println!(
                "| {l} | {seed} | {:.1e} | {:.1e} | {:.1e} |",
                r.beta_rel, r.state_rel, r.error_bound
            );
        }
    }
}
