//! The extended chain-of-integrators model of the paper's §V–VI for given
//! `T`, ρ and `m` (ERRATA items 2–4), and the backward-observability
//! estimator matrices built from it. Everything here is computed once, at
//! construction, in `f64`, and rounded once to the controller's scalar type.
//!
//! The extended state is x̄ = (ξ₁, …, ξ_ρ, ξ_{ρ+1} = α), `N = ρ + 1`:
//!
//! * Ā = exp(N_shift·T): upper-triangular Toeplitz, Ā\[i\]\[j\] = T^{j−i}/(j−i)!;
//! * B̄ = [T^ρ/ρ!, T^{ρ−1}/(ρ−1)!, …, T, 0]ᵀ, C = [1, 0, …, 0];
//! * O stacks C·Ā^{−j}, j = 0…m−1: O\[j\]\[i\] = (−jT)^i / i!;
//! * M (m × m): M\[r\]\[c\] = C·Ā^{−(r−c+1)}·B̄ for 1 ≤ c ≤ r, else 0, and
//!   C·Ā^{−s}·B̄ = (T^ρ/ρ!)·((1 − s)^ρ − (−s)^ρ);
//! * the estimator x̄̂(k) = (OᵀO)⁻¹Oᵀ (Y(k) + β̂·M·U(k−1)).
//!
//! Numerically, O = V·D with the integer Vandermonde matrix V\[j\]\[i\] = (−j)^i
//! and D = diag(T^i/i!), so (OᵀO)⁻¹Oᵀ = D⁻¹V⁺: the pseudo-inverse is taken of
//! the `T`-independent, column-equilibrated V by Householder QR (a fixed
//! number of operations, no iteration), and the ill-conditioning in `T` is
//! carried exactly by the diagonal scaling.

use crate::Real;
use nalgebra::SMatrix;

/// i! as `f64` (exact for the sizes used here).
pub(crate) fn factorial(i: usize) -> f64 {
    (1..=i).fold(1.0, |acc, k| acc * k as f64)
}

/// Entry (i, j) of Ā = exp(N·T) of the extended chain of integrators
/// (ERRATA item 3): T^{j−i}/(j−i)! on and above the diagonal, 0 below. The
/// one formula behind [`Model::a_bar`], the ADRC baseline's observer and the
/// naive reference implementation.
pub fn chain_a_bar(t: f64, i: usize, j: usize) -> f64 {
    if j >= i {
        libm::pow(t, (j - i) as f64) / factorial(j - i)
    } else {
        0.0
    }
}

/// Entry i of B̄ = [T^ρ/ρ!, T^{ρ−1}/(ρ−1)!, …, T, 0]ᵀ for relative degree
/// `rho` (ERRATA item 2; ρ + 1 entries, the last 0).
pub fn chain_b_bar(t: f64, rho: usize, i: usize) -> f64 {
    if i < rho {
        libm::pow(t, (rho - i) as f64) / factorial(rho - i)
    } else {
        0.0
    }
}

/// μ(s) = (1 − s)^ρ − (−s)^ρ, so that C·Ā^{−s}·B̄ = (T^ρ/ρ!)·μ(s).
fn mu(rho: usize, s: usize) -> f64 {
    let s = s as f64;
    libm::pow(1.0 - s, rho as f64) - libm::pow(-s, rho as f64)
}

