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
//! factor R of size (2ρ+2) × (2ρ+2) by Givens rotations (2ρ+2 rotations per
//! row, one `hypot` each), so every excitation sample costs the same fixed
//! amount, and the l rows need no storage. The u(j−1) column is ordered last,
//! so its coefficient is the first step of back substitution: one division.

use crate::{Real, Refusal};

/// Thresholds under which the identified β̂ is accepted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Acceptance<F> {
    /// A column of 𝒵₀ counts as independent when |R_ii| > tol·‖column i‖
    /// (the sine of its angle to the previous columns). Default `200·(2ρ+2)·ε`.
    pub rank_tolerance: F,
    /// Refuse when the estimated relative error of β̂,
    /// [`Certificate::error_bound`], exceeds this. Default `0.05`.
    pub max_error_bound: F,
    /// Resolution of the measurement `y` (e.g. one ADC step), used in the
    /// error estimate; `0` means only the scalar type's rounding.
    pub y_resolution: F,
    /// Refuse when |β̂| < `beta_min` (> 0). Default `1e-6`.
    pub beta_min: F,
    /// The sign of β if known: refuse a β̂ of the other sign.
    pub beta_sign: Option<Sign>,
    /// Refuse with [`Refusal::ExcitationTimeout`] when the window has not
    /// completed after this many samples (bad samples drop rows).
    pub max_excitation_samples: u32,
}

/// A declared sign of β.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sign {
    /// β > 0.
    Positive,
    /// β < 0.
    Negative,
}

/// The data-quality certificate computed when the excitation window
/// completes. Available through [`crate::Controller::certificate`].
#[derive(Clone, Copy, Debug, PartialEq)]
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
}

/// One Givens rotation zeroing `a` into the pivot `r`; returns (c, s).
#[inline(always)]
fn givens<F: Real>(r: &mut F, a: &mut F) -> (F, F) {
    // √(r² + a²) directly while the squares can neither overflow nor
    // underflow (|x| in [2^-60, 2^60] for f32 and f64 alike); scaled
    // otherwise.
    let (lo, hi) = (
        F::from_f64(8.673617379884035e-19),
        F::from_f64(1.152921504606847e18),
    );
    let m = r.abs().max(a.abs());
    let n = r.abs().min(a.abs());
    let h = if m < hi && (n > lo || n == F::zero()) {
        (*r * *r + *a * *a).sqrt()
    } else if m > F::zero() {
        // Scaled: n/m ≤ 1, so nothing overflows (and no f64 inside, unlike
        // libm's hypotf).
        let q = n / m;
        m * (F::one() + q * q).sqrt()
    } else {
        F::zero()
    };
    if h > F::zero() {
        let (c, s) = (*r / h, *a / h);
        *r = h;
        *a = F::zero();
        (c, s)
    } else {
        (F::one(), F::zero())
    }
}

/// Applies the rotation (c, s) to the pair of rows (r, a).
#[inline(always)]
fn rotate<'a, F: Real>(c: F, s: F, pairs: impl Iterator<Item = (&'a mut F, &'a mut F)>) {
    for (x, y) in pairs {
        let (rx, ay) = (*x, *y);
        *x = c * rx + s * ay;
        *y = c * ay - s * rx;
    }
}

/// Inverts an upper-triangular matrix with non-zero diagonal in place
/// (LAPACK's trti2: column j of the inverse from the already inverted
/// leading block and the original column j).
fn invert_upper_in_place<F: Real, const N: usize>(r: &mut [[F; N]; N]) {
    for j in 0..N {
        r[j][j] = F::one() / r[j][j];
        let ajj = -r[j][j];
        for i in 0..j {
            let mut s = F::zero();
            for k in i..j {
                s = s + r[i][k] * r[k][j];
            }
            r[i][j] = s * ajj;
        }
    }
}

/// x = R⁻¹b for upper-triangular R with non-zero diagonal.
fn back_substitute<F: Real, const N: usize>(r: &[[F; N]; N], b: &[F; N]) -> [F; N] {
    let mut x = [F::zero(); N];
    for i in (0..N).rev() {
        let mut s = b[i];
        for k in (i + 1)..N {
            s = s - r[i][k] * x[k];
        }
        x[i] = s / r[i][i];
    }
    x
}

fn frob2<F: Real, const N: usize>(a: &[[F; N]; N]) -> F {
    a.iter().flatten().fold(F::zero(), |s, &x| s + x * x)
}

