//! Robust mode's closed loop: a Kalman filter on the extended chain model
//! with a noise gain set by the estimated measurement noise, a recursive
//! instrumental-variable estimator of β (and of α's local slope) that runs
//! in closed loop with a dither as the instrument, and the law on the
//! filter's estimate.
//!
//! **Model.** Locally, α(ξ, η) = c + a·ξ: c a random walk (α̇ white of
//! intensity `q`, [`crate::Settings::alpha_drift`]; it carries η's
//! influence and everything else slow), a = (a₁ … a_ρ) the slope of α in
//! ξ, β the input gain. The filter's state is x = (ξ₁, …, ξ_ρ, c); the
//! parameters θ = (a, β). y(k) = ξ₁(k) + v(k), v white of variance σ²
//! (estimated from the identification window's residual).
//!
//! **Scaling.** Everything runs on z = D·x, D = diag(1, T, …, T^ρ), time in
//! samples: the chain becomes Ã[i][j] = 1/(j−i)!, the input column
//! g = (1/ρ!, …, 1, 0), and the parameters ã_j = a_j·T^{ρ−j}, ζ = β·T^ρ.
//! The covariance is in units of q·T^{2ρ+1}, so the filter's gain depends on
//! T, σ and q only through r = σ²/(q·T^{2ρ+1}); every entry is O(1), which
//! keeps `f32` usable.
//!
//! **Prediction.** The zero-order-hold step of ż = (A₀ + e_{ρ−1}ãᵀ)z +
//! e_{ρ−1}ζu to first order in ã: z⁺ ↦ (Ã + Σ ã_j Φ_j)z + (g + Σ ã_j Γ_j)ζu
//! with the exact integrals Φ_j[i][k] = 1/(ρ−i+k−j)! (i < ρ, k ≥ j) and
//! Γ_j[i] = 1/(2ρ−i−j)! (i < ρ). The neglected O(ã²) terms shift β̂ by
//! about (a_ρT)²/6 relative (7e-5 for the paper's plant); without the ã
//! terms, β̂ would carry the paper's O(T) bias (a_ρT/3 = 1.3 % there).
//!
//! **Gain.** The Riccati recursion of the chain model (ã = 0) runs one
//! step per sample from the covariance of the hand-over estimate until the
//! gain has converged (relative change ≤ √ε, or [`MAX_RICCATI_STEPS`]);
//! then it is frozen. A missed or rejected sample is a prediction step (no
//! correction; the law runs on the prediction).
//!
//! **β in closed loop.** The prediction error e(k) = y(k) − ŷ⁻(k) is, to
//! first order, ψ(k)ᵀ(θ − θ_f) + noise, with ψ the sensitivity of ŷ⁻ to θ
//! through the filter (recursively: S ← Ã(I − L·e₀ᵀ)S + ∂(prediction)/∂θ).
//! In closed loop ψ is correlated with the noise (u feeds back noisy
//! estimates), so least squares on it is biased. The instrument is the
//! same sensitivity computed from the dither's response alone — a
//! noise-free closed-loop model driven by the known dither — which is
//! independent of the noise: the recursive IV estimate θ̂ (forgetting
//! factor λ = 1 − T/[`crate::Settings::forgetting_time`]) is consistent in
//! closed loop (Söderström & Stoica; Forssell & Chou 1998).
//!
//! **Gated, bumpless acceptance.** The filter and the law run on θ_f. θ_f
//! moves towards θ̂ (by at most [`SLEW`] of the way per sample) only while
//! β̂ has the declared sign by 4 standard errors (σ̂ₑ²·|P_ββ|) and lies in
//! the prior. The law divides by the upper confidence bound β̂ + 2·SE,
//! clamped into [β_min, β_max] (over-estimating β is the safe side), which
//! approaches β̂ as the standard error shrinks.
//!
//! **Output path.** As in paper mode the law is folded so that y(k)→u(k)
//! is one subtraction and one multiply-add: u(k) = pre + w·(y(k) − ẑ₀⁻(k)).

use crate::{Model, Real, Window};

/// After this many Riccati steps the gain is frozen whatever its change.
pub(crate) const MAX_RICCATI_STEPS: u16 = 4096;

/// The fraction of the way θ_f moves towards an accepted θ̂ per sample,
/// and the largest relative change of the law's β per sample (bumpless).
pub(crate) const SLEW: f64 = 0.05;

