//! The noise study on any scenario: paper mode, robust mode (f64 and f32)
//! and ADRC given the true b0 at several observer bandwidths, against the
//! measurement noise, several seeds each, all in one parallel run
//! (`ddfl study`). The reproduction's noise study is a call of it on the
//! paper's plant ([`crate::noise_study`]).
//!
//! **Contenders**, derived from a scenario file's `[controller]`:
//! - `paper`: the file's controller in paper mode, the paper's method as
//!   published (no prior: `beta_sign`, `beta_min`, `beta_max` at their
//!   defaults), when the file gives `m` and `l`;
//! - `robust`, `robust_f32`: the file's controller in robust mode (it needs
//!   `beta_sign` and `beta_max`), in f64 and f32. A file in paper mode
//!   leaves m and l to robust mode's defaults; a file in robust mode keeps
//!   its own;
//! - `adrc_b0_w<ω_o>`: ADRC given b0 = `[baselines] adrc_b0`, or else the
//!   plant's β at the initial state, with the file's gains, at each ω_o;
//! - `exact_fl`: exact feedback linearization with the file's gains and
//!   the true ξ, α and β (the [`Oracle`] baseline), when the plant gives α
//!   and β and the plan asks for it (`ddfl study` does; the reproduction's
//!   noise study does not). It reads the true state, so the noise does not
//!   reach it: it is the reference for what the file's K does exactly —
//!   its start, and its noise-free band — not a contender at σ > 0.
//!
//! **Runs.** Seed s drives the excitation and dither (`seed = s`) and the
//! noise (`noise_seed = s`). A sensor is white noise of σ × `[study]
//! y_scale` (in the units of y), or an ADC (bits over a range). The file's
//! `[simulation]` is kept otherwise; its `[baselines]` are not run.

use crate::baselines::{Adrc, Oracle};
use crate::controllers::{robust_default_m, DdflSpec, Scalar};
pub use crate::metrics::LOST_Y_SCALES;
use crate::metrics::{median_nonfinite_as_inf, median_skipping_nonfinite, Metrics};
use crate::sampled_loop::Quantization;
use crate::scenario::Scenario;
use ddfl_core::Mode;
use rayon::prelude::*;
use serde::Serialize;

/// The observer bandwidths ω_o (rad/s) of the ADRC contenders by default.
pub const ADRC_OMEGAS: [f64; 4] = [10.0, 20.0, 50.0, 100.0];

/// A controller of the study (serialized as its [`Contender::label`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Contender {
    /// ddfl in paper mode.
    Paper,
    /// ddfl in robust mode, f64.
    Robust,
    /// ddfl in robust mode, f32.
    RobustF32,
    /// ADRC given the true b0, at this observer bandwidth (rad/s).
    AdrcB0 {
        /// ω_o (rad/s).
        omega_o: f64,
    },
    /// Exact feedback linearization on the true state (the reference).
    ExactFl,
}

impl Serialize for Contender {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.label())
    }
}

impl Contender {
    /// The label in tables, study.csv and summary.json (`robust_f32`,
    /// `adrc_b0_w20`).
    pub fn label(self) -> String {
        match self {
            Self::Paper => "paper".into(),
            Self::Robust => "robust".into(),
            Self::RobustF32 => "robust_f32".into(),
            Self::AdrcB0 { omega_o } => format!("adrc_b0_w{omega_o}"),
            Self::ExactFl => "exact_fl".into(),
        }
    }

    /// Whether this is ddfl (paper or robust mode).
    pub fn is_ddfl(self) -> bool {
        matches!(self, Self::Paper | Self::Robust | Self::RobustF32)
    }
}

/// The measurement of a run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Sensor {
    /// White Gaussian noise of this σ, in units of the scenario's
    /// `[study] y_scale`.
    Noise(f64),
    /// An ADC: `bits` over [lo, hi] (in the units of y), no added noise.
    Adc {
        /// Resolution in bits.
        bits: u32,
        /// Lower end of the range.
        lo: f64,
        /// Upper end of the range.
        hi: f64,
    },
}

impl Sensor {
    /// A short label (`sigma=1e-3`, `adc12`).
    pub fn label(self) -> String {
        match self {
            Self::Noise(s) => format!("sigma={s:e}"),
            Self::Adc { bits, .. } => format!("adc{bits}"),
        }
    }

