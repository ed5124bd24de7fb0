//! Robust mode's closed loop: a Kalman filter on the extended chain model
//! with a noise gain set by the measured noise, a recursive
//! instrumental-variable estimator of β that runs in closed loop with a
//! dither as the instrument, and the law on the filter's estimate.
//!
//! **Model.** The paper's extended chain (ERRATA items 2–3) with α a random
//! walk: x = (ξ₁, …, ξ_ρ, α), ẋ_ρ… : ξ̇_ρ = α + β·u, α̇ white of intensity
//! `q` ([`crate::Settings::alpha_drift`]), y(k) = ξ₁(k) + v(k), v white of
//! variance σ². β is the one parameter.
//!
//! **Units.** No default carries the units of a plant: q is derived at the
//! start from the input's authority, q = [`ALPHA_DRIFT_PER_AUTHORITY`]·
//! (β̂·a)²·ω_c (a the excitation's level, ω_c = |K₀|^{1/ρ}), and raised
//! where the measured noise would put the filter below 2·ω_c
//! ([`FILTER_BANDWIDTH_MIN`]: a cap on the noise ratio r, a function of
//! ω_c·T alone); the dither's amplitude is a; the exploration time and the
//! IV's memory are counts of closed-loop time constants 1/ω_c. Scaling u
//! by c (β, its prior ÷ c; the excitation and the u limits × c) or y by c
//! (ξ, α, β, σ, the prior, the y bounds × c) scales the trajectory and
//! nothing else
//! (`tests/robust_units.rs`: bit-identical for c = 2⁻⁵).
//!
//! **Scaling.** Everything runs on z = D·x, D = diag(1, T, …, T^ρ), time in
//! samples: the zero-order-hold step is z ← Ã·z + g·ζ·u with the constant
//! Ã[i][j] = 1/(j−i)!, g = (1/ρ!, …, 1, 0) and ζ = β·T^ρ; the process noise
//! is q·T^{2ρ+1}·Q̃ with Q̃[i][j] = 1/((2ρ+1−i−j)(ρ−i)!(ρ−j)!). With the
//! covariance in units of q·T^{2ρ+1} the gain depends on T, σ and q only
//! through r = σ²/(q·T^{2ρ+1}), and every entry is O(1) — which keeps `f32`
//! usable (the unscaled covariance spans T^{2ρ+1} ≈ 3e-9).
//!
//! **Gain.** The Riccati recursion runs one step per sample from the
//! covariance of the hand-over estimate until the gain has converged
//! (relative change ≤ √ε, or [`MAX_RICCATI_STEPS`]); then it is frozen. σ²
//! starts from the identification window's residual; that estimate is
//! biased low (the regression's noisy y-columns absorb part of the noise),
//! so at the end of the exploration time σ² is measured again from the
//! innovations (Mehra: E e² = q·T^{2ρ+1}·(P⁻₀₀ + r)) and the recursion
//! re-converges. A missed or rejected sample is a prediction step (no
//! correction; α̂ extrapolated by its recent drift, [`DRIFT_WEIGHT`]; the
//! law runs on the prediction).
//!
//! **β in closed loop.** The prediction error e(k) = y(k) − ŷ⁻(k) is, to
//! first order, ψ(k)·(ζ − ζ_f) + noise, with ψ the sensitivity of ŷ⁻ to ζ
//! through the filter (recursively s ← Ã(I − L·e₀ᵀ)s + g·u). In closed
//! loop ψ is correlated with the noise (u feeds back noisy estimates), so
//! least squares on it is biased. The instrument is the same sensitivity
//! computed from the dither's response alone — a noise-free model of the
//! closed loop (ξ^(ρ) = K·ξ + β·d) driven by the known dither — which is
//! independent of the noise: the recursive IV estimate ζ̂ (forgetting
//! factor λ = 1 − T/[`crate::Settings::forgetting_time`]) is consistent in
//! closed loop as far as α's response to the dither is absorbed by the
//! random walk (Söderström & Stoica; Forssell & Chou 1998); its accuracy
//! on the paper's plant: docs/robust-mode.md.
//!
//! **Gated, bumpless acceptance.** The filter predicts with ζ_f and the law
//! divides by β_law. While β̂ fixes the declared sign by
//! [`ACCEPT_STANDARD_ERRORS`] standard errors (IV covariance σₑ²·P²·M, M the
//! instruments' weighted energy, σₑ² the innovations' mean square over the
//! samples seen) and lies in the prior, ζ_f moves towards ζ̂ by [`SLEW`] of
//! the way per sample and β_law towards the upper confidence bound
//! β̂ + [`LAW_UCB`]·SE (clamped into [β_min, β_max]; over-estimating β is
//! the safe side; towards β̂ itself once SE < [`PRECISE_SE`]·β̂, where the
//! margin is small and a β_law ≠ β_f would leave a constant α as an
//! offset) by at most [`SLEW`] relative per sample. Before that,
//! from the IV's [`min_iv_samples`]th sample, the unaccepted β̂ still
//! bounds β: β_f moves into β̂ ± [`FILTER_BOUND`]·SE and β_law towards the
//! upper bound, but not below β_f — with β_law ≥ β_f the law's quasi-static
//! loop gain β/(β_law + β − β_f) is at most 1, so a law that started on
//! β_max comes down without waiting for the sign to be certain; for ρ ≤ 2
//! by e^{−2} per closed-loop time constant ([`START_DESCENT`]) as far as
//! the wider bound β̂ + [`START_UCB`]·SE, by [`SLEW`] below it (an
//! open-loop-unstable plant grows on the start's β_max).
//!
//! **Dither.** Full amplitude ([`crate::Settings::dither_amplitude`], by
//! default the excitation's level) until
//! β̂'s relative standard error is below
//! [`crate::Settings::beta_accuracy`], then as (SE/(accuracy·β̂))⁸: past
//! the aim the dither dies off, and with the forgetting scaled by its power
//! the information it gave is kept (noise-free a plant whose exploration
//! time is long stops carrying its dither once β̂ is known); after
//! [`crate::Settings::exploration_time`] the tail [`NOISE_TAIL`], sized by
//! the noise measured there, times that.
//!
//! **α's drift from the innovations.** After the exploration time (with
//! the derived α drift and β̂ accepted) the noise ratio r follows the
//! innovations' low-frequency power κ̂ ([`LOW_BAND`]): one step of
//! [`DRIFT_STEP`] per [`DRIFT_PERIOD`] (two while κ̂ < KAPPA_SLOW/DRIFT_STEP),
//! slower while κ̂ < [`KAPPA_SLOW`]
//! (α moves less than q assumes; down to a filter of 0.35 times the loop's
//! bandwidth, [`FOLLOW_BANDWIDTH_MIN`]), faster while
//! κ̂ > [`KAPPA_FAST`] (the filter lags what α does; up to the derived q).
//! While slower the IV and its noise estimate pause and the dither is off:
//! a slower filter leaves α's response to the dither, and any disturbance
//! it lags, in the innovations, which would bias β̂ (docs/decisions.md,
//! "The IV paused while the filter is slower"). Fixed cost: a low-pass,
//! two sums and a count per sample, a step (N² multiplies, the Riccati
//! recursion re-converging) once per period at most.
//!
//! **Output path.** As in paper mode the law is folded so that y(k)→u(k)
//! is one subtraction and one multiply-add: u(k) = pre + w·(y(k) − ẑ₀⁻(k)).

use crate::{Model, Real, Window};

/// After this many Riccati steps the gain is frozen whatever its change.
pub(crate) const MAX_RICCATI_STEPS: u16 = 4096;

/// The fraction of the way ζ_f moves towards an accepted ζ̂ per sample,
/// and the largest relative change of the law's β per sample (bumpless).
/// Slow enough that a short confidently wrong IV episode (during a large
/// start transient α moves far faster than the random walk assumes, and the
/// model error correlates with the instrument) moves neither much, fast
/// enough that the law's β comes down from a prior's 10× over-estimate in
/// ln 10/ln 1.025 ≈ 92 samples (before acceptance, for ρ ≤ 2, it may come
/// down faster: [`START_DESCENT`]). The safety survey behind the value:
/// docs/decisions.md ("The acceptance slews 2.5 % per sample").
pub(crate) const SLEW: f64 = 0.025;

/// The dither's amplitude after the exploration time, relative to its
/// amplitude before, until σ̂ is measured there (then [`NOISE_TAIL`]).
const TAIL: f64 = 0.01;

