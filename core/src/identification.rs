//! Identification of β̂ (Proposition 1, ERRATA item 5), streamed over the
//! excitation window, and its data-quality [`Certificate`].
//!
//! β̂ is row ρ+1 of 𝒜 = 𝒵₁𝒵₀^† scaled by ρ!/T^ρ: the least-squares
//! regression of y(j) on φ(j) = [y(j−ρ−1) … y(j−1), u(j−ρ−1) … u(j−1)] over
//! `l` consecutive j, β̂ = (coefficient of u(j−1))·ρ!/T^ρ.
//!
//! **Formulation.** The y-part of φ is replaced by the backward differences
//! ∇⁰y(j−1), …, ∇^ρ y(j−1) and the target y(j) by ∇^{ρ+1}y(j) (Newton's
//! backward formula: y(j) = Σᵢ₌₀^ρ ∇ⁱy(j−1) + ∇^{ρ+1}y(j)). This is an
//! invertible change of the y-columns of 𝒵₀ and subtracts y-columns from
//! the target, so the coefficients of the u-columns — and hence β̂ — are
//! exactly those of the paper's regression, while the near-collinear lagged
//! outputs become well separated and the exact model's y-coefficients become
//! zero. This is what keeps `f32` usable.
//!
//! **Streaming.** Each regression row is rotated into an upper-triangular
//! factor R of size (2ρ+2) × (2ρ+2) by square-root-free Givens rotations
//! (Gentleman 1973; the `includ` update of Miller's AS 274): R = D^{1/2}·R̄
//! with R̄ unit upper triangular and D = diag(d), so a row costs 2ρ+2
//! divisions and no square root, every excitation sample costs the same
//! fixed amount, and the l rows need no storage. R itself is never formed:
//! [`Identification::certify`] works on D, R̄ and z̄ = D^{−1/2}·Qᵀt. The
//! u(j−1) column is ordered last and R̄ has a unit diagonal, so its
//! coefficient is z̄_last itself: β̂ = z̄_last·ρ!/T^ρ, with no division.
//!
//! A row entry so large that its squared weight overflows (|y| ≳ 1e19 in
//! f32) makes the factor non-finite, and the window is refused; it never
//! yields a β̂.

use crate::{ConfigError, Mode, Real, Refusal, Settings, Sign};

/// Thresholds under which the identified β̂ is accepted (validated from
/// [`crate::Settings`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Acceptance<F> {
    /// A column of 𝒵₀ counts as independent when |R_ii| > tol·‖column i‖
    /// (the sine of its angle to the previous columns). Default `200·(2ρ+2)·ε`.
    pub(crate) rank_tolerance: F,
    /// Refuse when the estimated relative error of β̂,
    /// [`Certificate::error_bound`], exceeds this. Default `0.05`.
    pub(crate) max_error_bound: F,
    /// Resolution of the measurement `y` (e.g. one ADC step), used in the
    /// error estimate; `0` means only the scalar type's rounding.
    pub(crate) y_resolution: F,
    /// Refuse when |β̂| < `beta_min` (> 0). Default `1e-6`.
    pub(crate) beta_min: F,
    /// Refuse when |β̂| > `beta_max` (+∞: no bound).
    pub(crate) beta_max: F,
    /// Robust mode: also refuse a window that does not fix the sign.
    pub(crate) require_sign: bool,
    /// The sign of β if known: refuse a β̂ of the other sign.
    pub(crate) beta_sign: Option<Sign>,
    /// Refuse with [`Refusal::ExcitationTimeout`] when the window has not
    /// completed after this many samples (bad samples drop rows).
    pub(crate) max_excitation_samples: u32,
}

/// How many statistical standard errors |β̂| must exceed in robust mode
/// for the window to fix the sign of β (a normal tail of 3e-5).
pub(crate) const SIGN_STANDARD_ERRORS: f64 = 4.0;

/// The prior on β: |β| in [β_min, β_max] and, if declared, its sign.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Prior<F> {
    pub(crate) beta_min: F,
    /// +∞ when not given.
    pub(crate) beta_max: F,
    pub(crate) sign: Option<Sign>,
    /// Robust mode (which needs a declared sign and a finite β_max).
    pub(crate) robust: bool,
}

