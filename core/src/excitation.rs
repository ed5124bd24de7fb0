//! The persistently exciting input applied during the identification window
//! (paper §II-A and Proposition 1): a seeded Gaussian sequence (the paper uses
//! MATLAB's `randn`) or a pseudo-random binary sequence. Both are
//! reproducible from a 64-bit seed, `no_std`, and cost a fixed number of
//! operations per sample.

use crate::{ConfigError, Real};

/// The shape of the excitation input. Amplitudes are in the units of `u`.
///
/// In a scenario file: `excitation = { kind = "gaussian", std_dev = 1.0,
/// bound = 4.0 }` or `{ kind = "prbs", amplitude = 1.0, hold = 2 }`
/// (`mean` defaults to 0, `hold` to 1).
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

/// The table form of [`Excitation`] in scenario files: flat, tagged by
/// `kind` (an internally tagged serde enum would need `alloc`).
#[cfg(feature = "serde")]
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, rename = "excitation")]
struct ExcitationTable<F> {
    kind: ExcitationKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mean: Option<F>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    std_dev: Option<F>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bound: Option<F>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    amplitude: Option<F>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    hold: Option<u16>,
}

#[cfg(feature = "serde")]
#[derive(Clone, Copy, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
enum ExcitationKind {
    Gaussian,
    Prbs,
}

#[cfg(feature = "serde")]
impl<F: Real + serde::Serialize> serde::Serialize for Excitation<F> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let t = match *self {
            Self::Gaussian {
                mean,
                std_dev,
                bound,
            } => ExcitationTable {
                kind: ExcitationKind::Gaussian,
                mean: Some(mean),
                std_dev: Some(std_dev),
                bound: Some(bound),
                amplitude: None,
                hold: None,
            },
            Self::Prbs {
                mean,
                amplitude,
                hold,
            } => ExcitationTable {
                kind: ExcitationKind::Prbs,
                mean: Some(mean),
                std_dev: None,
                bound: None,
                amplitude: Some(amplitude),
                hold: Some(hold),
            },
        };
        t.serialize(s)
    }
}

#[cfg(feature = "serde")]
impl<'de, F: Real + serde::Deserialize<'de>> serde::Deserialize<'de> for Excitation<F> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let t = ExcitationTable::<F>::deserialize(d)?;
        let need =
            |v: Option<F>, name: &'static str| v.ok_or_else(|| D::Error::missing_field(name));
        let mean = t.mean.unwrap_or_else(F::zero);
        match t.kind {
            ExcitationKind::Gaussian => {
                if t.amplitude.is_some() || t.hold.is_some() {
                    return Err(D::Error::custom(
                        "a gaussian excitation takes mean, std_dev and bound (amplitude and hold are prbs fields)",
                    ));
                }
                Ok(Self::Gaussian {
                    mean,
                    std_dev: need(t.std_dev, "std_dev")?,
                    bound: need(t.bound, "bound")?,
                })
            }
            ExcitationKind::Prbs => {
                if t.std_dev.is_some() || t.bound.is_some() {
                    return Err(D::Error::custom(
                        "a prbs excitation takes mean, amplitude and hold (std_dev and bound are gaussian fields)",
                    ));
                }
                Ok(Self::Prbs {
                    mean,
                    amplitude: need(t.amplitude, "amplitude")?,
                    hold: t.hold.unwrap_or(1),
                })
            }
        }
    }
}

impl<F: Real> Default for Excitation<F> {
    /// The paper's excitation ([`Excitation::paper`]).
    fn default() -> Self {
        Self::paper()
    }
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

    /// The excitation's level: σ of the Gaussian, the PRBS's amplitude
    /// (units of u). Robust mode sizes its dither, and measures α's drift,
    /// by it.
    pub fn level(&self) -> F {
        match *self {
            Self::Gaussian { std_dev, .. } => std_dev,
            Self::Prbs { amplitude, .. } => amplitude,
        }
    }

