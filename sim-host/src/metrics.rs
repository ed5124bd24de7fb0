//! Summary numbers of a trace (what the paper's claims are stated in).

use crate::controllers::PhaseTag;
use crate::sampled_loop::{RecordSink, Trace};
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

/// Per-step times in fixed memory: exact below 1,024 ns, then 32 bins per
/// octave (quantiles to 2.2 %), the maximum exact. A run of any length
/// keeps 1,728 counters per phase.
#[derive(Clone, Debug)]
pub struct TimingHistogram {
    bins: Vec<u32>,
    max: u64,
    count: usize,
}

impl Default for TimingHistogram {
    fn default() -> Self {
        Self {
            bins: vec![0; Self::EXACT + 32 * 22],
            max: 0,
            count: 0,
        }
    }
}

impl TimingHistogram {
    const EXACT: usize = 1024;

    fn bin(ns: u64) -> usize {
        if (ns as usize) < Self::EXACT {
            return ns as usize;
        }
        let octave = 63 - ns.leading_zeros() as usize; // ≥ 10
        let frac = ((ns >> (octave - 5)) & 31) as usize;
        (Self::EXACT + 32 * (octave - 10) + frac).min(Self::EXACT + 32 * 22 - 1)
    }

    /// The smallest time of bin `i`.
    fn lower(i: usize) -> u64 {
        if i < Self::EXACT {
            return i as u64;
        }
        let (octave, frac) = ((i - Self::EXACT) / 32 + 10, (i - Self::EXACT) % 32);
        (32 + frac as u64) << (octave - 5)
    }

    /// Counts one step of `ns` nanoseconds.
    pub fn add(&mut self, ns: u64) {
        self.bins[Self::bin(ns)] += 1;
        self.max = self.max.max(ns);
        self.count += 1;
    }

