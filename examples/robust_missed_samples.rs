//! Missed samples in robust mode: the paper's case 1 (T = 0.02, 30 s,
//! seeds 1–20, robust mode as the noise study configures it) with 20 % of
//! the samples missed at random from t = 5 s on (`step_missed`: the filter
//! makes a prediction step and the law runs on the prediction), against the
//! same runs without misses; paper mode beside it. The target: the
//! band stays within 2× the nominal. A second table repeats robust mode at
//! σ = 0 with other `alpha_drift` (q). A third gives the largest ‖ξ‖ after
//! an outage (every sample NaN for 0.1, 0.3 or 1 s from t = 20 s; median
//! over the seeds, and the runs that diverged). With `--blocks N` a fourth table
//! gives robust mode's ratio (and the diverged runs with misses) on seed
//! blocks 21–40, 41–60, … (N − 1 blocks after the first 20 seeds). README,
//! "Measurement noise: robust mode".
//!
//! `cargo run --release --example robust_missed_samples [-- --blocks 5]`
use clap::Parser;
use ddfl::sim::metrics::median_nonfinite_as_inf;
use ddfl::sim::metrics::norm;
use ddfl::sim::noise_study::{scenario, scenario_with_misses, Contender, Sensor, SEEDS};
use ddfl::sim::sampled_loop::Injection;
use ddfl::sim::scenario::Scenario;

/// Medians over the seeds of the band without and with misses, and the
/// diverged runs of each; `q` overrides `alpha_drift` when given.
fn bands(who: Contender, sigma: f64, q: Option<f64>) -> (f64, f64, usize, usize) {
    bands_on(who, sigma, q, 1..=SEEDS)
}

/// [`bands`] on the given seeds.
fn bands_on(
    who: Contender,
    sigma: f64,
    q: Option<f64>,
    seeds: std::ops::RangeInclusive<u64>,
) -> (f64, f64, usize, usize) {
    let (mut nominal, mut dropped, mut div0, mut div1) = (Vec::new(), Vec::new(), 0, 0);
    let run = |mut s: Scenario, n: &mut usize| {
        if let Some(q) = q {
            s.controller.settings.alpha_drift = Some(q);
        }
        let m = s.run_ddfl().expect("valid scenario").metrics;
        if m.diverged {
            *n += 1;
            f64::INFINITY
        } else {
            m.xi_norm_max_last_third
        }
    };
    for seed in seeds {
        let sensor = Sensor::Noise(sigma);
        nominal.push(run(scenario(1, who, sensor, seed), &mut div0));
        dropped.push(run(
            scenario_with_misses(1, who, sensor, seed, 0.2),
            &mut div1,
        ));
    }
    (
        median_nonfinite_as_inf(nominal),
        median_nonfinite_as_inf(dropped),
        div0,
        div1,
    )
}

/// b1/b0, or "–" when half or more of the runs diverged (a median of ∞).
fn ratio(b0: f64, b1: f64) -> String {
    if b0.is_finite() && b1.is_finite() {
        format!("{:.2}", b1 / b0)
    } else {
        "–".into()
    }
}

/// Median over the seeds of max‖ξ‖ from the outage on, and the diverged
/// runs.
fn outage(who: Contender, sigma: f64, duration: f64) -> (f64, usize) {
    let (mut peaks, mut diverged) = (Vec::new(), 0);
    for seed in 1..=SEEDS {
        let mut s = scenario(1, who, Sensor::Noise(sigma), seed);
        s.simulation.injections = vec![Injection::NanBurst {
            start: OUTAGE_START,
            duration,
        }];
        let r = s.run_ddfl().expect("valid scenario");
        if r.metrics.diverged {
            diverged += 1;
            peaks.push(f64::INFINITY);
        } else {
            let peak = r
                .trace
                .records
                .iter()
                .filter(|x| x.t >= OUTAGE_START)
                .map(|x| norm(&x.truth.xi[..r.trace.rho]))
                .fold(0.0, f64::max);
            peaks.push(peak);
        }
    }
    (median_nonfinite_as_inf(peaks), diverged)
}

/// The outage's start (s).
const OUTAGE_START: f64 = 20.0;

/// Command line.
#[derive(clap::Parser)]
struct Args {
    /// Also run seeds 21..=20·N in blocks of 20 (robust mode, f64).
    #[arg(long)]
    blocks: Option<u64>,
}

fn main() {
    println!("| σ | controller | band, no misses | band, 20 % missed | ratio | diverged (no misses, missed) |");
    println!("|---|---|---|---|---|---|");
    for sigma in [0.0, 1e-4, 1e-3, 1e-2] {
        for who in [Contender::Paper, Contender::Robust, Contender::RobustF32] {
            let (b0, b1, div0, div1) = bands(who, sigma, None);
            println!(
                "| {sigma:e} | {} | {b0:.3e} | {b1:.3e} | {} | {div0}/{SEEDS}, {div1}/{SEEDS} |",
                who.label(),
                ratio(b0, b1)
            );
        }
    }
    println!();
    println!("| q (σ = 0, robust, f64) | band, no misses | band, 20 % missed | ratio |");
    println!("|---|---|---|---|");
    for q in [4.0, 16.0, 64.0] {
        let (b0, b1, _, _) = bands(Contender::Robust, 0.0, Some(q));
        println!("| {q} | {b0:.3e} | {b1:.3e} | {} |", ratio(b0, b1));
    }
    println!();
    println!("| σ | controller | outage 0.1 s | 0.3 s | 1 s |");
    println!("|---|---|---|---|---|");
    for sigma in [0.0, 1e-3] {
        for who in [Contender::Paper, Contender::Robust] {
            print!("| {sigma:e} | {} |", who.label());
            for duration in [0.1, 0.3, 1.0] {
                let (peak, diverged) = outage(who, sigma, duration);
                print!(" {peak:.3e} ({diverged}/{SEEDS} diverged) |");
            }
            println!();
        }
    }
    let Some(blocks) = Args::parse().blocks else {
        return;
    };
    println!();
    print!("| σ (robust, f64) |");
    for b in 1..blocks {
        print!(" seeds {}–{} |", b * SEEDS + 1, (b + 1) * SEEDS);
    }
    println!();
    println!("|---|{}", "---|".repeat(blocks.saturating_sub(1) as usize));
    for sigma in [0.0, 1e-4, 1e-3, 1e-2] {
        print!("| {sigma:e} |");
        for b in 1..blocks {
            let seeds = b * SEEDS + 1..=(b + 1) * SEEDS;
            let (b0, b1, div0, div1) = bands_on(Contender::Robust, sigma, None, seeds);
            print!(" {} ({div0}, {div1} diverged) |", ratio(b0, b1));
        }
        println!();
    }
}
