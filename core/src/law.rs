//! The feedback law u = β̂⁻¹(−α̂ + v), v = K·(ξ̂ − ξ_ref) + y_ref^(ρ)
//! (paper §IV and Theorem 1, extended by a reference), the gains, the
//! actuator limits and the safe action (set through [`crate::Settings`]).

use crate::{ConfigError, Real, Settings};
use nalgebra::Complex;

/// The gains K of the linear law v = K·(ξ̂ − ξ_ref) + y_ref^(ρ); `K[i]`
/// multiplies ξ̂ᵢ₊₁. The closed-loop characteristic polynomial of the
/// linearized chain is s^ρ − K\[ρ−1\]s^{ρ−1} − … − K\[0\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains<F, const RHO: usize>(pub [F; RHO]);

impl<F: Real, const RHO: usize> Gains<F, RHO> {
    /// The settings' gains: exactly ρ finite values.
    pub(crate) fn from_settings(s: &Settings<F>) -> Result<Self, ConfigError> {
        let g = Self(s.gain_array::<RHO>()?);
        g.validate()?;
        Ok(g)
    }

    /// Checks that every gain is finite.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.0.iter().all(|k| k.is_finite()) {
            Ok(())
        } else {
            Err(ConfigError::Gains)
        }
    }

    /// The gains that place the continuous-time closed-loop poles of the
    /// linearized chain at `poles` (s⁻¹): K\[i\] = −cᵢ where
    /// Π(s − λ) = s^ρ + c_{ρ−1}s^{ρ−1} + … + c₀. Complex poles must come in
    /// conjugate pairs. The paper's K = [−20, −10] ↔ poles −5 ± √5
    /// (−2.76, −7.24).
    ///
    /// ```
    /// use ddfl_core::Gains;
    /// use nalgebra::Complex;
    /// let s5 = 5f64.sqrt();
    /// let k = Gains::<f64, 2>::from_poles([Complex::new(-5.0 + s5, 0.0), Complex::new(-5.0 - s5, 0.0)]).unwrap();
    /// assert!((k.0[0] + 20.0).abs() < 1e-12 && (k.0[1] + 10.0).abs() < 1e-12);
    /// ```
    pub fn from_poles(poles: [Complex<F>; RHO]) -> Result<Self, ConfigError> {
        // Expand Π(s − λ) in f64: c[0..=RHO], monic, c[RHO] = 1.
        let mut c = [Complex::new(0.0f64, 0.0); 9];
        if RHO >= c.len() {
            return Err(ConfigError::Poles);
        }
        c[0] = Complex::new(1.0, 0.0);
        for (n, p) in poles.iter().enumerate() {
            let p = Complex::new(p.re.to_f64(), p.im.to_f64());
            if !(p.re.is_finite() && p.im.is_finite()) {
                return Err(ConfigError::Poles);
            }
            // Multiply by (s − p): new[k] = old[k−1] − p·old[k].
            for k in (0..=n + 1).rev() {
                let lower = if k > 0 {
                    c[k - 1]
                } else {
                    Complex::new(0.0, 0.0)
                };
                c[k] = lower - p * c[k];
            }
        }
        // Now c[k] is the coefficient of s^k.
        let scale = c
            .iter()
            .take(RHO)
            .fold(1.0f64, |m, x| m.max(libm::hypot(x.re, x.im)));
        let mut k = [F::zero(); RHO];
        for (ki, ci) in k.iter_mut().zip(c.iter()) {
            if ci.im.abs() > 1e-9 * scale {
                return Err(ConfigError::Poles);
            }
            *ki = F::from_f64(-ci.re);
        }
        let g = Self(k);
        g.validate().map_err(|_| ConfigError::Poles)?;
        Ok(g)
    }

    /// [`Gains::from_poles`] for real poles.
    pub fn from_real_poles(poles: [F; RHO]) -> Result<Self, ConfigError> {
        Self::from_poles(poles.map(|p| Complex::new(p, F::zero())))
    }
}

/// The reference trajectory at the current sample: ξ_ref =
/// (y_ref, ẏ_ref, …, y_ref^(ρ−1)) and the feed-forward y_ref^(ρ).
/// Zero by default (regulation to the origin, as in the paper).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference<F, const RHO: usize> {
    /// y_ref and its first ρ−1 derivatives.
    pub xi: [F; RHO],
    /// y_ref^(ρ), added to v.
    pub feedforward: F,
}

