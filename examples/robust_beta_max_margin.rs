//! How far above the plant's β the prior's upper bound may lie, on any
//! scenario file: robust mode as `ddfl study` configures it, with
//! β_min = |β|/10 (and one row at |β|/100) and β_max = c·|β| for several c
//! (a row's prior is written [β_min, β_max]/|β| · β), at one noise level.
//! When the window is refused the law starts on β_max and, the filter's
//! extended state absorbing the rest, cancels about |β|/β_max of α: an
//! open-loop unstable plant escapes when that is too little, while a noisy
//! start (ρ = 4) is held better by a larger β_max (docs/robust-mode.md,
//! "The family"; docs/decisions.md, "A safe start after a refused window").
//!
//! With `--point`, the prior is a point c·|β| (c from 0.5 to 3): the loop
//! runs on an error in β that it cannot learn away, which separates the
//! loop's tolerance from the start's and the estimator's.
//!
//! `cargo run --release --example robust_beta_max_margin -- FILE [--sigma S]
//! [--seeds N] [--point]` (σ in units of the file's `[study] y_scale`, 1e-2 by
//! default; seeds 1..=N, 20 by default).
use clap::Parser;
use ddfl::sim::study::{cells, Contender, Plan, Sensor, StudyScenario};

/// Command line.
#[derive(clap::Parser)]
struct Args {
    /// The scenario file.
    file: std::path::PathBuf,
    /// The noise level, in units of the file's y scale.
    #[arg(long, default_value_t = 1e-2)]
    sigma: f64,
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 20)]
    seeds: u64,
    /// Point priors instead: β_min = c·|β|, β_max = 1.0001·c·|β| for
    /// c ∈ {0.5, 0.7, 1, 1.5, 2, 3}, so that the filter and the law run on
    /// c·β throughout (the IV's β̂ is clamped into the prior): the loop's
    /// tolerance of an error in β, without the start or the estimator.
    #[arg(long)]
    point: bool,
}

fn main() -> Result<(), String> {
    let args = Args::parse();
    let base = StudyScenario::from_file(&args.file)?;
    let beta = base.b0.abs();
    // (β_min/|β|, β_max/|β|)
    let priors: Vec<(f64, f64)> = if args.point {
        [0.5, 0.7, 1.0, 1.5, 2.0, 3.0]
            .iter()
            .map(|&c| (c, 1.0001 * c))
            .collect()
    } else {
        vec![
            (0.1, 1.1),
            (0.1, 1.5),
            (0.1, 2.0),
            (0.1, 3.0),
            (0.01, 3.0),
            (0.1, 4.0),
            (0.1, 5.0),
            (0.1, 10.0),
        ]
    };
    let scenarios: Vec<StudyScenario> = priors
        .iter()
        .map(|&(lo, hi)| {
            let mut s = base.clone();
            s.scenario.name = format!("[{lo}, {hi}]·β");
            s.robust.settings.beta_min = lo * beta;
            s.robust.settings.beta_max = Some(hi * beta);
            s
        })
        .collect();
    let plan = Plan {
        only: vec![Contender::Robust, Contender::RobustF32],
        ..Plan::new(scenarios, vec![Sensor::Noise(args.sigma)], args.seeds)
    };
    let cells = cells(&plan.run(&|| {})?);
    println!(
        "{}, σ = {:e} (× y scale), seeds 1–{}:\n",
        base.scenario.name, args.sigma, args.seeds
    );
    println!("| prior | contender | diverged | band | start peak (median) |");
    println!("|---|---|---|---|---|");
    for c in &cells {
        println!(
            "| {} | {} | {}/{} | {:.3e} | {:.3e} |",
            c.scenario,
            c.contender.label(),
            c.diverged,
            c.seeds,
            c.band,
            c.start_peak_median
        );
    }
    Ok(())
}
