//! The sampled-data loop: plant ↔ controller at period T, as firmware runs
//! it. At t = kT the plant's output is measured (noise, quantization,
//! injected faults), the controller is stepped once with that value only,
//! and its u is held (ZOH) — after an optional computation delay — until
//! the next sample, while the plant is integrated by RK4 substeps.

use crate::controllers::{SampledController, StepReport};
use crate::integrate::{default_substeps, Rk4};
use crate::plant::{Plant, Truth};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// ADC quantization: `bits` over `[lo, hi]`, values outside are clipped.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quantization {
    /// Resolution in bits (1…31).
    pub bits: u32,
    /// Lower end of the range.
    pub lo: f64,
    /// Upper end of the range.
    pub hi: f64,
}

impl Quantization {
    /// The converter's resolution (one code, in the units of y).
    pub fn resolution(&self) -> f64 {
        (self.hi - self.lo) / ((1u64 << self.bits) - 1) as f64
    }
    /// The converted value.
    pub fn apply(&self, y: f64) -> f64 {
        let s = self.resolution();
        self.lo + ((y.clamp(self.lo, self.hi) - self.lo) / s).round() * s
    }
}

/// A fault injected into the measurement, active on [start, start+duration).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Injection {
    /// The sensor repeats the value it had at `start`.
    Stuck {
        /// Start (s).
        start: f64,
        /// Duration (s).
        duration: f64,
    },
    /// The sensor reads NaN.
    NanBurst {
        /// Start (s).
        start: f64,
        /// Duration (s).
        duration: f64,
    },
    /// Extra Gaussian noise of standard deviation `std_dev`.
    NoiseBurst {
        /// Start (s).
        start: f64,
        /// Duration (s).
        duration: f64,
        /// σ of the added noise.
        std_dev: f64,
    },
    /// Each sample is missed with `probability` (reported to the controller
    /// as missed), over the whole run after `start`.
    Drop {
        /// Start (s).
        start: f64,
        /// Probability in [0, 1].
        probability: f64,
    },
}

impl Injection {
    fn active(&self, t: f64) -> bool {
        match *self {
            Self::Stuck { start, duration }
            | Self::NanBurst { start, duration }
            | Self::NoiseBurst {
                start, duration, ..
            } => t >= start && t < start + duration,
            Self::Drop { start, .. } => t >= start,
        }
    }
    /// The end of the fault (s); `∞` for drops.
    pub fn end(&self) -> f64 {
        match *self {
            Self::Stuck { start, duration }
            | Self::NanBurst { start, duration }
            | Self::NoiseBurst {
                start, duration, ..
            } => start + duration,
            Self::Drop { .. } => f64::INFINITY,
        }
    }
}

/// Options of one simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopOptions {
    /// Sample period T (s).
    pub t: f64,
    /// Duration (s).
    pub duration: f64,
    /// RK4 substeps per period.
    pub substeps: usize,
    /// σ of additive Gaussian measurement noise.
    pub noise_std: f64,
    /// Seed of the noise and of the injections.
    pub noise_seed: u64,
    /// ADC quantization.
    pub quantization: Option<Quantization>,
    /// Computation delay as a fraction of T in [0, 1): u(k) takes effect at
    /// kT + delay·T (the paper assumes 0, ERRATA item 8).
    pub delay: f64,
    /// Injected measurement faults.
    pub injections: Vec<Injection>,
    /// The run is stopped and reported as diverged when a state component
    /// or the applied input leaves ±`divergence_bound` or turns non-finite.
    pub divergence_bound: f64,
}

/// The default [`LoopOptions::divergence_bound`].
pub const DIVERGENCE_BOUND: f64 = 1e6;

impl LoopOptions {
    /// Noise-free, no delay, default substeps.
    pub fn new(t: f64, duration: f64) -> Self {
        Self {
            t,
            duration,
            substeps: default_substeps(t),
            noise_std: 0.0,
            noise_seed: 0,
            quantization: None,
            delay: 0.0,
            injections: Vec::new(),
            divergence_bound: DIVERGENCE_BOUND,
        }
    }
}

/// One sample of a simulation.
#[derive(Clone, Copy, Debug)]
pub struct Record {
    /// t = kT.
    pub t: f64,
    /// The true output.
    pub y_true: f64,
    /// What the controller was given (`None` = missed; may be NaN).
    pub y_meas: Option<f64>,
    /// Ground truth at t.
    pub truth: Truth,
    /// The controller's report (its u is the applied input).
    pub rep: StepReport,
}

/// A simulation's trace.
#[derive(Clone, Debug)]
pub struct Trace {
    /// Controller name.
    pub controller: String,
    /// Relative degree of the plant.
    pub rho: usize,
    /// Sample period.
    pub t: f64,
    /// Samples.
    pub records: Vec<Record>,
    /// Final plant state.
    pub z_final: Vec<f64>,
    /// The time at which the state or the input turned non-finite or left
    /// the divergence bound; the run stopped there.
    pub diverged_at: Option<f64>,
}

/// Where the samples of a run go as they are produced: the metrics, a CSV
/// file, a vector (a [`Trace`]), or several of them.
pub trait RecordSink {
    /// One sample, in order.
    fn record(&mut self, r: &Record);
}