impl<F: Real> Prior<F> {
    /// β_min finite and > 0; β_max, if given, finite and above β_min;
    /// robust mode with a sign and a β_max.
    pub(crate) fn from_settings(s: &Settings<F>) -> Result<Self, ConfigError> {
        if !(s.beta_min.is_finite() && s.beta_min > F::zero()) {
            return Err(ConfigError::BetaMin);
        }
        if s.beta_max
            .is_some_and(|b| !(b.is_finite() && b > s.beta_min))
        {
            return Err(ConfigError::Prior);
        }
        let robust = s.mode == Mode::Robust;
        if robust && (s.beta_sign.is_none() || s.beta_max.is_none()) {
            return Err(ConfigError::Prior);
        }
        Ok(Self {
            beta_min: s.beta_min,
            beta_max: s.beta_max.unwrap_or(F::infinity()),
            sign: s.beta_sign,
            robust,
        })
    }

    /// Robust mode: the signed β of the prior's safe side (sign·β_max) that
    /// a refused window starts from; `None` in paper mode.
    pub(crate) fn robust_start(&self) -> Option<F> {
        match (self.robust, self.sign) {
            (true, Some(Sign::Negative)) => Some(-self.beta_max),
            (true, _) => Some(self.beta_max),
            (false, _) => None,
        }
    }
}

impl<F: Real> Acceptance<F> {
    /// The settings' thresholds with the prior, for a regression of
    /// `unknowns` = 2ρ + 2 columns; `min_samples` = l + ρ + 2, the shortest
    /// window.
    pub(crate) fn from_settings(
        s: &Settings<F>,
        prior: &Prior<F>,
        unknowns: usize,
        min_samples: usize,
    ) -> Result<Self, ConfigError> {
        let acc = Self {
            rank_tolerance: s
                .rank_tolerance
                .unwrap_or_else(|| F::from_f64(200.0 * unknowns as f64) * F::epsilon()),
            max_error_bound: s.max_error_bound,
            y_resolution: s.y_resolution,
            beta_min: prior.beta_min,
            beta_max: prior.beta_max,
            require_sign: prior.robust,
            beta_sign: prior.sign,
            max_excitation_samples: s.max_excitation_samples,
        };
        acc.validate(min_samples)?;
        Ok(acc)
    }

    /// Checks the thresholds; `min_samples` = l + ρ + 2, the shortest
    /// window.
    pub(crate) fn validate(&self, min_samples: usize) -> Result<(), ConfigError> {
        let pos = |x: F| x.is_finite() && x > F::zero();
        let res_ok = self.y_resolution.is_finite() && self.y_resolution >= F::zero();
        if pos(self.rank_tolerance)
            && self.rank_tolerance < F::one()
            && pos(self.max_error_bound)
            && res_ok
            && self.max_excitation_samples as usize >= min_samples
        {
            Ok(())
        } else {
            Err(ConfigError::Acceptance)
        }
    }
}

/// The data-quality certificate computed when the excitation window
/// completes. Available through [`crate::Controller::certificate`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Certificate<F> {
    /// Numerical rank of 𝒵₀ (the differenced regression matrix; the rank is
    /// the same as the paper's 𝒵₀).
    pub rank: u8,
    /// Number of columns, 2ρ + 2: full rank is `rank == columns`.
    pub columns: u8,
    /// Regression rows used (= l).
    pub rows: u16,
    /// Condition estimate ‖R̃‖_F·‖R̃⁻¹‖_F of the column-equilibrated
    /// differenced regression matrix (what the solver sees; within a factor
    /// 2ρ+2 of its 2-norm condition). ∞ when rank deficient.
    pub condition: F,
    /// RMS residual of the fit, in the units of y (on ∇^{ρ+1}y).
    pub residual_rms: F,
    /// Residual relative to the target's RMS (0 = the data fit the model
    /// exactly).
    pub residual_relative: F,
    /// First-order bound on the relative error of β̂ caused by the rounding
    /// (or the configured resolution) of y and by the solver's rounding:
    /// (‖δt‖ + Σ|θ_c|·‖δA_c‖ + ‖R⁻¹e‖·‖δA‖·‖r‖)/|z_last|. It does not
    /// include the O(T) model error of the paper.
    pub error_bound: F,
    /// The identified β̂ (NaN when rank deficient).
    pub beta_hat: F,
    /// Estimated noise variance of the regression target ∇^{ρ+1}y:
    /// Σ residual² / (l − 2ρ − 2) (∞ when l = 2ρ + 2 leaves no degree of
    /// freedom); see [`Certificate::noise_rms`].
    pub noise_variance: F,
    /// The statistical variance of β̂; see [`Certificate::beta_std_error`].
    /// (Variances are stored so that the hand-over takes no extra square
    /// root; the sign test compares squares.)
    pub beta_variance: F,
}

