//! Scenarios: a plant, a ddfl controller, the loop options and the
//! baselines, from a TOML file or built in (the paper's cases).
//!
//! ```toml
//! name = "case1"
//! duration = 15.0
//!
//! [plant]
//! name = "paper"            # paper | minimum-phase | rho3 | rho1 | expr (equations: plants/expr.rs)
//! delta = 1.0
//! perturbation = "0.3sin"   # none | 0.3sin
//! initial = [1.0, 0.0, 2.5, 0.0]
//!
//! [controller]               # the shape, then any field of ddfl_core::Settings
//! scalar = "f64"            # f32 | f64
//! rho = 2
//! m = 3
//! l = 8
//! T = 0.02
//! gains = [-20.0, -10.0]
//! excitation = { kind = "gaussian", std_dev = 1.0, bound = 4.0 }
//! seed = 1
//! # u_min, u_max, rate_limit, u_initial, y_min, y_max, safe_u, reference,
//! # beta_sign, beta_min, y_resolution, max_error_bound, rank_tolerance,
//! # max_excitation_samples: see the Settings docs
//!
//! [simulation]
//! noise_std = 0.0
//! delay = 0.0
//! quantization = { bits = 12, lo = -5.0, hi = 5.0 }
//! injections = [{ kind = "nan-burst", start = 5.0, duration = 0.1 }]
//!
//! [baselines]
//! oracle = true
//! adrc_omega_o = 50.0
//! adrc_b0 = 2.0             # optional: a second ADRC given this b0
//! ```

use crate::baselines::{Adrc, Oracle};
use crate::controllers::{DdflSpec, SampledController};
use crate::integrate::default_substeps;
use crate::metrics::Metrics;
use crate::metrics::MetricsSink;
use crate::plant::Plant;
use crate::plants::{
    BetaPerturbation, ExprPlant, ExprSpec, MinimumPhase, PaperPlant, Rho1Plant, Rho3Plant,
};
use crate::sampled_loop::{
    run_loop, sample_count, simulate, Injection, LoopOptions, Quantization, RecordSink, Trace,
};
use serde::{Deserialize, Serialize};

/// The plant of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "name", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PlantSpec {
    /// [`PaperPlant`].
    Paper {
        /// δ.
        delta: f64,
        /// Δβ.
        perturbation: BetaPerturbation,
        /// Initial (ξ₁, ξ₂, η₁, η₂).
        #[serde(default)]
        initial: Option<Vec<f64>>,
    },
    /// [`MinimumPhase`].
    MinimumPhase {
        /// Initial (ξ₁, ξ₂, η₁, η₂).
        #[serde(default)]
        initial: Option<Vec<f64>>,
    },
    /// [`Rho3Plant`].
    Rho3 {
        /// Initial (ξ₁, ξ₂, ξ₃, η₁, η₂).
        #[serde(default)]
        initial: Option<Vec<f64>>,
    },
    /// [`Rho1Plant`].
    Rho1 {
        /// Initial (ξ₁, η₁, η₂).
        #[serde(default)]
        initial: Option<Vec<f64>>,
    },
    /// [`ExprPlant`]: equations typed into the scenario file.
    Expr(ExprSpec),
}

impl PlantSpec {
    /// The plant and its initial state; errors (of an expression plant)
    /// name the field.
    pub fn build(&self) -> Result<(Box<dyn Plant>, Vec<f64>), String> {
        let (p, init): (Box<dyn Plant>, &Option<Vec<f64>>) = match self {
            Self::Paper {
                delta,
                perturbation,
                initial,
            } => (
                Box::new(PaperPlant {
                    delta: *delta,
                    perturbation: *perturbation,
                }),
                initial,
            ),
            Self::MinimumPhase { initial } => (Box::new(MinimumPhase), initial),
            Self::Rho3 { initial } => (Box::new(Rho3Plant), initial),
            Self::Rho1 { initial } => (Box::new(Rho1Plant), initial),
            Self::Expr(spec) => {
                let p = ExprPlant::new(spec)?;
                let z0 = p.initial_state();
                return Ok((Box::new(p), z0));
            }
        };
        let z0 = init.clone().unwrap_or_else(|| p.initial_state());
        Ok((p, z0))
    }
}