/// The dither's tail in noise units. At the end of the exploration time,
/// where σ̂ is measured from the innovations, the dither's amplitude
/// becomes d = NOISE_TAIL·σ̂·|K₀|/|β_law| (at most the full amplitude):
/// its closed-loop effect on y at DC, |β|·d/|K₀| (ξ^(ρ) = K·ξ + β·d), is
/// then NOISE_TAIL·σ̂. Unit-free: it follows the noise rather than u's
/// units, so the dither's share of the band is the noise's on every plant,
/// and noise-free the dither stops. Half of σ̂ because σ̂, measured from
/// the innovations, also carries what α's random walk does not predict
/// (1.8–2.9·σ at σ = 1e-4 on the paper's plant, 1.1–1.2·σ at 1e-2), and
/// the tail's β information buys little in steady state (the
/// measurements: docs/decisions.md, "The dither's tail sized by the
/// noise" and "The tail at half of σ̂").
const NOISE_TAIL: f64 = 0.5;

/// Standard errors by which β̂ must fix the declared sign to be accepted.
pub(crate) const ACCEPT_STANDARD_ERRORS: f64 = 4.0;

/// Standard errors above the window's β̂ at which the law starts, and
/// above the unaccepted IV's β̂ down to which the law may fall fast
/// ([`START_DESCENT`]: the 1-SE bound, reached fast, let a confidently low
/// early β̂ take the law to β_min; docs/decisions.md, "The law's descent
/// before acceptance").
const START_UCB: f64 = 2.0;

/// Standard errors above the IV's β̂ that the law's β follows.
const LAW_UCB: f64 = 1.0;

/// The relative standard error of an accepted β̂ below which the law's β
/// follows β̂ itself rather than its upper bound β̂ + LAW_UCB·SE: with the
/// law's β ≠ the filter's β_f the law cancels the filter's α̂ by the share
/// β_f/β_law, and a constant α leaves y at (β_f − β_law)/β·α/|K₀| (an
/// ADRC's integrator cancels it). Tested once per α-drift period
/// ([`Observer::precise`]); below it the margin the bound buys is at most
/// this share of β. Dimensionless; measured, with the alternative of
/// moving β_f instead (at 0.03, 0.05 and 0.1), in docs/decisions.md ("β_law
/// on a precise β̂").
const PRECISE_SE: f64 = 0.05;

/// The half-width, in standard errors, of the confidence interval around
/// an unaccepted β̂ into which the filter's β_f is moved. One SE, not two:
/// a β_f held at β̂ − 2·SE is far below β while SE is a large share of β̂
/// (the gate needs SE < β̂/4), and the (β − β_f)·u the filter's extended
/// state absorbs then feeds back unstably (docs/decisions.md, "The
/// hand-over's reconstruction window, and β_f within one standard error").
const FILTER_BOUND: f64 = 1.0;

/// The derived defaults' time scales, in closed-loop time constants 1/ω_c
/// (ω_c = |K₀|^{1/ρ}): the exploration time and the IV's memory.
const EXPLORATION_TIME_CONSTANTS: f64 = 70.0;
const FORGETTING_TIME_CONSTANTS: f64 = 270.0;

/// The derived α drift per (β̂·a)²·ω_c (`Settings::alpha_drift`): α's
/// random walk moves it by √0.2 ≈ 0.45 of the input's authority β̂·a
/// (RMS) per closed-loop time constant. Measured on the family (0.25
/// before; docs/decisions.md, "The derived α drift's factor").
const ALPHA_DRIFT_PER_AUTHORITY: f64 = 0.2;

/// The derived α drift's floor, as the filter's bandwidth in closed-loop
/// bandwidths ω_c. The steady-state filter on the chain (q, σ², period T,
/// ω·T ≪ 1) has its poles on a Butterworth circle of radius
/// ω_f = (q/(σ²·T))^{1/(2ρ+2)}; r = σ²/(q·T^{2ρ+1}) = (ω_f·T)^{−(2ρ+2)}, so
/// ω_f ≥ 2·ω_c caps r at (2·ω_c·T)^{−(2ρ+2)}. Below it the loop's own α
/// (a function of ξ) is fed back through a filter slower than the loop,
/// which a prior centred far below β (a small derived q) and a high noise
/// bring about. ADRC's rule of thumb puts ω_o at 3–10·ω_c; 2 is the
/// lowest that serves, leaving the filters already above it alone (the
/// measurements: docs/decisions.md, "The derived α drift's floor").
const FILTER_BANDWIDTH_MIN: f64 = 2.0;

/// The memory (samples) of the innovation variance that re-measures σ² at
/// the end of the exploration time.
const NOISE_MEMORY: f64 = 100.0;

/// The corner of the low-pass (first order, in ω_c) through which the
/// innovations' low-frequency power κ̂ is measured: κ̂ = Σe_lp²/(Σe²·w/(2 −
/// w)), w = LOW_BAND·ω_c·T, so that white innovations give κ̂ = 1. Below
/// the filter's bandwidth ω_f the innovations' spectrum is about
/// σ²·((ω/ω_f)^{2ρ+2} + q_true/q): an α drift q far above what α does shows
/// as κ̂ ≪ 1 (down to the low-pass's leakage of the filter's band, about
/// 0.01), one too small for what α does as κ̂ > 1.
const LOW_BAND: f64 = 0.2;

/// The α drift follows the innovations after the exploration time, in
/// steps of [`DRIFT_STEP`] of the noise ratio r = σ²/(q·T^{2ρ+1}), one per
/// [`DRIFT_PERIOD`]: slower while κ̂ < KAPPA_SLOW (down to a filter of
/// bandwidth [`FOLLOW_BANDWIDTH_MIN`]·ω_c), faster while κ̂ > KAPPA_FAST (up to the
/// derived q), held between. The thresholds separate, on the family, the
/// plants whose band the derived filter served from those it made too
/// fast, and a filter too slow for what α does (the measurements:
/// docs/decisions.md, "Kept: the α drift follows the innovations"; 0.2
/// rather than 0.1 since the IV pauses while the filter is slower).
const KAPPA_SLOW: f64 = 0.2;
const KAPPA_FAST: f64 = 0.5;

/// The step of the noise ratio (×4: the filter's bandwidth by 4^{1/(2ρ+2)},
/// 1.26 at ρ = 2): small enough that the loop's own transient after a step
/// does not read as a model error (one step to the floor did: the
/// innovations of the state the fast filter had agitated; docs/decisions.md).
/// Two at once (×16) while κ̂ < KAPPA_SLOW/DRIFT_STEP: κ̂ ≈ q_true/q, so
/// the double step keeps the single step's margin over what α does, and a
/// derived filter far faster than α needs reaches its floor in half the
/// periods (the measurements: docs/decisions.md, "Two steps at once while
/// κ̂ is far below").
const DRIFT_STEP: f64 = 4.0;

/// The slowest filter the steps go to, as its bandwidth in ω_c: 0.35·ω_c,
/// below the derived α drift's floor [`FILTER_BANDWIDTH_MIN`]. That floor
/// keeps a filter started on a guess (the prior, the window's β̂) from
/// feeding the loop's own α back slower than the loop; the steps go below
/// it only on the innovations' evidence, with β̂ accepted, and come back
/// up when κ̂ shows a lag. A disturbance that appears after the steps
/// down shows late in the low-passed innovations, the lower the floor the
/// later: with the IV paused while the filter is slower it costs the band,
/// not β̂, and the loads measured at 0.35·ω_c (sinusoids at 3, 15 and
/// 50 rad/s, 3× the input's authority) stay within the best ADRC's at
/// σ ≤ 1e-3; 0.25·ω_c bought the family little more and took them
/// towards it (docs/decisions.md, "Kept: the α drift follows the
/// innovations").
const FOLLOW_BANDWIDTH_MIN: f64 = 0.35;

/// (FILTER_BANDWIDTH_MIN/FOLLOW_BANDWIDTH_MIN)^{2N}: the steps' largest
/// noise ratio per the derived floor's (N = ρ + 1 states).
const fn follow_floor_ratio(n: usize) -> f64 {
    let base = FILTER_BANDWIDTH_MIN / FOLLOW_BANDWIDTH_MIN;
    let mut x = 1.0;
    let mut i = 0;
    while i < 2 * n {
        x *= base;
        i += 1;
    }
    x
}

/// The samples between steps, in low-pass time constants 1/w (20/ω_c):
/// about four independent values of e_lp per κ̂, short enough that the
/// slowest plants' filters settle within a study's run (docs/decisions.md).
const DRIFT_PERIOD: f64 = 4.0;

/// The weight of the newest correction in the drift of α̂ that a missed
/// sample extrapolates (an exponential mean over about 1/`DRIFT_WEIGHT` = 4
/// samples of L_ρ·e): long enough to average the noise out of the drift,
/// short enough to follow α along the orbit (the weights tried:
/// docs/decisions.md).
const DRIFT_WEIGHT: f64 = 0.25;

/// The prediction's variance, relative to its settled value, above which
/// the IV pauses: about three missed samples in a row near σ = 0.
const OUTAGE_VARIANCE: f64 = 100.0;

