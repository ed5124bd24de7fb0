//! How far an over-estimated input gain is "the safe side" on the paper's
//! plant: ADRC given b0 = 2 (the truth), 4, 8 and 20, at ω_o = 20, 50 and
//! 100 rad/s, case 1, σ = 0 and 1e-3, seeds 1–10, 30 s. README,
//! "Measurement noise: robust mode".
//!
//! `cargo run --release --example adrc_b0_margin`
use ddfl::sim::baselines::Adrc;
use ddfl::sim::noise_study::{scenario, Contender, Sensor};
use ddfl::sim::scenario::Role;

fn main() {
    println!("| b0 | omega_o | sigma | diverged | median band |");
    println!("|---|---|---|---|---|");
    for b0 in [2.0, 4.0, 8.0, 20.0] {
        for w in [20.0, 50.0, 100.0] {
            for sigma in [0.0, 1e-3] {
                let mut bands = Vec::new();
                let mut diverged = 0;
                for seed in 1..=10 {
                    let s = scenario(
                        1,
                        Contender::AdrcB0 { omega_o: 20.0 },
                        Sensor::Noise(sigma),
                        seed,
                    );
                    let mut adrc = Adrc::with_b0(s.controller.gains(), s.controller.t(), w, b0);
                    let m = s
                        .run_with(Role::AdrcB0, &mut adrc)
                        .expect("valid scenario")
                        .metrics;
                    if m.diverged {
                        diverged += 1;
                    } else {
                        bands.push(m.xi_norm_max_last_third);
                    }
                }
                bands.sort_by(f64::total_cmp);
                let band = bands
                    .get(bands.len() / 2)
                    .map_or("–".to_string(), |b| format!("{b:.3e}"));
                println!("| {b0} | {w} | {sigma:e} | {diverged}/10 | {band} |");
            }
        }
    }
}