    /// The median, 99th percentile (lower edges of their bins) and maximum.
    pub fn timing(&self) -> Timing {
        if self.count == 0 {
            return Timing::default();
        }
        let q = |p: f64| {
            let rank = ((self.count - 1) as f64 * p).round() as usize;
            let mut seen = 0usize;
            for (i, &c) in self.bins.iter().enumerate() {
                seen += c as usize;
                if seen > rank {
                    return Self::lower(i);
                }
            }
            self.max
        };
        Timing {
            median: q(0.5),
            p99: q(0.99),
            max: self.max,
            count: self.count,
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
    /// Median over the last half of the run of |β_law(t) − β(t)|/|β(t)|:
    /// how far the β the law divides by is from the plant's β at the
    /// state (a sample without a β in force counts as +∞; NaN if the plant
    /// does not know β; +∞ for a diverged run).
    pub beta_tracking_error: f64,
    /// The 98th percentile of that error over the last half.
    pub beta_tracking_p98: f64,
    /// The last time (s) at which that error exceeded 5 % (or no β was in
    /// force); NaN if it never did.
    pub beta_off_5pct_last_t: f64,
    /// RMS of ‖ξ‖ over the last half.
    pub xi_rms_last_half: f64,
    /// Median over the 60-second windows of the last half (a shorter last
    /// half: one window) of the maximum ‖ξ‖ in each.
    pub xi_window_max_median_last_half: f64,
    /// max ‖ξ‖ over the first 10 s (the whole run if shorter): the start's
    /// transient.
    pub xi_norm_max_first_10s: f64,
    /// The smallest and the largest finite β of the plant over the run
    /// (equal where β is constant: the study's constant-β target applies
    /// there, its tracking target elsewhere); +∞ and −∞ when the plant
    /// reports none. Not in `summary.json`.
    #[serde(skip)]
    pub beta_true_min: f64,
    /// See `beta_true_min`.
    #[serde(skip)]
    pub beta_true_max: f64,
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

    /// The run is lost: it diverged (a state or u past the run's divergence
    /// bound) or ended with ‖ξ‖ above [`LOST_Y_SCALES`] × `y_scale` (the
    /// plant's y scale; a NaN final state counts as lost).
    pub fn lost(&self, y_scale: f64) -> bool {
        self.diverged || !(self.xi_norm_final <= LOST_Y_SCALES * y_scale)
    }

    /// |β̂ − β|/|β| at the end of the run (β the plant's, at the final
    /// state; NaN without β̂ or β).
    pub fn beta_rel_error(&self) -> f64 {
        ((self.beta_hat - self.beta_true) / self.beta_true).abs()
    }

    /// Of a trace of a plant with `n_eta` internal states.
    pub fn of(trace: &Trace, n_eta: usize) -> Self {
        let mut sink = MetricsSink::new(trace.rho, n_eta, trace.t, trace.records.len());
        for r in &trace.records {
            sink.record(r);
        }
        sink.finish(trace.diverged_at.is_some())
    }
}

/// A run that ends with ‖ξ‖ above this many y scales (a study's
/// `[study] y_scale`) counts as lost although it has not reached the
/// divergence bound (an absolute 1e6 by default): it has left the plant's
/// scale ([`Metrics::lost`]). Far above what a held run ends at: ‖ξ‖ mixes
/// y with its derivatives (up to ω_c^{ρ−1}·y), and the largest final ‖ξ‖
/// of a held robust-mode or ADRC run in the family study is about 7e2 ×
/// the y scale (ADRC at ω_o = 50 on the two-mass system at σ = 1e-2),
/// where robust mode's lost ones end at 5e4–2e5 (paper mode's runs end up
/// to 8.5e3 and still count as held; docs/family.md, "in one line").
pub const LOST_Y_SCALES: f64 = 1e4;

/// The window of [`Metrics::xi_window_max_median_last_half`] (s).
pub const XI_WINDOW: f64 = 60.0;
/// The start of [`Metrics::xi_norm_max_first_10s`] (s).
pub const START_WINDOW: f64 = 10.0;
/// The tolerance of [`Metrics::beta_off_5pct_last_t`].
pub const BETA_TOLERANCE: f64 = 0.05;

/// The metrics of a run computed while it runs: each sample updates them
/// and is dropped. Memory: the per-sample errors whose medians are asked
/// for (‖ξ − ξ̂‖ and |α − α̂| over the closed loop, the β tracking error over
/// the last half: at most 24 bytes per sample, [`MetricsSink::BYTES_PER_SAMPLE`]),
/// the windows' maxima and fixed-size timing histograms.
#[derive(Clone, Debug)]
pub struct MetricsSink {
    rho: usize,
    n_eta: usize,
    t: f64,
    /// Samples the run will have (its duration); the last third and the last
    /// half are counted from it.
    samples: usize,
    k: usize,
    m: Metrics,
    last: Option<crate::sampled_loop::Record>,
    du2: f64,
    du_count: usize,
    xi2_last_half: f64,
    window: usize,
    window_max: f64,
    window_maxima: Vec<f64>,
    xi_err: Vec<f64>,
    alpha_err: Vec<f64>,
    track: Vec<f64>,
    timings: [TimingHistogram; 5],
}

impl MetricsSink {
    /// The most memory a run's metrics keep per sample (bytes).
    pub const BYTES_PER_SAMPLE: usize = 24;

    /// For a run of `samples` samples at period `t` of a plant of relative
    /// degree `rho` with `n_eta` internal states.
    pub fn new(rho: usize, n_eta: usize, t: f64, samples: usize) -> Self {
        let window = ((XI_WINDOW / t).round() as usize).max(1);
        Self {
            rho,
            n_eta,
            t,
            samples,
            k: 0,
            m: Metrics {
                xi_norm_max_last_third: 0.0,
                eta_norm_min_last_half: f64::INFINITY,
                eta_norm_max_last_half: 0.0,
                handover_t: f64::NAN,
                beta_off_5pct_last_t: f64::NAN,
                beta_true_min: f64::INFINITY,
                beta_true_max: f64::NEG_INFINITY,
                ..Default::default()
            },
            last: None,
            du2: 0.0,
            du_count: 0,
            xi2_last_half: 0.0,
            window,
            window_max: 0.0,
            window_maxima: Vec::new(),
            xi_err: Vec::new(),
            alpha_err: Vec::new(),
            track: Vec::new(),
            timings: Default::default(),
        }
    }

    /// The metrics, once the run is over (`diverged`: it was stopped early;
    /// its state metrics are then +∞).
    pub fn finish(mut self, diverged: bool) -> Metrics {
        let mut m = self.m;
        m.diverged = diverged;
        m.iae_y *= self.t;
        if let Some(r) = self.last {
            m.refused = r.rep.refusal.is_some() || r.rep.beta_from_prior;
            m.beta_from_prior = r.rep.beta_from_prior;
            m.beta_hat = r.rep.beta_hat.unwrap_or(f64::NAN);
            m.beta_law = r.rep.beta_law.unwrap_or(f64::NAN);
            m.beta_true = r.truth.beta;
            m.beta_error_bound = r.rep.beta_error_bound.unwrap_or(f64::NAN);
            m.refusal = r.rep.refusal.map(|x| format!("{x:?}"));
            m.xi_norm_final = norm(&r.truth.xi[..self.rho]);
        } else {
            m.beta_hat = f64::NAN;
            m.beta_law = f64::NAN;
            m.beta_true = f64::NAN;
            m.beta_error_bound = f64::NAN;
        }
        m.chatter = if self.du_count == 0 {
            f64::NAN
        } else {
            (self.du2 / self.du_count as f64).sqrt()
        };
        let half = self.samples - self.samples / 2;
        m.xi_rms_last_half = (self.xi2_last_half / half.max(1) as f64).sqrt();
        if self.k > self.samples / 2 && !(self.k - self.samples / 2).is_multiple_of(self.window) {
            // A last window shorter than XI_WINDOW counts only when it is the
            // whole last half.
            if self.window_maxima.is_empty() {
                self.window_maxima.push(self.window_max);
            }
        }
        m.xi_window_max_median_last_half = median_skipping_nonfinite(self.window_maxima);
        m.xi_error_median = median_skipping_nonfinite(self.xi_err);
        m.alpha_error_median = median_skipping_nonfinite(self.alpha_err);
        if m.beta_true.is_nan() {
            m.beta_tracking_error = f64::NAN;
            m.beta_tracking_p98 = f64::NAN;
        } else {
            m.beta_tracking_p98 = percentile(&mut self.track, 0.98);
            m.beta_tracking_error = median_nonfinite_as_inf(self.track);
        }
        if diverged {
            m.xi_norm_final = f64::INFINITY;
            m.xi_norm_max_last_third = f64::INFINITY;
            m.eta_norm_min_last_half = f64::INFINITY;
            m.eta_norm_max_last_half = f64::INFINITY;
            m.chatter = f64::INFINITY;
            m.xi_rms_last_half = f64::INFINITY;
            m.xi_window_max_median_last_half = f64::INFINITY;
            m.beta_tracking_error = f64::INFINITY;
            m.beta_tracking_p98 = f64::INFINITY;
            m.xi_norm_max_first_10s = f64::INFINITY;
        }
        for (phase, h) in PhaseTag::ALL
            .iter()
            .map(|p| p.as_str())
            .chain(["handover"])
            .zip(&self.timings)
        {
            if h.count > 0 {
                m.step_ns.insert(phase, h.timing());
            }
        }
        m
    }
}

/// The `p`-quantile of `v` (nearest rank; NaN when empty), non-finite
/// values counting as +∞.
fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() as f64 - 1.0) * p).round() as usize;
    let x = v[i];
    if x.is_finite() {
        x
    } else {
        f64::INFINITY
    }
}