/// The IV recursion's samples before its β̂ may be accepted (and before
/// the law and the filter follow its interval), for N = ρ + 1 filter
/// states: 20 up to ρ = 2, 50 from ρ = 3. On the short chains the IV's β̂
/// is close to β within a few samples, and the sooner the law leaves a prior's upper end the less
/// an open-loop-unstable plant grows on it; from ρ = 3 the early estimate
/// is confidently wrong for a while (α answers the dither through the
/// longer chain), and 50 keeps it from the loop. The measurements:
/// docs/decisions.md, "The IV's gate at fewer samples". A compile-time
/// constant per shape: no storage, no cost per sample.
const fn min_iv_samples(n: usize) -> u16 {
    if n <= 3 {
        20
    } else {
        50
    }
}

/// The law's descent while β̂ is not accepted (ρ ≤ 2), per closed-loop
/// time constant 1/ω_c: e^{−START_DESCENT}, so that from a prior's 10× the
/// law's β reaches β within ln 10/2 ≈ 1.15 time constants if β̂'s wider
/// bound lets it. An open-loop-unstable plant grows on the start's β_max
/// (it cancels a tenth of α) at its own rate, which a closed loop designed
/// for it exceeds, so the descent is set in the loop's time constants
/// rather than in samples as SLEW is (docs/decisions.md, "The law's descent
/// before acceptance").
const START_DESCENT: f64 = 2.0;

/// The factor by which the law's β may come down per sample while β̂ is
/// not accepted, before the common slew's (1 − SLEW): for ρ ≤ 2
/// e^{−START_DESCENT·ω_c·T}, within [1/2, 1 − SLEW], divided by
/// (1 − SLEW), so that with the slew the law falls by e^{−START_DESCENT·ω_c·T}
/// per sample; 1 (the slew alone) from ρ = 3, where an early, confidently
/// wrong β̂ reaching the loop sooner costs more than it saves (as for
/// [`min_iv_samples`]).
fn descent_factor(n: usize, omega_c_t: f64) -> f64 {
    if n <= 3 {
        libm::exp(-START_DESCENT * omega_c_t).clamp(0.5, 1.0 - SLEW) / (1.0 - SLEW)
    } else {
        1.0
    }
}

/// The sample count after which 1/(s + 2) ≤ `one_minus_lambda` in F for
/// every s (`Observer::seen`, 0..=65,535): s* − 1 for the first such s*,
/// 0 when s* = 0 (seen = 0 then takes the exact path, which gives the same
/// weight), 65,535 when there is none (the exact path always). 1/(s + 2)
/// rounded is non-increasing in s (s + 2 ≤ 65,537 is exact in f32 and
/// f64), so a bisection (17 steps, once, at construction) finds s*.
fn full_memory_after<F: Real>(one_minus_lambda: F) -> u16 {
    // reached(s): the weight is 1 − λ (a weight above it is the division's).
    let reached = |s: u32| noise_mean_weight(s, one_minus_lambda) == one_minus_lambda;
    // The first s in 0..65,536 with reached(s), or 65,536: invariant
    // !reached(lo − 1) (or lo = 0), reached(hi) (or hi = 65,536).
    let (mut lo, mut hi) = (0u32, 65_536u32);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if reached(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    u16::try_from(lo.saturating_sub(1)).unwrap_or(u16::MAX)
}

/// σₑ²'s weight after `seen` samples, max(1/(seen + 2), 1 − λ): the mean
/// over the samples seen (the start's value counting as one) until the
/// IV's memory 1/(1 − λ) is full, then its exponential weight.
#[inline(always)]
fn noise_mean_weight<F: Real>(seen: u32, one_minus_lambda: F) -> F {
    let we = F::one() / F::from_u32(seen + 2);
    if we > one_minus_lambda {
        we
    } else {
        one_minus_lambda
    }
}

/// The robust mode's running estimator and law.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Observer<F, const N: usize> {
    /// ẑ⁻(k): the predicted scaled state for the coming sample.
    pub(crate) z: [F; N],
    /// Kalman gain L for the coming sample (scaled coordinates).
    pub(crate) gain: [F; N],
    /// P⁻ (units of q·T^{2ρ+1}), until frozen.
    pub(crate) p: [[F; N]; N],
    /// r = σ̂²/(q·T^{2ρ+1}), and the unit q·T^{2ρ+1}.
    pub(crate) r: F,
    pub(crate) unit: F,
    pub(crate) steps: u16,
    pub(crate) frozen: bool,
    /// β̂'s standard error below [`PRECISE_SE`] of β̂ at the last α-drift
    /// period's end (false before the α drift follows the innovations):
    /// the law's β then follows β̂.
    pub(crate) precise: bool,
    /// ζ̂ = T^ρ·β̂: the IV estimate; ζ_f: the value the filter predicts with.
    pub(crate) zeta: F,
    pub(crate) zeta_f: F,
    /// The IV recursion's P ≈ (Σ λ^{k−j}·ζ(j)ψ(j))⁻¹ and M = Σ λ^{k−j}·ζ(j)²
    /// (ζ the instrument): the estimate's variance is σₑ²·P²·M.
    pub(crate) piv: F,
    pub(crate) m: F,
    /// The sensitivities, row i = (∂ẑ⁻_i/∂ζ, the instrument's: the same
    /// recursion on the dither's noise-free response), side by side so
    /// that one pass over Φ steps both.
    pub(crate) s: [[F; 2]; N],
    /// Φ's first column: Φ = Ã·(I − L·e₀ᵀ) differs from Ã only there
    /// (Φ_i0 = Ã_i0 − (Ã·L)_i); set with the gain.
    pub(crate) phi0: [F; N],
    /// The noise-free closed-loop response to the dither (scaled ξ; the
    /// last entry stays 0).
    pub(crate) zd: [F; N],
    /// Means of e²: over the samples seen up to the IV's memory, then
    /// exponential with it (in units of the settled prediction variance;
    /// [`Self::iv_step`]), and exponential with a memory of
    /// [`NOISE_MEMORY`] samples.
    pub(crate) e2: F,
    pub(crate) e2_fast: F,
    /// Closed-loop samples seen (saturating).
    pub(crate) seen: u16,
    /// The low-passed innovation e_lp (weight [`ObserverModel::lp_weight`])
    /// and the sums of e_lp² and e² over the current [`DRIFT_PERIOD`]: κ̂
    /// ([`LOW_BAND`]).
    pub(crate) lp: F,
    pub(crate) lp2_sum: F,
    pub(crate) e2_sum: F,
    /// While the α drift follows the innovations ([`KAPPA_SLOW`]), the
    /// samples left in the current period, drift_period ..= 1; 0 before.
    /// r_fast: the derived noise ratio, the fastest the steps go.
    pub(crate) period: u16,
    pub(crate) r_fast: F,
    /// [`OUTAGE_VARIANCE`] times P⁻₀₀ when the gain last settled: after an
    /// outage the prediction's variance exceeds it, and the IV pauses.
    /// −∞ while the α drift follows the innovations with a filter slower
    /// than the derived one, where the IV pauses too ([`Self::settled_p00`]).
    /// Stored multiplied: the test costs no multiply per sample.
    pub(crate) p00_outage: F,
    /// The standard error of β̂, tracked by one Newton step per sample.
    pub(crate) se: F,
    /// β in the law (signed), and its inverse.
    pub(crate) beta_law: F,
    pub(crate) inv_beta_law: F,
    /// The law on z per unit 1/β (gains and reference): u = (q_z·z + c)/β.
    pub(crate) q_z: [F; N],
    pub(crate) c: F,
    /// The dither of the coming sample, and its amplitude relative to the
    /// setting.
    pub(crate) dither: F,
    pub(crate) dither_scale: F,
    /// The dither's relative amplitude after the exploration time: set
    /// there from σ̂ and the law's β ([`NOISE_TAIL`]).
    pub(crate) tail: F,
    /// Prepared output terms: u = pre + w·(y − z₀); q_l = q_z·L (changes
    /// only with the gain or the law).
    pub(crate) pre: F,
    pub(crate) w: F,
    pub(crate) q_l: F,
    /// The drift of α̂ per sample (scaled): an exponential mean of its
    /// corrections L_ρ·e, weight [`DRIFT_WEIGHT`], a missed sample's
    /// correction counting as 0. A missed sample adds it to the
    /// prediction's α̂.
    pub(crate) drift: F,
}