    /// An ADC from `BITS:LO:HI` (the CLI's `--adc`, e.g. `12:-5:5`): 1 to
    /// 31 bits over [LO, HI], LO < HI.
    pub fn parse_adc(s: &str) -> Result<Self, String> {
        let bad = || format!("--adc {s}: expected BITS:LO:HI, e.g. 12:-5:5");
        let parts: Vec<&str> = s.split(':').collect();
        let [bits, lo, hi] = parts.as_slice() else {
            return Err(bad());
        };
        let bits: u32 = bits.parse().map_err(|_| bad())?;
        let lo: f64 = lo.parse().map_err(|_| bad())?;
        let hi: f64 = hi.parse().map_err(|_| bad())?;
        if !(1..=31).contains(&bits) || !(lo < hi) {
            return Err(bad());
        }
        Ok(Self::Adc { bits, lo, hi })
    }

    /// σ in the units of y for a plant of `y_scale` (0 for an ADC).
    pub fn sigma(self, y_scale: f64) -> f64 {
        match self {
            Self::Noise(s) => s * y_scale,
            Self::Adc { .. } => 0.0,
        }
    }
}

/// One scenario of a study, with the contenders its file gives.
#[derive(Clone, Debug)]
pub struct StudyScenario {
    /// The scenario as its file gives it.
    pub scenario: Scenario,
    /// The paper-mode controller, when the file gives m and l.
    pub paper: Option<DdflSpec>,
    /// The robust-mode controller (f64).
    pub robust: DdflSpec,
    /// The b0 the ADRC contenders are given.
    pub b0: f64,
    /// Whether the plant gives α and β (the exact-FL reference can run).
    pub has_truth: bool,
}

impl StudyScenario {
    /// [`Self::from_toml`] on a file's text; errors name the file
    /// (`reading PATH: …`, `PATH: …`).
    pub fn from_file(path: &std::path::Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("reading {}: {e}", path.display()))?;
        Self::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Parses and validates a scenario file's text for the study: the same
    /// checks and messages as `ddfl scenario`, then what the study needs
    /// (robust mode's `beta_sign` and `beta_max`, a β for ADRC's b0).
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let scenario = Scenario::from_toml(text)?;
        let table: toml::Table = toml::from_str(text).map_err(|e| format!("scenario: {e}"))?;
        let given = |key: &str| {
            table
                .get("controller")
                .and_then(|c| c.as_table())
                .is_some_and(|c| c.contains_key(key))
        };
        let file = &scenario.controller;
        let paper = (given("m") && given("l")).then(|| {
            let mut p = file.clone();
            let d = ddfl_core::Settings::<f64>::new(p.t(), &p.gains());
            p.settings.mode = Mode::Paper;
            p.settings.beta_sign = d.beta_sign;
            p.settings.beta_min = d.beta_min;
            p.settings.beta_max = d.beta_max;
            p
        });
        let mut robust = file.clone();
        if file.settings.mode != Mode::Robust {
            robust.settings.mode = Mode::Robust;
            robust.m = robust_default_m(robust.rho);
            robust.settings.l = None;
        }
        if robust.settings.beta_sign.is_none() || robust.settings.beta_max.is_none() {
            return Err(
                "controller.beta_sign/beta_max: the study's robust mode needs the sign of beta and a prior (beta_min, beta_max)"
                    .into(),
            );
        }
        robust.build().map(|_| ())?;
        let b0 = match scenario.baselines.adrc_b0 {
            Some(b0) => b0,
            None => {
                let (plant, z0) = scenario.plant.build()?;
                plant.truth(&z0).beta
            }
        };
        if !(b0.is_finite() && b0 != 0.0) {
            return Err(
                "baselines.adrc_b0: the study's ADRC needs b0: give plant.beta or baselines.adrc_b0"
                    .into(),
            );
        }
        let has_truth = scenario.plant.build()?.0.has_truth();
        Ok(Self {
            scenario,
            paper,
            robust,
            b0,
            has_truth,
        })
    }

    /// The contenders of this scenario, in table order (`exact_fl`: with
    /// the exact-FL reference, when the plant gives α and β).
    pub fn contenders(&self, omegas: &[f64], exact_fl: bool) -> Vec<Contender> {
        let mut v = Vec::new();
        if self.paper.is_some() {
            v.push(Contender::Paper);
        }
        v.extend([Contender::Robust, Contender::RobustF32]);
        v.extend(omegas.iter().map(|&omega_o| Contender::AdrcB0 { omega_o }));
        if exact_fl && self.has_truth {
            v.push(Contender::ExactFl);
        }
        v
    }

    /// The scenario of one run (`duration`: an override).
    pub fn run_scenario(
        &self,
        who: Contender,
        sensor: Sensor,
        seed: u64,
        duration: Option<f64>,
    ) -> Scenario {
        let mut s = self.scenario.clone();
        if let Some(d) = duration {
            s.duration = d;
        }
        let mut spec = match who {
            Contender::Paper => self.paper.clone().unwrap_or_else(|| self.robust.clone()),
            Contender::RobustF32 => DdflSpec {
                scalar: Scalar::F32,
                ..self.robust.clone()
            },
            _ => self.robust.clone(),
        };
        spec.settings.seed = seed;
        s.controller = spec;
        s.simulation.noise_std = sensor.sigma(s.study.y_scale);
        s.simulation.noise_seed = seed;
        if let Sensor::Adc { bits, lo, hi } = sensor {
            s.simulation.quantization = Some(Quantization { bits, lo, hi });
        }
        s.baselines.oracle = Some(false);
        s.baselines.adrc_omega_o = None;
        s.baselines.adrc_b0 = None;
        s
    }

    /// One run's metrics (no trace is kept).
    pub fn run(
        &self,
        who: Contender,
        sensor: Sensor,
        seed: u64,
        duration: Option<f64>,
    ) -> Result<Metrics, String> {
        self.run_recording(who, sensor, seed, duration, &mut ())
    }

    /// [`Self::run`], handing each sample to `sink` as it is produced (a
    /// `Vec<Record>` keeps the trace).
    pub fn run_recording(
        &self,
        who: Contender,
        sensor: Sensor,
        seed: u64,
        duration: Option<f64>,
        sink: &mut dyn crate::sampled_loop::RecordSink,
    ) -> Result<Metrics, String> {
        let s = self.run_scenario(who, sensor, seed, duration);
        let mut ctl: Box<dyn crate::controllers::SampledController> = match who {
            Contender::AdrcB0 { omega_o } => Box::new(Adrc::with_b0(
                s.controller.gains(),
                s.controller.t(),
                omega_o,
                self.b0,
            )),
            Contender::ExactFl => Box::new(Oracle::new(s.controller.gains())),
            _ => s.controller.build()?,
        };
        s.run_streaming(ctl.as_mut(), sink).map(|(_, m)| m)
    }
}

