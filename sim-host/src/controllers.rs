//! The controllers a simulation can drive, behind one object-safe trait:
//! ddfl-core (any supported scalar and shape, chosen at run time), and the
//! baselines in [`crate::baselines`].

use crate::plant::{Truth, MAX_PART};
use ddfl_core::{ConfigError, Controller, Phase, Real, Refusal, SampleFault, Settings, ShapeTable};
use std::hint::black_box;
use std::time::Instant;

/// The phase of a step, without payload.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PhaseTag {
    /// Identification window.
    Exciting,
    /// Closed loop.
    Running,
    /// Closed loop suspended after rejected samples.
    Recovering,
    /// Identification refused.
    Refused,
}

impl PhaseTag {
    /// All phases, in report order.
    pub const ALL: [PhaseTag; 4] = [
        Self::Exciting,
        Self::Running,
        Self::Recovering,
        Self::Refused,
    ];
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Exciting => "exciting",
            Self::Running => "running",
            Self::Recovering => "recovering",
            Self::Refused => "refused",
        }
    }
}

/// What one controller step reported.
#[derive(Clone, Copy, Debug, Default)]
pub struct StepReport {
    /// Applied input.
    pub u: f64,
    /// Phase after the step (`None` for controllers without phases).
    pub phase: Option<PhaseTag>,
    /// Whether this sample was the hand-over (identification completed).
    pub handover: bool,
    /// ξ̂ (first ρ entries) when available.
    pub xi_hat: Option<[f64; MAX_PART]>,
    /// α̂ when available.
    pub alpha_hat: Option<f64>,
    /// β̂ once identified.
    pub beta_hat: Option<f64>,
    /// The β the law divides by (robust mode: the gated upper confidence
    /// bound; paper mode: β̂).
    pub beta_law: Option<f64>,
    /// Robust mode: the estimated measurement-noise level σ̂.
    pub noise_level: Option<f64>,
    /// The fault of this sample.
    pub fault: Option<SampleFault>,
    /// Wall time of the controller call itself, ns.
    pub ns: u64,
    /// The certificate's error bound on β̂, once identified or refused.
    pub beta_error_bound: Option<f64>,
    /// The refusal, if the identification was refused.
    pub refusal: Option<Refusal>,
    /// Robust mode: the loop runs on the conservative prior after a refusal.
    pub beta_from_prior: bool,
    /// Robust mode: the β the filter predicts with.
    pub beta_filter: Option<f64>,
    /// Robust mode: the amplitude of the dither's next draw.
    pub dither_amplitude: Option<f64>,
    /// The identification window's β̂ and its statistical standard error
    /// (the certificate's), once the window has completed.
    pub window_beta: Option<(f64, f64)>,
}

/// A sampled-data controller: one call per sample, given y(kT) (or `None`
/// for a missed sample). `truth` is for the oracle baseline only; ddfl
/// ignores it.
pub trait SampledController: Send {
    /// A name for reports.
    fn name(&self) -> String;
    /// One sample.
    fn step(&mut self, y: Option<f64>, truth: &Truth) -> StepReport;
    /// Replays a logged sample: y and the input that was actually applied.
    /// Returns the u this controller would have commanded and its report.
    /// Controllers that cannot replay return `None`.
    fn replay(&mut self, _y: Option<f64>, _u_applied: f64) -> Option<(f64, StepReport)> {
        None
    }
}

/// Scalar type of the core.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scalar {
    /// Single precision (the Cortex-M4F's FPU).
    F32,
    /// Double precision.
    #[default]
    F64,
}

/// A ddfl controller to build at run time: the shape (scalar type, ρ, m:
/// the const parameters of [`Controller`]) and the core's [`Settings`].
///
/// In a scenario file this is the `[controller]` table: the keys `scalar`
/// (`"f32"` or `"f64"`, default f64), `rho` and `m`, and every field of
/// [`Settings`] under its own name (`T`, `gains`, `l`, `excitation`, …,
/// with the core's defaults). A setting added to the core is a key here
/// with no change to the simulator.
#[derive(Clone, Debug, PartialEq)]
pub struct DdflSpec {
    /// Scalar type.
    pub scalar: Scalar,
    /// Relative degree ρ.
    pub rho: usize,
    /// Reconstruction window m.
    pub m: usize,
    /// Everything else: the core's settings (in f64; rounded once to the
    /// scalar type when the controller is built).
    pub settings: Settings<f64>,
}

/// The shape keys of the `[controller]` table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ShapeKeys {
    #[serde(default)]
    scalar: Scalar,
    rho: usize,
    #[serde(default)]
    m: Option<usize>,
}