/// Settings-only quantities of the observer (computed at construction).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ObserverModel<F, const N: usize> {
    /// e₀ = (1, 0, …): Ã's first column, Φ's after a prediction only.
    pub(crate) e0: [F; N],
    /// 1/T^i and T^i.
    pub(crate) inv_t_pow: [F; N],
    pub(crate) t_pow: [F; N],
    /// K̃_j = K_j·T^{ρ−j}: the gains on z (for the dither's response).
    pub(crate) k_z: [F; N],
    /// The covariance unit q·T^{2ρ+1}: given (`alpha_drift`), or per unit
    /// (β̂·a)² (derived; [`ObserverModel::unit_for`] multiplies it in),
    /// with the flag saying which.
    unit: F,
    unit_per_authority: bool,
    /// Floor of σ² (y_resolution²/12).
    pub(crate) sigma2_floor: F,
    /// The largest noise ratio r with the derived α drift: the filter no
    /// slower than [`FILTER_BANDWIDTH_MIN`]·ω_c (+∞ with `alpha_drift`
    /// given: the setting is used as given).
    r_max: F,
    /// 1 − λ, λ the IV's forgetting factor at the full dither.
    pub(crate) one_minus_lambda: F,
    /// The sample count after which σₑ²'s weight max(1/(seen + 2), 1 − λ)
    /// is 1 − λ: the steady state (`seen` above it) skips the division
    /// ([`full_memory_after`]).
    pub(crate) full_memory_after: u16,
    /// sign·(1 − SLEW) and sign·(1 + SLEW): the law's β may move by SLEW
    /// relative per sample.
    pub(crate) slew_down: F,
    pub(crate) slew_up: F,
    /// sign/T^ρ: β times the declared sign per ζ (its inverse, ζ per β
    /// times the sign, is taken by a division off the steady state's path).
    pub(crate) sign_inv_t_rho: F,
    /// [`descent_factor`]: the law's β may come down by this factor per
    /// sample, before the slew's, while β̂ is not accepted.
    pub(crate) descent: F,
    /// 1/T^{2ρ}: the variance of β per variance of ζ.
    pub(crate) inv_t_rho2: F,
    /// √ε: the relative change of the gain at which it counts as settled.
    pub(crate) gain_tolerance: F,
    /// ε·λ: the IV step's smallest usable denominator.
    pub(crate) den_floor: F,
    /// The relative standard error of β̂ below which the dither shrinks.
    pub(crate) beta_accuracy: F,
    /// |K₀|/a, a the dither's full amplitude (0 without a dither): the
    /// tail's relative amplitude per σ̂/|β_law| ([`NOISE_TAIL`]).
    pub(crate) tail_per_noise: F,
    /// Closed-loop samples of full dither (the exploration time / T), at
    /// most 65,534: one under the saturating sample count `seen`, which
    /// passes through every value below its ceiling once, so the end of
    /// the exploration time happens once.
    pub(crate) exploration_samples: u16,
    /// The low-pass's weight LOW_BAND·ω_c·T ([`LOW_BAND`]) and
    /// KAPPA_SLOW·w/(2 − w): κ̂ is below [`KAPPA_SLOW`] when
    /// kappa_slow·Σe² > Σe_lp².
    pub(crate) lp_weight: F,
    pub(crate) kappa_slow: F,
    /// KAPPA_FAST·w/(2 − w), and the samples per step ([`DRIFT_PERIOD`]).
    pub(crate) kappa_fast: F,
    pub(crate) drift_period: u16,
    /// The prior on |β| and the declared sign (+1/−1).
    pub(crate) beta_min: F,
    pub(crate) beta_max: F,
    /// √(β_min·β_max), the prior's logarithmic centre: the upper bound of
    /// the filter's start after a refused window (`Controller::robust_start`).
    pub(crate) beta_center: F,
    pub(crate) sign: F,
}

impl<F: Real, const N: usize> ObserverModel<F, N> {
    /// Robust mode's settings checked (`alpha_drift` finite and > 0,
    /// `forgetting_time` > 2T, `dither_amplitude` finite and ≥ 0,
    /// `dither_hold` ≥ 1, `beta_accuracy` finite and > 0,
    /// `exploration_time` finite and ≥ 0; checked in either mode) and the
    /// constants derived from them and from the prior.
    pub(crate) fn from_settings(
        st: &crate::Settings<F>,
        prior: &crate::identification::Prior<F>,
    ) -> Result<Self, crate::ConfigError> {
        let positive = |x: Option<F>| x.is_none_or(|x| x.is_finite() && x > F::zero());
        let non_negative = |x: Option<F>| x.is_none_or(|x| x.is_finite() && x >= F::zero());
        let ok = positive(st.alpha_drift)
            && st
                .forgetting_time
                .is_none_or(|x| x.is_finite() && x > F::from_f64(2.0) * st.sample_period)
            && non_negative(st.dither_amplitude)
            && st.dither_hold >= 1
            && st.beta_accuracy.is_finite()
            && st.beta_accuracy > F::zero()
            && non_negative(st.exploration_time);
        if !ok {
            return Err(crate::ConfigError::Robust);
        }
        Ok(Self::new(st, prior.beta_max))
    }

    /// From the validated settings and the prior's upper bound (+∞ for
    /// none; robust mode always has one).
    fn new(st: &crate::Settings<F>, beta_max: F) -> Self {
        let t = st.sample_period.to_f64();
        let rho = N - 1;
        let mut t_pow = [F::zero(); N];
        let mut inv_t_pow = [F::zero(); N];
        let mut k_z = [F::zero(); N];
        for i in 0..N {
            t_pow[i] = F::from_f64(libm::pow(t, i as f64));
            inv_t_pow[i] = F::from_f64(libm::pow(t, -(i as f64)));
            if i < rho {
                let k = st.gains.get(i).map_or(0.0, |x| Real::to_f64(*x));
                k_z[i] = F::from_f64(k * libm::pow(t, (rho - i) as f64));
            }
        }
        // ω_c = |K₀|^{1/ρ} (rad/s), the closed loop's bandwidth: the unit
        // of the derived time scales.
        let k0 = st
            .gains
            .first()
            .map_or(1.0, |x| libm::fabs(Real::to_f64(*x)));
        let omega_c = libm::pow(k0, 1.0 / rho as f64);
        let seconds = |x: Option<F>, constants: f64| x.map_or(constants / omega_c, |x| x.to_f64());
        let lambda = 1.0 - t / seconds(st.forgetting_time, FORGETTING_TIME_CONSTANTS);
        let y_res = st.y_resolution.to_f64();
        let explore = libm::round(seconds(st.exploration_time, EXPLORATION_TIME_CONSTANTS) / t);
        let t_2rho1 = libm::pow(t, (2 * rho + 1) as f64);
        let lp_weight = (LOW_BAND * omega_c * t).min(1.0);
        let (unit, unit_per_authority) = match st.alpha_drift {
            Some(q) => (q.to_f64() * t_2rho1, false),
            None => (ALPHA_DRIFT_PER_AUTHORITY * omega_c * t_2rho1, true),
        };
        let sign = if st.beta_sign == Some(crate::Sign::Negative) {
            -F::one()
        } else {
            F::one()
        };
        let mut e0 = [F::zero(); N];
        if let Some(first) = e0.first_mut() {
            *first = F::one();
        }
        Self {
            e0,
            inv_t_pow,
            t_pow,
            k_z,
            unit: F::from_f64(unit),
            unit_per_authority,
            sigma2_floor: F::from_f64(y_res * y_res / 12.0),
            r_max: if unit_per_authority {
                F::from_f64(libm::pow(
                    FILTER_BANDWIDTH_MIN * omega_c * t,
                    -((2 * rho + 2) as f64),
                ))
            } else {
                F::infinity()
            },
            one_minus_lambda: F::from_f64(1.0 - lambda),
            full_memory_after: full_memory_after(F::from_f64(1.0 - lambda)),
            den_floor: F::epsilon() * F::from_f64(lambda),
            gain_tolerance: F::epsilon().root(),
            inv_t_rho2: F::from_f64(libm::pow(t, -2.0 * rho as f64)),
            sign_inv_t_rho: inv_t_pow[N - 1] * sign,
            slew_down: (F::one() - F::from_f64(SLEW)) * sign,
            descent: F::from_f64(descent_factor(N, omega_c * t)),
            slew_up: (F::one() + F::from_f64(SLEW)) * sign,
            beta_accuracy: st.beta_accuracy,
            tail_per_noise: {
                let a = st.dither_level().to_f64();
                F::from_f64(if a > 0.0 { k0 / a } else { 0.0 })
            },
            exploration_samples: explore.clamp(0.0, 65_534.0) as u16,
            lp_weight: F::from_f64(lp_weight),
            kappa_slow: F::from_f64(KAPPA_SLOW * lp_weight / (2.0 - lp_weight)),
            kappa_fast: F::from_f64(KAPPA_FAST * lp_weight / (2.0 - lp_weight)),
            drift_period: libm::round(DRIFT_PERIOD / lp_weight).clamp(1.0, 65_535.0) as u16,
            beta_min: st.beta_min,
            beta_max,
            beta_center: F::from_f64(libm::sqrt(st.beta_min.to_f64() * beta_max.to_f64())),
            sign,
        }
    }

    /// C(2ρ+2, ρ+1) = C(2N, N): the certificate's residual variance per σ²
    /// (the variance of the (ρ+1)-th difference of white noise). A constant
    /// of the shape, not stored.
    #[inline(always)]
    pub(crate) fn residual_per_sigma2(&self) -> F {
        const fn central_binomial(n: usize) -> u32 {
            let mut c: u64 = 1;
            let mut j = 0;
            while j < n {
                c = c * (2 * n - j) as u64 / (j + 1) as u64;
                j += 1;
            }
            c as u32
        }
        F::from_u32(const { central_binomial(N) })
    }

