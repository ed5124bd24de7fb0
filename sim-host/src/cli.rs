//! The command line: `cargo run --release` (no arguments) reproduces the
//! paper into `out/`.

use crate::controllers::DdflSpec;
use crate::report::{
    case_table, chart, sweep_table, write_reproduction, Series, Staging, TraceCsv,
};
use crate::reproduce::reproduce;
use crate::scenario::Scenario;
use crate::study::{Plan, Sensor, StudyScenario};
use anyhow::{anyhow, bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// ddfl: data-driven feedback linearization — simulator and reproduction.
#[derive(Parser, Debug)]
#[command(version, about)]
pub struct Cli {
    /// Output folder (replaced as a whole when the run succeeds).
    #[arg(long, global = true, default_value = "out")]
    pub out: PathBuf,
    /// What to run (default: the paper reproduction).
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Reproduce the paper: cases 1 and 2 with the baselines, and the
    /// sampling-time sweep (the default).
    Reproduce,
    /// Run one scenario from a TOML file, with its baselines.
    Scenario {
        /// The scenario file.
        file: PathBuf,
    },
    /// Sweep a scenario over T or the noise level, several seeds each.
    Sweep {
        /// The scenario file.
        file: PathBuf,
        /// The parameter to sweep.
        #[arg(long, value_enum)]
        over: SweepParam,
        /// Comma-separated values.
        #[arg(long, value_delimiter = ',', required = true)]
        values: Vec<f64>,
        /// Seeds per value (excitation and noise seeds 1..=N).
        #[arg(long, default_value_t = 5)]
        seeds: u64,
    },
    /// The noise study on scenario files: paper mode (when a file gives m
    /// and l), robust mode (f64 and f32) and ADRC given the true b0 at
    /// several observer bandwidths, against the noise, several seeds each.
    /// Writes study.csv (a row per run), study.md (a table per scenario) and
    /// `study_<scenario>.svg`.
    Study {
        /// The scenario files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Noise levels σ, in units of each scenario's `[study] y_scale`.
        #[arg(long, value_delimiter = ',', default_value = "0,1e-4,1e-3,1e-2")]
        sigmas: Vec<f64>,
        /// Seeds 1..=N per cell (excitation, dither and noise).
        #[arg(long, default_value_t = 20)]
        seeds: u64,
        /// A duration (s) replacing every scenario's.
        #[arg(long)]
        duration: Option<f64>,
        /// An ADC sensor added to the noise levels, BITS:LO:HI (e.g.
        /// 12:-5:5); repeatable.
        #[arg(long)]
        adc: Vec<String>,
        /// The ADRC contenders' observer bandwidths (rad/s).
        #[arg(long, value_delimiter = ',', default_value = "10,20,50,100")]
        adrc_omegas: Vec<f64>,
    },
    /// Fault injection on case 1 and f32 against f64 over the T sweep.
    Reliability,
    /// Replay a logged CSV (columns t, y, u) through the core.
    Replay {
        /// The log.
        log: PathBuf,
        /// A TOML file with a `[controller]` table (default: the paper's
        /// controller at the log's sampling period).
        #[arg(long)]
        controller: Option<PathBuf>,
    },
}

/// A sweepable parameter.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SweepParam {
    /// The sample period T (s).
    #[value(name = "T")]
    T,
    /// σ of the measurement noise.
    Noise,
}

/// Entry point of both binaries.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command.unwrap_or(Command::Reproduce) {
        Command::Reproduce => run_reproduce(&cli.out),
        Command::Scenario { file } => run_scenario(&file, &cli.out),
        Command::Sweep {
            file,
            over,
            values,
            seeds,
        } => run_sweep(&file, over, &values, seeds, &cli.out),
        Command::Study {
            files,
            sigmas,
            seeds,
            duration,
            adc,
            adrc_omegas,
        } => {
            let mut sensors: Vec<Sensor> = sigmas.into_iter().map(Sensor::Noise).collect();
            for a in &adc {
                sensors.push(Sensor::parse_adc(a).map_err(|e| anyhow!(e))?);
            }
            let scenarios = files
                .iter()
                .map(|f| load_study_scenario(f))
                .collect::<Result<Vec<_>>>()?;
            let plan = Plan {
                adrc_omegas,
                duration,
                exact_fl: true,
                ..Plan::new(scenarios, sensors, seeds)
            };
            run_study(&plan, &cli.out)
        }
        Command::Reliability => {
            let stage = Staging::new(&cli.out)?;
            let faults = crate::reliability::run_faults();
            let prec = crate::reliability::precision(5);
            let json = serde_json::json!({"faults": faults, "precision": prec});
            std::fs::write(
                stage.path("reliability.json"),
                serde_json::to_string_pretty(&json)?,
            )?;
            print!("{}", crate::reliability::tables(&faults, &prec));
            let dir = stage.commit()?;
            println!("wrote {}", dir.display());
            Ok(())
        }
        Command::Replay { log, controller } => {
            let spec = match controller {
                Some(p) => Some(read_controller(&p)?),
                None => None,
            };
            std::fs::create_dir_all(&cli.out)?;
            let stem = log
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "log".into());
            let out = cli.out.join(format!("{stem}_replay.csv"));
            let n = crate::replay::replay(&log, spec, &out)?;
            println!("replayed {n} samples into {}", out.display());
            Ok(())
        }
    }
}