/// The Moore–Penrose pseudo-inverse of a full-column-rank `M × N` matrix
/// (`M ≥ N`) by Householder QR: A⁺ = R⁻¹Qᵀ. Fixed operation count.
/// Returns `None` if a pivot of R vanishes (rank deficiency).
fn pinv_qr<const M: usize, const N: usize>(a: &[[f64; N]; M]) -> Option<[[f64; M]; N]> {
    let mut r = *a;
    // Qᵀ accumulated on the identity.
    let mut qt = [[0.0; M]; M];
    for (i, row) in qt.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for k in 0..N {
        let norm = libm::sqrt((k..M).map(|i| r[i][k] * r[i][k]).sum::<f64>());
        if norm == 0.0 {
            return None;
        }
        let alpha = if r[k][k] > 0.0 { -norm } else { norm };
        let mut v = [0.0; M];
        for i in k..M {
            v[i] = r[i][k];
        }
        v[k] -= alpha;
        let vnorm2: f64 = (k..M).map(|i| v[i] * v[i]).sum();
        if vnorm2 == 0.0 {
            continue;
        }
        for j in 0..N {
            let d: f64 = (k..M).map(|i| v[i] * r[i][j]).sum::<f64>() * 2.0 / vnorm2;
            for i in k..M {
                r[i][j] -= d * v[i];
            }
        }
        for j in 0..M {
            let d: f64 = (k..M).map(|i| v[i] * qt[i][j]).sum::<f64>() * 2.0 / vnorm2;
            for i in k..M {
                qt[i][j] -= d * v[i];
            }
        }
    }
    // Back substitution R x = (Qᵀ)_{0..N} for every column.
    let mut out = [[0.0; M]; N];
    for j in 0..M {
        for i in (0..N).rev() {
            let s: f64 = ((i + 1)..N).map(|c| r[i][c] * out[c][j]).sum();
            if r[i][i] == 0.0 {
                return None;
            }
            out[i][j] = (qt[i][j] - s) / r[i][i];
        }
    }
    Some(out)
}

/// The backward-observability estimator for given `T`, ρ = `RHO`, `N = ρ + 1`
/// and window `m = M`, precomputed in the layout the per-sample path uses.
///
/// Built once by [`Model::new`]; immutable afterwards.
#[derive(Clone, Copy, Debug)]
pub struct Model<F, const RHO: usize, const N: usize, const M: usize> {
    pub(crate) t: F,
    /// γ₀ = C·B̄ = T^ρ/ρ!, the first Markov parameter per unit β.
    pub(crate) gamma0: F,
    /// 1/γ₀ = ρ!/T^ρ.
    pub(crate) inv_gamma0: F,
    /// Column 0 of P = (OᵀO)⁻¹Oᵀ: `p0[i]` multiplies y(k) in x̄̂ᵢ(k).
    pub(crate) p0: [F; N],
    /// The other columns of P, shifted: `p_next[i][t] = P[i][t+1]`
    /// (multiplies y(k−1−t)); `p_next[i][M−1] = 0`.
    pub(crate) p_next: [[F; M]; N],
    /// (P·M) shifted by one column: `pm[i][j]` multiplies β̂·u(k−1−j) in
    /// x̄̂ᵢ(k); `pm[i][M−1] = 0`.
    pub(crate) pm: [[F; M]; N],
}

impl<F: Real, const RHO: usize, const N: usize, const M: usize> Model<F, RHO, N, M> {
    const SHAPE: () = {
        assert!(RHO >= 1, "relative degree rho must be at least 1");
        assert!(RHO <= 8, "relative degree rho above 8 is not supported");
        assert!(
            N == RHO + 1,
            "N must equal rho + 1 (the extended state dimension)"
        );
        assert!(
            M >= N,
            "the reconstruction window m must be at least rho + 1"
        );
    };