    /// The noise ratio r capped at [`Self::r_max`]: the filter no slower
    /// than [`FILTER_BANDWIDTH_MIN`]·ω_c with the derived α drift.
    #[inline(always)]
    pub(crate) fn cap_noise_ratio(&self, r: F) -> F {
        if r < self.r_max {
            r
        } else {
            self.r_max
        }
    }

    /// The covariance unit q·T^{2ρ+1} for the input's authority |β|·a
    /// (`authority`): with the derived α drift, q is measured against it.
    #[inline(always)]
    pub(crate) fn unit_for(&self, authority: F) -> F {
        if self.unit_per_authority {
            self.unit * (authority * authority)
        } else {
            self.unit
        }
    }

    /// T^ρ (ζ = T^ρ·β): the last entry of D.
    #[inline(always)]
    pub(crate) fn t_rho(&self) -> F {
        self.t_pow[N - 1]
    }

    /// 1/T^ρ.
    #[inline(always)]
    pub(crate) fn inv_t_rho(&self) -> F {
        self.inv_t_pow[N - 1]
    }

    /// |β| clamped into the prior, with the declared sign.
    #[inline(always)]
    pub(crate) fn clamp_beta(&self, magnitude: F) -> F {
        let m = if magnitude > self.beta_max {
            self.beta_max
        } else if magnitude > self.beta_min {
            magnitude
        } else {
            self.beta_min
        };
        m * self.sign
    }
}

/// Ã[i][j] = 1/(j−i)! (j ≥ i).
#[inline(always)]
fn a_tilde<F: Real>(i: usize, j: usize) -> F {
    if j >= i {
        F::inv_factorial(j - i)
    } else {
        F::zero()
    }
}

/// g[i] = 1/(ρ−i)! for i < ρ, 0 for i = ρ.
#[inline(always)]
fn g<F: Real>(rho: usize, i: usize) -> F {
    if i < rho {
        F::inv_factorial(rho - i)
    } else {
        F::zero()
    }
}

/// Q̃[i][j] = 1/((2ρ+1−i−j)·(ρ−i)!·(ρ−j)!).
#[inline(always)]
fn q_tilde<F: Real>(rho: usize, i: usize, j: usize) -> F {
    F::inv_factorial(rho - i) * F::inv_factorial(rho - j)
        / F::from_u32((2 * rho + 1 - i - j) as u32)
}

/// z ← Ã·z + g·v (the scaled chain's step with input v = ζ·u).
#[inline(always)]
fn chain_step<F: Real, const N: usize>(z: &[F; N], v: F) -> [F; N] {
    let mut next = [F::zero(); N];
    for (i, n) in next.iter_mut().enumerate() {
        // The last row has g = 0: its term is left out (−0 + x folds to x;
        // 0·v would not fold).
        let mut acc = if i + 1 < N {
            g::<F>(N - 1, i) * v
        } else {
            -F::zero()
        };
        for (k, zk) in z.iter().enumerate().skip(i) {
            acc = acc + a_tilde::<F>(i, k) * *zk;
        }
        *n = acc;
    }
    next
}

/// s ← Φ·s + g·v for the two sensitivity columns, Φ = Ã with its first
/// column replaced by `col0`. The columns are written out (each Φ entry
/// used twice): an iterator over the pair made the Cortex-M4F's running
/// step about 100 thumb instructions longer (scripts/target.sh).
#[inline(always)]
fn sensitivity_step<F: Real, const N: usize>(
    s: &[[F; 2]; N],
    col0: &[F; N],
    v: [F; 2],
) -> [[F; 2]; N] {
    let mut next = [[F::zero(); 2]; N];
    for i in 0..N {
        // The last row has g = 0: −0 + x folds to x (0·v would not).
        let (mut a, mut b) = if i + 1 < N {
            let gi = g::<F>(N - 1, i);
            (gi * v[0], gi * v[1])
        } else {
            (-F::zero(), -F::zero())
        };
        a = a + col0[i] * s[0][0];
        b = b + col0[i] * s[0][1];
        for k in i.max(1)..N {
            let aik = a_tilde::<F>(i, k);
            a = a + aik * s[k][0];
            b = b + aik * s[k][1];
        }
        next[i] = [a, b];
    }
    next
}

/// Where the filter starts: β̂ and its variance (from the window's
/// certificate), the window's residual variance, and the covariance unit.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Start<F> {
    pub(crate) beta: F,
    pub(crate) beta_variance: F,
    pub(crate) residual_variance: F,
    /// The covariance unit q·T^{2ρ+1} ([`ObserverModel::unit_for`] the
    /// input's authority |β|·a, a the excitation's level: β the window's
    /// β̂, or the prior's logarithmic centre after a refused window; after
    /// an anomaly, the unit in force).
    pub(crate) unit: F,
}

impl<F: Real, const N: usize> Observer<F, N> {
    /// An observer with every value zero (not yet started; see
    /// [`Self::init`]): a constant of all zero bits, stored by
    /// `Stage::enter_observing` (which says why it is a constant).
    pub(crate) const EMPTY: Self = {
        let z = F::ZERO;
        Self {
            z: [z; N],
            gain: [z; N],
            p: [[z; N]; N],
            r: z,
            unit: z,
            steps: 0,
            frozen: false,
            precise: false,
            zeta: z,
            zeta_f: z,
            piv: z,
            m: z,
            s: [[z; 2]; N],
            phi0: [z; N],
            zd: [z; N],
            e2: z,
            e2_fast: z,
            seen: 0,
            lp: z,
            lp2_sum: z,
            e2_sum: z,
            period: 0,
            r_fast: z,
            p00_outage: z,
            se: z,
            beta_law: z,
            inv_beta_law: z,
            q_z: [z; N],
            c: z,
            dither: z,
            dither_scale: z,
            tail: z,
            pre: z,
            w: z,
            q_l: z,
            drift: z,
        }
    };

    /// Starts the observer, in place, at the hand-over sample k: the
    /// estimate of the paper's backward-observability reconstruction on the
    /// window (when it holds m valid outputs) with its covariance
    /// r·P̃P̃ᵀ + Q̃, or (y(k), 0, …) with a large covariance; then predicted to
    /// k + 1. A non-finite residual variance counts as r = 1. Cost O(N²·M),
    /// once; in place, so that no second observer is built on the stack.
    #[inline(always)]
    pub(crate) fn init<const RHO: usize, const M: usize>(
        &mut self,
        om: &ObserverModel<F, N>,
        model: &Model<F, RHO, N, M>,
        w: &Window<F, M>,
        start: Start<F>,
        law: (&[F; N], F),
    ) {
        let sigma2 = start.residual_variance / om.residual_per_sigma2();
        let sigma2 = if sigma2 > om.sigma2_floor {
            sigma2
        } else {
            om.sigma2_floor
        };
        let unit = start.unit;
        let r = sigma2 / unit;
        let r = if r.is_finite() { r } else { F::one() };
        let r = om.cap_noise_ratio(r);
        let z = F::zero();
        // Every field is (re)set below; no second observer on the stack.
        self.r = r;
        self.unit = unit;
        self.steps = 0;
        self.frozen = false;
        self.precise = false;
        self.m = z;
        self.s = [[z; 2]; N];
        self.zd = [z; N];
        self.seen = 0;
        self.lp = z;
        self.lp2_sum = z;
        self.e2_sum = z;
        self.period = 0;
        self.p00_outage = F::infinity();
        self.dither = z;
        self.dither_scale = F::one();
        self.tail = F::from_f64(TAIL);
        self.gain = [z; N];
        self.z = [z; N];
        self.p = [[z; N]; N];
        let beta = start.beta;
        if usize::from(w.valid_run) >= M {
            // x̄̂ = P·Y(k) + β̂·PM·U(k−1), scaled by D; P̃ = D·P, and the
            // covariance r·P̃P̃ᵀ + Q̃, one entry at a time.
            for i in 0..N {
                let mut acc = model.p0[i] * w.y[0];
                for t in 1..M {
                    acc =
                        acc + model.p_next[i][t - 1] * w.y[t] + beta * model.pm[i][t - 1] * w.u[t];
                }
                self.z[i] = acc * om.t_pow[i];
            }
            for i in 0..N {
                for j in 0..N {
                    let mut acc = model.p0[i] * model.p0[j];
                    for t in 1..M {
                        acc = acc + model.p_next[i][t - 1] * model.p_next[j][t - 1];
                    }
                    self.p[i][j] = acc * om.t_pow[i] * om.t_pow[j] * r + q_tilde(N - 1, i, j);
                }
            }
        } else {
            self.z[0] = w.y[0];
            let big = F::from_f64(1e6) * (r + F::one());
            for (i, row) in self.p.iter_mut().enumerate() {
                row[i] = big;
            }
        }
        let se = start.beta_variance.root();
        self.se = se;
        let beta_law = om.clamp_beta(beta * om.sign + F::from_f64(START_UCB) * se);
        self.beta_law = beta_law;
        self.inv_beta_law = F::one() / beta_law;
        // The IV's P is a variance per unit innovation variance.
        let e2 = r * unit;
        let e2 = if e2 > z {
            e2
        } else {
            F::epsilon() * F::epsilon()
        };
        self.e2 = e2;
        self.e2_fast = e2;
        let wide = om.beta_max * om.t_rho();
        let bv = start.beta_variance * om.t_rho() * om.t_rho();
        self.piv = if bv.is_finite() && bv < wide * wide {
            bv
        } else {
            wide * wide
        } / e2;
        self.zeta = beta * om.t_rho();
        self.zeta_f = self.zeta;
        self.set_law(om, law.0, law.1);
        self.riccati_predict();
        self.z = chain_step(&self.z, self.zeta_f * w.u[0]);
        self.update_gain();
        self.prepare();
    }