/// The dither's amplitude after the exploration time, relative to the
/// setting: enough to keep tracking a drifting β, small beside the law's
/// own activity.
pub(crate) const TAIL: f64 = 0.01;

/// Standard errors by which β̂ must fix the declared sign to be accepted.
pub(crate) const ACCEPT_STANDARD_ERRORS: f64 = 4.0;

/// The robust mode's running estimator and law.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Observer<F, const N: usize> {
    /// ẑ⁻(k): the predicted scaled state for the coming sample.
    pub(crate) z: [F; N],
    /// ẑ(k) after the last correction (the reported estimate, scaled).
    pub(crate) z_post: [F; N],
    /// Kalman gain L for the coming sample (scaled coordinates).
    pub(crate) gain: [F; N],
    /// P⁻ of the chain model (units of q·T^{2ρ+1}), until frozen.
    pub(crate) p: [[F; N]; N],
    /// r = σ̂²/(q·T^{2ρ+1}).
    pub(crate) r: F,
    pub(crate) steps: u16,
    pub(crate) frozen: bool,
    /// θ̂ = (ã₀ … ã_{ρ−1}, ζ): the IV estimate.
    pub(crate) theta: [F; N],
    /// θ_f: the parameters in force in the filter and the law.
    pub(crate) theta_f: [F; N],
    /// The IV recursion's P ≈ (Σ λ^{k−j}·ζ(j)ψ(j)ᵀ)⁻¹.
    pub(crate) piv: [[F; N]; N],
    /// S = ∂ẑ⁻/∂θ (rows: states; columns: parameters).
    pub(crate) s: [[F; N]; N],
    /// M = Σ λ^{k−j}·ζ(j)ζ(j)ᵀ of the instruments: the IV estimate's
    /// covariance is σₑ²·P·M·Pᵀ.
    pub(crate) m: [[F; N]; N],
    /// The instrument's sensitivity (the same recursion on the dither's
    /// noise-free response).
    pub(crate) sd: [[F; N]; N],
    /// The noise-free closed-loop response to the dither (scaled ξ; the
    /// last entry stays 0).
    pub(crate) zd: [F; N],
    /// Exponentially weighted mean of e² (the innovation variance), with
    /// the IV's memory, and with a memory of [`NOISE_MEMORY`] samples.
    pub(crate) e2: F,
    pub(crate) e2_fast: F,
    /// Samples seen by the IV recursion (saturating).
    pub(crate) seen: u16,
    /// The standard error of β̂, tracked by one Newton step per sample.
    pub(crate) se: F,
    /// β in the law (signed), and its inverse.
    pub(crate) beta_law: F,
    pub(crate) inv_beta_law: F,
    /// The law on z per unit 1/β (gains and reference): u = (q_z·z + c)/β.
    pub(crate) q_z: [F; N],
    pub(crate) c: F,
    /// The dither of the coming sample.
    pub(crate) dither: F,
    /// The dither's amplitude relative to the setting (1 until β̂ is known
    /// to the accuracy asked for, then shrinking with its standard error).
    pub(crate) dither_scale: F,
    /// Prepared output terms: u = pre + w·(y − z₀).
    pub(crate) pre: F,
    pub(crate) w: F,
}

/// Settings-only quantities of the observer (computed at construction).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ObserverModel<F, const N: usize> {
    /// 1/T^i.
    pub(crate) inv_t_pow: [F; N],
    /// T^i.
    pub(crate) t_pow: [F; N],
    /// K̃_j = K_j·T^{ρ−j}: the gains on z (for the dither's response).
    pub(crate) k_z: [F; N],
    /// T^ρ: ζ = T^ρ·β.
    pub(crate) t_rho: F,
    /// q·T^{2ρ+1}: the covariance unit.
    pub(crate) unit: F,
    /// C(2ρ+2, ρ+1): the certificate's residual variance per σ².
    pub(crate) residual_per_sigma2: F,
    /// Floor of σ² (y_resolution²/12).
    pub(crate) sigma2_floor: F,
    /// The IV's forgetting factor λ and 1 − λ.
    pub(crate) lambda: F,
    pub(crate) one_minus_lambda: F,
    /// The relative standard error of β̂ below which the dither shrinks.
    pub(crate) beta_accuracy: F,
    /// Closed-loop samples of full dither (the exploration time / T).
    pub(crate) exploration_samples: u16,
    /// Prior variance of ã_j (|a_j| ≲ `SLOPE_PRIOR`).
    pub(crate) slope_var: [F; N],
    /// The prior on |β| and the declared sign (+1/−1).
    pub(crate) beta_min: F,
    pub(crate) beta_max: F,
    pub(crate) sign: F,
}