impl<F: Real, const RHO: usize> Default for Reference<F, RHO> {
    fn default() -> Self {
        Self {
            xi: [F::zero(); RHO],
            feedforward: F::zero(),
        }
    }
}

impl<F: Real, const RHO: usize> Reference<F, RHO> {
    /// The settings' reference: empty (regulation to 0) or ρ + 1 finite
    /// values.
    pub(crate) fn from_settings(s: &Settings<F>) -> Result<Self, ConfigError> {
        let r = match s.reference.len() {
            0 => Self::default(),
            n if n == RHO + 1 => {
                let mut xi = [F::zero(); RHO];
                xi.copy_from_slice(&s.reference[..RHO]);
                Self {
                    xi,
                    feedforward: s.reference[RHO],
                }
            }
            _ => return Err(ConfigError::Reference),
        };
        r.validate()?;
        Ok(r)
    }

    /// A constant set-point y_ref (derivatives zero).
    pub fn setpoint(y: F) -> Self {
        let mut r = Self::default();
        r.xi[0] = y;
        r
    }

    /// Checks that every value is finite.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.xi.iter().all(|x| x.is_finite()) && self.feedforward.is_finite() {
            Ok(())
        } else {
            Err(ConfigError::Reference)
        }
    }
}

/// Actuator limits. The applied u always lies in `[u_min, u_max]` and, with a
/// rate limit, within `rate·T` of the previous applied u.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Limits<F> {
    /// Lower limit (may be −∞).
    pub(crate) u_min: F,
    /// Upper limit (may be +∞), `> u_min`.
    pub(crate) u_max: F,
    /// Maximum |du/dt| in units of u per second, `> 0`; `None` = unlimited.
    pub(crate) rate: Option<F>,
    /// The input applied before the first sample (the "previous u" of
    /// sample 0, for hold and rate limit); inside the limits.
    pub(crate) u_initial: F,
}

impl<F: Real> Limits<F> {
    /// The settings' limits; the initial input defaults to 0 clamped into
    /// them.
    pub(crate) fn from_settings(s: &Settings<F>) -> Result<Self, ConfigError> {
        let u_initial = s.u_initial.unwrap_or_else(|| {
            // Plain comparisons: NaN limits are refused by `validate`.
            if F::zero() < s.u_min {
                s.u_min
            } else if F::zero() > s.u_max {
                s.u_max
            } else {
                F::zero()
            }
        });
        let limits = Self {
            u_min: s.u_min,
            u_max: s.u_max,
            rate: s.rate_limit,
            u_initial,
        };
        limits.validate()?;
        Ok(limits)
    }

    /// Checks `u_min < u_max` (no NaN), the rate and the initial input.
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        let rate_ok = self.rate.is_none_or(|r| r.is_finite() && r > F::zero());
        let init_ok = self.u_initial.is_finite()
            && self.u_initial >= self.u_min
            && self.u_initial <= self.u_max;
        if self.u_min < self.u_max && rate_ok && init_ok {
            Ok(())
        } else {
            Err(ConfigError::ActuatorLimits)
        }
    }
}

/// Plausibility bounds on y: a sample outside `[y_min, y_max]` is rejected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct OutputBounds<F> {
    pub(crate) y_min: F,
    pub(crate) y_max: F,
}

impl<F: Real> OutputBounds<F> {
    /// `y_min < y_max` (infinite allowed, NaN not).
    pub(crate) fn from_settings(s: &Settings<F>) -> Result<Self, ConfigError> {
        if s.y_min.is_nan() || s.y_max.is_nan() || s.y_min >= s.y_max {
            return Err(ConfigError::OutputBounds);
        }
        Ok(Self {
            y_min: s.y_min,
            y_max: s.y_max,
        })
    }
}

/// What the controller outputs when it cannot compute a control (rejected or
/// missed sample, window refilling, anomaly, refused identification).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum SafeAction<F> {
    /// Hold the last applied u.
    Hold,
    /// Apply this fixed u (inside the limits; the rate limit still applies).
    Fixed(F),
}

impl<F: Real> SafeAction<F> {
    /// Hold, or a finite fixed u inside the limits.
    pub(crate) fn from_settings(s: &Settings<F>) -> Result<Self, ConfigError> {
        match s.safe_u {
            None => Ok(Self::Hold),
            Some(u) if u.is_finite() && u >= s.u_min && u <= s.u_max => Ok(Self::Fixed(u)),
            Some(_) => Err(ConfigError::SafeOutput),
        }
    }
}
