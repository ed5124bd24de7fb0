//! The controllers a simulation can drive, behind one object-safe trait:
//! ddfl-core (any supported scalar and shape, chosen at run time), and the
//! baselines in [`crate::baselines`].

use crate::plant::{Truth, MAX_PART};
use ddfl_core::{
    Config, Controller, Excitation, Limits, Phase, Real, Refusal, SafeAction, SampleFault, Sign,
};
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
    /// The fault of this sample.
    pub fault: Option<SampleFault>,
    /// Wall time of the controller call itself, ns.
    pub ns: u64,
    /// The certificate's error bound on β̂, once identified or refused.
    pub beta_error_bound: Option<f64>,
    /// The refusal, if the identification was refused.
    pub refusal: Option<Refusal>,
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
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scalar {
    /// Single precision (the Cortex-M4F's FPU).
    F32,
    /// Double precision.
    F64,
}

/// The excitation, as configured in scenario files.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum ExcitationSpec {
    /// Seeded Gaussian.
    Gaussian {
        /// Offset.
        #[serde(default)]
        mean: f64,
        /// σ.
        std_dev: f64,
        /// Clip half-width.
        bound: f64,
    },
    /// PRBS.
    Prbs {
        /// Offset.
        #[serde(default)]
        mean: f64,
        /// Amplitude.
        amplitude: f64,
        /// Samples per bit.
        #[serde(default = "one")]
        hold: u16,
    },
}

fn one() -> u16 {
    1
}

impl Default for ExcitationSpec {
    fn default() -> Self {
        Self::Gaussian {
            mean: 0.0,
            std_dev: 1.0,
            bound: 4.0,
        }
    }
}

/// Everything needed to build a ddfl controller at run time.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DdflSpec {
    /// Scalar type.
    #[serde(default = "default_scalar")]
    pub scalar: Scalar,
    /// Relative degree ρ.
    pub rho: usize,
    /// Reconstruction window m.
    pub m: usize,
    /// Identification columns l.
    pub l: usize,
    /// Sample period T (s).
    #[serde(rename = "T")]
    pub t: f64,
    /// Gains K (ρ entries).
    pub gains: Vec<f64>,
    /// Excitation.
    #[serde(default)]
    pub excitation: ExcitationSpec,
    /// Excitation seed.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Actuator limits.
    #[serde(default = "neg_inf")]
    pub u_min: f64,
    /// Actuator limits.
    #[serde(default = "pos_inf")]
    pub u_max: f64,
    /// Rate limit (units/s).
    #[serde(default)]
    pub rate_limit: Option<f64>,
    /// Plausibility bounds on y.
    #[serde(default = "neg_inf")]
    pub y_min: f64,
    /// Plausibility bounds on y.
    #[serde(default = "pos_inf")]
    pub y_max: f64,
    /// Fixed safe output (default: hold the last u).
    #[serde(default)]
    pub safe_u: Option<f64>,
    /// Declared sign of β: +1 or −1.
    #[serde(default)]
    pub beta_sign: Option<i8>,
    /// Minimum |β̂|.
    #[serde(default)]
    pub beta_min: Option<f64>,
    /// Resolution of y for the certificate.
    #[serde(default)]
    pub y_resolution: Option<f64>,
}

fn default_scalar() -> Scalar {
    Scalar::F64
}
fn default_seed() -> u64 {
    1
}
fn neg_inf() -> f64 {
    f64::NEG_INFINITY
}
fn pos_inf() -> f64 {
    f64::INFINITY
}

impl DdflSpec {
    /// The paper's controller at sample period `t` with excitation seed `seed`.
    pub fn paper(t: f64, seed: u64) -> Self {
        Self {
            scalar: Scalar::F64,
            rho: 2,
            m: 3,
            l: 8,
            t,
            gains: vec![-20.0, -10.0],
            excitation: ExcitationSpec::default(),
            seed,
            u_min: f64::NEG_INFINITY,
            u_max: f64::INFINITY,
            rate_limit: None,
            y_min: f64::NEG_INFINITY,
            y_max: f64::INFINITY,
            safe_u: None,
            beta_sign: None,
            beta_min: None,
            y_resolution: None,
        }
    }