/// The prior scale of α's slope a_j in ξ_j (units of α per unit ξ_j): the
/// IV recursion starts at a = 0 with this standard deviation.
const SLOPE_PRIOR: f64 = 10.0;

impl<F: Real, const N: usize> ObserverModel<F, N> {
    /// From the validated settings and the prior's upper bound (+∞ for
    /// none; robust mode always has one).
    pub(crate) fn new(st: &crate::Settings<F>, beta_max: F) -> Self {
        let t = st.sample_period.to_f64();
        let k: &[F] = &st.gains;
        let q = st.alpha_drift.to_f64();
        let forgetting_time = st.forgetting_time.to_f64();
        let beta_accuracy = st.beta_accuracy.to_f64();
        let exploration_time = st.exploration_time.to_f64();
        let y_resolution = st.y_resolution.to_f64();
        let sign = if st.beta_sign == Some(crate::Sign::Negative) {
            -1.0
        } else {
            1.0
        };
        let prior = (st.beta_min.to_f64(), beta_max.to_f64(), sign);
        let rho = N - 1;
        let mut t_pow = [F::zero(); N];
        let mut inv_t_pow = [F::zero(); N];
        let mut k_z = [F::zero(); N];
        let mut slope_var = [F::zero(); N];
        for i in 0..N {
            t_pow[i] = F::from_f64(libm::pow(t, i as f64));
            inv_t_pow[i] = F::from_f64(libm::pow(t, -(i as f64)));
            if i < rho {
                let s = libm::pow(t, (rho - i) as f64);
                k_z[i] = F::from_f64(k.get(i).map_or(0.0, |x| Real::to_f64(*x)) * s);
                slope_var[i] = F::from_f64((SLOPE_PRIOR * s) * (SLOPE_PRIOR * s));
            }
        }
        let mut binom = 1.0;
        for j in 0..N {
            binom = binom * (2 * N - j) as f64 / (j + 1) as f64;
        }
        let lambda = 1.0 - t / forgetting_time;
        Self {
            inv_t_pow,
            t_pow,
            k_z,
            t_rho: F::from_f64(libm::pow(t, rho as f64)),
            unit: F::from_f64(q * libm::pow(t, (2 * rho + 1) as f64)),
            residual_per_sigma2: F::from_f64(libm::round(binom)),
            sigma2_floor: F::from_f64(y_resolution * y_resolution / 12.0),
            lambda: F::from_f64(lambda),
            one_minus_lambda: F::from_f64(1.0 - lambda),
            slope_var,
            beta_accuracy: F::from_f64(beta_accuracy),
            exploration_samples: libm::round(exploration_time / t).clamp(0.0, 65_535.0) as u16,
            beta_min: F::from_f64(prior.0),
            beta_max: F::from_f64(prior.1),
            sign: F::from_f64(prior.2),
        }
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

/// Q̃[i][j] = 1/((2ρ+1−i−j)·(ρ−i)!·(ρ−j)!).
#[inline(always)]
fn q_tilde<F: Real>(rho: usize, i: usize, j: usize) -> F {
    F::inv_factorial(rho - i) * F::inv_factorial(rho - j)
        / F::from_u32((2 * rho + 1 - i - j) as u32)
}

/// Where the filter starts: β̂ and its variance (from the window's
/// certificate, or the prior's), and the window's residual variance.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Start<F> {
    pub(crate) beta: F,
    pub(crate) beta_variance: F,
    pub(crate) residual_variance: F,
}

impl<F: Real, const N: usize> Observer<F, N> {
    /// The observer at the hand-over sample k: the estimate of the
    /// paper's backward-observability reconstruction on the window (when
    /// it holds m valid outputs) with its covariance r·P̃P̃ᵀ + Q̃, or
    /// (y(k), 0, …) with a large covariance; then predicted to k + 1.
    /// A non-finite residual variance counts as r = 1. Cost O(N²·M), once.
    pub(crate) fn start<const RHO: usize, const M: usize>(
        om: &ObserverModel<F, N>,
        model: &Model<F, RHO, N, M>,
        w: &Window<F, M>,
        start: Start<F>,
        law: (&[F; N], F),
    ) -> Self {
        let sigma2 = start.residual_variance / om.residual_per_sigma2;
        let sigma2 = if sigma2 > om.sigma2_floor {
            sigma2
        } else {
            om.sigma2_floor
        };
        let r = sigma2 / om.unit;
        let r = if r.is_finite() { r } else { F::one() };
        let z = F::zero();
        let mut x = [z; N];
        let mut p = [[z; N]; N];
        let beta = start.beta;
        if usize::from(w.valid_run) >= M {
            // x̄̂ = P·Y(k) + β̂·PM·U(k−1), scaled by D; P̃ = D·P.
            let mut rows = [[z; M]; N];
            for i in 0..N {
                let s = om.t_pow[i];
                rows[i][0] = model.p0[i] * s;
                let mut acc = model.p0[i] * w.y[0];
                for t in 1..M {
                    rows[i][t] = model.p_next[i][t - 1] * s;
                    acc =
                        acc + model.p_next[i][t - 1] * w.y[t] + beta * model.pm[i][t - 1] * w.u[t];
                }
                x[i] = acc * s;
            }
            for i in 0..N {
                for j in 0..N {
                    let mut acc = z;
                    for t in 0..M {
                        acc = acc + rows[i][t] * rows[j][t];
                    }
                    p[i][j] = acc * r + q_tilde(N - 1, i, j);
                }
            }
        } else {
            x[0] = w.y[0];
            let big = F::from_f64(1e6) * (r + F::one());
            for (i, row) in p.iter_mut().enumerate() {
                row[i] = big;
            }
        }
        let se = start.beta_variance.root();
        let beta_law = om.clamp_beta(beta * om.sign + F::from_f64(START_UCB) * se);
        let mut theta = [z; N];
        theta[N - 1] = beta * om.t_rho;
        let theta_f = theta;
        // The IV's P is a covariance per unit innovation variance.
        let e2 = r * om.unit;
        let e2 = if e2 > F::zero() {
            e2
        } else {
            F::epsilon() * F::epsilon()
        };
        let mut piv = [[z; N]; N];
        for i in 0..N - 1 {
            piv[i][i] = om.slope_var[i] / e2;
        }
        let wide = om.beta_max * om.t_rho;
        let bv = start.beta_variance * om.t_rho * om.t_rho;
        piv[N - 1][N - 1] = if bv.is_finite() && bv < wide * wide {
            bv
        } else {
            wide * wide
        } / e2;
        let mut o = Self {
            z: x,
            z_post: x,
            gain: [z; N],
            p,
            r,
            steps: 0,
            frozen: false,
            theta,
            theta_f,
            piv,
            m: [[z; N]; N],
            s: [[z; N]; N],
            sd: [[z; N]; N],
            zd: [z; N],
            e2,
            e2_fast: e2,
            seen: 0,
            se,
            beta_law,
            inv_beta_law: F::one() / beta_law,
            q_z: [z; N],
            c: z,
            dither: z,
            dither_scale: F::one(),
            pre: z,
            w: z,
        };
        o.set_law(om, law.0, law.1);
        o.riccati_predict();
        o.predict(w.u[0]);
        o.update_gain();
        o.prepare();
        o
    }

