//! The controller's fixed configuration: the validated [`Settings`] and the
//! model built from them, computed once. Everything the per-sample path
//! reads but never writes lives here; what changes from sample to sample is
//! the controller's state ([`crate::controller`]).

use crate::{
    Acceptance, ConfigError, Excitation, Gains, Limits, Mode, Model, ObserverModel, Real,
    Reference, SafeAction, Settings, Sign,
};

/// The validated, immutable configuration of a controller of relative
/// degree `RHO` (`N = ρ + 1`) and reconstruction window `M`: the model
/// matrices (depending on T, ρ, m only) and every setting in its typed,
/// checked form. Built once by [`Config::new`]; a controller's
/// [`crate::Controller::reset`] keeps it and rebuilds only the state.
#[derive(Clone, Copy, Debug)]
pub struct Config<F, const RHO: usize, const N: usize, const M: usize> {
    pub(crate) model: Model<F, RHO, N, M>,
    pub(crate) gains: Gains<F, RHO>,
    pub(crate) reference: Reference<F, RHO>,
    pub(crate) limits: Limits<F>,
    pub(crate) y_min: F,
    pub(crate) y_max: F,
    pub(crate) safe: SafeAction<F>,
    pub(crate) excitation: Excitation<F>,
    pub(crate) seed: u64,
    pub(crate) acceptance: Acceptance<F>,
    /// Robust mode: the conservative β of the prior used when a window is
    /// refused (sign·β_max); `None` in paper mode.
    pub(crate) beta_prior: Option<F>,
    /// Robust mode's Kalman-filter constants.
    pub(crate) observer: ObserverModel<F, N>,
    /// Robust mode's dither, a PRBS of ±amplitude with each bit held for
    /// `hold` samples; `None` when off.
    pub(crate) dither: Option<(F, u16)>,
    /// Identification columns l.
    pub(crate) l: u16,
    /// rate·T, or +∞.
    pub(crate) rate_step: F,
}

/// The largest number of identification columns l (the regression's row
/// counter is 16 bits).
pub const MAX_COLUMNS: usize = 60_000;

impl<F: Real, const RHO: usize, const N: usize, const M: usize> Config<F, RHO, N, M> {
    /// Checks `settings` as a whole and builds the model. The error names
    /// the first offending group, in this order: sample period, gains,
    /// reference, columns l, actuator limits, output bounds, safe output,
    /// excitation, β_min, prior (β_max, robust mode's sign), acceptance
    /// thresholds, model. Never panics.
    pub fn new(s: &Settings<F>) -> Result<Self, ConfigError> {
        let t = s.sample_period;
        if !(t.is_finite() && t > F::zero()) {
            return Err(ConfigError::SamplePeriod);
        }
        let gains = Gains(s.gain_array::<RHO>()?);
        gains.validate()?;
        let reference = match s.reference.len() {
            0 => Reference::default(),
            n if n == RHO + 1 => {
                let mut xi = [F::zero(); RHO];
                xi.copy_from_slice(&s.reference[..RHO]);
                Reference {
                    xi,
                    feedforward: s.reference[RHO],
                }
            }
            _ => return Err(ConfigError::Reference),
        };
        reference.validate()?;
        let l = s.columns(RHO);
        if !(2 * N..=MAX_COLUMNS).contains(&l) {
            return Err(ConfigError::Columns);
        }
        let u_initial = s.u_initial.unwrap_or_else(|| {
            // 0 clamped into the limits (plain comparisons: NaN limits are
            // refused by the limits' own check just below).
            if F::zero() < s.u_min {
                s.u_min
            } else if F::zero() > s.u_max {
                s.u_max
            } else {
                F::zero()
            }
        });
        let limits = Limits {
            u_min: s.u_min,
            u_max: s.u_max,
            rate: s.rate_limit,
            u_initial,
        };
        limits.validate()?;
        if s.y_min.is_nan() || s.y_max.is_nan() || s.y_min >= s.y_max {
            return Err(ConfigError::OutputBounds);
        }
        let safe = match s.safe_u {
            None => SafeAction::Hold,
            Some(u) if u.is_finite() && u >= s.u_min && u <= s.u_max => SafeAction::Fixed(u),
            Some(_) => return Err(ConfigError::SafeOutput),
        };
        s.excitation.validate(s.u_min, s.u_max)?;
        if !(s.beta_min.is_finite() && s.beta_min > F::zero()) {
            return Err(ConfigError::BetaMin);
        }
        let beta_max = s.beta_max.unwrap_or(F::infinity());
        if s.beta_max
            .is_some_and(|b| !(b.is_finite() && b > s.beta_min))
        {
            return Err(ConfigError::Prior);
        }
        let beta_prior = match (s.mode, s.beta_sign, s.beta_max) {
            (Mode::Paper, _, _) => None,
            (Mode::Robust, Some(Sign::Positive), Some(b)) => Some(b),
            (Mode::Robust, Some(Sign::Negative), Some(b)) => Some(-b),
            (Mode::Robust, _, _) => return Err(ConfigError::Prior),
        };
        let acceptance = Acceptance {
            rank_tolerance: s
                .rank_tolerance
                .unwrap_or_else(|| F::from_f64(200.0 * (2 * N) as f64) * F::epsilon()),
            max_error_bound: s.max_error_bound,
            y_resolution: s.y_resolution,
            beta_min: s.beta_min,
            beta_max,
            require_sign: s.mode == Mode::Robust,
            beta_sign: s.beta_sign,
            max_excitation_samples: s.max_excitation_samples,
        };
        acceptance.validate(l + RHO + 2)?;
        let robust_ok = s.alpha_drift.is_finite()
            && s.alpha_drift > F::zero()
            && s.forgetting_time.is_finite()
            && s.forgetting_time > F::from_f64(2.0) * t
            && s.dither_amplitude.is_finite()
            && s.dither_amplitude >= F::zero()
            && s.dither_hold >= 1
            && s.beta_accuracy.is_finite()
            && s.beta_accuracy > F::zero()
            && s.exploration_time.is_finite()
            && s.exploration_time >= F::zero();
        if !robust_ok {
            return Err(ConfigError::Robust);
        }
        let dither =
            (s.dither_amplitude > F::zero()).then_some((s.dither_amplitude, s.dither_hold));
        let observer = ObserverModel::new(s, beta_max);
        let model = Model::new(t)?;
        let rate_step = match limits.rate {
            Some(r) => r * t,
            None => F::infinity(),
        };
        Ok(Self {
            model,
            gains,
            reference,
            limits,
            y_min: s.y_min,
            y_max: s.y_max,
            safe,
            excitation: s.excitation,
            seed: s.seed,
            acceptance,
            beta_prior,
            observer,
            dither,
            // `l` ≤ MAX_COLUMNS < 2^16, checked above.
            l: l as u16,
            rate_step,
        })
    }

    /// The model matrices built at construction.
    pub fn model(&self) -> &Model<F, RHO, N, M> {
        &self.model
    }

    /// The identification columns l in force.
    pub fn columns(&self) -> usize {
        usize::from(self.l)
    }

    /// The gains in force.
    pub fn gains(&self) -> Gains<F, RHO> {
        self.gains
    }

    /// The reference in force.
    pub fn reference(&self) -> Reference<F, RHO> {
        self.reference
    }
}