    fn config<F: Real, const RHO: usize>(&self) -> Result<Config<F, RHO>, String> {
        let k: [f64; RHO] = self.gains.clone().try_into().map_err(|g: Vec<f64>| {
            format!(
                "controller.gains: expected {RHO} gains (one per ξ), got {}",
                g.len()
            )
        })?;
        let f = F::from_f64;
        let mut c = Config::<F, RHO>::new(f(self.t), k.map(f));
        c.excitation = match self.excitation {
            ExcitationSpec::Gaussian {
                mean,
                std_dev,
                bound,
            } => Excitation::Gaussian {
                mean: f(mean),
                std_dev: f(std_dev),
                bound: f(bound),
            },
            ExcitationSpec::Prbs {
                mean,
                amplitude,
                hold,
            } => Excitation::Prbs {
                mean: f(mean),
                amplitude: f(amplitude),
                hold,
            },
        };
        c.seed = self.seed;
        c.limits = Limits {
            u_min: f(self.u_min),
            u_max: f(self.u_max),
            rate: self.rate_limit.map(f),
            u_initial: f(0.0f64.clamp(self.u_min, self.u_max)),
        };
        c.y_min = f(self.y_min);
        c.y_max = f(self.y_max);
        c.safe = match self.safe_u {
            Some(u) => SafeAction::Fixed(f(u)),
            None => SafeAction::Hold,
        };
        c.acceptance.beta_sign = match self.beta_sign {
            None => None,
            Some(1) => Some(Sign::Positive),
            Some(-1) => Some(Sign::Negative),
            Some(s) => return Err(format!("controller.beta_sign: expected 1 or -1, got {s}")),
        };
        if let Some(b) = self.beta_min {
            c.acceptance.beta_min = f(b);
        }
        if let Some(r) = self.y_resolution {
            c.acceptance.y_resolution = f(r);
        }
        Ok(c)
    }

    /// Builds the controller; errors name the offending field.
    pub fn build(&self) -> Result<Box<dyn SampledController>, String> {
        macro_rules! shape {
            ($rho:literal, $n:literal, $m:literal, [$($l:literal),*]) => { $(
                if (self.rho, self.m, self.l) == ($rho, $m, $l) {
                    return match self.scalar {
                        Scalar::F64 => Ddfl::<f64, $rho, $n, $m, $l>::boxed(self),
                        Scalar::F32 => Ddfl::<f32, $rho, $n, $m, $l>::boxed(self),
                    };
                }
            )* };
        }
        shape!(1, 2, 2, [4, 6, 8]);
        shape!(1, 2, 3, [4, 6, 8]);
        shape!(1, 2, 4, [4, 6, 8]);
        shape!(1, 2, 8, [4, 6, 8]);
        shape!(2, 3, 3, [6, 8, 10, 12]);
        shape!(2, 3, 4, [6, 8, 10, 12]);
        shape!(2, 3, 5, [6, 8, 10, 12]);
        shape!(2, 3, 6, [6, 8, 10, 12]);
        shape!(2, 3, 8, [6, 8, 10, 12]);
        shape!(2, 3, 16, [6, 8, 10, 12]);
        shape!(3, 4, 4, [8, 10, 12]);
        shape!(3, 4, 5, [8, 10, 12]);
        shape!(3, 4, 6, [8, 10, 12]);
        shape!(3, 4, 8, [8, 10, 12]);
        shape!(3, 4, 16, [8, 10, 12]);
        shape!(4, 5, 5, [10, 12]);
        shape!(4, 5, 6, [10, 12]);
        shape!(4, 5, 10, [10, 12]);
        shape!(4, 5, 16, [10, 12]);
        Err(format!(
                "controller: unsupported shape rho={}, m={}, l={}; supported: rho=1: m in [2,3,4,8], l in [4,6,8]; \
                 rho=2: m in [3,4,5,6,8,16], l in [6,8,10,12]; rho=3: m in [4,5,6,8,16], l in [8,10,12]; \
                 rho=4: m in [5,6,10,16], l in [10,12]",
            self.rho, self.m, self.l
        ))
    }
}

/// ddfl-core behind [`SampledController`].
pub struct Ddfl<F, const RHO: usize, const N: usize, const M: usize, const L: usize> {
    ctl: Controller<F, RHO, N, M, L>,
    label: String,
    was_exciting: bool,
}

impl<F: Real, const RHO: usize, const N: usize, const M: usize, const L: usize>
    Ddfl<F, RHO, N, M, L>
{
    fn boxed(spec: &DdflSpec) -> Result<Box<dyn SampledController>, String> {
        let cfg = spec.config::<F, RHO>()?;
        let ctl =
            Controller::<F, RHO, N, M, L>::new(cfg).map_err(|e| format!("controller: {e}"))?;
        Ok(Box::new(Self {
            ctl,
            label: format!(
                "ddfl ({}, rho={RHO}, m={M}, l={L})",
                core::any::type_name::<F>()
            ),
            was_exciting: true,
        }))
    }

    fn report(&mut self, out: ddfl_core::Output<F, RHO>, ns: u64) -> StepReport {
        let phase = match out.phase {
            Phase::Exciting => PhaseTag::Exciting,
            Phase::Running => PhaseTag::Running,
            Phase::Recovering => PhaseTag::Recovering,
            Phase::Refused(_) => PhaseTag::Refused,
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
            fault: out.fault,
            ns,
            beta_error_bound: self.ctl.certificate().map(|c| c.error_bound.to_f64()),
            refusal: self.refusal(),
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

impl<F: Real, const RHO: usize, const N: usize, const M: usize, const L: usize> SampledController
    for Ddfl<F, RHO, N, M, L>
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