    /// The IV estimate β̂ = ζ̂/T^ρ.
    pub(crate) fn beta_estimate(&self, om: &ObserverModel<F, N>) -> F {
        self.theta[N - 1] / om.t_rho
    }

    /// Installs the law u = (q·x̄̂ + c)/β (q over the unscaled extended
    /// state per unit 1/β: the gains and −1 for α).
    pub(crate) fn set_law(&mut self, om: &ObserverModel<F, N>, q: &[F; N], c: F) {
        for i in 0..N {
            self.q_z[i] = q[i] * om.inv_t_pow[i];
        }
        self.c = c;
    }

    /// The law's value for y(k): one subtraction, one multiply-add.
    #[inline(always)]
    pub(crate) fn law_value(&self, y: F) -> F {
        self.pre + self.w * (y - self.z[0])
    }

    /// The law on the prediction alone (a missed or rejected sample).
    #[inline(always)]
    pub(crate) fn law_predicted(&self) -> F {
        self.pre
    }

    /// The update of sample k with y(k) (`None`: prediction only) and the
    /// applied u(k), whose dither part was `d`; `d_next` is the dither of
    /// the coming sample. Fixed cost.
    #[inline(always)]
    pub(crate) fn update(&mut self, om: &ObserverModel<F, N>, y: Option<F>, u: F, d: F, d_next: F) {
        let mut corrected = false;
        if let Some(y) = y {
            let e = y - self.z[0];
            self.iv_step(om, e);
            for i in 0..N {
                self.z[i] = self.z[i] + self.gain[i] * e;
            }
            if !self.frozen {
                let p0 = self.p[0];
                for i in 0..N {
                    for j in 0..N {
                        self.p[i][j] = self.p[i][j] - self.gain[i] * p0[j];
                    }
                }
            }
            corrected = true;
        }
        self.z_post = self.z;
        self.accept(om);
        self.sensitivities(om, u, d, corrected);
        self.predict(u);
        if self.seen == om.exploration_samples && corrected {
            // The end of exploration: the noise level from the innovations
            // (Mehra: E e² = unit·(P⁻₀₀ + r)), now that the parameters are
            // in force; the Riccati recursion converges again from here.
            let r = self.e2_fast / om.unit - self.p[0][0];
            let floor = om.sigma2_floor / om.unit;
            if r.is_finite() {
                self.r = if r > floor { r } else { floor };
                self.frozen = false;
                self.steps = 0;
            }
        }
        if !self.frozen {
            self.riccati_predict();
            let old = self.gain;
            self.update_gain();
            self.steps = self.steps.saturating_add(1);
            let tol = F::epsilon().root();
            let settled = old
                .iter()
                .zip(self.gain.iter())
                .all(|(a, b)| (*a - *b).fabs() <= tol * b.fabs());
            if settled || self.steps >= MAX_RICCATI_STEPS {
                self.frozen = true;
            }
        }
        self.dither = d_next;
        self.prepare();
    }