impl<F: Real> Certificate<F> {
    /// Estimated noise level of the regression target ∇^{ρ+1}y, in the
    /// units of y: √(Σ residual² / (l − 2ρ − 2)). Measurement noise σ on y
    /// appears here as σ·√C(2ρ+2, ρ+1) (√20 at ρ = 2), plus the model's
    /// O(T^{ρ+1}) mismatch.
    pub fn noise_rms(&self) -> F {
        self.noise_variance.root()
    }

    /// The statistical standard error of β̂: √`noise_variance`/R_ll·ρ!/T^ρ,
    /// the square root of the last diagonal entry of σ̂²(𝒵₀ᵀ𝒵₀)⁻¹ of the
    /// differenced regression. Its meaning: with independent, zero-mean
    /// residuals of equal variance, β̂ − β is approximately normal with this
    /// standard deviation. It does not include the errors-in-variables bias
    /// that noise in the lagged outputs adds (it shrinks β̂ toward 0), nor
    /// the paper's O(T) model error; robust mode's sign test at 4 standard
    /// errors leaves room for the former. Its coverage is checked against
    /// the truth by `tests/robust_certificate.rs`.
    pub fn beta_std_error(&self) -> F {
        self.beta_variance.root()
    }

    /// Nothing certified yet (overwritten when the window completes).
    pub(crate) fn empty() -> Self {
        Self {
            rank: 0,
            columns: 0,
            rows: 0,
            condition: F::infinity(),
            residual_rms: F::infinity(),
            residual_relative: F::infinity(),
            error_bound: F::infinity(),
            beta_hat: F::nan(),
            noise_variance: F::infinity(),
            beta_variance: F::infinity(),
        }
    }
}

/// One column of a square-root-free Givens rotation of the row (weight
/// `w`, entry `x`) into the pivot of weight `d`: updates `d` and `w`, returns
/// (c̄, s̄) for [`sqrt_free_rotate`]. A zero pivot weight and a zero entry
/// leave everything as it is; an overflowing weight (|x| beyond ~1e19 in
/// f32) makes the factor non-finite, and the window is then refused.
#[inline(always)]
fn sqrt_free_pivot<F: Real>(d: &mut F, w: &mut F, x: F) -> (F, F) {
    let wx = *w * x;
    let dp = *d + wx * x;
    if dp > F::zero() {
        let inv = F::one() / dp;
        let c = *d * inv;
        *w = *w * c;
        *d = dp;
        (c, wx * inv)
    } else {
        (F::one(), F::zero())
    }
}

/// Applies (c̄, s̄) with the row's pivot entry `x` to the pairs (r̄, a) of
/// the pivot row and the rest of the regression row.
#[inline(always)]
fn sqrt_free_rotate<'a, F: Real>(
    c: F,
    s: F,
    x: F,
    pairs: impl Iterator<Item = (&'a mut F, &'a mut F)>,
) {
    for (r, a) in pairs {
        let ak = *a;
        *a = ak - x * *r;
        *r = c * *r + s * ak;
    }
}

