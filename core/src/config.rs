//! The controller's fixed configuration: the validated [`Settings`] and the
//! model built from them, computed once. Everything the per-sample path
//! reads but never writes lives here; what changes from sample to sample is
//! the controller's state ([`crate::controller`]).

use crate::identification::Prior;
use crate::law::OutputBounds;
use crate::{
    Acceptance, ConfigError, Excitation, Gains, Limits, Model, ObserverModel, Real, Reference,
    SafeAction, Settings,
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
    pub(crate) bounds: OutputBounds<F>,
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
    /// Checks `settings` as a whole and builds the model. Each group is
    /// checked by its own type; the error names the first offending group,
    /// in this order: sample period, gains, reference, columns l, actuator
    /// limits, output bounds, safe output, excitation, the prior (β_min,
    /// β_max, robust mode's sign), acceptance thresholds, robust mode's
    /// observer, model. Never panics.
    pub fn new(s: &Settings<F>) -> Result<Self, ConfigError> {
        let t = s.sample_period;
        if !(t.is_finite() && t > F::zero()) {
            return Err(ConfigError::SamplePeriod);
        }
        let gains = Gains::from_settings(s)?;
        let reference = Reference::from_settings(s)?;
        let l = s.columns(RHO);
        if !(2 * N..=MAX_COLUMNS).contains(&l) {
            return Err(ConfigError::Columns);
        }
        let limits = Limits::from_settings(s)?;
        let bounds = OutputBounds::from_settings(s)?;
        let safe = SafeAction::from_settings(s)?;
        s.excitation.validate(s.u_min, s.u_max)?;
        let prior = Prior::from_settings(s)?;
        let acceptance = Acceptance::from_settings(s, &prior, 2 * N, l + RHO + 2)?;
        let observer = ObserverModel::from_settings(s, &prior)?;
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
            bounds,
            safe,
            excitation: s.excitation,
            seed: s.seed,
            acceptance,
            beta_prior: prior.robust_start(),
            observer,
            dither: {
                let a = s.dither_level();
                (a > F::zero()).then_some((a, s.dither_hold))
            },
            // `l` ≤ MAX_COLUMNS < 2^16, checked above.
            l: l as u16,
            rate_step,
        })
    }

    /// The model matrices built at construction (internal: see
    /// [`crate::internals`]).
    #[doc(hidden)]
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