    /// One recursive-IV step with the prediction error `e`: regressor ψ =
    /// S[0], instrument ζ = S_d[0], pseudo-target e + ψ·θ_f.
    #[inline(always)]
    fn iv_step(&mut self, om: &ObserverModel<F, N>, e: F) {
        let psi = self.s[0];
        let zeta = self.sd[0];
        let lambda = om.lambda;
        let mut pz = [F::zero(); N];
        let mut psi_p = [F::zero(); N];
        let mut target = e;
        let mut fit = F::zero();
        for i in 0..N {
            target = target + psi[i] * self.theta_f[i];
            fit = fit + psi[i] * self.theta[i];
            for j in 0..N {
                pz[i] = pz[i] + self.piv[i][j] * zeta[j];
                psi_p[j] = psi_p[j] + psi[i] * self.piv[i][j];
            }
        }
        let mut den = lambda;
        for i in 0..N {
            den = den + psi[i] * pz[i];
        }
        self.e2 = lambda * self.e2 + om.one_minus_lambda * e * e;
        let k = F::from_f64(1.0 / NOISE_MEMORY);
        self.e2_fast = self.e2_fast + k * (e * e - self.e2_fast);
        self.seen = self.seen.saturating_add(1);
        // A vanishing or non-finite denominator (no information, or an
        // overflow) skips the step; the covariance is kept as it was.
        if !(den.fabs() > F::epsilon() * lambda) || !den.is_finite() {
            return;
        }
        for i in 0..N {
            for j in 0..N {
                self.m[i][j] = lambda * self.m[i][j] + zeta[i] * zeta[j];
            }
        }
        let inv = F::one() / den;
        let innov = (target - fit) * inv;
        let inv_lambda = F::one() / lambda;
        for i in 0..N {
            self.theta[i] = self.theta[i] + pz[i] * innov;
            for j in 0..N {
                self.piv[i][j] = (self.piv[i][j] - pz[i] * psi_p[j] * inv) * inv_lambda;
            }
        }
    }