/// Inverts a unit upper-triangular matrix in place. The diagonal is
/// implicit: its storage (which holds the weights d) is neither read nor
/// written. Column j of the inverse comes from the already inverted leading
/// block and the original column j (LAPACK's trti2, unit diagonal); no
/// division.
#[inline(always)]
fn invert_unit_upper_in_place<F: Real, const N: usize>(r: &mut [[F; N]; N]) {
    for j in 1..N {
        for i in 0..j {
            let mut s = r[i][j];
            for k in (i + 1)..j {
                s = s + r[i][k] * r[k][j];
            }
            r[i][j] = -s;
        }
    }
}

/// b ← U⁻¹b for a unit upper-triangular U (implicit diagonal); no division.
#[inline(always)]
fn unit_back_substitute<F: Real, const N: usize>(u: &[[F; N]; N], b: &mut [F; N]) {
    for i in (0..N).rev() {
        let mut s = b[i];
        for k in (i + 1)..N {
            s = s - u[i][k] * b[k];
        }
        b[i] = s;
    }
}

/// Square roots of `v` in place, through the one out-of-line copy
/// ([`crate::real::root_cold`]) that the once-per-start paths share.
#[inline(always)]
fn roots_in_place<F: Real>(v: &mut [F]) {
    for x in v.iter_mut() {
        *x = crate::real::root_cold(*x);
    }
}

/// The streaming least-squares state of the β regression (2ρ+2 unknowns),
/// `N = ρ + 1`. R = [[R₁₁, R₁₂], [0, R₂₂]] is kept in N × N blocks.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Identification<F, const N: usize> {
    /// The factor in blocks: R̄ (strictly upper part) with the weights d on
    /// the diagonal, and z̄. [`Self::certify`] consumes it in place (z̄
    /// becomes θ, R̄ becomes R̄⁻¹); R = D^{1/2}·R̄ is never formed.
    r11: [[F; N]; N],
    r12: [[F; N]; N],
    r22: [[F; N]; N],
    z1: [F; N],
    z2: [F; N],
    /// Σ residual² of the rows so far.
    ss_res: F,
    /// ∇ⁱy(j−1), i = 0…ρ: the difference table of the last outputs.
    diffs: [F; N],
    /// Consecutive valid outputs in the difference table (saturating).
    y_run: u8,
    /// max |y| over the rows (for the resolution estimate).
    y_abs_max: F,
    rows: u16,
}

impl<F: Real, const N: usize> Identification<F, N> {
    /// An empty regression.
    pub(crate) fn new() -> Self {
        let z = F::zero();
        Self {
            r11: [[z; N]; N],
            r12: [[z; N]; N],
            r22: [[z; N]; N],
            z1: [z; N],
            z2: [z; N],
            ss_res: z,
            diffs: [z; N],
            y_run: 0,
            y_abs_max: z,
            rows: 0,
        }
    }

    /// Regression rows accumulated so far.
    pub(crate) fn rows(&self) -> u16 {
        self.rows
    }

    /// Feeds the output y(j) (`None` if the sample was rejected or missed).
    /// `inputs` = [u(j−ρ−1), …, u(j−1)] are the inputs applied before it,
    /// `inputs_known` says whether all of them were applied by this
    /// controller. A row enters the regression when y(j−ρ−1) … y(j) are all
    /// valid and the inputs are known; a rejected sample thus drops the ρ+2
    /// rows that would contain it, and the window continues.
    ///
    /// Fixed cost: (ρ+1)(ρ+2)/2 differences and 2ρ+2 square-root-free
    /// Givens rotations (2ρ+2 divisions, no square root). Out of line, so
    /// that its frame is not added to its caller's.
    #[inline(never)]
    pub(crate) fn push(&mut self, y: Option<F>, inputs: &[F; N], inputs_known: bool) {
        let Some(y) = y else {
            self.y_run = 0;
            return;
        };
        // New difference table ∇ⁱy(j), i = 0…ρ, and the target ∇^{ρ+1}y(j).
        let mut new = [F::zero(); N];
        let mut d = y;
        for (n, p) in new.iter_mut().zip(self.diffs.iter()) {
            *n = d;
            d = d - *p;
        }
        let target = d;
        if usize::from(self.y_run) >= N && inputs_known {
            let mut a = self.diffs;
            self.add_row(&mut a, inputs, target, y);
        }
        self.diffs = new;
        self.y_run = self.y_run.saturating_add(1);
    }