    /// The IV estimate β̂ = ζ̂/T^ρ.
    pub(crate) fn beta_estimate(&self, om: &ObserverModel<F, N>) -> F {
        self.zeta / om.t_rho()
    }

    /// Installs the law u = (q·x̄̂ + c)/β (q over the unscaled extended
    /// state per unit 1/β: the gains and −1 for α).
    pub(crate) fn set_law(&mut self, om: &ObserverModel<F, N>, q: &[F; N], c: F) {
        let mut q_l = F::zero();
        for i in 0..N {
            self.q_z[i] = q[i] * om.inv_t_pow[i];
            q_l = q_l + self.q_z[i] * self.gain[i];
        }
        self.q_l = q_l;
        self.c = c;
    }

    /// The law's value for y(k): one subtraction, one multiply-add.
    #[inline(always)]
    pub(crate) fn law_value(&self, y: F) -> F {
        self.pre + self.w * (y - self.z[0])
    }

    /// The law on the prediction alone (a missed or rejected sample), with
    /// α̂ extrapolated by its drift (as [`Self::update`] then predicts).
    #[inline(always)]
    pub(crate) fn law_predicted(&self) -> F {
        self.pre + self.q_z[N - 1] * self.drift * self.inv_beta_law
    }

    /// The update of sample k with y(k) (`None`: prediction only) and the
    /// applied u(k), whose dither part was `d`; `d_next` is the dither of
    /// the coming sample. Returns ẑ(k) after the correction (scaled; see
    /// [`Self::estimate`]). Fixed cost.
    #[inline(always)]
    pub(crate) fn update(
        &mut self,
        om: &ObserverModel<F, N>,
        y: Option<F>,
        u: F,
        d: F,
        d_next: F,
    ) -> [F; N] {
        let corrected = y.is_some();
        // ẑ(k) after the correction, kept in a local until the prediction.
        let mut z_post = self.z;
        if let Some(y) = y {
            let e = y - z_post[0];
            self.iv_step(om, e);
            for (zi, li) in z_post.iter_mut().zip(self.gain.iter()) {
                *zi = *zi + *li * e;
            }
            let w = F::from_f64(DRIFT_WEIGHT);
            self.drift = self.drift + w * (self.gain[N - 1] * e - self.drift);
            if !self.frozen {
                let p0 = self.p[0];
                for i in 0..N {
                    for j in 0..N {
                        self.p[i][j] = self.p[i][j] - self.gain[i] * p0[j];
                    }
                }
            }
        } else {
            // A missed or rejected sample. The random walk predicts α̂
            // constant, but α moves along the orbit: α̂ is extrapolated by
            // its drift (docs/decisions.md has the alternatives measured).
            // The missing correction enters
            // the drift's mean as 0, so that an outage extrapolates by at
            // most drift/DRIFT_WEIGHT in all (a linear extrapolation
            // grows without bound over an outage).
            z_post[N - 1] = z_post[N - 1] + self.drift;
            self.drift = self.drift * F::from_f64(1.0 - DRIFT_WEIGHT);
            // The steady-state gain is the one for a one-step prediction,
            // too large after a longer one (near σ = 0 it is nearly
            // dead-beat). The covariance grows by this prediction step, and
            // the recursion runs until the gain has settled again.
            self.frozen = false;
            self.steps = 0;
        }
        self.accept(om);
        self.sensitivities(om, u, d, corrected);
        self.z = chain_step(&z_post, self.zeta_f * u);
        if corrected && self.seen == om.exploration_samples {
            self.end_exploration(om);
        }
        if !self.frozen {
            self.riccati_predict();
            let old = self.gain;
            self.update_gain();
            self.steps = self.steps.saturating_add(1);
            let tol = om.gain_tolerance;
            let settled = old
                .iter()
                .zip(self.gain.iter())
                .all(|(a, b)| (*a - *b).fabs() <= tol * b.fabs());
            if settled || self.steps >= MAX_RICCATI_STEPS {
                self.frozen = true;
                self.p00_outage = self.settled_p00();
            }
        }
        self.dither = d_next;
        self.prepare();
        z_post
    }

    /// The end of the exploration time (once per start): σ² measured from
    /// the innovations (Mehra), now that β̂ is in force, and the recursion
    /// converging again to the new ratio; the dither's tail sized by σ̂
    /// ([`NOISE_TAIL`]). A non-finite measurement keeps both as they were.
    #[inline(always)]
    fn end_exploration(&mut self, om: &ObserverModel<F, N>) {
        let r = self.e2_fast / self.unit - self.p[0][0];
        let floor = om.sigma2_floor / self.unit;
        if r.is_finite() {
            let r = if r > floor { r } else { floor };
            self.tail = Self::noise_tail(om, r * self.unit, self.beta_law);
            let r = om.cap_noise_ratio(r);
            self.r = r;
            self.frozen = false;
            self.steps = 0;
            // From here the α drift follows the innovations (the derived
            // α drift only; a given one is used as given), from the
            // derived filter, once β̂ is accepted.
            if om.unit_per_authority && self.accepted(om) {
                self.r_fast = r;
                self.lp = F::zero();
                self.lp2_sum = F::zero();
                self.e2_sum = F::zero();
                self.period = om.drift_period;
            }
        }
        // Once: the count moves past the exploration time even where the
        // IV does not count this sample (paused after an outage, or held).
        self.seen = self.seen.saturating_add(1);
    }

    /// The dither's tail after the exploration time for the noise σ̂² and
    /// the law's β: d/a = NOISE_TAIL·σ̂·|K₀|/(|β_law|·a), at most 1. Runs
    /// once per start and per step: the shared out-of-line root.
    #[inline(always)]
    fn noise_tail(om: &ObserverModel<F, N>, sigma2: F, beta_law: F) -> F {
        let tail = F::from_f64(NOISE_TAIL) * crate::real::root_cold(sigma2) * om.tail_per_noise
            / beta_law.fabs();
        if tail < F::one() {
            tail
        } else {
            F::one()
        }
    }

    /// κ̂ over one [`DRIFT_PERIOD`] while the α drift follows the
    /// innovations; at the period's end a step ([`Self::drift_step`]).
    /// Fixed cost: a low-pass, two sums, a count.
    #[inline(always)]
    fn drift_follow(&mut self, om: &ObserverModel<F, N>, e: F) {
        self.lp = self.lp + om.lp_weight * (e - self.lp);
        self.lp2_sum = self.lp2_sum + self.lp * self.lp;
        self.e2_sum = self.e2_sum + e * e;
        if self.period > 1 {
            self.period -= 1;
        } else {
            // One call site (drift_step is inlined): the direction first.
            let slower = self.lp2_sum < om.kappa_slow * self.e2_sum;
            let faster = self.lp2_sum > om.kappa_fast * self.e2_sum;
            self.drift_step(om, slower, faster);
        }
    }

