//! Robust mode on one scenario file, seed by seed: the identification
//! window's outcome (accepted, or refused and started on the prior) with
//! its β̂ and statistical standard error, the law's β 20, 50 and 100
//! samples after the hand-over, the peak of |y| over the run, and when the
//! run left 1000·|y(0)| (if it did). With `--csv SEED`, that seed sample by
//! sample: y, u, α and α̂, the IV's β̂, the filter's β_f and the law's β,
//! the dither's amplitude (0 while the α drift is stepped down) and σ̂.
//! Every β is printed relative to the plant's β (the study's b0).
//!
//! `cargo run --release --example robust_start_trace -- FILE [--sigma S |
//! --adc BITS:LO:HI] [--f32] [--seeds N] [--duration SECONDS] [--csv SEED]
//! [--every K]` (σ in units of the file's `[study] y_scale`, 1e-2 by
//! default; seeds 1..=N, 20 by default; 2 s by default; every K-th sample
//! of the CSV). docs/decisions.md ("A safe start after a refused window",
//! "The hand-over's reconstruction window") quotes it.
use clap::Parser;
use ddfl::sim::sampled_loop::Record;
use ddfl::sim::study::{Contender, Sensor, StudyScenario};

/// Command line.
#[derive(clap::Parser)]
struct Args {
    /// The scenario file.
    file: std::path::PathBuf,
    /// The noise level, in units of the file's y scale.
    #[arg(long, default_value_t = 1e-2)]
    sigma: f64,
    /// An ADC instead of the noise: BITS:LO:HI (as `ddfl study --adc`).
    #[arg(long)]
    adc: Option<String>,
    /// The f32 controller instead of the f64 one.
    #[arg(long)]
    f32: bool,
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 20)]
    seeds: u64,
    /// Simulated seconds per run.
    #[arg(long, default_value_t = 2.0)]
    duration: f64,
    /// Print this seed's run sample by sample (CSV).
    #[arg(long)]
    csv: Option<u64>,
    /// Print every K-th sample of the CSV.
    #[arg(long, default_value_t = 1)]
    every: usize,
}

fn main() -> Result<(), String> {
    let args = Args::parse();
    let st = StudyScenario::from_file(&args.file)?;
    let beta = st.b0;
    let rel = |b: Option<f64>| b.map_or(f64::NAN, |b| b / beta);
    let sensor = match &args.adc {
        Some(a) => Sensor::parse_adc(a)?,
        None => Sensor::Noise(args.sigma),
    };
    println!("{}, {} (σ × y scale):\n", st.scenario.name, sensor.label());
    println!("| seed | window | window β̂/β | its SE/|β| | law's β/β at +20, +50, +100 | peak |y|/|y(0)| | left 1000·|y(0)| at (s) |");
    println!("|---|---|---|---|---|---|---|");
    for seed in 1..=args.seeds {
        let mut rec: Vec<Record> = Vec::new();
        st.run_recording(
            if args.f32 {
                Contender::RobustF32
            } else {
                Contender::Robust
            },
            sensor,
            seed,
            Some(args.duration),
            &mut rec,
        )?;
        let Some(h) = rec.iter().position(|r| r.rep.handover) else {
            println!("| {seed} | not completed | | | | | |");
            continue;
        };
        let after = |k: usize| rel(rec.get(h + k).and_then(|r| r.rep.beta_law));
        // The certificate is reported from the sample after the hand-over.
        let w = rec.get(h + 1).map_or(&rec[h].rep, |r| &r.rep);
        let y0 = rec[0].y_true.abs().max(f64::MIN_POSITIVE);
        let peak = rec.iter().map(|r| r.y_true.abs()).fold(0.0, f64::max) / y0;
        let left = rec
            .iter()
            .find(|r| !(r.y_true.abs() <= 1e3 * y0))
            .map_or("–".to_string(), |r| format!("{:.3}", r.t));
        println!(
            "| {seed} | {} | {:.3} | {:.3} | {:.2}, {:.2}, {:.2} | {:.3e} | {left} |",
            if w.beta_from_prior {
                "refused"
            } else {
                "accepted"
            },
            w.window_beta.map_or(f64::NAN, |b| b.0 / beta),
            w.window_beta.map_or(f64::NAN, |b| b.1 / beta.abs()),
            after(20),
            after(50),
            after(100),
            peak,
        );
        if args.csv == Some(seed) {
            println!("\nk,t,y,u,alpha,alpha_hat,beta_hat/beta,beta_f/beta,beta_law/beta,dither,sigma_hat");
            for (k, r) in rec.iter().enumerate().step_by(args.every.max(1)) {
                println!(
                    "{k},{:.4},{:.4e},{:.4e},{:.4e},{:.4e},{:.4},{:.4},{:.4},{:.4e},{:.4e}",
                    r.t,
                    r.y_true,
                    r.rep.u,
                    r.truth.alpha,
                    r.rep.alpha_hat.unwrap_or(f64::NAN),
                    rel(r.rep.beta_hat),
                    rel(r.rep.beta_filter),
                    rel(r.rep.beta_law),
                    r.rep.dither_amplitude.unwrap_or(f64::NAN),
                    r.rep.noise_level.unwrap_or(f64::NAN),
                );
            }
            println!();
        }
    }
    Ok(())
}