    #[inline(always)]
    fn add_row(&mut self, a: &mut [F; N], inputs: &[F; N], mut t: F, y: F) {
        let mut b = *inputs;
        let mut w = F::one();
        self.y_abs_max = self.y_abs_max.max(y.fabs()).max(a[0].fabs());
        for i in 0..N {
            let x = a[i];
            let (c, s) = sqrt_free_pivot(&mut self.r11[i][i], &mut w, x);
            let row = &mut self.r11[i];
            sqrt_free_rotate(c, s, x, row.iter_mut().zip(a.iter_mut()).skip(i + 1));
            sqrt_free_rotate(c, s, x, self.r12[i].iter_mut().zip(b.iter_mut()));
            sqrt_free_rotate(c, s, x, core::iter::once((&mut self.z1[i], &mut t)));
        }
        for i in 0..N {
            let x = b[i];
            let (c, s) = sqrt_free_pivot(&mut self.r22[i][i], &mut w, x);
            let row = &mut self.r22[i];
            sqrt_free_rotate(c, s, x, row.iter_mut().zip(b.iter_mut()).skip(i + 1));
            sqrt_free_rotate(c, s, x, core::iter::once((&mut self.z2[i], &mut t)));
        }
        self.ss_res = self.ss_res + w * t * t;
        self.rows = self.rows.saturating_add(1);
    }

    /// ‖column c‖² of 𝒵₀ in the y block and in the u block, from D and
    /// R̄ (rotations preserve column norms: ‖𝒵₀e_c‖² = ‖D^{1/2}R̄e_c‖² =
    /// Σ_k d_k·r̄_kc²). Reads R̄, so it is called before the inversion.
    #[inline(always)]
    fn column_norms2(&self, c: usize) -> (F, F) {
        let mut sa = self.r11[c][c];
        let mut sb = self.r22[c][c];
        for k in 0..c {
            sa = sa + self.r11[k][k] * self.r11[k][c] * self.r11[k][c];
            sb = sb + self.r22[k][k] * self.r22[k][c] * self.r22[k][c];
        }
        for k in 0..N {
            sb = sb + self.r11[k][k] * self.r12[k][c] * self.r12[k][c];
        }
        (sa, sb)
    }

    /// ‖target‖² = ‖z‖² + Σ residual², z = D^{1/2}·z̄.
    #[inline(always)]
    fn target_ss(&self) -> F {
        let mut s = self.ss_res;
        for i in 0..N {
            s = s
                + self.r11[i][i] * self.z1[i] * self.z1[i]
                + self.r22[i][i] * self.z2[i] * self.z2[i];
        }
        s
    }