/// What a study runs.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The scenarios.
    pub scenarios: Vec<StudyScenario>,
    /// The measurements.
    pub sensors: Vec<Sensor>,
    /// Seeds 1..=seeds per cell.
    pub seeds: u64,
    /// The ADRC contenders' observer bandwidths (rad/s).
    pub adrc_omegas: Vec<f64>,
    /// A duration (s) replacing every scenario's.
    pub duration: Option<f64>,
    /// Only these contenders (empty: all of each scenario's).
    pub only: Vec<Contender>,
    /// Whether the exact-FL reference runs (`Contender::ExactFl`; off in
    /// [`Plan::new`], so that the reproduction's noise study and its
    /// summary.json keep their contenders).
    pub exact_fl: bool,
}

impl Plan {
    /// The study of `scenarios` at `sensors`, seeds 1..=`seeds`, every
    /// contender with ADRC at [`ADRC_OMEGAS`], the scenarios' durations.
    pub fn new(scenarios: Vec<StudyScenario>, sensors: Vec<Sensor>, seeds: u64) -> Self {
        Self {
            scenarios,
            sensors,
            seeds,
            adrc_omegas: ADRC_OMEGAS.to_vec(),
            duration: None,
            only: Vec::new(),
            exact_fl: false,
        }
    }
}

/// One run of a study: a row of `study.csv`.
#[derive(Clone, Debug)]
pub struct Row {
    /// The scenario's name.
    pub scenario: String,
    /// The controller.
    pub contender: Contender,
    /// The measurement.
    pub sensor: Sensor,
    /// σ in the units of y (0 for an ADC).
    pub sigma: f64,
    /// The scenario's `[study] y_scale`.
    pub y_scale: f64,
    /// The seed.
    pub seed: u64,
    /// The run's metrics.
    pub metrics: Metrics,
}