impl crate::sampled_loop::RecordSink for MetricsSink {
    fn record(&mut self, r: &crate::sampled_loop::Record) {
        let (i, n) = (self.k, self.samples);
        let m = &mut self.m;
        let xi = norm(&r.truth.xi[..self.rho]);
        let last_third = (2 * n) / 3;
        let last_half = n / 2;
        if i >= last_third.max(1) {
            if let Some(prev) = self.last {
                let d = r.rep.u - prev.rep.u;
                self.du2 += d * d;
                self.du_count += 1;
            }
        }
        if i >= last_third {
            m.xi_norm_max_last_third = m.xi_norm_max_last_third.max(xi);
        }
        if i >= last_half {
            let eta = norm(&r.truth.eta[..self.n_eta]);
            m.eta_norm_min_last_half = m.eta_norm_min_last_half.min(eta);
            m.eta_norm_max_last_half = m.eta_norm_max_last_half.max(eta);
            self.xi2_last_half += xi * xi;
            self.window_max = self.window_max.max(xi);
            if (i + 1 - last_half).is_multiple_of(self.window) {
                self.window_maxima.push(self.window_max);
                self.window_max = 0.0;
            }
            let err = match r.rep.beta_law {
                Some(b) => ((b - r.truth.beta) / r.truth.beta).abs(),
                None => f64::INFINITY,
            };
            self.track.push(err);
        }
        if r.truth.beta.is_finite() {
            m.beta_true_min = m.beta_true_min.min(r.truth.beta);
            m.beta_true_max = m.beta_true_max.max(r.truth.beta);
            let off = r
                .rep
                .beta_law
                .is_none_or(|b| !(((b - r.truth.beta) / r.truth.beta).abs() <= BETA_TOLERANCE));
            if off {
                m.beta_off_5pct_last_t = r.t;
            }
        }
        if r.t < START_WINDOW {
            m.xi_norm_max_first_10s = m.xi_norm_max_first_10s.max(xi);
        }
        m.u_abs_max = m.u_abs_max.max(r.rep.u.abs());
        // Σ|ξ₁|, scaled by T in `finish`.
        m.iae_y += r.truth.xi[0].abs();
        m.u_non_finite |= !r.rep.u.is_finite();
        m.faulted_samples += usize::from(r.rep.fault.is_some());
        m.safe_samples += usize::from(matches!(
            r.rep.phase,
            Some(PhaseTag::Recovering) | Some(PhaseTag::Refused)
        ));
        if let (Some(xh), Some(ah)) = (r.rep.xi_hat, r.rep.alpha_hat) {
            if m.handover_t.is_nan() {
                m.handover_t = r.t;
            }
            let d: Vec<f64> = (0..self.rho).map(|j| xh[j] - r.truth.xi[j]).collect();
            self.xi_err.push(norm(&d));
            self.alpha_err.push((ah - r.truth.alpha).abs());
        }
        if r.rep.handover {
            self.timings[4].add(r.rep.ns);
        } else if let Some(p) = r.rep.phase {
            let idx = PhaseTag::ALL.iter().position(|q| *q == p).unwrap_or(0);
            self.timings[idx].add(r.rep.ns);
        }
        self.last = Some(*r);
        self.k += 1;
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
