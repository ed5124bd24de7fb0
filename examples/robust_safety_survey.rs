//! The noise study's safety cells (robust mode, cases 1 and 2, f64 and
//! f32, σ = 0 to 1e-2 and the 12-bit ADC in f32) over more seeds than the
//! study's 20: the seeds whose run was lost (diverged, or ended with ‖ξ‖
//! above `LOST_Y_SCALES` × the scenario's y scale, as `ddfl study`
//! counts) and those whose law ran with a wrong-sign β. README,
//! "Measurement noise: robust mode".
//!
//! `cargo run --release --example robust_safety_survey [-- --seeds N]`
//! (seeds 1..=N, 100 by default).
use clap::Parser;
use ddfl::sim::noise_study::{run, Contender, Sensor, ADC12, SIGMAS};

/// Command line.
#[derive(clap::Parser)]
struct Args {
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 100)]
    seeds: u64,
}

fn main() {
    let seeds = Args::parse().seeds;
    println!(
        "| case | controller | measurement | diverged | seeds diverged | wrong-sign β in the law |"
    );
    println!("|---|---|---|---|---|---|");
    for case in [1u8, 2] {
        let y_scale = ddfl::sim::noise_study::case(case).scenario.study.y_scale;
        for who in [Contender::Robust, Contender::RobustF32] {
            let mut sensors: Vec<Sensor> = SIGMAS.iter().map(|s| Sensor::Noise(*s)).collect();
            if who == Contender::RobustF32 {
                sensors.push(ADC12);
            }
            for sensor in sensors {
                let (mut diverged, mut wrong) = (Vec::new(), Vec::new());
                for seed in 1..=seeds {
                    let m = run(case, who, sensor, seed);
                    if m.lost(y_scale) {
                        diverged.push(seed);
                    }
                    if m.law_sign_wrong() {
                        wrong.push(seed);
                    }
                }
                println!(
                    "| {case} | {} | {} | {}/{seeds} | {diverged:?} | {} |",
                    who.label(),
                    sensor.label(),
                    diverged.len(),
                    wrong.len()
                );
            }
        }
    }
}
