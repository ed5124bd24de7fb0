//! Reliability experiments: the paper's case 1 with injected faults, and the
//! f32 against f64 accuracy over the sampling-time sweep.

use crate::controllers::Scalar;
use crate::metrics::{median_skipping_nonfinite, Metrics};
use crate::plants::BetaPerturbation;
use crate::reproduce::{sweep_scenario, BETA_NOMINAL, SWEEP_T};
use crate::sampled_loop::{Injection, Trace};
use crate::scenario::Scenario;
use rayon::prelude::*;
use serde::Serialize;

/// When the faults start (s).
pub const FAULT_START: f64 = 5.0;

/// A fault experiment.
#[derive(Clone, Debug)]
pub struct FaultCase {
    /// Short name.
    pub name: &'static str,
    /// What is injected.
    pub injected: &'static str,
    /// The scenario (case 1 with the injection).
    pub scenario: Scenario,
    /// When the fault is over (s); ∞ if it lasts to the end.
    pub end: f64,
}

/// The fault-free run every fault case is compared with: the paper's case 1.
fn nominal() -> crate::scenario::RunResult {
    Scenario::paper_case(1, 0.02, 1)
        .run_ddfl()
        .expect("built-in scenario is valid")
}

/// The fault experiments of the reliability issue, on the paper's case 1.
pub fn fault_cases() -> Vec<FaultCase> {
    fault_cases_for(&nominal().metrics)
}

/// The fault experiments, given the nominal run's metrics (the actuator
/// limit is half its max |u|).
fn fault_cases_for(nominal: &Metrics) -> Vec<FaultCase> {
    let base = Scenario::paper_case(1, 0.02, 1);
    let nominal_u = nominal.u_abs_max;
    let with = |name: &'static str, injected: &'static str, inj: Vec<Injection>, end: f64| {
        let mut s = base.clone();
        s.name = name.into();
        s.simulation.injections = inj;
        s.simulation.noise_seed = 11;
        FaultCase {
            name,
            injected,
            scenario: s,
            end,
        }
    };
    let mut limited = base.clone();
    limited.name = "actuator-limit".into();
    limited.controller.settings.u_min = -0.5 * nominal_u;
    limited.controller.settings.u_max = 0.5 * nominal_u;
    vec![
        with(
            "stuck",
            "sensor stuck at its value for 0.5 s at t = 5 s",
            vec![Injection::Stuck {
                start: FAULT_START,
                duration: 0.5,
            }],
            FAULT_START + 0.5,
        ),
        with(
            "nan-bursts",
            "NaN for 0.2 s at t = 5 s and 0.1 s at t = 6 s",
            vec![
                Injection::NanBurst {
                    start: FAULT_START,
                    duration: 0.2,
                },
                Injection::NanBurst {
                    start: FAULT_START + 1.0,
                    duration: 0.1,
                },
            ],
            FAULT_START + 1.1,
        ),
        with(
            "drop-20%",
            "20 % of the samples missed at random from t = 5 s on",
            vec![Injection::Drop {
                start: FAULT_START,
                probability: 0.2,
            }],
            f64::INFINITY,
        ),
        with(
            "noise-burst",
            "Gaussian noise σ = 0.01 for 0.5 s at t = 5 s",
            vec![Injection::NoiseBurst {
                start: FAULT_START,
                duration: 0.5,
                std_dev: 0.01,
            }],
            FAULT_START + 0.5,
        ),
        FaultCase {
            name: "actuator-limit",
            injected: "u limited to ±half the max |u| of the unconstrained loop, whole run",
            scenario: limited,
            end: f64::INFINITY,
        },
    ]
}

/// What a fault experiment produced.
#[derive(Clone, Debug, Serialize)]
pub struct FaultOutcome {
    /// Name.
    pub name: &'static str,
    /// What was injected.
    pub injected: &'static str,
    /// Samples the controller rejected or was told were missed.
    pub faulted_samples: usize,
    /// Samples it applied the safe action on after the hand-over.
    pub safe_samples: usize,
    /// Samples whose u was at a limit.
    pub saturated_samples: usize,
    /// max ‖ξ‖ from the fault's start to its end + 2 s.
    pub xi_max_during: f64,
    /// max ‖ξ‖ over the last third of the run (t ≥ 10 s).
    pub xi_max_last_third: f64,
    /// Same for the fault-free run.
    pub xi_max_last_third_nominal: f64,
    /// max ‖ξ − ξ_nominal‖ from the fault's end + 2 s on (NaN if the fault
    /// lasts to the end).
    pub deviation_after: f64,
    /// max |u|.
    pub u_abs_max: f64,
    /// Any non-finite u.
    pub u_non_finite: bool,
}