    /// The gate: θ_f towards θ̂ while β̂ fixes the declared sign by
    /// [`ACCEPT_STANDARD_ERRORS`] and lies in the prior; the law's β towards
    /// the upper confidence bound, both bumpless.
    #[inline(always)]
    fn accept(&mut self, om: &ObserverModel<F, N>) {
        let zeta = self.theta[N - 1] * om.sign;
        // σₑ²·(P·M·Pᵀ)_ββ, plus the prior's share P_ββ (which dominates
        // before the instruments carry information).
        let pb = self.piv[N - 1];
        let mut quad = F::zero();
        for i in 0..N {
            let mut acc = F::zero();
            for j in 0..N {
                acc = acc + self.m[i][j] * pb[j];
            }
            quad = quad + pb[i] * acc;
        }
        let var = self.e2 * (quad.fabs() + pb[N - 1].fabs() * om.one_minus_lambda);
        let k2 = F::from_f64(ACCEPT_STANDARD_ERRORS * ACCEPT_STANDARD_ERRORS);
        let beta = zeta / om.t_rho;
        let certain = zeta > F::zero()
            && zeta * zeta > k2 * var
            && beta >= om.beta_min
            && beta <= om.beta_max
            && self.theta.iter().all(|t| t.is_finite())
            && self.seen >= MIN_IV_SAMPLES;
        let slew = F::from_f64(SLEW);
        // SE² = var/T^{2ρ}; √ by one Newton step from the last value.
        let se2 = var / (om.t_rho * om.t_rho);
        let s = self.se;
        let s = if s > F::zero() && s.is_finite() {
            (s + se2 / s) * F::from_f64(0.5)
        } else {
            se2.root()
        };
        self.se = s;
        if certain {
            for i in 0..N - 1 {
                // A slope enters only once it is known to a quarter of
                // its prior scale, and inside that scale.
                let v = self.e2 * self.piv[i][i].fabs();
                let t = self.theta[i];
                if v * F::from_f64(16.0) < om.slope_var[i] && t * t < om.slope_var[i] {
                    self.theta_f[i] = self.theta_f[i] + slew * (t - self.theta_f[i]);
                }
            }
            self.theta_f[N - 1] =
                self.theta_f[N - 1] + slew * (self.theta[N - 1] - self.theta_f[N - 1]);
            // The law's β towards the upper confidence bound β̂ + 2·SE, by
            // at most `SLEW` relative per sample.
            let target = beta + F::from_f64(2.0) * s;
            let b = self.beta_law * om.sign;
            let (lo, hi) = (b * (F::one() - slew), b * (F::one() + slew));
            let next = if target < lo {
                lo
            } else if target > hi {
                hi
            } else {
                target
            };
            let next = om.clamp_beta(next);
            if next.is_finite() {
                self.beta_law = next;
                self.inv_beta_law = F::one() / next;
            }
            // The dither shrinks with the relative standard error of β̂
            // below the accuracy asked for (full amplitude above it), and
            // to `TAIL` of that after the exploration time.
            let rel = s / beta;
            let scale = if rel < om.beta_accuracy {
                rel / om.beta_accuracy
            } else {
                F::one()
            };
            self.dither_scale = if self.seen >= om.exploration_samples {
                scale * F::from_f64(TAIL)
            } else {
                scale
            };
        } else {
            self.dither_scale = F::one();
        }
    }

    /// The sensitivities ∂ẑ⁻(k+1)/∂θ of the prediction through the filter,
    /// and the same recursion on the dither's noise-free response (the
    /// instrument).
    #[inline(always)]
    fn sensitivities(&mut self, om: &ObserverModel<F, N>, u: F, d: F, corrected: bool) {
        let rho = N - 1;
        let zeta_f = self.theta_f[N - 1];
        // The dither's noise-free closed-loop response: ξ^(ρ) = K·ξ + β·d
        // (the law cancels α), and its u = (K − a)·ξ/β + d.
        let mut kd = F::zero();
        let mut ad = F::zero();
        for j in 0..rho {
            kd = kd + om.k_z[j] * self.zd[j];
            ad = ad + self.theta_f[j] * self.zd[j];
        }
        let ud = (kd - ad) * self.inv_beta_law / om.t_rho + d;
        let zd_post = self.zd;
        let mut next = [F::zero(); N];
        for (i, n) in next.iter_mut().enumerate().take(rho) {
            let mut acc = F::inv_factorial(rho - i) * (kd + zeta_f * d);
            for j in i..rho {
                acc = acc + a_tilde::<F>(i, j) * self.zd[j];
            }
            *n = acc;
        }
        self.zd = next;
        for (s, x, uu) in [(&mut self.s, &self.z_post, u), (&mut self.sd, &zd_post, ud)] {
            // (I − L·e₀ᵀ)·S, then Ã·(…).
            let mut m = *s;
            if corrected {
                let s0 = m[0];
                for i in 0..N {
                    for j in 0..N {
                        m[i][j] = m[i][j] - self.gain[i] * s0[j];
                    }
                }
            }
            let mut out = [[F::zero(); N]; N];
            for i in 0..N {
                for j in 0..N {
                    let mut acc = F::zero();
                    for k in i..N {
                        acc = acc + a_tilde::<F>(i, k) * m[k][j];
                    }
                    out[i][j] = acc;
                }
            }
            // ∂/∂ã_j: Φ_j·x + Γ_j·ζ·u; ∂/∂ζ: (g + Σ ã_j Γ_j)·u.
            for i in 0..rho {
                let mut gu = F::inv_factorial(rho - i);
                for j in 0..rho {
                    let mut acc = F::inv_factorial(2 * rho - i - j) * zeta_f * uu;
                    for k in j..N {
                        acc = acc + F::inv_factorial(rho - i + k - j) * x[k];
                    }
                    out[i][j] = out[i][j] + acc;
                    gu = gu + self.theta_f[j] * F::inv_factorial(2 * rho - i - j);
                }
                out[i][N - 1] = out[i][N - 1] + gu * uu;
            }
            *s = out;
        }
    }