impl Plan {
    /// Every (scenario, contender, sensor, seed), in table order.
    fn jobs(&self) -> Vec<(usize, Contender, Sensor, u64)> {
        let mut jobs = Vec::new();
        for (i, sc) in self.scenarios.iter().enumerate() {
            let mut omegas = self.adrc_omegas.clone();
            for c in &self.only {
                if let Contender::AdrcB0 { omega_o } = *c {
                    if !omegas.contains(&omega_o) {
                        omegas.push(omega_o);
                    }
                }
            }
            let exact = self.exact_fl || self.only.contains(&Contender::ExactFl);
            let all = sc.contenders(&omegas, exact);
            let chosen = all
                .into_iter()
                .filter(|c| self.only.is_empty() || self.only.contains(c));
            for who in chosen {
                for &sensor in &self.sensors {
                    for seed in 1..=self.seeds {
                        jobs.push((i, who, sensor, seed));
                    }
                }
            }
        }
        jobs
    }

    /// The number of runs.
    pub fn runs(&self) -> usize {
        self.jobs().len()
    }

    /// Checks, before any run, that the runs fit in memory (with the
    /// duration override), as many at once as rayon runs in parallel.
    pub fn check(&self) -> Result<(), String> {
        if self.seeds == 0 || self.sensors.is_empty() || self.scenarios.is_empty() {
            return Err("study: needs at least one scenario, one sensor and one seed".into());
        }
        for sc in &self.scenarios {
            let mut s = sc.scenario.clone();
            if let Some(d) = self.duration {
                if !(d.is_finite() && d > s.controller.t()) {
                    return Err(format!("--duration: expected a value > T, got {d}"));
                }
                s.duration = d;
            }
            s.check_memory(
                crate::metrics::MetricsSink::BYTES_PER_SAMPLE,
                rayon::current_num_threads(),
            )
            .map_err(|e| format!("{}: {e}", s.name))?;
        }
        Ok(())
    }

    /// Runs every job in parallel; `tick` is called after each run (a
    /// progress bar). Rows come back in table order.
    pub fn run(&self, tick: &(dyn Fn() + Sync)) -> Result<Vec<Row>, String> {
        self.check()?;
        self.jobs()
            .into_par_iter()
            .map(|(i, contender, sensor, seed)| {
                let sc = &self.scenarios[i];
                let metrics = sc
                    .run(contender, sensor, seed, self.duration)
                    .map_err(|e| format!("{}: {e}", sc.scenario.name))?;
                tick();
                Ok(Row {
                    scenario: sc.scenario.name.clone(),
                    contender,
                    sensor,
                    sigma: sensor.sigma(sc.scenario.study.y_scale),
                    y_scale: sc.scenario.study.y_scale,
                    seed,
                    metrics,
                })
            })
            .collect()
    }
}

/// The statistics of one (scenario, contender, sensor) over its seeds.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    /// Scenario name.
    pub scenario: String,
    /// Controller.
    pub contender: Contender,
    /// Measurement.
    pub sensor: Sensor,
    /// σ in the units of y.
    pub sigma: f64,
    /// The scenario's `[study] y_scale`.
    pub y_scale: f64,
    /// Seeds run.
    pub seeds: u64,
    /// Runs lost: diverged (a state or u past the run's divergence bound)
    /// or ended with ‖ξ‖ above [`LOST_Y_SCALES`] × the y scale.
    pub diverged: usize,
    /// Runs whose β in force (the law's) at the end has the wrong sign.
    pub wrong_sign: usize,
    /// Runs that ended on the prior (robust) or refused (paper).
    pub refused: usize,
    /// Median over the runs of max‖ξ‖ over the last third (a diverged run
    /// counts as ∞).
    pub band: f64,
    /// Median chatter (RMS of u(k) − u(k−1) over the last third; diverged:
    /// ∞).
    pub chatter: f64,
    /// Median |β̂ − β|/|β| at the end of the run (ddfl only; NaN for ADRC).
    pub beta_error_median: f64,
    /// 95th percentile of that error.
    pub beta_error_p95: f64,
    /// The largest of those errors.
    pub beta_error_max: f64,
    /// Median of the runs' β tracking error (median over the last half of
    /// |β_law − β|/|β|; diverged: ∞; NaN for the exact-FL reference).
    pub beta_tracking_median: f64,
    /// Median of the runs' 98th percentile of that error.
    pub beta_tracking_p98_median: f64,
    /// Median and largest of the start's peak (max ‖ξ‖ over the first
    /// 10 s; diverged: ∞).
    pub start_peak_median: f64,
    /// See `start_peak_median`.
    pub start_peak_max: f64,
    /// Median RMS ‖ξ‖ over the last half.
    pub xi_rms_median: f64,
    /// Median of the runs' median 60-second-window maximum of ‖ξ‖ over the
    /// last half.
    pub window_max_median: f64,
    /// Median of the last time the β tracking error exceeded 5 %.
    pub beta_off_5pct_last_t_median: f64,
    /// The plant's β was the same finite value throughout every run (issue
    /// 21's constant-β target applies; where it moves, with time or the
    /// state, the tracking target does).
    pub beta_constant: bool,
}

