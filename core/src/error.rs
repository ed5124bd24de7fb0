//! Configuration errors (construction time) and the reasons the controller
//! refuses to close the loop or rejects a sample (run time).

use core::fmt;

/// An invalid configuration, reported by [`crate::Config::new`] and
/// [`crate::Controller::new`] (and by [`crate::Controller::set_gains`],
/// [`crate::Controller::set_reference`] and [`crate::Gains::from_poles`]).
/// Nothing is built or changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ConfigError {
    /// `T` is not finite or not strictly positive, or so small that
    /// `T^ρ/ρ!` underflows in the scalar type.
    SamplePeriod,
    /// A gain of `K` is not finite, or the settings hold a number of gains
    /// other than ρ.
    Gains,
    /// The desired poles are not finite or not closed under conjugation.
    Poles,
    /// A reference value is not finite, or the settings' reference is
    /// neither empty nor ρ + 1 values.
    Reference,
    /// `u_min`/`u_max` are not finite or `u_min ≥ u_max`, or the rate limit
    /// or the initial input is invalid.
    ActuatorLimits,
    /// The plausibility bounds on `y` are NaN or `y_min ≥ y_max`.
    OutputBounds,
    /// The excitation's parameters are not finite or non-positive, or its
    /// range is not inside `[u_min, u_max]`.
    Excitation,
    /// The fixed safe output is not finite or outside `[u_min, u_max]`.
    SafeOutput,
    /// `β_min` is not finite or not strictly positive.
    BetaMin,
    /// One of the identification acceptance thresholds (rank tolerance,
    /// error bound, resolution, excitation timeout) is invalid.
    Acceptance,
    /// The number of identification columns l is outside
    /// 2ρ + 2 ..= [`crate::MAX_COLUMNS`].
    Columns,
    /// The prior on β is inconsistent: `beta_max` not finite or not above
    /// `beta_min`, or robust mode without a declared sign or a `beta_max`.
    Prior,
    /// A robust-mode setting is invalid: `alpha_drift` not finite and
    /// > 0, or a dither amplitude not finite and ≥ 0, or a dither hold of 0.
    Robust,
    /// The estimator's pseudo-inverse (OᵀO)⁻¹Oᵀ could not be formed (a
    /// vanishing pivot of the Vandermonde factor; not reachable for
    /// m ≥ ρ + 1, reported rather than assumed).
    Model,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::SamplePeriod => "sample period T must be finite and > 0 (and T^rho/rho! representable)",
            Self::Gains => "gains K must be rho finite values",
            Self::Poles => "poles must be finite and closed under complex conjugation",
            Self::Reference => "reference must be empty or rho + 1 finite values",
            Self::ActuatorLimits => "actuator limits need finite u_min < u_max, a finite rate limit > 0 and an initial u inside the limits",
            Self::OutputBounds => "output plausibility bounds need y_min < y_max (infinite allowed)",
            Self::Excitation => "excitation parameters must be finite, > 0, and its range inside [u_min, u_max]",
            Self::SafeOutput => "fixed safe output must be finite and inside [u_min, u_max]",
            Self::BetaMin => "beta_min must be finite and > 0",
            Self::Acceptance => "identification thresholds must be finite and > 0 (rank tolerance < 1, timeout >= l + rho + 2)",
            Self::Columns => "identification columns l must be in 2 rho + 2 ..= 60000",
            Self::Robust => "robust mode needs a finite alpha_drift > 0, a forgetting_time > 2T, a finite dither_amplitude >= 0, a dither_hold >= 1, a beta_accuracy > 0 and an exploration_time >= 0",
            Self::Model => "the estimator's pseudo-inverse could not be formed",
            Self::Prior => "the prior needs beta_min < beta_max (finite); robust mode needs beta_sign and beta_max",
        })
    }
}

impl core::error::Error for ConfigError {}

/// Why the identification certificate was refused; the controller then stays
/// in its safe state until [`crate::Controller::restart_excitation`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Refusal {
    /// The regression matrix 𝒵₀ is numerically rank deficient (e.g. constant
    /// excitation): `rank` of `columns` = 2ρ + 2.
    RankDeficient {
        /// Numerical rank found.
        rank: u8,
        /// Required rank 2ρ + 2.
        columns: u8,
    },
    /// The estimated relative error of β̂ (condition × data resolution)
    /// exceeds the configured bound: the data cannot determine β̂ in this
    /// scalar type.
    IllConditioned,
    /// β̂ (or an intermediate of the fit) is not finite.
    NotFinite,
    /// |β̂| is below the configured `β_min`.
    BetaTooSmall,
    /// The sign of β̂ contradicts the declared sign of β.
    SignMismatch,
    /// Too many rejected samples: the window did not complete within the
    /// configured number of excitation samples.
    ExcitationTimeout,
    /// The window does not fix the sign of β: |β̂| is within 4 statistical
    /// standard errors of 0 ([`crate::Certificate::beta_std_error`]).
    SignUncertain,
    /// |β̂| is above the prior's `beta_max`.
    OutsidePrior,
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::RankDeficient { rank, columns } => write!(
                f,
                "regression data rank deficient ({rank} of {columns}): excitation not persistently exciting"
            ),
            Self::IllConditioned => f.write_str("regression too ill-conditioned for the scalar type and data resolution"),
            Self::NotFinite => f.write_str("identified beta is not finite"),
            Self::BetaTooSmall => f.write_str("identified |beta| below beta_min"),
            Self::SignMismatch => f.write_str("identified beta has the wrong sign"),
            Self::ExcitationTimeout => f.write_str("excitation window did not complete (too many rejected samples)"),
            Self::SignUncertain => f.write_str("the data do not fix the sign of beta (|beta_hat| within 4 standard errors of 0)"),
            Self::OutsidePrior => f.write_str("identified |beta| above beta_max"),
        }
    }
}

impl core::error::Error for Refusal {}

/// What was wrong with one sample. The sample did not enter the window and
/// the output of that sample is the configured safe action.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum SampleFault {
    /// `y` was NaN or ±∞.
    NonFinite,
    /// `y` was outside the configured plausibility bounds.
    Implausible,
    /// The caller reported the sample as missed.
    Missed,
    /// A finite, plausible sample produced a non-finite intermediate (e.g.
    /// overflow); the anomaly flag is latched.
    Anomaly,
}

impl fmt::Display for SampleFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NonFinite => "non-finite measurement",
            Self::Implausible => "measurement outside plausibility bounds",
            Self::Missed => "missed sample",
            Self::Anomaly => "non-finite intermediate",
        })
    }
}
