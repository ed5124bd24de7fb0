//! The user-facing settings: one plain-data type that holds every parameter
//! a controller is built from, with the one copy of their defaults.
//!
//! [`Settings`] is what a user writes (in Rust, in a scenario file's
//! `[controller]` table through the optional `serde` feature, or through the
//! C ABI's config struct, which maps onto it field by field). It is checked
//! once, by [`crate::Config::new`], into the controller's validated
//! configuration; every error is a typed [`ConfigError`] that names the
//! offending group. Nothing in it is read per sample.

use crate::{ConfigError, Excitation, Real};

/// The largest relative degree a [`Settings`] can hold gains for (the
/// model supports ρ ≤ 8; the run-time shape table, [`crate::SHAPES`], ρ ≤ 4).
pub const MAX_RHO: usize = 8;

/// Gains K, one per ξᵢ (`K[i]` multiplies ξ̂ᵢ₊₁); exactly ρ entries.
pub type GainList<F> = heapless::Vec<F, MAX_RHO>;
/// The reference: empty (regulation to 0) or ρ + 1 entries, y_ref and its
/// first ρ−1 derivatives, then the feed-forward y_ref^(ρ).
pub type ReferenceList<F> = heapless::Vec<F, { MAX_RHO + 1 }>;

/// A declared sign of β. In a scenario file: `beta_sign = 1` or `-1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sign {
    /// β > 0.
    Positive,
    /// β < 0.
    Negative,
}

/// Which method runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum Mode {
    /// The paper's method as published: a window is accepted on the
    /// rounding certificate alone; a refusal holds the safe action.
    #[default]
    Paper,
    /// For real sensors (`core/src/observer.rs`, docs/robust-mode.md):
    /// the window must fix the sign of β statistically (|β̂| > 4
    /// standard errors, estimated from the regression residual), agree with
    /// the declared sign and lie inside the prior `[beta_min, beta_max]`;
    /// a refused window does not hold an open loop but starts the closed
    /// loop from its β̂ clamped into the prior. The loop then runs a Kalman
    /// filter on the extended chain (noise gain from the measured noise)
    /// and identifies β in closed loop by instrumental variables on a
    /// dither, accepted gated and bumpless. Needs `beta_sign` and a finite
    /// `beta_max`.
    Robust,
}

