//! Prints the README's accuracy table: on the exact discrete chain of
//! integrators with constant α (T = 0.02, β = 2, ξ(0) = (0.5, −0.3, 0.2,
//! −0.1), α = 1.3), the relative errors of β̂ and of the extended state
//! x̄̂ = (ξ̂, α̂), beside κ(O) and κ(𝒵₀), for f32 and f64, ρ = 1…4.
//!
//! `cargo run --release --example accuracy`
#[path = "../tests/common/mod.rs"]
mod common;
use common::*;
use ddfl::core_ctl::Real;

const T: f64 = 0.02;

fn row<F: Real, const RHO: usize, const N: usize, const M: usize, const L: usize>(scale: f64) {
    let mut x0 = [0.0; N];
    let base = [0.5, -0.3, 0.2, -0.1];
    for i in 0..RHO {
        x0[i] = scale * base[i];
    }
    x0[N - 1] = 1.3;
    let ty = core::any::type_name::<F>();
    let ko = kappa_o::<RHO, N, M>(T);
    match exactness_measured::<F, RHO, N, M, L>(T, x0, 2.0, 50, |y| y) {
        Ok(r) => {
            let (_, kz) = batch_beta(&r.ys, &r.us, RHO, L, T);
            println!(
                "| {ty} | {RHO} | {M} | {L} | {scale} | {:.1e} | {:.1e} | {:.1e} | {:.1e} | {:.1e} |",
                r.beta_rel, r.state_rel, r.error_bound, ko, kz
            );
        }
        Err(phase) => {
            println!("| {ty} | {RHO} | {M} | {L} | {scale} | refused: {phase} | | | {ko:.1e} | |")
        }
    }
}

fn main() {
    println!("| scalar | ρ | m | l | ξ(0) scale | β̂ rel. err | x̄̂ rel. err | certificate bound | κ(O) | κ(𝒵₀) |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for scale in [1.0, 0.1] {
        row::<f64, 1, 2, 2, 8>(scale);
        row::<f64, 1, 2, 4, 8>(scale);
        row::<f64, 2, 3, 3, 8>(scale);
        row::<f64, 2, 3, 6, 8>(scale);
        row::<f64, 3, 4, 4, 12>(scale);
        row::<f64, 3, 4, 8, 12>(scale);
        row::<f64, 4, 5, 5, 16>(scale);
        row::<f64, 4, 5, 10, 16>(scale);
        row::<f32, 1, 2, 2, 8>(scale);
        row::<f32, 1, 2, 4, 8>(scale);
        row::<f32, 2, 3, 3, 8>(scale);
        row::<f32, 2, 3, 6, 8>(scale);
        row::<f32, 3, 4, 4, 12>(scale);
        row::<f32, 3, 4, 8, 12>(scale);
        row::<f32, 4, 5, 5, 16>(scale);
        row::<f32, 4, 5, 10, 16>(scale);
    }
}