    /// Builds the model for sample period `t` (seconds).
    ///
    /// Errors: [`crate::ConfigError::SamplePeriod`] if `t` is not finite and
    /// positive, or if a matrix entry (∝ T^{−ρ}) is not representable in `F`;
    /// [`crate::ConfigError::Model`] if the pseudo-inverse fails.
    pub fn new(t: F) -> Result<Self, crate::ConfigError> {
        #[allow(clippy::let_unit_value)]
        let () = Self::SHAPE;
        let tf = t.to_f64();
        if !(tf.is_finite() && tf > 0.0) {
            return Err(crate::ConfigError::SamplePeriod);
        }
        // Column-equilibrated Vandermonde V'[j][i] = (−j/(m−1))^i.
        let h = (M - 1).max(1) as f64;
        let mut v = [[0.0f64; N]; M];
        for (j, row) in v.iter_mut().enumerate() {
            for (i, e) in row.iter_mut().enumerate() {
                *e = libm::pow(-(j as f64) / h, i as f64);
            }
        }
        let vp = pinv_qr(&v).ok_or(crate::ConfigError::Model)?;
        let gamma0 = libm::pow(tf, RHO as f64) / factorial(RHO);
        let mut p0 = [F::zero(); N];
        let mut p_next = [[F::zero(); M]; N];
        let mut pm = [[F::zero(); M]; N];
        for i in 0..N {
            // V⁺ = S·V'⁺ with S = diag(h^{−i}); P = D⁻¹·V⁺.
            let scale = factorial(i) / libm::pow(tf, i as f64) / libm::pow(h, i as f64);
            p0[i] = F::from_f64(scale * vp[i][0]);
            for j in 1..M {
                p_next[i][j - 1] = F::from_f64(scale * vp[i][j]);
            }
            for c in 1..M {
                let s: f64 = (c..M).map(|r| vp[i][r] * mu(RHO, r - c + 1)).sum();
                pm[i][c - 1] = F::from_f64(scale * gamma0 * s);
            }
        }
        let g = F::from_f64(gamma0);
        let ig = F::from_f64(1.0 / gamma0);
        let finite = p0
            .iter()
            .chain(p_next.iter().chain(pm.iter()).flatten())
            .all(|x| x.is_finite());
        if !(finite && g.is_normal() && ig.is_finite()) {
            return Err(crate::ConfigError::SamplePeriod);
        }
        Ok(Self {
            t,
            gamma0: g,
            inv_gamma0: ig,
            p0,
            p_next,
            pm,
        })
    }

    /// The sample period `T` in seconds.
    pub fn sample_period(&self) -> F {
        self.t
    }

    /// γ₀ = C·B̄ = T^ρ/ρ!: β̂ = (coefficient of u(j−1))/γ₀ (ERRATA item 5).
    pub fn markov_scale(&self) -> F {
        self.gamma0
    }

    /// The estimator matrix (OᵀO)⁻¹Oᵀ, (ρ+1) × m, as used (rounded to `F`).
    pub fn estimator(&self) -> SMatrix<F, N, M> {
        SMatrix::from_fn(|i, j| {
            if j == 0 {
                self.p0[i]
            } else {
                self.p_next[i][j - 1]
            }
        })
    }

    /// (OᵀO)⁻¹Oᵀ·M, (ρ+1) × m, as used (rounded to `F`); column 0 is zero
    /// because U(k−1) starts with a 0.
    pub fn estimator_times_m(&self) -> SMatrix<F, N, M> {
        SMatrix::from_fn(|i, j| if j == 0 { F::zero() } else { self.pm[i][j - 1] })
    }

    /// Ā = exp(N·T) in `f64` (ERRATA item 3).
    pub fn a_bar(&self) -> SMatrix<f64, N, N> {
        let t = self.t.to_f64();
        SMatrix::from_fn(|i, j| chain_a_bar(t, i, j))
    }

    /// B̄ = [T^ρ/ρ!, …, T, 0]ᵀ in `f64` (ERRATA item 2).
    pub fn b_bar(&self) -> SMatrix<f64, N, 1> {
        let t = self.t.to_f64();
        SMatrix::from_fn(|i, _| chain_b_bar(t, RHO, i))
    }

    /// The backward observability matrix O (m × (ρ+1)), rows C·Ā^{−j}, in `f64`.
    pub fn observability(&self) -> SMatrix<f64, M, N> {
        let t = self.t.to_f64();
        SMatrix::from_fn(|j, i| libm::pow(-(j as f64) * t, i as f64) / factorial(i))
    }

    /// The input matrix M (m × m) of Proposition 1 (ERRATA item 4), in `f64`.
    pub fn input_matrix(&self) -> SMatrix<f64, M, M> {
        let g = self.gamma0.to_f64();
        SMatrix::from_fn(|r, c| {
            if c >= 1 && c <= r {
                g * mu(RHO, r - c + 1)
            } else {
                0.0
            }
        })
    }
}