/// Every user-facing parameter of the controller, as plain data.
///
/// `Settings::new(T, &K)` gives the paper's defaults; change fields, then
/// build with [`crate::Controller::new`] (or [`crate::Config::new`]). The
/// field names are the scenario file's `[controller]` keys (`T` for the
/// sample period) and the C config's members.
///
/// ```
/// use ddfl_core::{Controller, Settings};
/// let mut s = Settings::new(0.02, &[-20.0, -10.0]);
/// s.u_min = -12.0;
/// s.u_max = 12.0;
/// s.safe_u = Some(0.0);
/// let ctl = Controller::<f32, 2, 3, 3>::new(&s).unwrap();
/// assert_eq!(ctl.config().columns(), 12); // the default l = 2·(2ρ + 2)
/// ```
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        bound(
            serialize = "F: Real + serde::Serialize",
            deserialize = "F: Real + serde::Deserialize<'de>"
        )
    )
)]
pub struct Settings<F> {
    /// Sample period `T` in seconds (> 0).
    #[cfg_attr(feature = "serde", serde(rename = "T"))]
    pub sample_period: F,
    /// Gains K of v = K·(ξ̂ − ξ_ref) + y_ref^(ρ): exactly ρ values. The
    /// closed-loop polynomial of the linearized chain is
    /// s^ρ − K\[ρ−1\]s^{ρ−1} − … − K\[0\] (see [`crate::Gains::from_poles`]).
    pub gains: GainList<F>,
    /// The reference: empty (the paper's regulation to 0) or ρ + 1 values
    /// (y_ref, ẏ_ref, …, y_ref^(ρ−1), then the feed-forward y_ref^(ρ)).
    #[cfg_attr(feature = "serde", serde(default))]
    pub reference: ReferenceList<F>,
    /// Identification columns l ≥ 2ρ + 2 (regression rows streamed over the
    /// excitation window, which lasts l + ρ + 2 samples). `None`: the
    /// default 2·(2ρ + 2), twice the minimum, so that the regression is
    /// over-determined (see [`Settings::columns`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub l: Option<u16>,
    /// Lower actuator limit (−∞: none).
    #[cfg_attr(feature = "serde", serde(default = "neg_inf"))]
    pub u_min: F,
    /// Upper actuator limit (+∞: none), `> u_min`.
    #[cfg_attr(feature = "serde", serde(default = "pos_inf"))]
    pub u_max: F,
    /// Maximum |du/dt| in units of u per second, `> 0`; `None`: unlimited.
    #[cfg_attr(feature = "serde", serde(default))]
    pub rate_limit: Option<F>,
    /// The input applied before the first sample (the "previous u" of
    /// sample 0, for hold and the rate limit). `None`: 0 clamped into
    /// `[u_min, u_max]`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub u_initial: Option<F>,
    /// Plausibility bounds on y: a sample outside `[y_min, y_max]` is
    /// rejected. Infinite by default (only NaN/±∞ are rejected).
    #[cfg_attr(feature = "serde", serde(default = "neg_inf"))]
    pub y_min: F,
    /// Upper plausibility bound on y.
    #[cfg_attr(feature = "serde", serde(default = "pos_inf"))]
    pub y_max: F,
    /// The output when no control can be computed: `None` holds the last
    /// applied u; `Some(u)` applies u (inside the limits).
    #[cfg_attr(feature = "serde", serde(default))]
    pub safe_u: Option<F>,
    /// The persistently exciting input of the identification window
    /// (default: the paper's unit Gaussian, clipped at ±4σ).
    #[cfg_attr(feature = "serde", serde(default))]
    pub excitation: Excitation<F>,
    /// Seed of the excitation (reproducible).
    #[cfg_attr(feature = "serde", serde(default = "one_u64"))]
    pub seed: u64,
    /// The method: `"paper"` (default) or `"robust"` (see [`Mode`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub mode: Mode,
    /// The sign of β if known: a β̂ of the other sign is refused.
    #[cfg_attr(feature = "serde", serde(default))]
    pub beta_sign: Option<Sign>,
    /// Refuse when |β̂| < `beta_min` (> 0). Default `1e-6`.
    #[cfg_attr(feature = "serde", serde(default = "default_beta_min"))]
    pub beta_min: F,
    /// Refuse when |β̂| > `beta_max` (the prior's upper bound, `> beta_min`);
    /// `None`: no upper bound. Required by [`Mode::Robust`], whose
    /// conservative start it is: after a refused window the law divides by
    /// `beta_max` until β̂ is accepted. Keep it within 10× of the true
    /// |β|: a start on 1/β_max is a loop gain β/β_max times the design's
    /// (docs/robust-mode.md measures where that start holds).
    #[cfg_attr(feature = "serde", serde(default))]
    pub beta_max: Option<F>,
    /// Robust mode: intensity q of the random walk that the Kalman filter
    /// assumes for α (E\[(α(t+h) − α(t))²\] = q·h, in (units of α)²/s;
    /// `> 0`). Larger tracks a faster-changing α at a higher noise gain.
    /// `None` (the default): derived at the hand-over from what the
    /// controller knows, q = 0.2·(β̂·a)²·ω_c, with a the excitation's level
    /// ([`Excitation::level`]) and ω_c = |K₀|^{1/ρ} the closed loop's
    /// bandwidth: α's changes over one closed-loop time constant are
    /// measured against the input's authority β̂·a, so that q carries the
    /// plant's units by construction; raised where needed (with the noise
    /// level measured) so that the filter's bandwidth is at least 2·ω_c.
    /// After the exploration time the derived q follows the innovations:
    /// lowered in steps while their low-frequency power shows α moving less
    /// than q assumes, raised back while it shows the filter lagging (at
    /// most to the derived value; the dither is off and β̂ holds while it
    /// is lower). A given value is used as given.
    #[cfg_attr(feature = "serde", serde(default))]
    pub alpha_drift: Option<F>,
    /// Robust mode: the memory of the closed-loop estimator of β, in
    /// seconds (forgetting factor λ = 1 − T/forgetting_time; `> 2T`): data
    /// older than this weigh less than 1/e. `None` (the default): 270
    /// closed-loop time constants, 270/ω_c. The forgetting is scaled by the
    /// dither's relative power (directional forgetting): with the dither at
    /// its tail the estimate holds rather than wanders.
    #[cfg_attr(feature = "serde", serde(default))]
    pub forgetting_time: Option<F>,
    /// Robust mode: amplitude of the dither added to the closed-loop input,
    /// a PRBS of ±`dither_amplitude` (units of u; `≥ 0`, 0 = off) that keeps
    /// the closed-loop data informative about β. `None` (the default): the
    /// excitation's level ([`Excitation::level`]), the input amplitude the
    /// window was identified with. Scaled down as β̂ becomes known (see
    /// `beta_accuracy`, `exploration_time`).
    #[cfg_attr(feature = "serde", serde(default))]
    pub dither_amplitude: Option<F>,
    /// Robust mode: the relative standard error of β̂ the closed-loop
    /// estimator aims at (`> 0`): the dither has its full amplitude until
    /// β̂ is known to this, then dies off as (SE/(beta_accuracy·|β̂|))⁸
    /// (the information already gathered is kept: the forgetting scales
    /// with the dither's power). Default 0.005.
    #[cfg_attr(feature = "serde", serde(default = "default_beta_accuracy"))]
    pub beta_accuracy: F,
    /// Robust mode: seconds of closed-loop operation with the full dither
    /// (`≥ 0`; counted up to 65,534 samples, where a longer time ends:
    /// 65.5 s at T = 1 ms); afterwards the dither drops to its tail, sized
    /// by the noise measured there (its closed-loop effect on y at DC half
    /// of σ̂; at most the full amplitude), so that the identification's
    /// excitation costs little in steady state and none noise-free. `None`
    /// (the default): 70 closed-loop time constants, 70/ω_c.
    #[cfg_attr(feature = "serde", serde(default))]
    pub exploration_time: Option<F>,
    /// Robust mode: samples per dither bit (its spectrum: ≥ 1; longer
    /// holds move the dither's power to lower frequencies). Default 5.
    #[cfg_attr(feature = "serde", serde(default = "default_dither_hold"))]
    pub dither_hold: u16,
    /// Resolution of the measurement y (e.g. one ADC step) used in the
    /// certificate's rounding term; `0`: only the scalar type's rounding.
    #[cfg_attr(feature = "serde", serde(default = "zero"))]
    pub y_resolution: F,
    /// Refuse when the certificate's estimated relative error of β̂ exceeds
    /// this. Default `0.05`.
    #[cfg_attr(feature = "serde", serde(default = "default_max_error_bound"))]
    pub max_error_bound: F,
    /// A column of 𝒵₀ counts as independent when |R_ii| > tol·‖column i‖.
    /// `None`: `200·(2ρ+2)·ε` of the scalar type.
    #[cfg_attr(feature = "serde", serde(default))]
    pub rank_tolerance: Option<F>,
    /// Refuse with [`crate::Refusal::ExcitationTimeout`] when the window has
    /// not completed after this many samples (bad samples drop rows);
    /// at least l + ρ + 2. Default 1000.
    #[cfg_attr(feature = "serde", serde(default = "default_max_excitation"))]
    pub max_excitation_samples: u32,
}