/// Keeps nothing (the metrics alone are wanted).
impl RecordSink for () {
    fn record(&mut self, _: &Record) {}
}

impl RecordSink for Vec<Record> {
    fn record(&mut self, r: &Record) {
        self.push(*r);
    }
}

impl<A: RecordSink, B: RecordSink> RecordSink for (A, B) {
    fn record(&mut self, r: &Record) {
        self.0.record(r);
        self.1.record(r);
    }
}

impl<S: RecordSink + ?Sized> RecordSink for &mut S {
    fn record(&mut self, r: &Record) {
        (**self).record(r);
    }
}

/// How a run ended (everything of a [`Trace`] but its samples).
#[derive(Clone, Debug)]
pub struct RunEnd {
    /// Controller name.
    pub controller: String,
    /// Final plant state.
    pub z_final: Vec<f64>,
    /// The time at which the state or the input turned non-finite or left
    /// the divergence bound; the run stopped there.
    pub diverged_at: Option<f64>,
}

/// The number of samples of a run of `duration` s at period `t`:
/// round(duration/T) + 1.
pub fn sample_count(duration: f64, t: f64) -> f64 {
    (duration / t).round() + 1.0
}

/// Runs the loop for `round(duration/T) + 1` samples from state `z0`,
/// keeping every sample (for short runs: figures and tests; long runs
/// stream into a [`RecordSink`] with [`run_loop`]).
pub fn simulate(
    plant: &dyn Plant,
    ctl: &mut dyn SampledController,
    z0: &[f64],
    o: &LoopOptions,
) -> Trace {
    let mut records = Vec::with_capacity(sample_count(o.duration, o.t) as usize);
    let end = run_loop(plant, ctl, z0, o, &mut records);
    Trace {
        controller: end.controller,
        rho: plant.relative_degree(),
        t: o.t,
        records,
        z_final: end.z_final,
        diverged_at: end.diverged_at,
    }
}

/// Runs the loop for `round(duration/T) + 1` samples from state `z0`,
/// handing each sample to `sink` as it is produced (nothing is kept here).
pub fn run_loop(
    plant: &dyn Plant,
    ctl: &mut dyn SampledController,
    z0: &[f64],
    o: &LoopOptions,
    sink: &mut dyn RecordSink,
) -> RunEnd {
    let n = plant.dim();
    let mut z = z0.to_vec();
    let samples = sample_count(o.duration, o.t) as usize;
    let delay = o.delay.clamp(0.0, 0.999);
    let (n1, n2) = if delay > 0.0 {
        let n1 = ((delay * o.substeps as f64).round() as usize).clamp(1, o.substeps.max(2) - 1);
        (n1, o.substeps.max(2) - n1)
    } else {
        (0, o.substeps)
    };
    let mut rk_a = Rk4::new(n, n1.max(1));
    let mut rk_b = Rk4::new(n, n2);
    let mut rng = ChaCha8Rng::seed_from_u64(o.noise_seed);
    let mut stuck: Vec<Option<f64>> = vec![None; o.injections.len()];
    let mut u_prev = 0.0;
    let mut diverged_at = None;
    for k in 0..samples {
        let t = k as f64 * o.t;
        let truth = plant.truth(&z);
        let y_true = plant.output(&z);
        let mut y = y_true;
        if o.noise_std > 0.0 {
            let e: f64 = StandardNormal.sample(&mut rng);
            y += o.noise_std * e;
        }
        let mut meas = Some(y);
        for (inj, held) in o.injections.iter().zip(stuck.iter_mut()) {
            if !inj.active(t) {
                continue;
            }
            match *inj {
                Injection::Stuck { .. } => {
                    let v = *held.get_or_insert(y);
                    meas = meas.map(|_| v);
                }
                Injection::NanBurst { .. } => meas = meas.map(|_| f64::NAN),
                Injection::NoiseBurst { std_dev, .. } => {
                    let e: f64 = StandardNormal.sample(&mut rng);
                    meas = meas.map(|v| v + std_dev * e);
                }
                Injection::Drop { probability, .. } => {
                    if rng.random::<f64>() < probability {
                        meas = None;
                    }
                }
            }
        }
        if let (Some(q), Some(v)) = (o.quantization, meas) {
            if v.is_finite() {
                meas = Some(q.apply(v));
            }
        }
        let rep = ctl.step(meas, &truth);
        sink.record(&Record {
            t,
            y_true,
            y_meas: meas,
            truth,
            rep,
        });
        if k + 1 == samples {
            break;
        }
        let u = rep.u;
        let bounded = |v: f64| v.is_finite() && v.abs() <= o.divergence_bound;
        if !(bounded(u) && z.iter().all(|v| bounded(*v))) {
            diverged_at = Some(t);
            break;
        }
        if delay > 0.0 {
            rk_a.advance(plant, &mut z, u_prev, delay * o.t);
            rk_b.advance(plant, &mut z, u, (1.0 - delay) * o.t);
        } else {
            rk_b.advance(plant, &mut z, u, o.t);
        }
        u_prev = u;
    }
    RunEnd {
        controller: ctl.name(),
        z_final: z,
        diverged_at,
    }
}