fn read_controller(path: &Path) -> Result<DdflSpec> {
    #[derive(serde::Deserialize)]
    struct File {
        controller: DdflSpec,
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let f: File = toml::from_str(&text).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    f.controller
        .build()
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    Ok(f.controller)
}

fn load_study_scenario(path: &Path) -> Result<StudyScenario> {
    StudyScenario::from_file(path).map_err(|e| anyhow!(e))
}

/// Runs a study with a progress bar, prints a table per scenario and writes
/// its files; nothing is written when it fails.
pub fn run_study(plan: &Plan, out: &Path) -> Result<()> {
    plan.check().map_err(|e| anyhow!(e))?;
    let stage = Staging::new(out)?;
    let bar = ProgressBar::new(plan.runs() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed} (eta {eta})")
            .expect("template"),
    );
    let rows = plan.run(&|| bar.inc(1)).map_err(|e| anyhow!(e))?;
    bar.finish_and_clear();
    let cells = crate::study::cells(&rows);
    for name in crate::study::scenario_names(&cells) {
        println!("{name}:");
        print!("{}", crate::study::table(&cells, &name));
    }
    crate::report::write_study(&stage, &rows, &cells)?;
    let dir = stage.commit()?;
    println!("wrote {}", dir.display());
    Ok(())
}

fn load_scenario(path: &Path) -> Result<Scenario> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    Scenario::from_toml(&text).map_err(|e| anyhow!("{}: {e}", path.display()))
}