    /// The certificate of the rows so far, written to `cert`, and the
    /// refusal if the data do not support a β̂ (`inv_gamma0` = ρ!/T^ρ).
    ///
    /// Everything is computed from D, R̄ and z̄ as streamed: θ solves
    /// R̄θ = z̄, so β̂ = z̄_last·ρ!/T^ρ needs no square root and no
    /// division. Fixed cost: 2ρ+9 square roots, 2ρ+6 divisions, two unit
    /// triangular inversions and two N×N products, in place on the factor
    /// (which is consumed: the regression cannot take more rows
    /// afterwards). The work is a sequence of out-of-line stages that keep
    /// their results in `self` and `cert`, so the stack holds one stage at a
    /// time. Square roots are [`Real::root`]: inline for f32, so the stages
    /// are leaves.
    #[inline(always)]
    pub(crate) fn certify(
        &mut self,
        inv_gamma0: F,
        acc: &Acceptance<F>,
        cert: &mut Certificate<F>,
    ) -> Option<Refusal> {
        self.summarize(acc, cert);
        if cert.rank < cert.columns {
            return Some(Refusal::RankDeficient {
                rank: cert.rank,
                columns: cert.columns,
            });
        }
        // Scalars pass between the stages by reference or straight from one
        // call into the next, so that none is live across a call here.
        let da_f2 = self.estimate(&inv_gamma0, acc, cert);
        let mut r = self.condition(da_f2);
        roots_in_place(&mut r);
        cert.condition = r[0];
        cert.error_bound = cert.error_bound + r[1];
        let (beta_hat, condition, error_bound) = (cert.beta_hat, cert.condition, cert.error_bound);
        if !(beta_hat.is_finite() && condition.is_finite() && error_bound.is_finite()) {
            Some(Refusal::NotFinite)
        } else if error_bound > acc.max_error_bound {
            Some(Refusal::IllConditioned)
        } else if acc.require_sign
            && !(beta_hat * beta_hat
                > F::from_f64(SIGN_STANDARD_ERRORS * SIGN_STANDARD_ERRORS) * cert.beta_variance)
        {
            Some(Refusal::SignUncertain)
        } else if beta_hat.fabs() < acc.beta_min {
            Some(Refusal::BetaTooSmall)
        } else if beta_hat.fabs() > acc.beta_max {
            Some(Refusal::OutsidePrior)
        } else {
            match acc.beta_sign {
                Some(Sign::Positive) if beta_hat < F::zero() => Some(Refusal::SignMismatch),
                Some(Sign::Negative) if beta_hat > F::zero() => Some(Refusal::SignMismatch),
                _ => None,
            }
        }
    }

    /// The numerical rank and the residuals, into `cert`. Column c is
    /// independent when R_cc² = d_c > tol²·‖column c‖² (and the column is not
    /// zero).
    #[inline(never)]
    fn summarize(&self, acc: &Acceptance<F>, cert: &mut Certificate<F>) {
        let tol2 = acc.rank_tolerance * acc.rank_tolerance;
        let independent = |d: F, n2: F| d > tol2 * n2 && n2 > F::zero();
        let mut rank = 0u8;
        for i in 0..N {
            let (na, nb) = self.column_norms2(i);
            rank += u8::from(independent(self.r11[i][i], na));
            rank += u8::from(independent(self.r22[i][i], nb));
        }
        let rows = F::from_u32(u32::from(self.rows.max(1)));
        let mut rms = [self.ss_res / rows, self.target_ss() / rows];
        roots_in_place(&mut rms);
        let [residual_rms, target_rms] = rms;
        *cert = Certificate {
            rank,
            columns: (2 * N) as u8,
            rows: self.rows,
            condition: F::infinity(),
            residual_rms,
            residual_relative: if target_rms > F::zero() {
                residual_rms / target_rms
            } else {
                F::infinity()
            },
            error_bound: F::infinity(),
            beta_hat: F::nan(),
            noise_variance: F::infinity(),
            beta_variance: F::infinity(),
        };
    }