impl Cell {
    /// Issue 21's safety target in this cell: no run diverged and no run's
    /// law ends on a β of the wrong sign.
    pub fn is_safe(&self) -> bool {
        self.diverged == 0 && self.wrong_sign == 0
    }

    /// One line on the cell's safety events: "scenario contender sensor:
    /// diverged d/seeds, wrong sign w" (the tests' messages).
    pub fn safety(&self) -> String {
        format!(
            "{} {} {}: diverged {}/{}, wrong sign {}",
            self.scenario,
            self.contender.label(),
            self.sensor.label(),
            self.diverged,
            self.seeds,
            self.wrong_sign
        )
    }
}

/// The `p`-quantile (nearest rank) of `v`; NaN when empty.
pub fn percentile(mut v: Vec<f64>, p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() as f64 - 1.0) * p).round() as usize;
    v[i]
}

/// The cell of the rows `runs` (one contender, one sensor, one scenario).
pub fn cell(runs: &[&Row]) -> Cell {
    let first = runs[0];
    let ms: Vec<&Metrics> = runs.iter().map(|r| &r.metrics).collect();
    let who = first.contender;
    let errs: Vec<f64> = ms
        .iter()
        .filter(|m| who.is_ddfl() && m.beta_hat.is_finite())
        .map(|m| m.beta_rel_error())
        .collect();
    let state = |f: fn(&Metrics) -> f64| {
        median_nonfinite_as_inf(
            ms.iter()
                .map(|m| if m.diverged { f64::INFINITY } else { f(m) })
                .collect(),
        )
    };
    let start: Vec<f64> = ms.iter().map(|m| m.xi_norm_max_first_10s).collect();
    Cell {
        scenario: first.scenario.clone(),
        contender: who,
        sensor: first.sensor,
        sigma: first.sigma,
        y_scale: first.y_scale,
        seeds: runs.len() as u64,
        diverged: ms.iter().filter(|m| m.lost(first.y_scale)).count(),
        wrong_sign: ms.iter().filter(|m| m.law_sign_wrong()).count(),
        refused: ms.iter().filter(|m| m.refused || m.beta_from_prior).count(),
        band: state(|m| m.xi_norm_max_last_third),
        chatter: state(|m| m.chatter),
        beta_error_median: if errs.is_empty() {
            f64::NAN
        } else {
            median_skipping_nonfinite(errs.clone())
        },
        beta_error_p95: percentile(errs.clone(), 0.95),
        beta_error_max: errs.iter().copied().fold(f64::NAN, f64::max),
        // The exact-FL reference divides by the plant's own β (its runs
        // report no law's β): nothing to track (here and below).
        beta_tracking_median: if who == Contender::ExactFl {
            f64::NAN
        } else {
            state(|m| m.beta_tracking_error)
        },
        beta_tracking_p98_median: if who == Contender::ExactFl {
            f64::NAN
        } else {
            state(|m| m.beta_tracking_p98)
        },
        start_peak_median: median_nonfinite_as_inf(start.clone()),
        start_peak_max: start.iter().copied().fold(0.0, |a, b| {
            if b.is_nan() {
                f64::INFINITY
            } else {
                a.max(b)
            }
        }),
        xi_rms_median: state(|m| m.xi_rms_last_half),
        window_max_median: state(|m| m.xi_window_max_median_last_half),
        beta_off_5pct_last_t_median: if who == Contender::ExactFl {
            f64::NAN
        } else {
            median_skipping_nonfinite(ms.iter().map(|m| m.beta_off_5pct_last_t).collect())
        },
        beta_constant: ms
            .iter()
            .all(|m| m.beta_true_min.is_finite() && m.beta_true_min == m.beta_true_max),
    }
}