/// Robust mode's reconstruction window when `m` is left out: the minimal
/// ρ + 1 for ρ ≤ 2, 3ρ + 3 for ρ ≥ 3 (12 and 15; at most the core's 16,
/// below the default l = 4ρ + 4). It only starts the filter at the
/// hand-over. For ρ ≥ 3 the minimal window's α̂ carries
/// σ·√C(2ρ, ρ)/T^ρ of noise (√70 for ρ = 4) into the first u's, which lost
/// runs and made the start tens of times the ADRC's; a least-squares fit
/// over 3ρ + 3 samples does not. For ρ ≤ 2 the longer fit changed no noisy
/// result and its bias cost the noise-free band with missed samples
/// (docs/decisions.md, "The hand-over's reconstruction window").
pub fn robust_default_m(rho: usize) -> usize {
    if rho <= 2 {
        rho + 1
    } else {
        3 * rho + 3
    }
}

impl<'de> serde::Deserialize<'de> for DdflSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let mut table = toml::Table::deserialize(d)?;
        let mut shape = toml::Table::new();
        for key in ["scalar", "rho", "m"] {
            if let Some(v) = table.remove(key) {
                shape.insert(key.into(), v);
            }
        }
        let keys = ShapeKeys::deserialize(toml::Value::Table(shape)).map_err(D::Error::custom)?;
        let settings =
            Settings::<f64>::deserialize(toml::Value::Table(table)).map_err(D::Error::custom)?;
        let m = match (keys.m, settings.mode) {
            (Some(m), _) => m,
            (None, ddfl_core::Mode::Robust) => robust_default_m(keys.rho),
            (None, _) => {
                return Err(D::Error::custom(
                    "controller.m: required in paper mode (robust mode chooses m = rho + 1, or 3*rho + 3 from rho = 3)",
                ))
            }
        };
        Ok(Self {
            scalar: keys.scalar,
            rho: keys.rho,
            m,
            settings,
        })
    }
}

impl serde::Serialize for DdflSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(serde::Serialize)]
        struct Flat<'a> {
            scalar: Scalar,
            rho: usize,
            m: usize,
            #[serde(flatten)]
            settings: &'a Settings<f64>,
        }
        Flat {
            scalar: self.scalar,
            rho: self.rho,
            m: self.m,
            settings: &self.settings,
        }
        .serialize(s)
    }
}

impl DdflSpec {
    /// The paper's controller (ρ = 2, m = 3, l = 8, K = [−20, −10], f64) at
    /// sample period `t` with excitation seed `seed`.
    pub fn paper(t: f64, seed: u64) -> Self {
        let mut settings = Settings::new(t, &[-20.0, -10.0]);
        settings.l = Some(8);
        settings.seed = seed;
        Self {
            scalar: Scalar::F64,
            rho: 2,
            m: 3,
            settings,
        }
    }

    /// The sample period T (s).
    pub fn t(&self) -> f64 {
        self.settings.sample_period
    }

    /// The gains K.
    pub fn gains(&self) -> Vec<f64> {
        self.settings.gains.to_vec()
    }

    /// Builds the controller; errors name the offending field. The shapes
    /// it can build are [`ddfl_core::SHAPES`].
    pub fn build(&self) -> Result<Box<dyn SampledController>, String> {
        let spec = self;
        macro_rules! dispatch {
            ($(($rho:literal, $n:literal: $($m:literal)*))*) => {
                match (spec.rho, spec.m) {
                    $($(($rho, $m) => {
                        return match spec.scalar {
                            Scalar::F64 => Ddfl::<f64, $rho, $n, $m>::boxed(spec),
                            Scalar::F32 => Ddfl::<f32, $rho, $n, $m>::boxed(spec),
                        };
                    })*)*
                    _ => {}
                }
            };
        }
        ddfl_core::for_each_shape!(dispatch);
        Err(unsupported_shape(self.rho, self.m))
    }
}

/// The error for a shape outside the table, listing the table.
pub fn unsupported_shape(rho: usize, m: usize) -> String {
    format!("controller: unsupported shape rho={rho}, m={m}; supported: {ShapeTable}")
}

/// A configuration error of the core, named by its `[controller]` key.
fn config_error(e: ConfigError, spec: &DdflSpec) -> String {
    let field = match e {
        ConfigError::SamplePeriod => "T",
        ConfigError::Gains => {
            return format!(
                "controller.gains: expected {} finite gains (one per xi), got {:?}",
                spec.rho, spec.settings.gains
            )
        }
        ConfigError::Poles => "gains",
        ConfigError::Reference => "reference",
        ConfigError::ActuatorLimits => "u_min/u_max/rate_limit/u_initial",
        ConfigError::OutputBounds => "y_min/y_max",
        ConfigError::Excitation => "excitation",
        ConfigError::SafeOutput => "safe_u",
        ConfigError::BetaMin => "beta_min",
        ConfigError::Acceptance => {
            "max_error_bound/y_resolution/rank_tolerance/max_excitation_samples"
        }
        ConfigError::Columns => "l",
        ConfigError::Model => "m",
        ConfigError::Prior => "beta_max/beta_sign/mode",
        ConfigError::Robust => "alpha_drift/forgetting_time/dither_amplitude/dither_hold",
        _ => "settings",
    };
    format!("controller.{field}: {e}")
}

