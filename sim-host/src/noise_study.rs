//! The noise study: paper mode, robust mode and ADRC given the true b0
//! (ω_o = 20 and 50 rad/s) on the paper's plant, against the measurement
//! noise σ, several seeds each, all measured in the same run.
//!
//! Every run is the paper's plant at T = 0.02 for 30 s with the paper's K.
//! Robust mode is configured as a user would: `beta_sign = 1`,
//! `beta_min = 0.2`, `beta_max = 20`, the noise level not given, m and l
//! left to the robust mode. Seed s drives both the excitation and the
//! noise (`noise_seed = s`).

use crate::baselines::Adrc;
use crate::controllers::{DdflSpec, Scalar};
use crate::metrics::{median_nonfinite_as_inf, median_skipping_nonfinite, Metrics};

use crate::plants::BetaPerturbation;
use crate::sampled_loop::Quantization;
use crate::scenario::{BaselineSpec, PlantSpec, Scenario, SimulationSpec};
use ddfl_core::{Mode, Sign};
use rayon::prelude::*;
use serde::Serialize;

/// The noise levels of the study (σ of white noise on y).
pub const SIGMAS: [f64; 4] = [0.0, 1e-4, 1e-3, 1e-2];
/// Seeds 1..=SEEDS of the full study.
pub const SEEDS: u64 = 20;
/// Duration of each run (s).
pub const DURATION: f64 = 30.0;
/// The true input gain of the paper's plant at ξ = 0.
pub const BETA_TRUE: f64 = 2.0;

/// A controller of the study.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Contender {
    /// ddfl in paper mode (the paper's m = 3, l = 8).
    Paper,
    /// ddfl in robust mode, f64.
    Robust,
    /// ddfl in robust mode, f32.
    RobustF32,
    /// ADRC given the true b0 = 2, ω_o = 20 rad/s.
    Adrc20,
    /// ADRC given the true b0 = 2, ω_o = 50 rad/s.
    Adrc50,
}

impl Contender {
    /// All contenders.
    pub const ALL: [Contender; 5] = [
        Self::Paper,
        Self::Robust,
        Self::RobustF32,
        Self::Adrc20,
        Self::Adrc50,
    ];
    /// A short label.
    pub fn label(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Robust => "robust",
            Self::RobustF32 => "robust_f32",
            Self::Adrc20 => "adrc_b0_w20",
            Self::Adrc50 => "adrc_b0_w50",
        }
    }
}

/// The measurement of a study row.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Sensor {
    /// White Gaussian noise of this σ.
    Noise(f64),
    /// A 12-bit ADC over ±5 (no added noise).
    Adc12,
}

impl Sensor {
    /// A short label.
    pub fn label(self) -> String {
        match self {
            Self::Noise(s) => format!("sigma={s:e}"),
            Self::Adc12 => "adc12".into(),
        }
    }
}

/// The scenario of one run.
pub fn scenario(case: u8, who: Contender, sensor: Sensor, seed: u64) -> Scenario {
    let mut s = Scenario::paper_case(case, 0.02, seed);
    s.name = format!("noise_case{case}");
    s.duration = DURATION;
    if let PlantSpec::Paper { perturbation, .. } = &mut s.plant {
        if case != 1 {
            *perturbation = BetaPerturbation::None;
        }
    }
    let mut spec = DdflSpec::paper(0.02, seed);
    if matches!(who, Contender::Robust | Contender::RobustF32) {
        spec.m = crate::controllers::robust_default_m(spec.rho);
        spec.settings.l = None;
        spec.settings.mode = Mode::Robust;
        spec.settings.beta_sign = Some(Sign::Positive);
        spec.settings.beta_min = 0.2;
        spec.settings.beta_max = Some(20.0);
        if who == Contender::RobustF32 {
            spec.scalar = Scalar::F32;
        }
    }
    s.controller = spec;
    s.simulation = SimulationSpec {
        noise_std: match sensor {
            Sensor::Noise(x) => x,
            Sensor::Adc12 => 0.0,
        },
        noise_seed: seed,
        quantization: match sensor {
            Sensor::Adc12 => Some(Quantization {
                bits: 12,
                lo: -5.0,
                hi: 5.0,
            }),
            Sensor::Noise(_) => None,
        },
        ..SimulationSpec::default()
    };
    s.baselines = BaselineSpec {
        oracle: Some(false),
        adrc_omega_o: None,
        adrc_b0: None,
    };
    s
}

/// When missed samples start in [`scenario_with_misses`] (s).
pub const MISSES_START: f64 = 5.0;

/// [`scenario`] with each sample from [`MISSES_START`] on missed with
/// `probability` (reported to the controller as missed): robust mode's
/// missed-sample check (`examples/robust_missed_samples.rs`,
/// `tests/robust_noise.rs`).
pub fn scenario_with_misses(
    case: u8,
    who: Contender,
    sensor: Sensor,
    seed: u64,
    probability: f64,
) -> Scenario {
    let mut s = scenario(case, who, sensor, seed);
    s.simulation.injections = vec![crate::sampled_loop::Injection::Drop {
        start: MISSES_START,
        probability,
    }];
    s
}