fn run_reproduce(out: &Path) -> Result<()> {
    let start = Instant::now();
    let stage = Staging::new(out)?;
    let rep = reproduce();
    write_reproduction(&stage, &rep)?;
    for c in &rep.cases {
        print!(
            "{}",
            case_table(
                &c.scenario.name,
                c.results
                    .iter()
                    .map(|r| (r.controller.as_str(), &r.metrics))
            )
        );
    }
    print!("{}", sweep_table(&rep.sweep));
    println!("noise study (paper's plant, T = 0.02, 30 s, seeds 1..=20):");
    print!("{}", crate::noise_study::table(&rep.noise));
    let s = rep.slopes;
    println!(
        "log-log slopes: |beta-beta^| (delta_beta=0) {:.3}; ||xi-xi^|| case 2 {:.3}; |alpha-alpha^| case 2 {:.3}",
        s.beta_error_none, s.xi_error_case2, s.alpha_error_case2
    );
    let dir = stage.commit()?;
    println!(
        "wrote {} in {:.1} s",
        dir.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

fn run_scenario(file: &Path, out: &Path) -> Result<()> {
    let sc = load_scenario(file)?;
    let stage = Staging::new(out)?;
    let (plant, _) = sc.plant.build().map_err(|e| anyhow!(e))?;
    let (rho, n_eta) = (plant.relative_degree(), plant.internal_dim());
    // Each trace is written as its run produces it; only the metrics stay.
    let mut results = Vec::new();
    for (role, mut ctl) in sc.controllers().map_err(|e| anyhow!(e))? {
        let path = stage.path(&format!("{}{}.csv", sc.name, role.file_suffix()));
        let mut csv = TraceCsv::create(&path, rho, n_eta)?;
        let (controller, metrics) = sc
            .run_streaming(ctl.as_mut(), &mut csv)
            .map_err(|e| anyhow!(e))?;
        csv.finish()?;
        results.push((role, controller, metrics));
    }
    let json = serde_json::json!({
        "scenario": sc,
        "results": results.iter().map(|(role, controller, metrics)| serde_json::json!({"role": role, "controller": controller, "metrics": metrics})).collect::<Vec<_>>(),
    });
    std::fs::write(
        stage.path("summary.json"),
        serde_json::to_string_pretty(&json)?,
    )?;
    print!(
        "{}",
        case_table(&sc.name, results.iter().map(|(_, c, m)| (c.as_str(), m)))
    );
    if let Some(note) = sc.oracle_note() {
        println!("{note}");
    }
    let dir = stage.commit()?;
    println!("wrote {}", dir.display());
    Ok(())
}

fn write_sweep_csv(path: &Path, runs: &[(f64, u64, crate::metrics::Metrics)]) -> Result<()> {
    let mut w = csv::Writer::from_path(path)?;
    for (value, seed, metrics) in runs {
        w.serialize(crate::rows::SweepRow {
            value: *value,
            seed: *seed,
            metrics,
        })?;
    }
    w.flush()?;
    Ok(())
}

fn run_sweep(file: &Path, over: SweepParam, values: &[f64], seeds: u64, out: &Path) -> Result<()> {
    let base = load_scenario(file)?;
    if values.is_empty() || seeds == 0 {
        bail!("--values and --seeds must not be empty");
    }
    let mut jobs = Vec::new();
    for &v in values {
        for seed in 1..=seeds {
            let mut s = base.clone();
            s.controller.settings.seed = seed;
            s.simulation.noise_seed = seed;
            match over {
                SweepParam::T => {
                    s.controller.settings.sample_period = v;
                    s.simulation.substeps = None;
                }
                SweepParam::Noise => s.simulation.noise_std = v,
            }
            s.validate()
                .map_err(|e| anyhow!("{}: with {over:?} = {v}: {e}", file.display()))?;
            jobs.push((v, seed, s));
        }
    }
    let stage = Staging::new(out)?;
    let bar = ProgressBar::new(jobs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed}").expect("template"),
    );
    let runs: Vec<(f64, u64, crate::metrics::Metrics)> = jobs
        .par_iter()
        .map(|(v, seed, s)| {
            let r = s.run_ddfl().map(|r| (*v, *seed, r.metrics));
            bar.inc(1);
            r
        })
        .collect::<std::result::Result<_, String>>()
        .map_err(|e| anyhow!(e))?;
    bar.finish_and_clear();
    write_sweep_csv(&stage.path("sweep.csv"), &runs)?;
    let results: Vec<(f64, crate::metrics::Metrics)> =
        runs.into_iter().map(|(v, _, m)| (v, m)).collect();
    let med = |v: f64, f: fn(&crate::metrics::Metrics) -> f64| {
        crate::metrics::median_skipping_nonfinite(
            results
                .iter()
                .filter(|(x, _)| *x == v)
                .map(|(_, m)| f(m))
                .collect(),
        )
    };
    println!(
        "{:>12} {:>12} {:>14} {:>14} {:>14}",
        format!("{over:?}"),
        "beta_hat",
        "max|xi| 3/3",
        "|xi-xi^|",
        "|a-a^|"
    );
    let mut pts = (Vec::new(), Vec::new());
    for &v in values {
        let (b, x, e, a) = (
            med(v, |m| m.beta_hat),
            med(v, |m| m.xi_norm_max_last_third),
            med(v, |m| m.xi_error_median),
            med(v, |m| m.alpha_error_median),
        );
        println!("{v:>12} {b:>12.5} {x:>14.4e} {e:>14.4e} {a:>14.4e}");
        pts.0.push((v, e));
        pts.1.push((v, a));
    }
    let log_x = values.iter().all(|&v| v > 0.0);
    chart(
        &stage.path("sweep.svg"),
        &format!("{}: reconstruction errors against {over:?}", base.name),
        (&format!("{over:?}"), "median error"),
        &[
            Series {
                name: "||xi - xi_hat||",
                points: pts.0,
                color: plotters::style::RGBColor(31, 119, 180),
                markers: true,
            },
            Series {
                name: "|alpha - alpha_hat|",
                points: pts.1,
                color: plotters::style::RGBColor(214, 39, 40),
                markers: true,
            },
        ],
        (log_x, true),
    )?;
    let dir = stage.commit()?;
    println!("wrote {}", dir.display());
    Ok(())
}