/// The streaming least-squares state of the β regression (2ρ+2 unknowns),
/// `N = ρ + 1`. R = [[R₁₁, R₁₂], [0, R₂₂]] is kept in N × N blocks.
#[derive(Clone, Copy, Debug)]
pub struct Identification<F, const N: usize> {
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

impl<F: Real, const N: usize> Default for Identification<F, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<F: Real, const N: usize> Identification<F, N> {
    /// An empty regression.
    pub fn new() -> Self {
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
    pub fn rows(&self) -> u16 {
        self.rows
    }

    /// Feeds the output y(j) (`None` if the sample was rejected or missed).
    /// `inputs` = [u(j−ρ−1), …, u(j−1)] are the inputs applied before it,
    /// `inputs_known` says whether all of them were applied by this
    /// controller. A row enters the regression when y(j−ρ−1) … y(j) are all
    /// valid and the inputs are known; a rejected sample thus drops the ρ+2
    /// rows that would contain it, and the window continues.
    ///
    /// Fixed cost: (ρ+1)(ρ+2)/2 differences and 2ρ+2 Givens rotations.
    pub fn push(&mut self, y: Option<F>, inputs: &[F; N], inputs_known: bool) {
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

    fn add_row(&mut self, a: &mut [F; N], inputs: &[F; N], mut t: F, y: F) {
        let mut b = *inputs;
        self.y_abs_max = self.y_abs_max.max(y.abs()).max(a[0].abs());
        for (i, (row11, row12)) in self.r11.iter_mut().zip(self.r12.iter_mut()).enumerate() {
            let (c, s) = givens(&mut row11[i], &mut a[i]);
            rotate(c, s, row11.iter_mut().zip(a.iter_mut()).skip(i + 1));
            rotate(c, s, row12.iter_mut().zip(b.iter_mut()));
            rotate(c, s, core::iter::once((&mut self.z1[i], &mut t)));
        }
        for (i, row22) in self.r22.iter_mut().enumerate() {
            let (c, s) = givens(&mut row22[i], &mut b[i]);
            rotate(c, s, row22.iter_mut().zip(b.iter_mut()).skip(i + 1));
            rotate(c, s, core::iter::once((&mut self.z2[i], &mut t)));
        }
        self.ss_res = self.ss_res + t * t;
        self.rows = self.rows.saturating_add(1);
    }

    /// ‖R̃‖_F·‖R̃⁻¹‖_F of the column-equilibrated factor R̃ = R·diag(1/‖col‖),
    /// in place (R is overwritten):
    /// [[A, B], [0, C]]⁻¹ = [[A⁻¹, −A⁻¹BC⁻¹], [0, C⁻¹]].
    fn equilibrated_condition(&mut self, norms: &[[F; N]; 2]) -> F {
        for row in self.r11.iter_mut() {
            for (x, n) in row.iter_mut().zip(norms[0].iter()) {
                *x = *x / *n;
            }
        }
        for (rb, rc) in self.r12.iter_mut().zip(self.r22.iter_mut()) {
            for ((x, y), n) in rb.iter_mut().zip(rc.iter_mut()).zip(norms[1].iter()) {
                *x = *x / *n;
                *y = *y / *n;
            }
        }
        let norm_r = frob2(&self.r11) + frob2(&self.r12) + frob2(&self.r22);
        invert_upper_in_place(&mut self.r22);
        // B ← B·C⁻¹, row by row (descending j reads only b[0..=j]).
        for b in self.r12.iter_mut() {
            for j in (0..N).rev() {
                let mut s = F::zero();
                for k in 0..j + 1 {
                    s = s + b[k] * self.r22[k][j];
                }
                b[j] = s;
            }
        }
        // B ← A⁻¹·B, column by column by back substitution.
        for c in 0..N {
            for i in (0..N).rev() {
                let mut s = self.r12[i][c];
                for k in (i + 1)..N {
                    s = s - self.r11[i][k] * self.r12[k][c];
                }
                self.r12[i][c] = s / self.r11[i][i];
            }
        }
        invert_upper_in_place(&mut self.r11);
        let norm_ri = frob2(&self.r11) + frob2(&self.r12) + frob2(&self.r22);
        (norm_r * norm_ri).sqrt()
    }

    /// Solves R·[x₁; x₂] = [b₁; b₂] by block back substitution (pivots
    /// non-zero: called only after the rank test).
    fn solve(&self, b1: &[F; N], b2: &[F; N]) -> ([F; N], [F; N]) {
        let x2 = back_substitute(&self.r22, b2);
        let mut rhs = *b1;
        for (r, row) in rhs.iter_mut().zip(self.r12.iter()) {
            *r = *r
                - row
                    .iter()
                    .zip(x2.iter())
                    .fold(F::zero(), |s, (a, b)| s + *a * *b);
        }
        (back_substitute(&self.r11, &rhs), x2)
    }

    /// The certificate of the rows so far, and the refusal if the data do
    /// not support a β̂ (`inv_gamma0` = ρ!/T^ρ).
    ///
    /// Fixed cost: two N×N triangular inversions and two N×N products,
    /// computed in place on the factor (which is consumed: the regression
    /// cannot take more rows afterwards), so no N×N temporaries are on the
    /// stack. Divides only by pivots that passed the rank test.
    pub fn certify(
        &mut self,
        inv_gamma0: F,
        acc: &Acceptance<F>,
    ) -> (Certificate<F>, Option<Refusal>) {
        let eps = F::epsilon();
        let rows = F::from_u32(u32::from(self.rows.max(1)));
        // Rotations preserve column norms: ‖𝒵₀ column c‖ = ‖R column c‖, and
        // ‖target‖² = ‖z‖² + Σ residual².
        let mut norms = [[F::zero(); N]; 2];
        for c in 0..N {
            let mut sa = F::zero();
            let mut sb = F::zero();
            for k in 0..N {
                sa = sa + self.r11[k][c] * self.r11[k][c];
                sb = sb + self.r12[k][c] * self.r12[k][c] + self.r22[k][c] * self.r22[k][c];
            }
            norms[0][c] = sa.sqrt();
            norms[1][c] = sb.sqrt();
        }
        let ss_target = self
            .z1
            .iter()
            .chain(self.z2.iter())
            .fold(self.ss_res, |s, &z| s + z * z);
        let independent = |d: F, n: F| d.abs() > acc.rank_tolerance * n && n > F::zero();
        let mut rank = 0u8;
        for i in 0..N {
            rank += u8::from(independent(self.r11[i][i], norms[0][i]));
            rank += u8::from(independent(self.r22[i][i], norms[1][i]));
        }
        let columns = (2 * N) as u8;
        let residual_rms = (self.ss_res / rows).sqrt();
        let target_rms = (ss_target / rows).sqrt();
        let residual_relative = if target_rms > F::zero() {
            residual_rms / target_rms
        } else {
            F::infinity()
        };
        let mut cert = Certificate {
            rank,
            columns,
            rows: self.rows,
            condition: F::infinity(),
            residual_rms,
            residual_relative,
            error_bound: F::infinity(),
            beta_hat: F::nan(),
        };
        if rank < columns {
            return (cert, Some(Refusal::RankDeficient { rank, columns }));
        }
        // θ by back substitution, and w = R⁻¹·e_last (for the residual term).
        let (t1, t2) = self.solve(&self.z1, &self.z2);
        let mut e_last = [F::zero(); N];
        e_last[N - 1] = F::one();
        let (w1, w2) = self.solve(&[F::zero(); N], &e_last);
        let beta_hat = t2[N - 1] * inv_gamma0;
        // First-order bound on |δθ_last|/|θ_last| (θ_last = z_last/R_ll and the
        // last row of R⁻¹ is e_lastᵀ/R_ll, so e_lastᵀA⁺ has norm 1/|R_ll|):
        // (‖δt‖ + Σ|θ_c|·‖δA_c‖ + ‖R⁻¹e_last‖·‖δA‖_F·‖r‖) / |z_last|,
        // with δy = max(ε·max|y|, resolution) per entry amplified by 2^i in ∇^i,
        // plus the solver's rounding (2ρ+2)·ε per column norm.
        let dy = (eps * self.y_abs_max).max(acc.y_resolution);
        let sqrt_l = rows.sqrt();
        let ne = eps * F::from_f64((2 * N) as f64);
        let two = F::from_f64(2.0);
        let mut amp = F::one();
        let mut sum_dtheta = F::zero();
        let mut da_f2 = F::zero();
        for i in 0..N {
            let da_y = sqrt_l * amp * dy + ne * norms[0][i];
            let da_u = ne * norms[1][i];
            sum_dtheta = sum_dtheta + t1[i].abs() * da_y + t2[i].abs() * da_u;
            da_f2 = da_f2 + da_y * da_y + da_u * da_u;
            amp = amp * two;
        }
        let dt = sqrt_l * amp * dy + ne * ss_target.sqrt();
        let w_norm = (w1
            .iter()
            .chain(w2.iter())
            .fold(F::zero(), |s, &v| s + v * v))
        .sqrt();
        let residual_term = w_norm * da_f2.sqrt() * self.ss_res.sqrt();
        let error_bound = (dt + sum_dtheta + residual_term) / self.z2[N - 1].abs();
        let condition = self.equilibrated_condition(&norms);
        cert.condition = condition;
        cert.error_bound = error_bound;
        cert.beta_hat = beta_hat;
        let refusal = if !(beta_hat.is_finite() && condition.is_finite() && error_bound.is_finite())
        {
            Some(Refusal::NotFinite)
        } else if error_bound > acc.max_error_bound {
            Some(Refusal::IllConditioned)
        } else if beta_hat.abs() < acc.beta_min {
            Some(Refusal::BetaTooSmall)
        } else {
            match acc.beta_sign {
                Some(Sign::Positive) if beta_hat < F::zero() => Some(Refusal::SignMismatch),
                Some(Sign::Negative) if beta_hat > F::zero() => Some(Refusal::SignMismatch),
                _ => None,
            }
        };
        (cert, refusal)
    }
}