    /// One step of the noise ratio, slower (×[`DRIFT_STEP`], at most
    /// [`FOLLOW_BANDWIDTH_MIN`]'s) or faster (÷, at least the derived r_fast). σ̂² =
    /// r·unit is kept (q·T^{2ρ+1} = unit moves the other way), and so is
    /// the covariance's physical value (P rescaled): the gain is
    /// continuous and the recursion settles on the new filter. Resets the
    /// period's sums; neither direction: only that.
    #[inline(always)]
    fn drift_step(&mut self, om: &ObserverModel<F, N>, slower: bool, faster: bool) {
        let step = F::from_f64(DRIFT_STEP);
        let r = if slower {
            // r at most r_max·(FILTER_BANDWIDTH_MIN/FOLLOW_BANDWIDTH_MIN)^{2ρ+2}
            // (r = (ω_f·T)^{−(2ρ+2)}): the filter no slower than
            // FOLLOW_BANDWIDTH_MIN·ω_c.
            let most = om.r_max * F::from_f64(const { follow_floor_ratio(N) });
            // Two steps at once while κ̂ < KAPPA_SLOW/DRIFT_STEP: the
            // innovations show α moving less than q/DRIFT_STEP² assumes,
            // with the single step's margin (κ̂ ≈ q_true/q).
            let far = self.lp2_sum < om.kappa_slow * F::from_f64(1.0 / DRIFT_STEP) * self.e2_sum;
            let r = if far {
                self.r * (step * step)
            } else {
                self.r * step
            };
            if r < most {
                r
            } else {
                most
            }
        } else if faster {
            let r = self.r / step;
            if r > self.r_fast {
                r
            } else {
                self.r_fast
            }
        } else {
            self.r
        };
        let c = r / self.r;
        // A ratio at 0 (σ̂² at its floor of 0) has no step: c = 0/0 fails
        // the comparisons, as a non-finite one does.
        if c > F::zero() && c <= F::max_value() && c != F::one() {
            // The IV pauses while the filter is slower than the derived
            // one (P⁻₀₀ settled at −∞, below), and the dither that serves it
            // is off there, back at the noise's tail with the derived filter.
            let below_derived = r > self.r_fast;
            self.tail = if below_derived {
                F::zero()
            } else {
                Self::noise_tail(om, self.r * self.unit, self.beta_law)
            };
            for row in self.p.iter_mut() {
                for x in row.iter_mut() {
                    *x = *x * c;
                }
            }
            self.unit = self.unit / c;
            self.r = r;
            if below_derived {
                self.p00_outage = F::neg_infinity();
            }
            self.frozen = false;
            self.steps = 0;
        }
        self.lp2_sum = F::zero();
        self.e2_sum = F::zero();
        self.period = om.drift_period;
        // Once per period: is β̂ precise enough for the law to drop its
        // margin ([`PRECISE_SE`])? SE < c·|β̂| (a NaN fails).
        self.precise = self.se < F::from_f64(PRECISE_SE) * (self.zeta * om.sign_inv_t_rho);
    }

    /// [`Self::p00_outage`] when the gain settles: OUTAGE_VARIANCE·P⁻₀₀, or −∞ while the α
    /// drift follows the innovations with a filter slower than the derived
    /// one (r > r_fast), so that the outage test pauses the IV there at no
    /// cost per sample. A step slower sets −∞ at once; after a step back to
    /// the derived filter the IV resumes when its gain has settled.
    #[inline(always)]
    fn settled_p00(&self) -> F {
        if self.period != 0 && self.r > self.r_fast {
            F::neg_infinity()
        } else {
            F::from_f64(OUTAGE_VARIANCE) * self.p[0][0]
        }
    }

    /// σₑ²·(P²·M + P·(1 − λ)): the IV estimate's variance (of ζ̂), plus the
    /// prior's share (which dominates before the instruments carry
    /// information).
    #[inline(always)]
    fn iv_variance(&self, om: &ObserverModel<F, N>) -> F {
        self.e2 * (self.piv * self.piv * self.m + self.piv.fabs() * om.one_minus_lambda)
    }

    /// β̂ accepted by the gate now ([`Self::certain`] on the current
    /// variance).
    fn accepted(&self, om: &ObserverModel<F, N>) -> bool {
        let beta = self.zeta * om.sign_inv_t_rho;
        self.certain(om, self.iv_variance(om), beta)
    }

    /// The gate's test on ζ̂ with variance `var`, `beta` = ζ̂·sign/T^ρ (β̂
    /// times the declared sign: |β̂| when the sign is right): ζ̂ fixes the
    /// declared sign by [`ACCEPT_STANDARD_ERRORS`] and β̂ lies in the prior
    /// (β_min > 0).
    #[inline(always)]
    fn certain(&self, om: &ObserverModel<F, N>, var: F, beta: F) -> bool {
        let zeta = self.zeta;
        let k2 = F::from_f64(ACCEPT_STANDARD_ERRORS * ACCEPT_STANDARD_ERRORS);
        zeta * zeta > k2 * var && beta >= om.beta_min && beta <= om.beta_max
    }

    /// One recursive-IV step with the prediction error `e`: regressor ψ =
    /// s₀, instrument ζ = s_d,₀, pseudo-target e + ψ·ζ_f.
    #[inline(always)]
    fn iv_step(&mut self, om: &ObserverModel<F, N>, e: F) {
        // After the exploration time the α drift follows the innovations.
        if self.period != 0 {
            self.drift_follow(om, e);
        }
        // While the filter is slower than the derived one the innovations
        // carry what it lags (α's response to the dither, a disturbance),
        // and after an outage the outage's model error, not β: the IV (and
        // its noise estimate, which the gate reads: an inflated one would
        // let β̂ go and bring the full dither back) pause. Both in one
        // test: after an outage P⁻₀₀ is above its settled value, and while
        // the filter is slower that value is −∞ (`settled_p00`); stored times
        // OUTAGE_VARIANCE.
        if self.p[0][0] > self.p00_outage {
            return;
        }
        let [psi, inst] = self.s[0];
        // Forgetting follows the information: the instrument's energy is
        // the dither's, so the IV forgets 1 − λ scaled by the dither's
        // relative power (directional forgetting for one parameter). With
        // the dither at its tail the estimate holds instead of wandering.
        let x = om.one_minus_lambda * self.dither_scale * self.dither_scale;
        let lambda = F::one() - x;
        let e_sq = e * e;
        // After a missed sample the prediction's variance P⁻₀₀ + r is above
        // its settled value until the gain has settled again: e² counts in
        // the settled units (before the first settling, as it is).
        let e_norm = if self.frozen {
            e_sq
        } else {
            let settled = self.p00_outage * F::from_f64(1.0 / OUTAGE_VARIANCE);
            let ratio = (settled + self.r) / (self.p[0][0] + self.r);
            if ratio < F::one() {
                e_sq * ratio
            } else {
                e_sq
            }
        };
        // σₑ² for the IV's variance: the mean of e² over the samples seen
        // (the start's value, the window's residual, counting as one), then
        // an exponential mean with the IV's memory 1/(1 − λ) (`seen`
        // saturates at 65,535: a longer memory averages over about that
        // many samples). The start's value alone, with the memory's weight,
        // understated the start transient's innovations by orders of
        // magnitude (docs/decisions.md, "The law on the IV's confidence
        // interval").
        let we = if self.seen > om.full_memory_after {
            om.one_minus_lambda
        } else {
            noise_mean_weight(u32::from(self.seen), om.one_minus_lambda)
        };
        self.e2 = self.e2 + we * (e_norm - self.e2);
        if self.seen <= om.exploration_samples {
            self.e2_fast = self.e2_fast + F::from_f64(1.0 / NOISE_MEMORY) * (e_sq - self.e2_fast);
        }
        self.seen = self.seen.saturating_add(1);
        self.m = lambda * self.m + inst * inst;
        let pz = self.piv * inst;
        let den = lambda + psi * pz;
        // A vanishing or non-finite denominator (no information, or an
        // overflow) skips the step; P is kept as it was.
        // (|den| ≤ MAX: finite, one comparison on the |den| at hand.)
        let den_abs = den.fabs();
        if !(den_abs > om.den_floor && den_abs <= F::max_value()) {
            return;
        }
        let inv = F::one() / den;
        let target = e + psi * self.zeta_f;
        self.zeta = self.zeta + pz * (target - psi * self.zeta) * inv;
        // (P − P·ζ·ψ·P/den)/λ = P·(den − ψ·P·ζ)/(den·λ) = P/den: the
        // scalar recursion's update, without a second division.
        self.piv = self.piv * inv;
    }

