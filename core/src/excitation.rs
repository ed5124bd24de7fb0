//! The persistently exciting input applied during the identification window
//! (paper §II-A and Proposition 1): a seeded Gaussian sequence (the paper uses
//! MATLAB's `randn`) or a pseudo-random binary sequence. Both are
//! reproducible from a 64-bit seed, `no_std`, and cost a fixed number of
//! operations per sample.

use crate::{ConfigError, Real};

/// The shape of the excitation input. Amplitudes are in the units of `u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Excitation<F> {
    /// u = mean + clamp(σ·n, −bound, +bound), n ~ N(0, 1) (Box–Muller).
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

    /// A uniform number in (0, 1] with 24 random bits (exact in f32 and f64).
    #[inline]
    fn next_open01<F: Real>(&mut self) -> F {
        let bits = (self.next_u64() >> 40) as u32; // 24 bits
        F::from_f64(f64::from(bits) + 1.0) * F::from_f64(1.0 / 16_777_216.0)
    }
}

/// The state of the excitation generator (the shape lives in the configuration).
#[derive(Clone, Copy, Debug)]
pub struct ExcitationSource<F> {
    rng: SplitMix64,
    /// Box–Muller's second value, or the LFSR register and hold counter.
    spare: Option<F>,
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
            rng,
            spare: None,
            lfsr,
            held: 0,
        }
    }

    /// A standard normal variate (Box–Muller in the scalar type, both values
    /// used): one `ln`, one `sqrt` and one `sin_cos` per pair.
    fn normal(&mut self) -> F {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1: F = self.rng.next_open01();
        let u2: F = self.rng.next_open01();
        let r = (F::from_f64(-2.0) * u1.ln()).sqrt();
        let (s, c) = (F::from_f64(core::f64::consts::TAU) * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }

    /// The next sample of `shape`; always inside [`Excitation::range`].
    /// Fixed cost per call (at most one Box–Muller pair).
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