#[cfg(feature = "serde")]
fn neg_inf<F: Real>() -> F {
    F::neg_infinity()
}
#[cfg(feature = "serde")]
fn pos_inf<F: Real>() -> F {
    F::infinity()
}
#[cfg(feature = "serde")]
fn zero<F: Real>() -> F {
    F::zero()
}
#[cfg(feature = "serde")]
fn one_u64() -> u64 {
    1
}
fn default_beta_min<F: Real>() -> F {
    F::from_f64(1e-6)
}
fn default_max_error_bound<F: Real>() -> F {
    F::from_f64(0.05)
}
fn default_beta_accuracy<F: Real>() -> F {
    F::from_f64(0.005)
}
fn default_dither_hold() -> u16 {
    5
}
fn default_max_excitation() -> u32 {
    1000
}

impl<F: Real> Settings<F> {
    /// Robust mode's full dither amplitude (units of u): `dither_amplitude`,
    /// by default the excitation's level. One source for the controller's
    /// dither and for the tail's size per noise.
    pub(crate) fn dither_level(&self) -> F {
        self.dither_amplitude.unwrap_or(self.excitation.level())
    }

    /// The paper's defaults for sample period `t` and gains `k` (ρ values):
    /// unit Gaussian excitation clipped at ±4σ, seed 1, no actuator or
    /// plausibility limits, hold as the safe action, β_min = 1e-6, no
    /// declared sign, l = 2·(2ρ+2). More than [`MAX_RHO`] gains leave the
    /// list empty, which [`crate::Config::new`] refuses as
    /// [`ConfigError::Gains`].
    pub fn new(t: F, k: &[F]) -> Self {
        Self {
            sample_period: t,
            gains: GainList::from_slice(k).unwrap_or_default(),
            reference: ReferenceList::new(),
            l: None,
            u_min: F::neg_infinity(),
            u_max: F::infinity(),
            rate_limit: None,
            u_initial: None,
            y_min: F::neg_infinity(),
            y_max: F::infinity(),
            safe_u: None,
            excitation: Excitation::paper(),
            seed: 1,
            mode: Mode::Paper,
            beta_sign: None,
            beta_min: default_beta_min(),
            beta_max: None,
            alpha_drift: None,
            forgetting_time: None,
            dither_amplitude: None,
            dither_hold: default_dither_hold(),
            beta_accuracy: default_beta_accuracy(),
            exploration_time: None,
            y_resolution: F::zero(),
            max_error_bound: default_max_error_bound(),
            rank_tolerance: None,
            max_excitation_samples: default_max_excitation(),
        }
    }

