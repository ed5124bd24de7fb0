//! Summary numbers of a trace (what the paper's claims are stated in).

use crate::controllers::PhaseTag;
use crate::sampled_loop::Trace;
use serde::Serialize;

/// Median, 99th percentile and maximum of per-step times (ns).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Timing {
    /// Median.
    pub median: u64,
    /// 99th percentile.
    pub p99: u64,
    /// Maximum.
    pub max: u64,
    /// Number of steps.
    pub count: usize,
}

impl Timing {
    /// Of a set of samples.
    pub fn of(mut v: Vec<u64>) -> Self {
        if v.is_empty() {
            return Self::default();
        }
        v.sort_unstable();
        let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        Self {
            median: q(0.5),
            p99: q(0.99),
            max: *v.last().unwrap_or(&0),
            count: v.len(),
        }
    }
}

/// The median over all runs, a diverged run (non-finite value) counting
/// as +∞ — so the median is ∞ when half of the runs or more diverged.
pub fn median_nonfinite_as_inf(mut v: Vec<f64>) -> f64 {
    for x in v.iter_mut() {
        if !x.is_finite() {
            *x = f64::INFINITY;
        }
    }
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The median of the finite values only, non-finite ones dropped (NaN if
/// none is finite): for per-sample errors, where a non-finite value means
/// "no estimate here", not "worse than any".
pub fn median_skipping_nonfinite(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The metrics of one run. A diverged run's state metrics are +∞ (not the
/// maximum over the samples before it stopped).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Metrics {
    /// The state or the input turned non-finite or left the divergence
    /// bound (the run was stopped there).
    pub diverged: bool,
    /// The identification was refused (in robust mode: the loop then ran on
    /// the conservative prior, `beta_from_prior`).
    pub refused: bool,
    /// Robust mode: the last window was refused and β̂ is the prior's.
    pub beta_from_prior: bool,
    /// β̂ (NaN without identification).
    pub beta_hat: f64,
    /// The β the law divided by at the end (robust mode: the accepted,
    /// gated value; paper mode: β̂). NaN without identification.
    pub beta_law: f64,
    /// The plant's β at the final state (NaN if the plant does not know it).
    pub beta_true: f64,
    /// RMS of u(k) − u(k−1) over the last third of the run.
    pub chatter: f64,
    /// ‖ξ(t_end)‖.
    pub xi_norm_final: f64,
    /// max ‖ξ‖ over the last third of the run.
    pub xi_norm_max_last_third: f64,
    /// min ‖η‖ over the last half.
    pub eta_norm_min_last_half: f64,
    /// max ‖η‖ over the last half.
    pub eta_norm_max_last_half: f64,
    /// max |u|.
    pub u_abs_max: f64,
    /// ∫|ξ₁| dt over the run (IAE of y).
    pub iae_y: f64,
    /// median over closed-loop samples of ‖ξ − ξ̂‖.
    pub xi_error_median: f64,
    /// median over closed-loop samples of |α − α̂|.
    pub alpha_error_median: f64,
    /// Time of the first closed-loop sample (s).
    pub handover_t: f64,
    /// Whether any applied u was non-finite.
    pub u_non_finite: bool,
    /// The certificate's error bound on β̂ (NaN without certificate).
    pub beta_error_bound: f64,
    /// The refusal reason, if identification was refused.
    pub refusal: Option<String>,
    /// Samples rejected or missed (a fault reported by the controller).
    pub faulted_samples: usize,
    /// Samples on which the controller applied its safe action after the
    /// hand-over (recovering or refused).
    pub safe_samples: usize,
    /// Step times per phase (ns).
    pub step_ns: std::collections::BTreeMap<&'static str, Timing>,
}

/// The Euclidean norm (of ξ or η: `truth.xi[..rho]`).
pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

impl Metrics {
    /// The β the law divided by at the end has the wrong sign (a finite
    /// β_law of the other sign than the plant's β, or 0); false without one.
    pub fn law_sign_wrong(&self) -> bool {
        self.beta_law.is_finite() && self.beta_law * self.beta_true <= 0.0
    }

    /// |β̂ − β|/|β| at the end of the run (β the plant's, at the final
    /// state; NaN without β̂ or β).
    pub fn beta_rel_error(&self) -> f64 {
        ((self.beta_hat - self.beta_true) / self.beta_true).abs()
    }

    /// Of a trace of a plant with `n_eta` internal states.
    pub fn of(trace: &Trace, n_eta: usize) -> Self {
        let rho = trace.rho;
        let r = &trace.records;
        let len = r.len();
        let xi_norm = |i: usize| norm(&r[i].truth.xi[..rho]);
        let eta_norm = |i: usize| norm(&r[i].truth.eta[..n_eta]);
        let last_third = (2 * len) / 3;
        let last_half = len / 2;
        let du: Vec<f64> = (last_third.max(1)..len)
            .map(|i| r[i].rep.u - r[i - 1].rep.u)
            .collect();
        let mut m = Metrics {
            diverged: trace.diverged_at.is_some(),
            refused: r
                .last()
                .is_some_and(|x| x.rep.refusal.is_some() || x.rep.beta_from_prior),
            beta_from_prior: r.last().is_some_and(|x| x.rep.beta_from_prior),
            beta_hat: r.last().and_then(|x| x.rep.beta_hat).unwrap_or(f64::NAN),
            beta_law: r.last().and_then(|x| x.rep.beta_law).unwrap_or(f64::NAN),
            beta_true: r.last().map_or(f64::NAN, |x| x.truth.beta),
            chatter: if du.is_empty() {
                f64::NAN
            } else {
                (du.iter().map(|d| d * d).sum::<f64>() / du.len() as f64).sqrt()
            },
            xi_norm_final: xi_norm(len - 1),
            xi_norm_max_last_third: (last_third..len).map(xi_norm).fold(0.0, f64::max),
            eta_norm_min_last_half: (last_half..len).map(eta_norm).fold(f64::INFINITY, f64::min),
            eta_norm_max_last_half: (last_half..len).map(eta_norm).fold(0.0, f64::max),
            u_abs_max: r.iter().map(|x| x.rep.u.abs()).fold(0.0, f64::max),
            iae_y: r.iter().map(|x| x.truth.xi[0].abs()).sum::<f64>() * trace.t,
            u_non_finite: r.iter().any(|x| !x.rep.u.is_finite()),
            handover_t: f64::NAN,
            beta_error_bound: r
                .last()
                .and_then(|x| x.rep.beta_error_bound)
                .unwrap_or(f64::NAN),
            refusal: r
                .last()
                .and_then(|x| x.rep.refusal)
                .map(|x| format!("{x:?}")),
            faulted_samples: r.iter().filter(|x| x.rep.fault.is_some()).count(),
            safe_samples: r
                .iter()
                .filter(|x| {
                    matches!(
                        x.rep.phase,
                        Some(PhaseTag::Recovering) | Some(PhaseTag::Refused)
                    )
                })
                .count(),
            ..Default::default()
        };
        let mut xi_err = Vec::new();
        let mut alpha_err = Vec::new();
        for x in r {
            if let (Some(xh), Some(ah)) = (x.rep.xi_hat, x.rep.alpha_hat) {
                if m.handover_t.is_nan() {
                    m.handover_t = x.t;
                }
                let d: Vec<f64> = (0..rho).map(|i| xh[i] - x.truth.xi[i]).collect();
                xi_err.push(norm(&d));
                alpha_err.push((ah - x.truth.alpha).abs());
            }
        }
        if m.diverged {
            m.xi_norm_final = f64::INFINITY;
            m.xi_norm_max_last_third = f64::INFINITY;
            m.eta_norm_min_last_half = f64::INFINITY;
            m.eta_norm_max_last_half = f64::INFINITY;
            m.chatter = f64::INFINITY;
        }
        m.xi_error_median = median_skipping_nonfinite(xi_err);
        m.alpha_error_median = median_skipping_nonfinite(alpha_err);
        for phase in PhaseTag::ALL {
            let ns: Vec<u64> = r
                .iter()
                .filter(|x| x.rep.phase == Some(phase) && !x.rep.handover)
                .map(|x| x.rep.ns)
                .collect();
            if !ns.is_empty() {
                m.step_ns.insert(phase.as_str(), Timing::of(ns));
            }
        }
        let hand: Vec<u64> = r
            .iter()
            .filter(|x| x.rep.handover)
            .map(|x| x.rep.ns)
            .collect();
        if !hand.is_empty() {
            m.step_ns.insert("handover", Timing::of(hand));
        }
        m
    }
}

/// Least-squares slope of log(y) against log(x) (finite, positive pairs).
pub fn loglog_slope(x: &[f64], y: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| **a > 0.0 && **b > 0.0 && b.is_finite())
        .map(|(a, b)| (a.ln(), b.ln()))
        .collect();
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}
