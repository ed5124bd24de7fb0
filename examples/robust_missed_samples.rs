//! Missed samples in robust mode: the paper's case 1 (T = 0.02, 30 s,
//! seeds 1–20, robust mode as the noise study configures it) with 20 % of
//! the samples missed at random from t = 5 s on (`step_missed`: the filter
//! makes a prediction step and the law runs on the prediction), against the
//! same runs without misses; paper mode beside it. The target: the
//! band stays within 2× the nominal. README, "Measurement noise: robust
//! mode".
//!
//! `cargo run --release --example robust_missed_samples`
use ddfl::sim::noise_study::{
    median_all as median, scenario, scenario_with_misses, Contender, Sensor, SEEDS,
};

fn main() {
    println!("| σ | controller | band, no misses | band, 20 % missed | ratio | diverged (no misses, missed) |");
    println!("|---|---|---|---|---|---|");
    for sigma in [0.0, 1e-4, 1e-3, 1e-2] {
        for who in [Contender::Paper, Contender::Robust, Contender::RobustF32] {
            let (mut nominal, mut dropped, mut div0, mut div1) = (Vec::new(), Vec::new(), 0, 0);
            for seed in 1..=SEEDS {
                let s = scenario(1, who, Sensor::Noise(sigma), seed);
                let d = scenario_with_misses(1, who, Sensor::Noise(sigma), seed, 0.2);
                let band = |m: ddfl::sim::metrics::Metrics, n: &mut usize| {
                    if m.diverged {
                        *n += 1;
                        f64::INFINITY
                    } else {
                        m.xi_norm_max_last_third
                    }
                };
                nominal.push(band(s.run_ddfl().expect("valid").metrics, &mut div0));
                dropped.push(band(d.run_ddfl().expect("valid").metrics, &mut div1));
            }
            let (b0, b1) = (median(nominal), median(dropped));
            // Half or more of the runs diverged (a median of ∞): no ratio.
            let ratio = if b0.is_finite() && b1.is_finite() {
                format!("{:.2}", b1 / b0)
            } else {
                "–".into()
            };
            println!(
                "| {sigma:e} | {} | {b0:.3e} | {b1:.3e} | {ratio} | {div0}/{SEEDS}, {div1}/{SEEDS} |",
                who.label()
            );
        }
    }
}