    /// β̂ into `cert` (θ solved in place in z̄), the data term of its error
    /// bound, (‖δt‖ + Σ|θ_c|·‖δA_c‖)/|z_last|, into `cert.error_bound`;
    /// returns ‖δA‖_F²/z_last² for the residual term.
    ///
    /// First-order bound on |δθ_last|/|θ_last| (θ_last = z_last/R_ll and the
    /// last row of R⁻¹ is e_lastᵀ/R_ll, so e_lastᵀA⁺ has norm 1/|R_ll|):
    /// (‖δt‖ + Σ|θ_c|·‖δA_c‖ + ‖R⁻¹e_last‖·‖δA‖_F·‖r‖) / |z_last|,
    /// with δy = max(ε·max|y|, resolution) per entry amplified by 2^i in ∇^i,
    /// plus the solver's rounding (2ρ+2)·ε per column norm.
    #[inline(never)]
    fn estimate(&mut self, inv_gamma0: &F, acc: &Acceptance<F>, cert: &mut Certificate<F>) -> F {
        // Column norms, √l, ‖target‖ and |z_last| = √d_last·|z̄_last| (from
        // z̄ before it becomes θ).
        let mut norms = [[F::zero(); N]; 2];
        for c in 0..N {
            let (na, nb) = self.column_norms2(c);
            norms[0][c] = na;
            norms[1][c] = nb;
        }
        let d_last = self.r22[N - 1][N - 1];
        // Residual variance per degree of freedom (l − 2ρ − 2 of them; none
        // in a square regression, where the noise cannot be estimated).
        let dof = u32::from(self.rows).saturating_sub((2 * N) as u32);
        let var = if dof > 0 {
            self.ss_res / F::from_u32(dof)
        } else {
            F::infinity()
        };
        cert.noise_variance = var;
        cert.beta_variance = var / d_last * *inv_gamma0 * *inv_gamma0;
        let mut sc = [
            F::from_u32(u32::from(self.rows.max(1))),
            self.target_ss(),
            d_last * self.z2[N - 1] * self.z2[N - 1],
        ];
        roots_in_place(norms.as_flattened_mut());
        roots_in_place(&mut sc);
        let [sqrt_l, target_norm, z_last] = sc;
        // θ = R̄⁻¹z̄ by block back substitution (unit diagonal).
        unit_back_substitute(&self.r22, &mut self.z2);
        for i in 0..N {
            let mut s = self.z1[i];
            for k in 0..N {
                s = s - self.r12[i][k] * self.z2[k];
            }
            self.z1[i] = s;
        }
        unit_back_substitute(&self.r11, &mut self.z1);
        cert.beta_hat = self.z2[N - 1] * *inv_gamma0;
        let eps = F::epsilon();
        let ne = eps * F::from_f64((2 * N) as f64);
        let dy = (eps * self.y_abs_max).max(acc.y_resolution) * sqrt_l;
        let two = F::from_f64(2.0);
        let mut amp = F::one();
        let mut data_term = ne * target_norm;
        let mut da_f2 = F::zero();
        for i in 0..N {
            let da_y = amp * dy + ne * norms[0][i];
            let da_u = ne * norms[1][i];
            data_term = data_term + self.z1[i].fabs() * da_y + self.z2[i].fabs() * da_u;
            da_f2 = da_f2 + da_y * da_y + da_u * da_u;
            amp = amp * two;
        }
        data_term = data_term + amp * dy;
        let inv_z = F::one() / z_last;
        cert.error_bound = data_term * inv_z;
        da_f2 * inv_z * inv_z
    }