    /// The gate and the law's β, from the IV's [`min_iv_samples`]th sample
    /// on. While β̂ fixes the declared sign by [`ACCEPT_STANDARD_ERRORS`]
    /// and lies in the prior (accepted), ζ_f moves towards ζ̂ and the law's
    /// β towards the upper confidence bound β̂ + [`LAW_UCB`]·SE (towards β̂
    /// itself while β̂ is precise, [`PRECISE_SE`]: the law then cancels
    /// the filter's α̂ in full). While it
    /// does not, β̂ still bounds β: the filter's β_f moves into the interval
    /// β̂ ± [`FILTER_BOUND`]·SE (within the prior) where it lies outside,
    /// and the law's β towards the larger of that upper bound and β_f.
    /// Each move is bumpless ([`SLEW`]); the dither's amplitude follows the
    /// accepted β̂'s standard error, and is full while none is accepted.
    #[inline(always)]
    fn accept(&mut self, om: &ObserverModel<F, N>) {
        let zeta = self.zeta;
        let var = self.iv_variance(om);
        // SE² = var/T^{2ρ}; √ by one Newton step from the last value.
        let se2 = var * om.inv_t_rho2;
        let s = self.se;
        // 0 < s ≤ MAX: positive and finite, by two comparisons.
        let se = if s > F::zero() && s <= F::max_value() {
            (s + se2 / s) * F::from_f64(0.5)
        } else {
            se2.root()
        };
        self.se = se;
        if self.seen < const { min_iv_samples(N) } {
            self.dither_scale = F::one();
            return;
        }
        let beta = zeta * om.sign_inv_t_rho;
        let certain = self.certain(om, var, beta);
        let slew = F::from_f64(SLEW);
        let ucb = beta + F::from_f64(LAW_UCB) * se;
        let target = if certain {
            self.zeta_f = self.zeta_f + slew * (zeta - self.zeta_f);
            // The dither follows the standard error: se/β < accuracy ⇔
            // se < accuracy·β (no division); past the aim it dies off as
            // (se/bound)⁸, steep enough that noise-free the exploration's
            // dither leaves the band (tests/robust_dither_tail.rs), smooth
            // enough that an SE near the aim does not switch it on and off.
            let bound = om.beta_accuracy * beta;
            let scale = if se < bound {
                let x = se / bound;
                let x = x * x;
                let x = x * x;
                x * x
            } else {
                F::one()
            };
            self.dither_scale = if self.seen >= om.exploration_samples {
                scale * self.tail
            } else {
                scale
            };
            if self.precise {
                beta
            } else {
                ucb
            }
        } else {
            self.dither_scale = F::one();
            // β_f towards the interval β̂ ± FILTER_BOUND·SE: up to its
            // lower end (at most β_max), or down to its upper end while that
            // is above β_min (a NaN bound fails the comparisons and leaves
            // β_f). The law follows β_f up (below).
            let beta_f = self.zeta_f * om.sign_inv_t_rho;
            let half = F::from_f64(FILTER_BOUND) * se;
            let lcb = beta - half;
            let hcb = beta + half;
            let to = if lcb > beta_f {
                if lcb < om.beta_max {
                    lcb
                } else {
                    om.beta_max
                }
            } else if hcb < beta_f && hcb > om.beta_min {
                hcb
            } else {
                beta_f
            };
            // (Only where β_f moves: ζ per β times the sign by a division,
            // off the steady state's path.)
            if to != beta_f {
                self.zeta_f = self.zeta_f + slew * (to / om.sign_inv_t_rho - self.zeta_f);
            }
            // The law's β not below β_f: with β_law ≥ β_f the law's
            // quasi-static loop gain β/(β_law + β − β_f) is at most 1
            // whatever β is (the filter's extended state absorbs
            // (β − β_f)·u).
            let target = if ucb > beta_f { ucb } else { beta_f };
            // The law comes down from the start's β_max by
            // e^{−START_DESCENT·ω_c·T} per sample rather than SLEW (ρ ≤ 2,
            // [`descent_factor`]), but not below the wider bound
            // β̂ + START_UCB·SE nor the target: β_law is moved so that the
            // slew below takes it to max(fast, floor). A NaN bound: by SLEW.
            let slow = self.beta_law * om.slew_down;
            let fast = slow * om.descent;
            let wide = ucb + F::from_f64(START_UCB - LAW_UCB) * se;
            let floor = if !(wide <= target) { wide } else { target };
            if floor < slow {
                let down = if fast > floor { fast } else { floor };
                self.beta_law = self.beta_law * (down / slow);
            }
            target
        };
        // |β_law|·(1 ∓ SLEW), the sign folded into the factors.
        let (lo, hi) = (self.beta_law * om.slew_down, self.beta_law * om.slew_up);
        let next = if target < lo {
            lo
        } else if target > hi {
            hi
        } else {
            target
        };
        // Clamped into the prior: finite (a NaN target clamps to β_min).
        let next = om.clamp_beta(next);
        if next != self.beta_law {
            self.beta_law = next;
            self.inv_beta_law = F::one() / next;
        }
    }

    /// The sensitivities ∂ẑ⁻(k+1)/∂ζ of the prediction through the filter,
    /// and the same recursion on the dither's noise-free response (the
    /// instrument).
    #[inline(always)]
    fn sensitivities(&mut self, om: &ObserverModel<F, N>, u: F, d: F, corrected: bool) {
        let rho = N - 1;
        // The dither's noise-free closed-loop response ξ^(ρ) = K·ξ + β·d
        // (the law cancels α), and its share of u, K·ξ/β + d.
        let mut kd = -F::zero(); // −0 + x folds to x
        for j in 0..rho {
            kd = kd + om.k_z[j] * self.zd[j];
        }
        let ud = kd * self.inv_beta_law * om.inv_t_rho() + d;
        self.zd = chain_step(&self.zd, kd + self.zeta_f * d);
        // s ← Φ·s + g·(u, u_d), both columns in one pass; Φ = Ã·(I − L·e₀ᵀ)
        // after a correction, Ã after a prediction only (first column e₀).
        let col0 = if corrected { &self.phi0 } else { &om.e0 };
        self.s = sensitivity_step(&self.s, col0, [u, ud]);
    }

    /// P ← Ã·P·Ãᵀ + Q̃.
    #[inline(always)]
    fn riccati_predict(&mut self) {
        let z = F::zero();
        let mut ap = [[z; N]; N];
        for i in 0..N {
            for j in 0..N {
                let mut acc = z;
                for k in i..N {
                    acc = acc + a_tilde::<F>(i, k) * self.p[k][j];
                }
                ap[i][j] = acc;
            }
        }
        for i in 0..N {
            for j in i..N {
                let mut acc = q_tilde(N - 1, i, j);
                for k in j..N {
                    acc = acc + ap[i][k] * a_tilde::<F>(j, k);
                }
                self.p[i][j] = acc;
                self.p[j][i] = acc;
            }
        }
    }

    /// L = P⁻:,₀/(P⁻₀₀ + r), q_z·L and Φ's first column Ã_i0 − (Ã·L)_i.
    #[inline(always)]
    fn update_gain(&mut self) {
        let inv = F::one() / (self.p[0][0] + self.r);
        let mut q_l = F::zero();
        for i in 0..N {
            self.gain[i] = self.p[i][0] * inv;
            q_l = q_l + self.q_z[i] * self.gain[i];
        }
        self.q_l = q_l;
        for i in 0..N {
            let mut al = F::zero();
            for k in i..N {
                al = al + a_tilde::<F>(i, k) * self.gain[k];
            }
            self.phi0[i] = a_tilde::<F>(i, 0) - al;
        }
    }

    /// pre = (q_z·z + c)/β_law + dither, w = q_z·L/β_law.
    #[inline(always)]
    pub(crate) fn prepare(&mut self) {
        let mut pre = self.c;
        for i in 0..N {
            pre = pre + self.q_z[i] * self.z[i];
        }
        self.pre = pre * self.inv_beta_law + self.dither;
        self.w = self.q_l * self.inv_beta_law;
    }

    /// x̄̂(k) unscaled, (ξ̂₁ … ξ̂_ρ, α̂), from the corrected scaled state
    /// that [`Self::update`] returns.
    #[inline(always)]
    pub(crate) fn estimate(om: &ObserverModel<F, N>, z_post: [F; N]) -> [F; N] {
        let mut x = z_post;
        for (xi, s) in x.iter_mut().zip(om.inv_t_pow.iter()) {
            *xi = *xi * *s;
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::{full_memory_after, noise_mean_weight};

    /// The weight max(1/(s + 2), 1 − λ) as `Observer::iv_step` takes it, by
    /// the threshold, against the division at every s in 0..=65,535.
    fn check<F: crate::Real>(one_minus_lambda: F) {
        let after = full_memory_after(one_minus_lambda);
        for s in 0..=u16::MAX {
            let exact = noise_mean_weight(u32::from(s), one_minus_lambda);
            if s > after {
                assert_eq!(exact, one_minus_lambda, "s = {s}, after = {after}");
            }
        }
        // The threshold is the last s whose division exceeds 1 − λ (not a
        // later one: the steady state reaches the cheap path at once).
        if after > 0 && after < u16::MAX {
            let we = F::one() / F::from_u32(u32::from(after) + 2);
            assert!(we > one_minus_lambda, "after = {after}");
        }
    }

    #[test]
    fn full_memory_threshold_is_exact() {
        // 1 − λ = T/forgetting_time: the probe's 0.005, the defaults' range,
        // exact reciprocals (1/64, 1/100), one below 1/65,537 (never
        // reached), and near 1/2.
        for x in [
            0.005,
            1.0 / 64.0,
            0.01,
            1e-3,
            3.7e-4,
            1.0 / 65_537.5,
            1e-6,
            0.49,
            0.5,
        ] {
            check::<f64>(x);
            check::<f32>(x as f32);
        }
        assert_eq!(full_memory_after(1e-6f64), u16::MAX);
        assert_eq!(full_memory_after(0.01f64), 97);
    }
}