/// ddfl-core behind [`SampledController`].
pub struct Ddfl<F, const RHO: usize, const N: usize, const M: usize> {
    ctl: Controller<F, RHO, N, M>,
    label: String,
    was_exciting: bool,
}

impl<F: Real, const RHO: usize, const N: usize, const M: usize> Ddfl<F, RHO, N, M> {
    fn boxed(spec: &DdflSpec) -> Result<Box<dyn SampledController>, String> {
        let settings = spec.settings.to_scalar::<F>();
        let ctl = Controller::<F, RHO, N, M>::new(&settings).map_err(|e| config_error(e, spec))?;
        Ok(Box::new(Self {
            label: format!(
                "ddfl ({}, rho={RHO}, m={M}, l={})",
                core::any::type_name::<F>(),
                ctl.config().columns()
            ),
            ctl,
            was_exciting: true,
        }))
    }

    fn report(&mut self, out: ddfl_core::Output<F, RHO>, ns: u64) -> StepReport {
        let phase = match out.phase {
            Phase::Exciting => PhaseTag::Exciting,
            Phase::Running => PhaseTag::Running,
            Phase::Recovering => PhaseTag::Recovering,
            Phase::Refused(_) => PhaseTag::Refused,
            // A phase this simulator does not know yet: shown as refused
            // (the safe side for the reports).
            _ => PhaseTag::Refused,
        };
        let handover = self.was_exciting && phase != PhaseTag::Exciting;
        self.was_exciting = phase == PhaseTag::Exciting;
        let (xi_hat, alpha_hat) = match out.estimate {
            Some(e) => {
                let mut xi = [0.0; MAX_PART];
                for (a, b) in xi.iter_mut().zip(e.xi.iter()) {
                    *a = Real::to_f64(*b);
                }
                (Some(xi), Some(e.alpha.to_f64()))
            }
            None => (None, None),
        };
        StepReport {
            u: out.u.to_f64(),
            phase: Some(phase),
            handover,
            xi_hat,
            alpha_hat,
            beta_hat: self.ctl.beta_hat().map(Real::to_f64),
            beta_law: self.ctl.beta_law().map(Real::to_f64),
            noise_level: self.ctl.noise_level().map(Real::to_f64),
            fault: out.fault,
            ns,
            beta_error_bound: self.ctl.certificate().map(|c| c.error_bound.to_f64()),
            refusal: self.refusal(),
            beta_from_prior: self.ctl.diagnostics().beta_from_prior,
            beta_filter: self.ctl.beta_filter().map(Real::to_f64),
            dither_amplitude: self.ctl.dither_amplitude().map(Real::to_f64),
            window_beta: self
                .ctl
                .certificate()
                .map(|c| (c.beta_hat.to_f64(), c.beta_std_error().to_f64())),
        }
    }

    /// The refusal, if any.
    pub fn refusal(&self) -> Option<Refusal> {
        match self.ctl.phase() {
            Phase::Refused(r) => Some(r),
            _ => None,
        }
    }
}

impl<F: Real, const RHO: usize, const N: usize, const M: usize> SampledController
    for Ddfl<F, RHO, N, M>
{
    fn name(&self) -> String {
        self.label.clone()
    }

    fn step(&mut self, y: Option<f64>, _truth: &Truth) -> StepReport {
        let ctl = &mut self.ctl;
        let (out, ns) = match y {
            Some(y) => {
                let y = F::from_f64(y);
                let t0 = Instant::now();
                let out = black_box(ctl.step(black_box(y)));
                (out, t0.elapsed().as_nanos() as u64)
            }
            None => {
                let t0 = Instant::now();
                let out = black_box(ctl.step_missed());
                (out, t0.elapsed().as_nanos() as u64)
            }
        };
        self.report(out, ns)
    }

    fn replay(&mut self, y: Option<f64>, u_applied: f64) -> Option<(f64, StepReport)> {
        let commanded = match y {
            Some(y) => self.ctl.output(F::from_f64(y)),
            None => self.ctl.output_missed(),
        };
        let out = self.ctl.update_applied(F::from_f64(u_applied));
        Some((commanded.to_f64(), self.report(out, 0)))
    }
}