    /// z ← (Ã + Σ ã_j Φ_j)·z + (g + Σ ã_j Γ_j)·ζ·u.
    #[inline(always)]
    fn predict(&mut self, u: F) {
        let rho = N - 1;
        let zu = self.theta_f[N - 1] * u;
        let mut next = [F::zero(); N];
        for (i, n) in next.iter_mut().enumerate() {
            let mut acc = F::zero();
            for k in i..N {
                acc = acc + a_tilde::<F>(i, k) * self.z[k];
            }
            if i < rho {
                let mut g = F::inv_factorial(rho - i);
                for j in 0..rho {
                    let aj = self.theta_f[j];
                    g = g + aj * F::inv_factorial(2 * rho - i - j);
                    let mut phi = F::zero();
                    for k in j..N {
                        phi = phi + F::inv_factorial(rho - i + k - j) * self.z[k];
                    }
                    acc = acc + aj * phi;
                }
                acc = acc + g * zu;
            }
            *n = acc;
        }
        self.z = next;
    }

    /// P ← Ã·P·Ãᵀ + Q̃ (the chain model).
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

    /// L = P⁻:,₀/(P⁻₀₀ + r).
    #[inline(always)]
    fn update_gain(&mut self) {
        let inv = F::one() / (self.p[0][0] + self.r);
        for i in 0..N {
            self.gain[i] = self.p[i][0] * inv;
        }
    }

    /// pre = (q_z·z − α̂'s slope part + c)/β_law + dither, w = (…)·L/β_law:
    /// the law cancels the whole α̂ = c + a·ξ̂.
    #[inline(always)]
    pub(crate) fn prepare(&mut self) {
        let rho = N - 1;
        let mut pre = self.c;
        let mut w = F::zero();
        for i in 0..N {
            // q_z[ρ] = −1/T^ρ multiplies z_ρ = T^ρ·c; the slope part of α̂,
            // Σ a_j ξ_j = Σ ã_j z_j / T^ρ, enters with the same factor.
            let q = if i < rho {
                self.q_z[i] + self.q_z[rho] * self.theta_f[i]
            } else {
                self.q_z[i]
            };
            pre = pre + q * self.z[i];
            w = w + q * self.gain[i];
        }
        self.pre = pre * self.inv_beta_law + self.dither;
        self.w = w * self.inv_beta_law;
    }

    /// x̄̂(k) unscaled: (ξ̂₁ … ξ̂_ρ, α̂ = c + a·ξ̂).
    #[inline(always)]
    pub(crate) fn estimate(&self, om: &ObserverModel<F, N>) -> [F; N] {
        let rho = N - 1;
        let mut x = self.z_post;
        let mut slope = F::zero();
        for j in 0..rho {
            slope = slope + self.theta_f[j] * x[j];
        }
        x[rho] = x[rho] + slope;
        for (xi, s) in x.iter_mut().zip(om.inv_t_pow.iter()) {
            *xi = *xi * *s;
        }
        x
    }
}

/// Standard errors above the window's β̂ at which the law starts.
const START_UCB: f64 = 2.0;

/// The memory (samples) of the innovation variance that sets r while
/// exploring.
const NOISE_MEMORY: f64 = 100.0;

/// The IV recursion's samples before its β̂ may be accepted.
const MIN_IV_SAMPLES: u16 = 50;