/// Issue 21's β target in robust mode's cell `c`, by the noise σ in units
/// of the y scale: where β is constant, the median |β̂ − β|/|β| at the end
/// ≤ 1 % at σ ≤ 1e-4 and ≤ 3 % at 1e-3; where it moves, the median β
/// tracking error ≤ 5 % at σ ≤ 1e-3 and ≤ 15 % at 1e-2. `None` where no
/// target applies (a constant β at σ > 1e-3, a moving one at σ > 1e-2,
/// an ADC); else whether it is met (a NaN misses).
pub fn beta_target_met(c: &Cell) -> Option<bool> {
    let Sensor::Noise(_) = c.sensor else {
        return None;
    };
    // The study's levels are decades; a relative slack of 1e-9 keeps
    // 1e-4 × y_scale ÷ y_scale on its level.
    let level = c.sigma / c.y_scale * (1.0 - 1e-9);
    let (value, bound) = if c.beta_constant {
        match level {
            l if l <= 1e-4 => (c.beta_error_median, 0.01),
            l if l <= 1e-3 => (c.beta_error_median, 0.03),
            _ => return None,
        }
    } else {
        match level {
            l if l <= 1e-3 => (c.beta_tracking_median, 0.05),
            l if l <= 1e-2 => (c.beta_tracking_median, 0.15),
            _ => return None,
        }
    };
    Some(value <= bound)
}

/// The cells of `rows`, in table order (rows of one cell are adjacent, as
/// [`Plan::run`] returns them).
pub fn cells(rows: &[Row]) -> Vec<Cell> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < rows.len() {
        let same = |r: &Row| {
            r.scenario == rows[i].scenario
                && r.contender == rows[i].contender
                && r.sensor == rows[i].sensor
        };
        let group: Vec<&Row> = rows[i..].iter().take_while(|r| same(r)).collect();
        i += group.len();
        out.push(cell(&group));
    }
    out
}

/// A Markdown cell value: 4 significant digits, "–" for NaN.
fn num(x: f64) -> String {
    if x.is_nan() {
        "–".into()
    } else {
        format!("{x:.3e}")
    }
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.2} %", 100.0 * x)
    } else if x.is_nan() {
        "–".into()
    } else {
        "inf".into()
    }
}

/// The table of one scenario's cells (Markdown): per (contender, sensor)
/// the diverged and wrong-sign counts, the windows on the prior, the
/// median band, chatter, β error at the end, β tracking error and the
/// start's peak.
pub fn table(cells: &[Cell], scenario: &str) -> String {
    let mut out = String::from(
        "| contender | sensor | σ | diverged | wrong sign | on prior/refused | band | chatter | β̂ error | β tracking | start peak (median / max) |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in cells.iter().filter(|c| c.scenario == scenario) {
        out.push_str(&format!(
            "| {} | {} | {:.0e} | {}/{} | {} | {} | {} | {} | {} | {} | {} / {} |\n",
            c.contender.label(),
            c.sensor.label(),
            c.sigma,
            c.diverged,
            c.seeds,
            c.wrong_sign,
            c.refused,
            num(c.band),
            num(c.chatter),
            pct(c.beta_error_median),
            pct(c.beta_tracking_median),
            num(c.start_peak_median),
            num(c.start_peak_max),
        ));
    }
    out
}

/// Every cell's steady state over the last half of its runs (the long-run
/// view, e.g. with `--duration 3600`): medians over the seeds of the RMS
/// ‖ξ‖, of the median 60-second-window maximum of ‖ξ‖, of the β tracking
/// error (|β_law − β|/|β|: its median and its 98th percentile over the
/// last half), and of the last time that error exceeded 5 %; and the
/// cell's chatter (as in [`table`]: over the last third), the price of each
/// RMS.
pub fn steady_state_table(cells: &[Cell]) -> String {
    let mut out = String::from(
        "| scenario | contender | sensor | diverged | RMS ‖ξ‖ | 60 s max ‖ξ‖ | chatter (last third) | β tracking | β tracking p98 | last off by 5 % (s) |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in cells {
        out.push_str(&format!(
            "| {} | {} | {} | {}/{} | {} | {} | {} | {} | {} | {} |\n",
            c.scenario,
            c.contender.label(),
            c.sensor.label(),
            c.diverged,
            c.seeds,
            num(c.xi_rms_median),
            num(c.window_max_median),
            num(c.chatter),
            pct(c.beta_tracking_median),
            pct(c.beta_tracking_p98_median),
            num(c.beta_off_5pct_last_t_median),
        ));
    }
    out
}

