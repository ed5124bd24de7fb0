//! How robust mode's start depends on where the true β sits in the prior:
//! the paper's plant (β = 2), T = 0.02, 30 s, robust mode as the noise
//! study configures it but with other priors [β_min, β_max]. A refused
//! window (every one at σ = 1e-2) starts the filter from its β̂ clamped into
//! [β_min, √(β_min·β_max)] (up to the prior's logarithmic centre) and the
//! law from the upper confidence bound clamped into the prior (β_max at
//! σ = 1e-2), so the priors below put the centre at β/25…2.5β and β_max at
//! 1.25β…50β. README, "Measurement noise: robust mode".
//!
//! `cargo run --release --example robust_prior_margin [-- --seeds N]`
//! (seeds 1..=N, 20 by default).
use clap::Parser;
use ddfl::sim::noise_study::{scenario, Contender, Sensor};

/// Command line.
#[derive(clap::Parser)]
struct Args {
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 20)]
    seeds: u64,
}

fn main() {
    let seeds = Args::parse().seeds;
    let priors = [
        (0.2, 20.0),
        (0.02, 20.0),
        (0.05, 20.0),
        (0.1, 10.0),
        (0.8, 20.0),
        (0.4, 40.0),
        (0.2, 80.0),
        (0.5, 50.0),
        (1.0, 100.0),
        (0.01, 2.5),
        (0.002, 2.5),
    ];
    println!(
        "| prior | centre / β | β_max / β | case | σ | diverged | median β̂ error (survivors) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (lo, hi) in priors {
        for case in [1u8, 2] {
            for sigma in [1e-3, 1e-2] {
                let runs: Vec<(bool, f64)> = (1..=seeds)
                    .map(|seed| {
                        let mut s = scenario(case, Contender::Robust, Sensor::Noise(sigma), seed);
                        s.controller.settings.beta_min = lo;
                        s.controller.settings.beta_max = Some(hi);
                        let m = s.run_ddfl().expect("valid scenario").metrics;
                        (m.lost(s.study.y_scale), (m.beta_hat - 2.0).abs() / 2.0)
                    })
                    .collect();
                let diverged = runs.iter().filter(|r| r.0).count();
                let mut errors: Vec<f64> = runs.iter().filter(|r| !r.0).map(|r| r.1).collect();
                errors.sort_by(f64::total_cmp);
                let median = errors
                    .get(errors.len() / 2)
                    .map_or("–".to_string(), |e| format!("{:.2} %", 100.0 * e));
                println!(
                    "| [{lo}, {hi}] | {:.2} | {:.2} | {case} | {sigma:e} | {diverged}/{seeds} | {median} |",
                    (lo * hi).sqrt() / 2.0,
                    hi / 2.0
                );
            }
        }
    }
}