    /// The identification columns l for relative degree `rho`: the setting,
    /// or the default 2·(2ρ+2).
    pub fn columns(&self, rho: usize) -> usize {
        match self.l {
            Some(l) => usize::from(l),
            None => 4 * rho + 4,
        }
    }

    /// The same settings in another scalar type (each value rounded to the
    /// nearest; used by hosts that read settings in f64 and run f32).
    pub fn to_scalar<G: Real>(&self) -> Settings<G> {
        let c = |x: F| G::from_f64(x.to_f64());
        Settings {
            sample_period: c(self.sample_period),
            gains: self.gains.iter().map(|x| c(*x)).collect(),
            reference: self.reference.iter().map(|x| c(*x)).collect(),
            l: self.l,
            u_min: c(self.u_min),
            u_max: c(self.u_max),
            rate_limit: self.rate_limit.map(c),
            u_initial: self.u_initial.map(c),
            y_min: c(self.y_min),
            y_max: c(self.y_max),
            safe_u: self.safe_u.map(c),
            excitation: self.excitation.to_scalar(),
            seed: self.seed,
            mode: self.mode,
            beta_sign: self.beta_sign,
            beta_min: c(self.beta_min),
            beta_max: self.beta_max.map(c),
            alpha_drift: self.alpha_drift.map(c),
            forgetting_time: self.forgetting_time.map(c),
            dither_amplitude: self.dither_amplitude.map(c),
            dither_hold: self.dither_hold,
            beta_accuracy: c(self.beta_accuracy),
            exploration_time: self.exploration_time.map(c),
            y_resolution: c(self.y_resolution),
            max_error_bound: c(self.max_error_bound),
            rank_tolerance: self.rank_tolerance.map(c),
            max_excitation_samples: self.max_excitation_samples,
        }
    }

    /// The gains as an array of ρ values, or [`ConfigError::Gains`] if the
    /// list has another length or a value is not finite.
    pub(crate) fn gain_array<const RHO: usize>(&self) -> Result<[F; RHO], ConfigError> {
        if self.gains.len() != RHO {
            return Err(ConfigError::Gains);
        }
        let mut k = [F::zero(); RHO];
        k.copy_from_slice(&self.gains);
        Ok(k)
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for Sign {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_i8(match self {
            Self::Positive => 1,
            Self::Negative => -1,
        })
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for Sign {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match i64::deserialize(d)? {
            1 => Ok(Self::Positive),
            -1 => Ok(Self::Negative),
            s => Err(serde::de::Error::custom(format_args!(
                "beta_sign: expected 1 or -1, got {s}"
            ))),
        }
    }
}