/// The scenarios of `cells`, in order.
pub fn scenario_names(cells: &[Cell]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for c in cells {
        if !names.contains(&c.scenario) {
            names.push(c.scenario.clone());
        }
    }
    names
}

/// The band robust mode is held to in a cell: the best ADRC's (the
/// smallest among the tunings that lost no run), and without noise at
/// least 1e-6 × the y scale (below that a band is rounding, not control).
pub fn band_target(best_adrc: f64, c: &Cell) -> f64 {
    if c.sigma == 0.0 && matches!(c.sensor, Sensor::Noise(_)) {
        best_adrc.max(1e-6 * c.y_scale)
    } else {
        best_adrc
    }
}

/// Robust mode (f64) against the best ADRC, one row per (scenario, noise
/// level): robust mode's band and chatter; the ADRC with the smallest band
/// among those that lost no run, its ω_o and band (at σ = 0 at least 1e-6 ×
/// the y scale: [`band_target`]); their ratio; the ADRC
/// tunings that have both a smaller band and a smaller chatter (robust mode
/// is dominated by them); robust mode's β̂ error (in parentheses where the
/// plant's β moves, [`beta_target_met`]) and β tracking; and its start peak
/// (max ‖ξ‖ over the first 10 s: the median and the worst seed) over the
/// smallest among the ADRC tunings that lost no run (issue 21's start
/// target: ≤ 2 and ≤ 3), and over the exact-FL reference's when it ran
/// (the column only when some cell has it; `–` in a scenario without it);
/// under the table, how many cells meet the target and
/// how many are within 2× / 3× of exact feedback linearization's start,
/// and how many meet issue 21's β targets.
/// Markdown.
pub fn comparison(cells: &[Cell]) -> String {
    let has_exact = cells.iter().any(|c| c.contender == Contender::ExactFl);
    let mut out = String::from(
        "| scenario | σ | robust: diverged | band | chatter | best ADRC (ω_o) | target band | band ÷ target | dominated by | β̂ error | β tracking | start ÷ best ADRC (median / worst) |",
    );
    out.push_str(if has_exact {
        " start ÷ exact FL (median / worst) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    } else {
        "\n|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    });
    // The summary under the table: noisy cells (σ > 0 or an ADC) and all.
    let (mut logs, mut behind, mut noisy, mut dominated_cells) = (Vec::new(), 0, 0, 0);
    let (mut lost, mut runs, mut start_met, mut rows) = (0, 0, 0, 0);
    let (mut exact_rows, mut exact_met, mut exact_beats_adrc) = (0, 0, 0);
    // Issue 21's β targets: (cells, met) where β is constant, where it moves.
    let (mut constant, mut moving) = ((0, 0), (0, 0));
    for c in cells.iter().filter(|c| c.contender == Contender::Robust) {
        if let Some(met) = beta_target_met(c) {
            let n = if c.beta_constant {
                &mut constant
            } else {
                &mut moving
            };
            n.0 += 1;
            n.1 += usize::from(met);
        }
        let adrc: Vec<&Cell> = cells
            .iter()
            .filter(|a| {
                a.scenario == c.scenario
                    && a.sensor == c.sensor
                    && matches!(a.contender, Contender::AdrcB0 { .. })
            })
            .collect();
        // The tunings that lost no run, and a ratio to one of their figures
        // ("–" without a positive finite one).
        let held = || adrc.iter().filter(|a| a.diverged == 0);
        let ratio = |x: f64, r: f64| {
            if r.is_finite() && r > 0.0 {
                format!("{:.2}", x / r)
            } else {
                "–".into()
            }
        };
        let best = held().min_by(|a, b| a.band.total_cmp(&b.band));
        let dominated: Vec<String> = adrc
            .iter()
            .filter(|a| band_target(a.band, c) < c.band && a.chatter < c.chatter)
            .map(|a| {
                a.contender
                    .label()
                    .trim_start_matches("adrc_b0_")
                    .to_string()
            })
            .collect();
        // The start peak against the smallest ADRC's (median, and worst
        // seed against worst seed).
        let start_median = held()
            .map(|a| a.start_peak_median)
            .fold(f64::INFINITY, f64::min);
        let start_max = held()
            .map(|a| a.start_peak_max)
            .fold(f64::INFINITY, f64::min);
        // The exact-FL reference's start (the file's K applied exactly).
        let exact = cells.iter().find(|a| {
            a.scenario == c.scenario && a.sensor == c.sensor && a.contender == Contender::ExactFl
        });
        if let Some(e) = exact {
            exact_rows += 1;
            exact_met += usize::from(
                c.start_peak_median <= 2.0 * e.start_peak_median
                    && c.start_peak_max <= 3.0 * e.start_peak_max,
            );
            exact_beats_adrc += usize::from(
                e.start_peak_median <= 2.0 * start_median && e.start_peak_max <= 3.0 * start_max,
            );
        }
        let (label, band) = match best {
            Some(b) => (
                b.contender
                    .label()
                    .trim_start_matches("adrc_b0_")
                    .to_string(),
                band_target(b.band, c),
            ),
            None => ("none (all lose runs)".into(), f64::NAN),
        };
        rows += 1;
        dominated_cells += usize::from(!dominated.is_empty());
        start_met += usize::from(
            c.start_peak_median <= 2.0 * start_median && c.start_peak_max <= 3.0 * start_max,
        );
        if !(c.sigma == 0.0 && matches!(c.sensor, Sensor::Noise(_))) {
            noisy += 1;
            lost += c.diverged;
            runs += c.seeds;
            let q = c.band / band;
            behind += usize::from(!(q <= 2.0));
            if q.is_finite() && q > 0.0 {
                logs.push(q.ln());
            }
        }
        out.push_str(&format!(
            "| {} | {} | {}/{} | {} | {} | {label} | {} | {} | {} | {} | {} | {} / {} |{}\n",
            c.scenario,
            c.sensor.label(),
            c.diverged,
            c.seeds,
            num(c.band),
            num(c.chatter),
            num(band),
            ratio(c.band, band),
            if dominated.is_empty() {
                "–".into()
            } else {
                dominated.join(", ")
            },
            if c.beta_constant {
                pct(c.beta_error_median)
            } else {
                format!("({})", pct(c.beta_error_median))
            },
            pct(c.beta_tracking_median),
            ratio(c.start_peak_median, start_median),
            ratio(c.start_peak_max, start_max),
            match (has_exact, exact) {
                (false, _) => String::new(),
                (true, None) => " – |".into(),
                (true, Some(e)) => format!(
                    " {} / {} |",
                    ratio(c.start_peak_median, e.start_peak_median),
                    ratio(c.start_peak_max, e.start_peak_max)
                ),
            },
        ));
    }
    let geomean = (logs.iter().sum::<f64>() / logs.len() as f64).exp();
    out.push_str(&format!(
        "\nOver the {} noisy cells (σ > 0 or an ADC) with a finite band ÷ target, its geometric mean is {geomean:.2}; {behind} of the {noisy} noisy cells are more than 2× behind (a lost run counts as ∞), and {lost} of their {runs} robust runs are lost. {dominated_cells} of the {rows} cells are dominated; the start target (≤ 2 / ≤ 3) is met in {start_met} of them.\n",
        logs.len(),
    ));
    out.push_str(&format!(
        "\nβ (issue 21's targets, σ in units of the y scale): where β is constant, β̂'s median error at the end is ≤ 1 % at σ ≤ 1e-4 and ≤ 3 % at 1e-3 in {} of the {} cells; where β moves (with time or the state; its β̂ error in parentheses, against β at the end), the median β tracking error is ≤ 5 % at σ ≤ 1e-3 and ≤ 15 % at 1e-2 in {} of the {} cells.\n",
        constant.1, constant.0, moving.1, moving.0,
    ));
    if exact_rows > 0 {
        out.push_str(&format!(
            "\nAgainst exact feedback linearization with the file's gains (the true state, α and β; the noise does not reach it), robust mode's start is within 2× (median) and 3× (worst seed) in {exact_met} of the {exact_rows} cells; exact feedback linearization itself meets the start target against the best ADRC in {exact_beats_adrc} of them.\n",
        ));
    }
    out
}
