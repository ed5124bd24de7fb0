//! The paper reproduction: cases 1 and 2 with the baselines, and the
//! sampling-time sweep of the β and reconstruction errors.

use crate::metrics::{loglog_slope, median_skipping_nonfinite, Metrics};
use crate::plants::BetaPerturbation;
use crate::scenario::{PlantSpec, Role, RunResult, Scenario};
use rayon::prelude::*;
use serde::Serialize;

/// The sampling times of the sweep (s).
pub const SWEEP_T: [f64; 6] = [0.04, 0.02, 0.01, 0.005, 0.0025, 0.00125];
/// Seeds per sweep point.
pub const SWEEP_SEEDS: u64 = 5;
/// The nominal β of the paper's plant (β = 2 + Δβ).
pub const BETA_NOMINAL: f64 = 2.0;

/// A case of the paper with its baselines.
#[derive(Clone, Debug)]
pub struct Case {
    /// The scenario.
    pub scenario: Scenario,
    /// ddfl and the baselines, each with its role.
    pub results: Vec<RunResult>,
}

impl Case {
    /// The result of the ddfl controller under test.
    pub fn ddfl(&self) -> &RunResult {
        self.results
            .iter()
            .find(|r| r.role == Role::Ddfl)
            .expect("run_all always runs ddfl")
    }
}

/// One point of the sampling-time sweep (medians over the seeds).
#[derive(Clone, Debug, Serialize)]
pub struct SweepPoint {
    /// "none" or "0.3sin".
    pub perturbation: &'static str,
    /// Sample period.
    #[serde(rename = "T")]
    pub t: f64,
    /// median |β̂ − 2|.
    pub beta_error_median: f64,
    /// median over seeds of the median ‖ξ − ξ̂‖.
    pub xi_error_median: f64,
    /// median over seeds of the median |α − α̂|.
    pub alpha_error_median: f64,
    /// median over seeds of max ‖ξ‖ over the last third.
    pub xi_norm_max_last_third: f64,
    /// Per-seed |β̂ − 2|.
    pub beta_errors: Vec<f64>,
}

/// Fitted log-log slopes of the sweep.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Slopes {
    /// |β − β̂| against T, Δβ = 0.
    pub beta_error_none: f64,
    /// ‖ξ − ξ̂‖ against T, case 2.
    pub xi_error_case2: f64,
    /// |α − α̂| against T, case 2.
    pub alpha_error_case2: f64,
}

/// The whole reproduction.
#[derive(Clone, Debug)]
pub struct Reproduction {
    /// Case 1 and case 2.
    pub cases: Vec<Case>,
    /// The sweep.
    pub sweep: Vec<SweepPoint>,
    /// Slopes of the sweep.
    pub slopes: Slopes,
    /// The noise study's runs ([`crate::noise_study`]), 20 seeds per cell.
    pub noise_rows: Vec<crate::study::Row>,
    /// Its cells.
    pub noise: Vec<crate::study::Cell>,
}

/// The scenario of a sweep point: Δβ = 0 is the paper's case 2 (δ = 0),
/// Δβ = 0.3 sin ξ₁ its case 1 (δ = 1).
pub fn sweep_scenario(perturbation: BetaPerturbation, t: f64, seed: u64) -> Scenario {
    let case = if perturbation == BetaPerturbation::None {
        2
    } else {
        1
    };
    let mut s = Scenario::paper_case(case, t, seed);
    s.baselines.oracle = Some(false);
    s.baselines.adrc_omega_o = None;
    if let PlantSpec::Paper {
        perturbation: p, ..
    } = &mut s.plant
    {
        *p = perturbation;
    }
    s
}

/// Runs the sweep over [`SWEEP_T`] × seeds for one perturbation (parallel).
pub fn sweep(perturbation: BetaPerturbation, ts: &[f64], seeds: u64) -> Vec<SweepPoint> {
    let jobs: Vec<(f64, u64)> = ts
        .iter()
        .flat_map(|&t| (1..=seeds).map(move |s| (t, s)))
        .collect();
    let runs: Vec<(f64, Metrics)> = jobs
        .par_iter()
        .map(|&(t, seed)| {
            let r = sweep_scenario(perturbation, t, seed)
                .run_ddfl()
                .expect("built-in scenario is valid");
            (t, r.metrics)
        })
        .collect();
    ts.iter()
        .map(|&t| {
            let ms: Vec<&Metrics> = runs
                .iter()
                .filter(|(tt, _)| *tt == t)
                .map(|(_, m)| m)
                .collect();
            let beta_errors: Vec<f64> = ms
                .iter()
                .map(|m| (m.beta_hat - BETA_NOMINAL).abs())
                .collect();
            SweepPoint {
                perturbation: if perturbation == BetaPerturbation::None {
                    "none"
                } else {
                    "0.3sin"
                },
                t,
                beta_error_median: median_skipping_nonfinite(beta_errors.clone()),
                xi_error_median: median_skipping_nonfinite(
                    ms.iter().map(|m| m.xi_error_median).collect(),
                ),
                alpha_error_median: median_skipping_nonfinite(
                    ms.iter().map(|m| m.alpha_error_median).collect(),
                ),
                xi_norm_max_last_third: median_skipping_nonfinite(
                    ms.iter().map(|m| m.xi_norm_max_last_third).collect(),
                ),
                beta_errors,
            }
        })
        .collect()
}

/// Slopes of a sweep with Δβ = 0.
pub fn slopes(none: &[SweepPoint]) -> Slopes {
    let t: Vec<f64> = none.iter().map(|p| p.t).collect();
    let f = |g: fn(&SweepPoint) -> f64| loglog_slope(&t, &none.iter().map(g).collect::<Vec<_>>());
    Slopes {
        beta_error_none: f(|p| p.beta_error_median),
        xi_error_case2: f(|p| p.xi_error_median),
        alpha_error_case2: f(|p| p.alpha_error_median),
    }
}

/// Runs the paper reproduction (cases at T = 0.02, seed 1; the sweep).
pub fn reproduce() -> Reproduction {
    let cases: Vec<Case> = [1u8, 2]
        .par_iter()
        .map(|&c| {
            let scenario = Scenario::paper_case(c, 0.02, 1);
            let results = scenario.run_all().expect("built-in scenario is valid");
            Case { scenario, results }
        })
        .collect();
    let mut sweep_points = sweep(BetaPerturbation::None, &SWEEP_T, SWEEP_SEEDS);
    let slopes = slopes(&sweep_points);
    sweep_points.extend(sweep(BetaPerturbation::Sin, &SWEEP_T, SWEEP_SEEDS));
    let noise_rows = crate::noise_study::rows(crate::noise_study::SEEDS);
    let noise = crate::study::cells(&noise_rows);
    Reproduction {
        cases,
        sweep: sweep_points,
        slopes,
        noise_rows,
        noise,
    }
}