/// Loop options of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// RK4 substeps per period (default: steps ≤ 1 ms, ≥ 4).
    #[serde(default)]
    pub substeps: Option<usize>,
    /// σ of Gaussian measurement noise.
    #[serde(default)]
    pub noise_std: f64,
    /// Seed of noise and injections.
    #[serde(default)]
    pub noise_seed: u64,
    /// ADC quantization.
    #[serde(default)]
    pub quantization: Option<Quantization>,
    /// Computation delay, fraction of T in [0, 1).
    #[serde(default)]
    pub delay: f64,
    /// Injected measurement faults.
    #[serde(default)]
    pub injections: Vec<Injection>,
    /// A run whose state or input leaves ± this bound (or turns
    /// non-finite) is stopped and reported as diverged. Default 1e6.
    #[serde(default = "default_divergence_bound")]
    pub divergence_bound: f64,
}

fn default_divergence_bound() -> f64 {
    crate::sampled_loop::DIVERGENCE_BOUND
}

impl Default for SimulationSpec {
    fn default() -> Self {
        Self {
            substeps: None,
            noise_std: 0.0,
            noise_seed: 0,
            quantization: None,
            delay: 0.0,
            injections: Vec::new(),
            divergence_bound: default_divergence_bound(),
        }
    }
}

/// Which baselines run beside ddfl.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineSpec {
    /// Oracle feedback linearization, which needs the plant's α and β.
    /// `None` (the default): run it when the plant gives them, and say so
    /// when it does not ([`Scenario::oracle_note`]); `Some(true)`: required
    /// (an error without them); `Some(false)`: off.
    #[serde(default)]
    pub oracle: Option<bool>,
    /// ADRC observer bandwidth (rad/s); `None` = no ADRC.
    #[serde(default = "default_omega")]
    pub adrc_omega_o: Option<f64>,
    /// A fixed b0 for a second ADRC, the "fair twin" given the input gain
    /// (e.g. the true β): it closes the loop from the first sample, with no
    /// identification window, beside the ADRC whose b0 comes from ddfl's
    /// window. `None` = no twin.
    #[serde(default)]
    pub adrc_b0: Option<f64>,
}

fn default_omega() -> Option<f64> {
    Some(50.0)
}
/// The memory this machine has available (bytes): `MemAvailable` of
/// /proc/meminfo, or 8 GiB where that cannot be read.
pub fn available_memory() -> f64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(8.0 * 1024.0 * 1024.0 * 1024.0, |kib| kib * 1024.0)
}

/// A byte count for a message (`1.2 TB`).
fn bytes(b: f64) -> String {
    match b {
        b if b >= 1e12 => format!("{:.1} TB", b / 1e12),
        b if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        b => format!("{:.0} MB", b / 1e6),
    }
}

fn default_duration() -> f64 {
    15.0
}

impl Default for BaselineSpec {
    fn default() -> Self {
        Self {
            oracle: None,
            adrc_omega_o: default_omega(),
            adrc_b0: None,
        }
    }
}

/// A complete scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (file names in the output).
    pub name: String,
    /// Duration (s).
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// Plant.
    pub plant: PlantSpec,
    /// Controller under test.
    pub controller: DdflSpec,
    /// Loop options.
    #[serde(default)]
    pub simulation: SimulationSpec,
    /// Baselines.
    #[serde(default)]
    pub baselines: BaselineSpec,
    /// How `ddfl study` runs this scenario.
    #[serde(default)]
    pub study: StudyOptions,
}

/// The `[study]` table: what `ddfl study` needs to know about the plant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyOptions {
    /// The typical magnitude of y in its units (> 0, default 1): the study's
    /// noise levels σ are multiplied by it, so that a plant whose y is in
    /// millimetres meets the same relative noise as one in metres.
    #[serde(default = "one")]
    pub y_scale: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for StudyOptions {
    fn default() -> Self {
        Self { y_scale: 1.0 }
    }
}