    /// The same shape in another scalar type (values rounded to nearest).
    pub fn to_scalar<G: Real>(&self) -> Excitation<G> {
        let c = |x: F| G::from_f64(x.to_f64());
        match *self {
            Self::Gaussian {
                mean,
                std_dev,
                bound,
            } => Excitation::Gaussian {
                mean: c(mean),
                std_dev: c(std_dev),
                bound: c(bound),
            },
            Self::Prbs {
                mean,
                amplitude,
                hold,
            } => Excitation::Prbs {
                mean: c(mean),
                amplitude: c(amplitude),
                hold,
            },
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
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator started from `seed`.
    pub(crate) const fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    #[inline]
    pub(crate) fn next_u64(&mut self) -> u64 {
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
pub(crate) struct ExcitationSource<F> {
    _scalar: core::marker::PhantomData<F>,
    rng: SplitMix64,
    /// The PRBS register and hold counter.
    lfsr: u32,
    held: u16,
}

impl<F: Real> ExcitationSource<F> {
    /// A source seeded with `seed`.
    pub(crate) fn new(seed: u64) -> Self {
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

    /// The next bit of the PRBS, each held for `hold` samples (the same
    /// register and counter as [`Excitation::Prbs`]): inline and call-free,
    /// for robust mode's dither.
    #[inline(always)]
    pub(crate) fn prbs_bit(&mut self, hold: u16) -> bool {
        if self.held == 0 {
            let bit = ((self.lfsr >> 30) ^ (self.lfsr >> 27)) & 1;
            self.lfsr = ((self.lfsr << 1) | bit) & 0x7FFF_FFFF;
        }
        self.held = if self.held + 1 >= hold {
            0
        } else {
            self.held + 1
        };
        self.lfsr & 1 == 1
    }

    /// The next sample of `shape`; always inside [`Excitation::range`].
    /// Fixed cost per call (at most one `ln` and one `sqrt`). Out of line,
    /// so that its frame is not added to its caller's.
    #[inline(never)]
    pub(crate) fn next_sample(&mut self, shape: &Excitation<F>) -> F {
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
                if self.prbs_bit(hold) {
                    mean + amplitude
                } else {
                    mean - amplitude
                }
            }
        }
    }
}

/// The excitation is reproducible from its seed and has the statistics it
/// claims (n = 200 000: the standard error of the mean is 1/√n ≈ 0.0022
/// and of the variance √(2/n) ≈ 0.0032; bounds are ~4.5 σ).
#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64 is Vigna's reference generator: from seed 0 its first
    /// outputs are the published test values.
    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(r.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn gaussian_is_standard_normal_and_reproducible() {
        let shape = Excitation::Gaussian {
            mean: 0.0,
            std_dev: 1.0,
            bound: 10.0,
        };
        let n = 200_000;
        let mut s = ExcitationSource::<f64>::new(42);
        let v: Vec<f64> = (0..n).map(|_| s.next_sample(&shape)).collect();
        let mean = v.iter().sum::<f64>() / n as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let tail = v.iter().filter(|x| x.abs() > 1.96).count() as f64 / n as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "variance {var}");
        assert!((tail - 0.05).abs() < 0.003, "P(|n| > 1.96) = {tail}");
        let mut again = ExcitationSource::<f64>::new(42);
        assert!(v.iter().take(100).all(|&x| x == again.next_sample(&shape)));
        let mut other = ExcitationSource::<f64>::new(43);
        assert!(v.iter().take(100).any(|&x| x != other.next_sample(&shape)));
        // f32 draws the same uniforms: the same sequence up to f32 rounding. The
        // rational's coefficients (up to ≈ 3e2) cancel to O(1), so f32 loses
        // ≈ 3e2·ε₃₂·|x| ≈ 1e-4 at |x| ≈ 5.
        let mut s32 = ExcitationSource::<f32>::new(42);
        let d = v
            .iter()
            .take(1000)
            .map(|&x| {
                (x - f64::from(s32.next_sample(&Excitation::Gaussian {
                    mean: 0.0,
                    std_dev: 1.0,
                    bound: 10.0,
                })))
                .abs()
            })
            .fold(0.0, f64::max);
        assert!(d < 1e-3, "max |f32 - f64| = {d:e}");
    }

    #[test]
    fn prbs_is_balanced_and_holds_its_bits() {
        let shape = Excitation::Prbs {
            mean: 0.5,
            amplitude: 2.0,
            hold: 3,
        };
        let mut s = ExcitationSource::<f64>::new(7);
        let v: Vec<f64> = (0..30_000).map(|_| s.next_sample(&shape)).collect();
        assert!(v.iter().all(|&x| x == 2.5 || x == -1.5));
        let high = v.iter().filter(|&&x| x > 0.5).count() as f64 / v.len() as f64;
        assert!((high - 0.5).abs() < 0.02, "{high}");
        for chunk in v.chunks_exact(3) {
            assert!(
                chunk[0] == chunk[1] && chunk[1] == chunk[2],
                "bit not held for 3 samples"
            );
        }
    }
}