/// One run's metrics.
pub fn run(case: u8, who: Contender, sensor: Sensor, seed: u64) -> Metrics {
    let s = scenario(case, who, sensor, seed);
    let r = match who {
        Contender::Adrc20 | Contender::Adrc50 => {
            let w = if who == Contender::Adrc20 { 20.0 } else { 50.0 };
            let mut adrc = Adrc::with_b0(s.controller.gains(), s.controller.t(), w, BETA_TRUE);
            s.run_with(crate::scenario::Role::AdrcB0, &mut adrc)
        }
        _ => s.run_ddfl(),
    };
    r.expect("the study's scenarios are valid").metrics
}

/// Medians (and the β statistics) of one (case, contender, sensor) cell.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    /// Paper case (1 or 2).
    pub case: u8,
    /// Controller.
    pub contender: Contender,
    /// Measurement.
    pub sensor: Sensor,
    /// Seeds run.
    pub seeds: u64,
    /// Runs that diverged.
    pub diverged: usize,
    /// Runs whose β in force (the law's) at the end has the wrong sign.
    pub wrong_sign: usize,
    /// Runs that ended on the prior (robust) or refused (paper).
    pub refused: usize,
    /// Median over the runs of max‖ξ‖ over the last third, a diverged run
    /// counting as ∞.
    pub band: f64,
    /// Median chatter (RMS of u(k) − u(k−1) over the last third; diverged:
    /// ∞).
    pub chatter: f64,
    /// Median |β̂ − β|/β at the end of the run (NaN for ADRC).
    pub beta_error_median: f64,
    /// 95th percentile of that error.
    pub beta_error_p95: f64,
    /// The largest of those errors.
    pub beta_error_max: f64,
}

fn percentile(mut v: Vec<f64>, p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() as f64 - 1.0) * p).round() as usize;
    v[i]
}

/// Runs one cell over seeds 1..=seeds.
pub fn cell(case: u8, who: Contender, sensor: Sensor, seeds: u64) -> Cell {
    let runs: Vec<Metrics> = (1..=seeds)
        .into_par_iter()
        .map(|seed| run(case, who, sensor, seed))
        .collect();
    let is_ddfl = !matches!(who, Contender::Adrc20 | Contender::Adrc50);
    let errs: Vec<f64> = runs
        .iter()
        .filter(|m| is_ddfl && m.beta_hat.is_finite())
        .map(|m| ((m.beta_hat - m.beta_true) / m.beta_true).abs())
        .collect();
    Cell {
        case,
        contender: who,
        sensor,
        seeds,
        diverged: runs.iter().filter(|m| m.diverged).count(),
        wrong_sign: runs
            .iter()
            .filter(|m| is_ddfl && m.law_sign_wrong())
            .count(),
        refused: runs
            .iter()
            .filter(|m| m.refused || m.beta_from_prior)
            .count(),
        band: median_nonfinite_as_inf(
            runs.iter()
                .map(|m| {
                    if m.diverged {
                        f64::INFINITY
                    } else {
                        m.xi_norm_max_last_third
                    }
                })
                .collect(),
        ),
        chatter: median_nonfinite_as_inf(
            runs.iter()
                .map(|m| if m.diverged { f64::INFINITY } else { m.chatter })
                .collect(),
        ),
        beta_error_median: if errs.is_empty() {
            f64::NAN
        } else {
            median_skipping_nonfinite(errs.clone())
        },
        beta_error_p95: percentile(errs.clone(), 0.95),
        beta_error_max: errs.iter().copied().fold(f64::NAN, f64::max),
    }
}

/// The whole study: case 1 against σ for every contender; case 2 against σ
/// for paper and robust mode (f64 and f32); the 12-bit ADC for every
/// contender in case 1 and for robust mode in case 2.
pub fn study(seeds: u64) -> Vec<Cell> {
    let mut jobs = Vec::new();
    for sensor in SIGMAS
        .iter()
        .map(|&s| Sensor::Noise(s))
        .chain([Sensor::Adc12])
    {
        for who in Contender::ALL {
            jobs.push((1u8, who, sensor));
        }
        for who in [Contender::Paper, Contender::Robust, Contender::RobustF32] {
            jobs.push((2u8, who, sensor));
        }
    }
    jobs.into_par_iter()
        .map(|(case, who, sensor)| cell(case, who, sensor, seeds))
        .collect()
}

/// The study as a Markdown table.
pub fn table(cells: &[Cell]) -> String {
    let mut out = String::from(
        "| case | sensor | controller | diverged | wrong sign | on prior/refused | band (median max‖ξ‖, last third) | chatter | β̂ error median | β̂ error p95 |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in cells {
        out.push_str(&format!(
            "| {} | {} | {} | {}/{} | {} | {} | {:.3e} | {:.3e} | {} | {} |\n",
            c.case,
            c.sensor.label(),
            c.contender.label(),
            c.diverged,
            c.seeds,
            c.wrong_sign,
            c.refused,
            c.band,
            c.chatter,
            pct(c.beta_error_median),
            pct(c.beta_error_p95),
        ));
    }
    out
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.2} %", 100.0 * x)
    } else {
        "–".into()
    }
}