/// What a controller is in a scenario: the one under test or a baseline.
/// Output files and reports are named by it, never by position.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// The ddfl controller under test.
    Ddfl,
    /// Exact feedback linearization with the true α, β and ξ.
    Oracle,
    /// ADRC (ESO) with b0 from ddfl's identification window.
    Adrc,
    /// ADRC (ESO) with a fixed, given b0 (`baselines.adrc_b0`).
    AdrcB0,
}

impl Role {
    /// The suffix of the role's output files: `""` for ddfl, `"_oracle"`,
    /// `"_adrc"`, `"_adrc_b0"`.
    pub fn file_suffix(self) -> &'static str {
        match self {
            Self::Ddfl => "",
            Self::Oracle => "_oracle",
            Self::Adrc => "_adrc",
            Self::AdrcB0 => "_adrc_b0",
        }
    }
}

/// A controller of a scenario with its role.
pub type RoleController = (Role, Box<dyn SampledController>);

/// One controller's result in a scenario.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// What the controller is in the scenario.
    pub role: Role,
    /// Controller name.
    pub controller: String,
    /// Metrics.
    pub metrics: Metrics,
    /// The trace.
    pub trace: Trace,
}

impl Scenario {
    /// The paper's case 1 (δ = 1, Δβ = 0.3 sin ξ₁) or case 2 (δ = 0, Δβ = 0)
    /// at T = 0.02, K = [−20, −10], l = 8, m = 3, 15 s.
    pub fn paper_case(case: u8, t: f64, seed: u64) -> Self {
        let (delta, perturbation) = if case == 1 {
            (1.0, BetaPerturbation::Sin)
        } else {
            (0.0, BetaPerturbation::None)
        };
        Self {
            name: format!("case{case}"),
            duration: 15.0,
            plant: PlantSpec::Paper {
                delta,
                perturbation,
                initial: None,
            },
            controller: DdflSpec::paper(t, seed),
            simulation: SimulationSpec::default(),
            baselines: BaselineSpec::default(),
            study: StudyOptions::default(),
        }
    }