    /// (‖R̃‖_F·‖R̃⁻¹‖_F)² of the column-equilibrated factor
    /// R̃ = D^{1/2}·R̄·diag(1/‖col‖) (‖R̃‖_F² = 2ρ+2), and the squared
    /// residual term ‖R⁻¹e_last‖²·`da_f2`·‖r‖² of the error bound, in place (R̄ becomes S = R̄⁻¹; R̃⁻¹ = diag(‖col‖)·S·D^{−1/2}):
    /// [[A, B], [0, C]]⁻¹ = [[A⁻¹, −A⁻¹BC⁻¹], [0, C⁻¹]] (the sign of the
    /// off-diagonal block is dropped: only squares are used). No square
    /// root; 2ρ+2 divisions.
    #[inline(never)]
    fn condition(&mut self, da_f2: F) -> [F; 2] {
        let mut n2 = [[F::zero(); N]; 2];
        for c in 0..N {
            let (na, nb) = self.column_norms2(c);
            n2[0][c] = na;
            n2[1][c] = nb;
        }
        invert_unit_upper_in_place(&mut self.r22);
        // B ← B·C⁻¹, row by row (descending j reads only b[0..=j]).
        for b in self.r12.iter_mut() {
            for j in (0..N).rev() {
                let mut s = b[j];
                for k in 0..j {
                    s = s + b[k] * self.r22[k][j];
                }
                b[j] = s;
            }
        }
        // B ← A⁻¹·B, column by column (unit back substitution).
        for c in 0..N {
            for i in (0..N).rev() {
                let mut s = self.r12[i][c];
                for k in (i + 1)..N {
                    s = s - self.r11[i][k] * self.r12[k][c];
                }
                self.r12[i][c] = s;
            }
        }
        invert_unit_upper_in_place(&mut self.r11);
        // ‖R̃⁻¹‖² = Σ ‖col i‖²·s_ij²/d_j over the upper triangle (s_ii = 1),
        // column by column. Column j of the u block ends, for j = last, as
        // ‖S·e_last‖², which gives ‖R⁻¹e_last‖² = ‖S·e_last‖²/d_last.
        let mut fi = F::zero();
        let mut w2 = F::zero();
        for j in 0..N {
            let mut sa = n2[0][j];
            let mut sb = n2[1][j];
            let mut wb = F::one();
            for i in 0..j {
                sa = sa + n2[0][i] * self.r11[i][j] * self.r11[i][j];
                sb = sb + n2[1][i] * self.r22[i][j] * self.r22[i][j];
                wb = wb + self.r22[i][j] * self.r22[i][j];
            }
            for i in 0..N {
                sb = sb + n2[0][i] * self.r12[i][j] * self.r12[i][j];
                wb = wb + self.r12[i][j] * self.r12[i][j];
            }
            let (ia, ib) = (F::one() / self.r11[j][j], F::one() / self.r22[j][j]);
            fi = fi + sa * ia + sb * ib;
            w2 = wb * ib;
        }
        // ‖R̃‖_F² = 2ρ+2: every column of R̃ has unit norm.
        [F::from_u32((2 * N) as u32) * fi, w2 * da_f2 * self.ss_res]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Data generated exactly by the differenced model of ρ = 1 (N = 2):
    /// y(j) − 2y(j−1) + y(j−2) = θ_u0·u(j−2) + θ_u1·u(j−1), i.e. the true
    /// y-coefficients are 0 and the u-coefficients are known. The streamed
    /// square-root-free factor must return them to rounding, with a zero
    /// residual and full rank.
    #[test]
    fn streamed_factor_solves_the_least_squares_problem_exactly() {
        let (c0, c1) = (0.3, 0.7);
        let mut ident = Identification::<f64, 2>::new();
        let mut rng = crate::excitation::SplitMix64::new(3);
        let mut us = [0.0f64; 40];
        for u in us.iter_mut() {
            *u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        }
        let mut ys = [0.0f64; 40];
        ys[1] = 0.1;
        for j in 2..40 {
            ys[j] = 2.0 * ys[j - 1] - ys[j - 2] + c0 * us[j - 2] + c1 * us[j - 1];
        }
        for j in 0..40 {
            let inputs = if j >= 2 {
                [us[j - 2], us[j - 1]]
            } else {
                [0.0; 2]
            };
            ident.push(Some(ys[j]), &inputs, j >= 2);
        }
        // Rows need y(j−2) … y(j) and the inputs: j = 2 … 39.
        assert_eq!(ident.rows(), 38);
        let acc = Acceptance {
            rank_tolerance: 1e-9,
            max_error_bound: 0.05,
            y_resolution: 0.0,
            beta_min: 1e-6,
            beta_max: f64::INFINITY,
            require_sign: true,
            beta_sign: None,
            max_excitation_samples: 1000,
        };
        let mut cert = Certificate::empty();
        // inv_gamma0 = 1: β̂ is the coefficient of u(j−1) itself.
        assert_eq!(ident.certify(1.0, &acc, &mut cert), None);
        assert_eq!((cert.rank, cert.columns, cert.rows), (4, 4, 38));
        assert!((cert.beta_hat - c1).abs() < 1e-12, "{}", cert.beta_hat);
        assert!(cert.residual_relative < 1e-12 && cert.condition.is_finite());
        // Exact data: no noise, so the sign is certain.
        assert!(cert.noise_rms() < 1e-13 && cert.beta_std_error() < 1e-12);
    }

    #[test]
    fn a_missing_output_drops_the_rows_that_would_contain_it() {
        let mut ident = Identification::<f64, 2>::new();
        for j in 0..10 {
            let y = if j == 5 { None } else { Some(j as f64) };
            ident.push(y, &[1.0, -1.0], true);
        }
        // Without the gap: rows at j = 2 … 9 (8); the gap at 5 drops j = 5,
        // 6, 7 (each needs y(j−2) … y(j)).
        assert_eq!(ident.rows(), 5);
    }
}