fn xi_norm(t: &Trace, i: usize) -> f64 {
    t.records[i].truth.xi[..t.rho]
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt()
}

/// Runs every fault case and the nominal run.
pub fn run_faults() -> Vec<FaultOutcome> {
    let nominal = nominal();
    let nom = &nominal.trace;
    fault_cases_for(&nominal.metrics)
        .par_iter()
        .map(|fc| {
            let r = fc.scenario.run_ddfl().expect("valid");
            let tr = &r.trace;
            let m: &Metrics = &r.metrics;
            let during_end = if fc.end.is_finite() {
                fc.end + 2.0
            } else {
                f64::INFINITY
            };
            let mut xi_max_during: f64 = 0.0;
            let mut deviation: f64 = if fc.end.is_finite() { 0.0 } else { f64::NAN };
            for (i, rec) in tr.records.iter().enumerate() {
                if rec.t >= FAULT_START && rec.t < during_end {
                    xi_max_during = xi_max_during.max(xi_norm(tr, i));
                }
                if fc.end.is_finite() && rec.t >= fc.end + 2.0 {
                    let d: f64 = (0..tr.rho)
                        .map(|k| (rec.truth.xi[k] - nom.records[i].truth.xi[k]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    deviation = deviation.max(d);
                }
            }
            let (lo, hi) = (
                fc.scenario.controller.settings.u_min,
                fc.scenario.controller.settings.u_max,
            );
            FaultOutcome {
                name: fc.name,
                injected: fc.injected,
                faulted_samples: m.faulted_samples,
                safe_samples: m.safe_samples,
                saturated_samples: tr
                    .records
                    .iter()
                    .filter(|x| x.rep.u <= lo || x.rep.u >= hi)
                    .count(),
                xi_max_during,
                xi_max_last_third: m.xi_norm_max_last_third,
                xi_max_last_third_nominal: nominal.metrics.xi_norm_max_last_third,
                deviation_after: deviation,
                u_abs_max: m.u_abs_max,
                u_non_finite: m.u_non_finite,
            }
        })
        .collect()
}

/// f32 against f64 at one sampling time (medians over seeds).
#[derive(Clone, Debug, Serialize)]
pub struct PrecisionPoint {
    /// Sample period.
    #[serde(rename = "T")]
    pub t: f64,
    /// median |β̂ − 2| (f64).
    pub beta_error_f64: f64,
    /// median |β̂ − 2| over the accepted f32 runs.
    pub beta_error_f32: f64,
    /// max over accepted seeds of |β̂_f32 − β̂_f64|/β̂_f64.
    pub beta_f32_vs_f64: f64,
    /// max over accepted seeds of the f32 certificate's error bound.
    pub f32_error_bound: f64,
    /// median ‖ξ − ξ̂‖ (f64).
    pub xi_error_f64: f64,
    /// median ‖ξ − ξ̂‖ over the accepted f32 runs.
    pub xi_error_f32: f64,
    /// median |α − α̂| (f64).
    pub alpha_error_f64: f64,
    /// median |α − α̂| over the accepted f32 runs.
    pub alpha_error_f32: f64,
    /// f32 runs refused (of the seeds), with the reason.
    pub f32_refused: usize,
    /// Seeds.
    pub seeds: usize,
    /// Per seed: (β̂_f64, β̂_f32 or NaN if refused, f32 error bound).
    pub per_seed: Vec<(f64, f64, f64)>,
}

/// The f32/f64 comparison on the paper's case 2 (Δβ = 0) over [`SWEEP_T`].
pub fn precision(seeds: u64) -> Vec<PrecisionPoint> {
    SWEEP_T
        .par_iter()
        .map(|&t| {
            let runs: Vec<(Metrics, Metrics)> = (1..=seeds)
                .map(|seed| {
                    let s64 = sweep_scenario(BetaPerturbation::None, t, seed);
                    let mut s32 = s64.clone();
                    s32.controller.scalar = Scalar::F32;
                    (
                        s64.run_ddfl().expect("valid").metrics,
                        s32.run_ddfl().expect("valid").metrics,
                    )
                })
                .collect();
            let ok: Vec<&(Metrics, Metrics)> =
                runs.iter().filter(|(_, b)| b.refusal.is_none()).collect();
            PrecisionPoint {
                t,
                beta_error_f64: median_skipping_nonfinite(
                    runs.iter()
                        .map(|(a, _)| (a.beta_hat - BETA_NOMINAL).abs())
                        .collect(),
                ),
                beta_error_f32: median_skipping_nonfinite(
                    ok.iter()
                        .map(|(_, b)| (b.beta_hat - BETA_NOMINAL).abs())
                        .collect(),
                ),
                beta_f32_vs_f64: ok
                    .iter()
                    .map(|(a, b)| ((b.beta_hat - a.beta_hat) / a.beta_hat).abs())
                    .fold(0.0, f64::max),
                f32_error_bound: ok
                    .iter()
                    .map(|(_, b)| b.beta_error_bound)
                    .fold(0.0, f64::max),
                xi_error_f64: median_skipping_nonfinite(
                    runs.iter().map(|(a, _)| a.xi_error_median).collect(),
                ),
                xi_error_f32: median_skipping_nonfinite(
                    ok.iter().map(|(_, b)| b.xi_error_median).collect(),
                ),
                alpha_error_f64: median_skipping_nonfinite(
                    runs.iter().map(|(a, _)| a.alpha_error_median).collect(),
                ),
                alpha_error_f32: median_skipping_nonfinite(
                    ok.iter().map(|(_, b)| b.alpha_error_median).collect(),
                ),
                f32_refused: runs.len() - ok.len(),
                seeds: runs.len(),
                per_seed: runs
                    .iter()
                    .map(|(a, b)| {
                        (
                            a.beta_hat,
                            if b.refusal.is_none() {
                                b.beta_hat
                            } else {
                                f64::NAN
                            },
                            b.beta_error_bound,
                        )
                    })
                    .collect(),
            }
        })
        .collect()
}

/// Markdown tables of both experiments.
pub fn tables(faults: &[FaultOutcome], prec: &[PrecisionPoint]) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(s, "| fault | injected | controller: rejected/missed, safe-action samples, at limit | max‖ξ‖ fault..+2 s | max‖ξ‖ t ≥ 10 s (nominal) | max‖ξ − ξ_nom‖ from end+2 s | max\\|u\\| | non-finite u |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for f in faults {
        let dev = if f.deviation_after.is_nan() {
            "— (lasts to the end)".to_string()
        } else {
            format!("{:.1e}", f.deviation_after)
        };
        let _ = writeln!(
            s,
            "| {} | {} | {}, {}, {} | {:.3} | {:.3} ({:.3}) | {} | {:.1} | {} |",
            f.name,
            f.injected,
            f.faulted_samples,
            f.safe_samples,
            f.saturated_samples,
            f.xi_max_during,
            f.xi_max_last_third,
            f.xi_max_last_third_nominal,
            dev,
            f.u_abs_max,
            if f.u_non_finite { "yes" } else { "no" }
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "| T | \\|β−β̂\\| f64 | \\|β−β̂\\| f32 | max \\|β̂₃₂−β̂₆₄\\|/β̂₆₄ | f32 bound | ‖ξ−ξ̂‖ f64 | ‖ξ−ξ̂‖ f32 | \\|α−α̂\\| f64 | \\|α−α̂\\| f32 | f32 refused |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for p in prec {
        let all_refused = p.f32_refused == p.seeds;
        let f = |v: f64, prec: usize| {
            if all_refused {
                "refused".to_string()
            } else {
                format!("{v:.prec$e}")
            }
        };
        let _ = writeln!(
            s,
            "| {} | {:.2e} | {} | {} | {} | {:.1e} | {} | {:.1e} | {} | {}/{} |",
            p.t,
            p.beta_error_f64,
            f(p.beta_error_f32, 2),
            f(p.beta_f32_vs_f64, 1),
            f(p.f32_error_bound, 1),
            p.xi_error_f64,
            f(p.xi_error_f32, 1),
            p.alpha_error_f64,
            f(p.alpha_error_f32, 1),
            p.f32_refused,
            p.seeds
        );
    }
    s
}