    /// Parses and validates a TOML scenario; errors name the field.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let s: Self = toml::from_str(text).map_err(|e| format!("scenario: {e}"))?;
        s.validate()?;
        Ok(s)
    }

    /// Checks everything that can be checked before running.
    pub fn validate(&self) -> Result<(), String> {
        if self.name.is_empty() || self.name.contains(['/', '\\']) {
            return Err("name: expected a non-empty file-name-safe string".into());
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(format!(
                "duration: expected a finite value > 0 s, got {}",
                self.duration
            ));
        }
        let (plant, z0) = self.plant.build()?;
        if self.baselines.oracle == Some(true) && !plant.has_truth() {
            return Err(
                "baselines.oracle: the oracle needs plant.alpha and plant.beta (or set oracle = false)"
                    .into(),
            );
        }
        if z0.len() != plant.dim() {
            return Err(format!(
                "plant.initial: expected {} values for plant `{}`, got {}",
                plant.dim(),
                plant.name(),
                z0.len()
            ));
        }
        if self.controller.rho != plant.relative_degree() {
            return Err(format!(
                "controller.rho: plant `{}` has relative degree {}, got {}",
                plant.name(),
                plant.relative_degree(),
                self.controller.rho
            ));
        }
        if !(self.controller.t().is_finite()
            && self.controller.t() > 0.0
            && self.controller.t() < self.duration)
        {
            return Err(format!(
                "controller.T: expected 0 < T < duration, got {}",
                self.controller.t()
            ));
        }
        let sim = &self.simulation;
        if !(sim.noise_std.is_finite() && sim.noise_std >= 0.0) {
            return Err(format!(
                "simulation.noise_std: expected a finite value >= 0, got {}",
                sim.noise_std
            ));
        }
        if !(0.0..1.0).contains(&sim.delay) {
            return Err(format!(
                "simulation.delay: expected a fraction of T in [0, 1), got {}",
                sim.delay
            ));
        }
        if sim.substeps == Some(0) {
            return Err("simulation.substeps: expected >= 1".into());
        }
        if let Some(q) = sim.quantization {
            if !(1..=31).contains(&q.bits) || !(q.lo < q.hi) {
                return Err("simulation.quantization: expected bits in 1..=31 and lo < hi".into());
            }
        }
        for inj in &sim.injections {
            let ok = match *inj {
                Injection::Stuck { start, duration } | Injection::NanBurst { start, duration } => {
                    start >= 0.0 && duration > 0.0
                }
                Injection::NoiseBurst {
                    start,
                    duration,
                    std_dev,
                } => start >= 0.0 && duration > 0.0 && std_dev >= 0.0,
                Injection::Drop { start, probability } => {
                    start >= 0.0 && (0.0..=1.0).contains(&probability)
                }
            };
            if !ok {
                return Err(format!(
                    "simulation.injections: {inj:?}: expected start >= 0, duration > 0, std_dev >= 0, probability in [0, 1]"
                ));
            }
        }
        if let Some(b0) = self.baselines.adrc_b0 {
            if !(b0.is_finite() && b0 != 0.0) || self.baselines.adrc_omega_o.is_none() {
                return Err(format!(
                    "baselines.adrc_b0: expected a finite non-zero b0 (and adrc_omega_o set), got {b0}"
                ));
            }
        }
        if !(sim.divergence_bound > 0.0) {
            return Err(format!(
                "simulation.divergence_bound: expected a value > 0, got {}",
                sim.divergence_bound
            ));
        }
        if let Some(w) = self.baselines.adrc_omega_o {
            if !(w.is_finite() && w > 0.0) {
                return Err(format!(
                    "baselines.adrc_omega_o: expected a finite value > 0 rad/s, got {w}"
                ));
            }
        }
        if !(self.study.y_scale.is_finite() && self.study.y_scale > 0.0) {
            return Err(format!(
                "study.y_scale: expected a finite value > 0, got {}",
                self.study.y_scale
            ));
        }
        self.check_memory(MetricsSink::BYTES_PER_SAMPLE, 1)?;
        self.controller.build().map(|_| ())
    }

    /// Whether the oracle baseline runs: as configured, or by default when
    /// the plant gives α and β.
    pub fn oracle_runs(&self) -> Result<bool, String> {
        Ok(match self.baselines.oracle {
            Some(on) => on,
            None => self.plant.build()?.0.has_truth(),
        })
    }

    /// A note for the output when the default oracle baseline does not run
    /// because the plant gives no α and β.
    pub fn oracle_note(&self) -> Option<&'static str> {
        let missing = self.baselines.oracle.is_none() && self.oracle_runs() == Ok(false);
        missing.then_some(
            "note: no oracle baseline: the plant gives no alpha and beta (plant.alpha, plant.beta)",
        )
    }

    /// The loop options.
    pub fn loop_options(&self) -> LoopOptions {
        let sim = &self.simulation;
        LoopOptions {
            t: self.controller.t(),
            duration: self.duration,
            substeps: sim
                .substeps
                .unwrap_or_else(|| default_substeps(self.controller.t())),
            noise_std: sim.noise_std,
            noise_seed: sim.noise_seed,
            quantization: sim.quantization,
            delay: sim.delay,
            injections: sim.injections.clone(),
            divergence_bound: sim.divergence_bound,
        }
    }

    /// Runs ddfl only.
    pub fn run_ddfl(&self) -> Result<RunResult, String> {
        let mut ctl = self.controller.build()?;
        self.run_with(Role::Ddfl, ctl.as_mut())
    }

    /// The samples of a run: round(duration/T) + 1.
    pub fn samples(&self) -> f64 {
        sample_count(self.duration, self.controller.t())
    }

    /// Checks, before a run, that `runs` runs at once keeping
    /// `bytes_per_sample` each fit in half the memory this machine has
    /// available; the error names the duration and what it would take.
    pub fn check_memory(&self, bytes_per_sample: usize, runs: usize) -> Result<(), String> {
        let samples = self.samples();
        let need = samples * (bytes_per_sample * runs.max(1)) as f64;
        let have = available_memory();
        if samples >= usize::MAX as f64 || need > 0.5 * have {
            return Err(format!(
                "duration: {} s at T = {} s is {samples:.3e} samples; {} run(s) at once keep about {} of metrics, \
                 more than half of the {} this machine has available (shorten the run or lengthen T)",
                self.duration,
                self.controller.t(),
                runs.max(1),
                bytes(need),
                bytes(have)
            ));
        }
        Ok(())
    }

    /// Runs `ctl` (any controller) on this scenario's plant and loop, as
    /// `role`, keeping the trace (for figures and tests; [`Self::run_streaming`]
    /// keeps none).
    pub fn run_with(
        &self,
        role: Role,
        ctl: &mut dyn SampledController,
    ) -> Result<RunResult, String> {
        self.check_memory(
            MetricsSink::BYTES_PER_SAMPLE + std::mem::size_of::<crate::sampled_loop::Record>(),
            1,
        )?;
        let (plant, z0) = self.plant.build()?;
        let o = self.loop_options();
        let trace = simulate(plant.as_ref(), ctl, &z0, &o);
        if let Some(f) = plant.failure().filter(|f| f.is_error(o.divergence_bound)) {
            return Err(f.message);
        }
        let metrics = Metrics::of(&trace, plant.internal_dim());
        Ok(RunResult {
            role,
            controller: trace.controller.clone(),
            metrics,
            trace,
        })
    }

    /// Runs `ctl` as `role`, handing each sample to `sink` as it is
    /// produced (e.g. a CSV writer) and computing the metrics on the way;
    /// no sample is kept. Returns the controller's name and the metrics.
    pub fn run_streaming(
        &self,
        ctl: &mut dyn SampledController,
        sink: &mut dyn RecordSink,
    ) -> Result<(String, Metrics), String> {
        let (plant, z0) = self.plant.build()?;
        let o = self.loop_options();
        let mut metrics = MetricsSink::new(
            plant.relative_degree(),
            plant.internal_dim(),
            o.t,
            self.samples() as usize,
        );
        let end = run_loop(plant.as_ref(), ctl, &z0, &o, &mut (&mut metrics, sink));
        if let Some(f) = plant.failure().filter(|f| f.is_error(o.divergence_bound)) {
            return Err(f.message);
        }
        Ok((end.controller, metrics.finish(end.diverged_at.is_some())))
    }

    /// The controllers of [`Self::run_all`], each with its role: ddfl, then
    /// the configured baselines.
    pub fn controllers(&self) -> Result<Vec<RoleController>, String> {
        let mut out: Vec<RoleController> = vec![(Role::Ddfl, self.controller.build()?)];
        if self.oracle_runs()? {
            out.push((Role::Oracle, Box::new(Oracle::new(self.controller.gains()))));
        }
        if let Some(w) = self.baselines.adrc_omega_o {
            let (k, t) = (self.controller.gains(), self.controller.t());
            let adrc = Adrc::new(k.clone(), t, w, self.controller.build()?);
            out.push((Role::Adrc, Box::new(adrc)));
            if let Some(b0) = self.baselines.adrc_b0 {
                out.push((Role::AdrcB0, Box::new(Adrc::with_b0(k, t, w, b0))));
            }
        }
        Ok(out)
    }

    /// Runs ddfl and the configured baselines (ddfl first; each result
    /// carries its [`Role`]), keeping their traces.
    pub fn run_all(&self) -> Result<Vec<RunResult>, String> {
        self.controllers()?
            .into_iter()
            .map(|(role, mut ctl)| self.run_with(role, ctl.as_mut()))
            .collect()
    }
}
