//! The persistently exciting input applied during the identification window
//! (paper §II-A and Proposition 1): a seeded Gaussian sequence (the paper uses
//! MATLAB's `randn`) or a pseudo-random binary sequence. Both are
//! reproducible from a 64-bit seed, `no_std`, and cost a fixed number of
//! operations per sample.

use crate::{ConfigError, Real};

/// The shape of the excitation input. Amplitudes are in the units of `u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Excitation<F> {
    /// u = mean + clamp(σ·n, −bound, +bound), n ~ N(0, 1) (inverse CDF of a
    /// 23-bit uniform).
    Gaussian {
        /// Offset (operating point) of the input.
        mean: F,
        /// Standard deviation σ > 0.
        std_dev: F,
        /// Clipping half-width > 0; `mean ± bound` must lie inside the
        /// actuator limits.
        bound: F,
    },
    /// u = mean ± amplitude from a maximal-length 31-bit LFSR
    /// (x³¹ + x²⁸ + 1), each bit held for `hold` samples.
    Prbs {
        /// Offset (operating point) of the input.
        mean: F,
        /// Amplitude > 0; `mean ± amplitude` must lie inside the limits.
        amplitude: F,
        /// Samples per bit, ≥ 1.
        hold: u16,
    },
}

impl<F: Real> Excitation<F> {
    /// The paper's excitation: unit-variance Gaussian, clipped at ±4σ.
    pub fn paper() -> Self {
        Self::Gaussian {
            mean: F::zero(),
            std_dev: F::one(),
            bound: F::from_f64(4.0),
        }
    }

    /// The interval `[lo, hi]` that every excitation sample lies in.
    pub fn range(&self) -> (F, F) {
        match *self {
            Self::Gaussian { mean, bound, .. } => (mean - bound, mean + bound),
            Self::Prbs {
                mean, amplitude, ..
            } => (mean - amplitude, mean + amplitude),
        }
    }

    /// Checks the parameters and that the range lies inside `[u_min, u_max]`.
    pub fn validate(&self, u_min: F, u_max: F) -> Result<(), ConfigError> {
        let ok = match *self {
            Self::Gaussian {
                mean,
                std_dev,
                bound,
            } => {
                mean.is_finite()
                    && std_dev.is_finite()
                    && std_dev > F::zero()
                    && bound.is_finite()
                    && bound > F::zero()
            }
            Self::Prbs {
                mean,
                amplitude,
                hold,
            } => mean.is_finite() && amplitude.is_finite() && amplitude > F::zero() && hold >= 1,
        };
        let (lo, hi) = self.range();
        if ok && lo >= u_min && hi <= u_max {
            Ok(())
        } else {
            Err(ConfigError::Excitation)
        }
    }
}

/// SplitMix64: a 64-bit generator with a full period, used to seed and to
/// drive the excitation. Reproducible on every target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator started from `seed`.
    pub const fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number (k + ½)/2²³ in (0, 1) from 23 random bits: exactly
    /// representable in f32 (24 significant bits), and so is 1 − p, so the
    /// tails of the quantile never see ln(0).
    #[inline]
    fn next_open01<F: Real>(&mut self) -> F {
        let bits = (self.next_u64() >> 41) as u32; // 23 bits
        (F::from_u32(bits) + F::from_f64(0.5)) * F::from_f64(1.0 / 8_388_608.0)
    }
}

/// The standard normal quantile Φ⁻¹(p), p in (0, 1), by Acklam's rational
/// approximations (relative error < 1.2e-9; below f32 resolution): one
/// branch per region, one `ln` and one `sqrt` in the tails, no loop and no
/// trigonometry.
fn normal_quantile<F: Real>(p: F) -> F {
    let c = F::from_f64;
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let p_low = c(0.02425);
    let tail = |q: F| {
        let num =
            ((((c(C[0]) * q + c(C[1])) * q + c(C[2])) * q + c(C[3])) * q + c(C[4])) * q + c(C[5]);
        let den = (((c(D[0]) * q + c(D[1])) * q + c(D[2])) * q + c(D[3])) * q + F::one();
        num / den
    };
    if p < p_low || p > F::one() - p_low {
        // One `ln` and one (inline, correctly rounded) square root for both
        // tails; the sign flip is exact.
        let (pt, sign) = if p < p_low {
            (p, F::one())
        } else {
            (F::one() - p, -F::one())
        };
        sign * tail((c(-2.0) * pt.ln()).root())
    } else {
        let q = p - c(0.5);
        let r = q * q;
        let num = (((((c(A[0]) * r + c(A[1])) * r + c(A[2])) * r + c(A[3])) * r + c(A[4])) * r
            + c(A[5]))
            * q;
        let den =
            ((((c(B[0]) * r + c(B[1])) * r + c(B[2])) * r + c(B[3])) * r + c(B[4])) * r + F::one();
        num / den
    }
}

/// The state of the excitation generator (the shape lives in the configuration).
#[derive(Clone, Copy, Debug)]
pub struct ExcitationSource<F> {
    _scalar: core::marker::PhantomData<F>,
    rng: SplitMix64,
    /// The PRBS register and hold counter.
    lfsr: u32,
    held: u16,
}

impl<F: Real> ExcitationSource<F> {
    /// A source seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        let mut rng = SplitMix64::new(seed);
        // A non-zero 31-bit LFSR state derived from the seed.
        let lfsr = ((rng.next_u64() >> 33) as u32 & 0x7FFF_FFFF) | 1;
        Self {
            _scalar: core::marker::PhantomData,
            rng,
            lfsr,
            held: 0,
        }
    }

    /// A standard normal variate: the quantile of a 23-bit uniform
    /// (|n| ≤ 5.3).
    fn normal(&mut self) -> F {
        normal_quantile(self.rng.next_open01())
    }

    /// The next sample of `shape`; always inside [`Excitation::range`].
    /// Fixed cost per call (at most one `ln` and one `sqrt`). Out of line,
    /// so that its frame is not added to its caller's.
    #[inline(never)]
    pub fn next_sample(&mut self, shape: &Excitation<F>) -> F {
        match *shape {
            Excitation::Gaussian {
                mean,
                std_dev,
                bound,
            } => {
                let n = self.normal() * std_dev;
                mean + n.max(-bound).min(bound)
            }
            Excitation::Prbs {
                mean,
                amplitude,
                hold,
            } => {
                if self.held == 0 {
                    let bit = ((self.lfsr >> 30) ^ (self.lfsr >> 27)) & 1;
                    self.lfsr = ((self.lfsr << 1) | bit) & 0x7FFF_FFFF;
                }
                self.held = if self.held + 1 >= hold {
                    0
                } else {
                    self.held + 1
                };
                if self.lfsr & 1 == 1 {
                    mean + amplitude
                } else {
                    mean - amplitude
                }
            }
        }
    }
}
