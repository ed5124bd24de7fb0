//! `ddfl._ddfl`: the Python bindings of ddfl-core (the firmware's controller,
//! the same bits) and of the simulator (`simulate`, `study`).
//!
//! Settings reach the core through its serde feature: the keywords of
//! `Controller(...)` are deserialized (pythonize) into the simulator's
//! `DdflSpec`, the `[controller]` table of a scenario file, so that a new
//! setting of the core is a keyword here with no change to this file.
#![forbid(unsafe_code)]

use ddfl_core::{Controller as Core, Phase, Real, SampleFault, SHAPES};
use ddfl_sim::controllers::{DdflSpec, Scalar};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The last sample's report: u, phase, fault and the estimate.
#[derive(Clone, Copy, Default)]
struct Last {
    u: f64,
    fault: Option<SampleFault>,
    xi: [f64; 4],
    alpha: f64,
    estimate: bool,
}

/// A controller of any shape and scalar type behind one interface (f64 in
/// and out; an f32 controller rounds y to f32 once, as a firmware caller
/// converting its ADC reading does).
trait Shaped: Send + Sync {
    fn step(&mut self, y: Option<f64>) -> Last;
    fn output(&mut self, y: f64) -> f64;
    fn update(&mut self) -> Last;
    fn reset(&mut self);
    fn restart_excitation(&mut self);
    fn phase(&self) -> Phase;
    fn beta_hat(&self) -> Option<f64>;
    fn beta_law(&self) -> Option<f64>;
    fn beta_filter(&self) -> Option<f64>;
    fn dither_amplitude(&self) -> Option<f64>;
    fn diagnostics(&self) -> ddfl_core::Diagnostics;
    fn rho(&self) -> usize;
    /// One step per y (NaN: missed) into `u`, and per step the phase code
    /// and β̂ when `full`; the last sample's report.
    fn run(&mut self, y: &[f64], full: bool) -> (Vec<f64>, Vec<u8>, Vec<f64>, Last);
}

struct Typed<F: Real, const RHO: usize, const N: usize, const M: usize>(Core<F, RHO, N, M>);

fn last<F: Real, const RHO: usize>(out: ddfl_core::Output<F, RHO>) -> Last {
    let mut l = Last {
        u: Real::to_f64(out.u),
        fault: out.fault,
        ..Last::default()
    };
    if let Some(e) = out.estimate {
        for (x, v) in l.xi.iter_mut().zip(e.xi.iter()) {
            *x = Real::to_f64(*v);
        }
        l.alpha = Real::to_f64(e.alpha);
        l.estimate = true;
    }
    l
}

impl<F: Real, const RHO: usize, const N: usize, const M: usize> Typed<F, RHO, N, M> {
    /// One sample: `step` with y, `step_missed` for `None`.
    #[inline(always)]
    fn sample(&mut self, y: Option<f64>) -> ddfl_core::Output<F, RHO> {
        match y {
            Some(y) => self.0.step(F::from_f64(y)),
            None => self.0.step_missed(),
        }
    }
}

impl<F: Real, const RHO: usize, const N: usize, const M: usize> Shaped for Typed<F, RHO, N, M>
where
    Core<F, RHO, N, M>: Send + Sync,
{
    fn step(&mut self, y: Option<f64>) -> Last {
        last(self.sample(y))
    }
    fn output(&mut self, y: f64) -> f64 {
        Real::to_f64(self.0.output(F::from_f64(y)))
    }
    fn update(&mut self) -> Last {
        last(self.0.update())
    }
    fn reset(&mut self) {
        self.0.reset();
    }
    fn restart_excitation(&mut self) {
        self.0.restart_excitation();
    }
    fn phase(&self) -> Phase {
        self.0.phase()
    }
    fn beta_hat(&self) -> Option<f64> {
        self.0.beta_hat().map(Real::to_f64)
    }
    fn beta_law(&self) -> Option<f64> {
        self.0.beta_law().map(Real::to_f64)
    }
    fn beta_filter(&self) -> Option<f64> {
        self.0.beta_filter().map(Real::to_f64)
    }
    fn dither_amplitude(&self) -> Option<f64> {
        self.0.dither_amplitude().map(Real::to_f64)
    }
    fn diagnostics(&self) -> ddfl_core::Diagnostics {
        self.0.diagnostics()
    }
    fn rho(&self) -> usize {
        RHO
    }
    fn run(&mut self, y: &[f64], full: bool) -> (Vec<f64>, Vec<u8>, Vec<f64>, Last) {
        let mut u = Vec::with_capacity(y.len());
        let (mut phase, mut beta) = (Vec::new(), Vec::new());
        let mut l = Last::default();
        if full {
            phase.reserve(y.len());
            beta.reserve(y.len());
        }
        for &v in y {
            let out = self.sample((!v.is_nan()).then_some(v));
            u.push(Real::to_f64(out.u));
            if full {
                phase.push(phase_code(out.phase));
                beta.push(self.0.beta_hat().map_or(f64::NAN, Real::to_f64));
            }
            l = last(out);
        }
        (u, phase, beta, l)
    }
}

/// Builds the controller of `spec`'s shape: the one shape table of the core.
fn build(spec: &DdflSpec) -> PyResult<Box<dyn Shaped>> {
    macro_rules! dispatch {
        ($(($rho:literal, $n:literal: $($m:literal)*))*) => {
            match (spec.rho, spec.m) {
                $($(($rho, $m) => {
                    return match spec.scalar {
                        Scalar::F64 => typed::<f64, $rho, $n, $m>(spec),
                        Scalar::F32 => typed::<f32, $rho, $n, $m>(spec),
                    };
                })*)*
                _ => {}
            }
        };
    }
    ddfl_core::for_each_shape!(dispatch);
    Err(PyValueError::new_err(
        ddfl_sim::controllers::unsupported_shape(spec.rho, spec.m),
    ))
}

fn typed<F: Real, const RHO: usize, const N: usize, const M: usize>(
    spec: &DdflSpec,
) -> PyResult<Box<dyn Shaped>>
where
    Core<F, RHO, N, M>: Send + Sync,
{
    let settings = spec.settings.to_scalar::<F>();
    match Core::<F, RHO, N, M>::new(&settings) {
        Ok(c) => Ok(Box::new(Typed(c))),
        Err(e) => Err(PyValueError::new_err(format!("{e}"))),
    }
}

/// A serde error of the settings as a Python exception: an unknown key is
/// a `TypeError` naming it (as an unknown keyword argument is), anything
/// else a `ValueError`.
fn settings_error(e: impl std::fmt::Display) -> PyErr {
    let text = e.to_string();
    if text.contains("unknown field") {
        PyTypeError::new_err(format!("ddfl.Controller: {text}"))
    } else {
        PyValueError::new_err(format!("ddfl.Controller: {text}"))
    }
}

fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Exciting => "exciting",
        Phase::Running => "running",
        Phase::Recovering => "recovering",
        Phase::Refused(_) => "refused",
        _ => "unknown",
    }
}

fn phase_code(p: Phase) -> u8 {
    match p {
        Phase::Exciting => 0,
        Phase::Running => 1,
        Phase::Recovering => 2,
        Phase::Refused(_) => 3,
        _ => 99,
    }
}

fn fault_name(f: Option<SampleFault>) -> Option<&'static str> {
    f.map(|f| match f {
        SampleFault::NonFinite => "non_finite",
        SampleFault::Implausible => "implausible",
        SampleFault::Missed => "missed",
        SampleFault::Anomaly => "anomaly",
        _ => "other",
    })
}

/// The data-driven feedback-linearizing controller (ddfl-core), of shape
/// (rho, m) in f32 or f64.
#[pyclass(module = "ddfl")]
struct Controller {
    inner: Box<dyn Shaped>,
    spec: DdflSpec,
    last: Last,
}

#[pymethods]
impl Controller {
    /// Controller(rho=2, m=None, scalar="f64", **settings); see ddfl.pyi.
    #[new]
    #[pyo3(signature = (rho=2, m=None, scalar="f64", **settings))]
    fn new(
        py: Python<'_>,
        rho: usize,
        m: Option<usize>,
        scalar: &str,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let table = match settings {
            Some(d) => d.copy()?,
            None => PyDict::new(py),
        };
        table.set_item("rho", rho)?;
        if let Some(m) = m {
            table.set_item("m", m)?;
        }
        table.set_item("scalar", scalar)?;
        let spec: DdflSpec = pythonize::depythonize(table.as_any()).map_err(settings_error)?;
        let inner = build(&spec)?;
        Ok(Self {
            inner,
            spec,
            last: Last::default(),
        })
    }

    /// u(k) for y(k): output and update in one call. A NaN or ±inf y is a
    /// faulty sample (the core's documented safe output; see `fault`).
    fn step(&mut self, y: f64) -> f64 {
        self.last = self.inner.step(Some(y));
        self.last.u
    }

    /// u(k) for a sample that did not arrive.
    fn step_missed(&mut self) -> f64 {
        self.last = self.inner.step(None);
        self.last.u
    }

    /// The latency-split form's first half: u(k) from y(k), at once.
    fn output(&mut self, y: f64) -> f64 {
        self.inner.output(y)
    }

    /// The latency-split form's second half, before the next output.
    fn update(&mut self) -> f64 {
        self.last = self.inner.update();
        self.last.u
    }

    /// Back to the start: a new excitation window, as constructed.
    fn reset(&mut self) {
        self.inner.reset();
        self.last = Last::default();
    }

    /// Re-identify β̂: a new excitation window (the loop opens meanwhile).
    fn restart_excitation(&mut self) {
        self.inner.restart_excitation();
    }

    /// One u per y in one call, without the GIL: NaN in `y` is a missed
    /// sample. Returns u, or (u, phase, beta_hat) with `full=True` (phase
    /// codes 0 exciting, 1 running, 2 recovering, 3 refused; β̂ NaN until
    /// known).
    #[pyo3(signature = (y, full=false))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        y: PyReadonlyArray1<'py, f64>,
        full: bool,
    ) -> PyResult<PyObject> {
        let y = y.as_slice()?.to_vec();
        let inner = &mut self.inner;
        let (u, phase, beta, lastv) = py.allow_threads(|| inner.run(&y, full));
        if !y.is_empty() {
            self.last = lastv;
        }
        let u = PyArray1::from_vec(py, u);
        if full {
            let t = (
                u,
                PyArray1::from_vec(py, phase),
                PyArray1::from_vec(py, beta),
            );
            Ok(t.into_pyobject(py)?.into_any().unbind())
        } else {
            Ok(u.into_any().unbind())
        }
    }

    /// "exciting", "running", "recovering" or "refused".
    #[getter]
    fn phase(&self) -> &'static str {
        phase_name(self.inner.phase())
    }

    /// Why the window was refused (the core's text), or None.
    #[getter]
    fn refusal(&self) -> Option<String> {
        match self.inner.phase() {
            Phase::Refused(r) => Some(format!("{r}")),
            _ => None,
        }
    }

    /// The last sample's fault ("non_finite", "implausible", "missed",
    /// "anomaly"), or None.
    #[getter]
    fn fault(&self) -> Option<&'static str> {
        fault_name(self.last.fault)
    }

    /// β̂ once identified, else None.
    #[getter]
    fn beta_hat(&self) -> Option<f64> {
        self.inner.beta_hat()
    }

    /// The β the law divides by, else None.
    #[getter]
    fn beta_law(&self) -> Option<f64> {
        self.inner.beta_law()
    }

    /// Robust mode: the β the filter predicts with, else None.
    #[getter]
    fn beta_filter(&self) -> Option<f64> {
        self.inner.beta_filter()
    }

    /// Robust mode: the amplitude of the dither's next draw (units of u),
    /// else None.
    #[getter]
    fn dither_amplitude(&self) -> Option<f64> {
        self.inner.dither_amplitude()
    }

    /// The last sample's ξ̂ (ρ values), or None.
    #[getter]
    fn xi_hat(&self) -> Option<Vec<f64>> {
        self.last
            .estimate
            .then(|| self.last.xi[..self.inner.rho()].to_vec())
    }

    /// The last sample's α̂, or None.
    #[getter]
    fn alpha_hat(&self) -> Option<f64> {
        self.last.estimate.then_some(self.last.alpha)
    }

    /// The core's counters and flags.
    #[getter]
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = self.inner.diagnostics();
        let out = PyDict::new(py);
        out.set_item("rejected", d.rejected)?;
        out.set_item("missed", d.missed)?;
        out.set_item("anomalies", d.anomalies)?;
        out.set_item("anomaly_latched", d.anomaly_latched)?;
        out.set_item("saturated", d.saturated)?;
        out.set_item("beta_from_prior", d.beta_from_prior)?;
        Ok(out)
    }

    /// The settings in force, as the `[controller]` table's keys.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pythonize::pythonize(py, &self.spec).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "ddfl.Controller(rho={}, m={}, scalar=\"{}\", phase=\"{}\")",
            self.spec.rho,
            self.spec.m,
            match self.spec.scalar {
                Scalar::F32 => "f32",
                Scalar::F64 => "f64",
            },
            phase_name(self.inner.phase())
        )
    }
}

/// A scenario's TOML text from a path, a TOML string or a dict with the
/// same keys.
fn scenario_text(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = obj.extract::<String>() {
        if !s.contains('\n') && std::path::Path::new(&s).is_file() {
            return std::fs::read_to_string(&s)
                .map_err(|e| PyValueError::new_err(format!("{s}: {e}")));
        }
        return Ok(s);
    }
    if obj.downcast::<PyDict>().is_ok() {
        let v: toml::Table = pythonize::depythonize(obj)
            .map_err(|e| PyValueError::new_err(format!("scenario: {e}")))?;
        return toml::to_string(&v).map_err(|e| PyValueError::new_err(format!("scenario: {e}")));
    }
    if let Ok(p) = obj.extract::<std::path::PathBuf>() {
        return std::fs::read_to_string(&p)
            .map_err(|e| PyValueError::new_err(format!("{}: {e}", p.display())));
    }
    Err(PyTypeError::new_err(
        "expected a scenario: a TOML path, a TOML string or a dict",
    ))
}

/// A trace as columns: numbers as float arrays (None as NaN), text (phase,
/// fault) as lists; the columns and names of the CSV trace files.
fn trace_columns<'py>(
    py: Python<'py>,
    trace: &ddfl_sim::sampled_loop::Trace,
) -> PyResult<Bound<'py, PyDict>> {
    let n_eta = trace.z_final.len().saturating_sub(trace.rho);
    let mut names: Vec<String> = Vec::new();
    let mut numbers: Vec<Vec<f64>> = Vec::new();
    let mut texts: Vec<Vec<Option<String>>> = Vec::new();
    let mut is_text: Vec<bool> = Vec::new();
    for record in &trace.records {
        let row = ddfl_sim::rows::TraceRow {
            record,
            rho: trace.rho,
            n_eta,
        };
        let serde_json::Value::Object(map) =
            serde_json::to_value(row).map_err(|e| PyValueError::new_err(e.to_string()))?
        else {
            continue;
        };
        if names.is_empty() {
            for (k, v) in &map {
                names.push(k.clone());
                is_text.push(v.is_string() || k == "phase" || k == "fault");
                numbers.push(Vec::new());
                texts.push(Vec::new());
            }
        }
        for (i, k) in names.iter().enumerate() {
            let v = map.get(k);
            if is_text[i] {
                texts[i].push(v.and_then(|v| v.as_str()).map(String::from));
            } else {
                numbers[i].push(v.and_then(|v| v.as_f64()).unwrap_or(f64::NAN));
            }
        }
    }
    let out = PyDict::new(py);
    for (i, k) in names.iter().enumerate() {
        if is_text[i] {
            out.set_item(k, std::mem::take(&mut texts[i]))?;
        } else {
            out.set_item(k, PyArray1::from_vec(py, std::mem::take(&mut numbers[i])))?;
        }
    }
    Ok(out)
}

/// Runs a scenario with its baselines; returns {role: {"trace": {column:
/// array}, "metrics": dict}}.
#[pyfunction]
fn simulate<'py>(py: Python<'py>, scenario: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let text = scenario_text(scenario)?;
    let sc = ddfl_sim::scenario::Scenario::from_toml(&text).map_err(PyValueError::new_err)?;
    let runs = py
        .allow_threads(|| sc.run_all())
        .map_err(PyValueError::new_err)?;
    let out = PyDict::new(py);
    for r in runs {
        let role = PyDict::new(py);
        role.set_item("controller", &r.controller)?;
        role.set_item("trace", trace_columns(py, &r.trace)?)?;
        role.set_item(
            "metrics",
            pythonize::pythonize(py, &r.metrics)
                .map_err(|e| PyValueError::new_err(e.to_string()))?,
        )?;
        let name = serde_json::to_value(r.role)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default();
        out.set_item(name, role)?;
    }
    Ok(out)
}

/// The noise study (`ddfl study`, the exact-FL reference included) on
/// scenarios; returns its rows as a list of dicts (study.csv's columns).
#[pyfunction]
#[pyo3(signature = (scenarios, sigmas=vec![0.0, 1e-4, 1e-3, 1e-2], seeds=20, duration=None, adrc_omegas=vec![10.0, 20.0, 50.0, 100.0]))]
fn study<'py>(
    py: Python<'py>,
    scenarios: Vec<Bound<'py, PyAny>>,
    sigmas: Vec<f64>,
    seeds: u64,
    duration: Option<f64>,
    adrc_omegas: Vec<f64>,
) -> PyResult<Bound<'py, PyList>> {
    use ddfl_sim::study::{Plan, Sensor, StudyScenario};
    let mut list = Vec::new();
    for s in &scenarios {
        let text = scenario_text(s)?;
        list.push(StudyScenario::from_toml(&text).map_err(PyValueError::new_err)?);
    }
    let mut plan = Plan::new(list, sigmas.into_iter().map(Sensor::Noise).collect(), seeds);
    plan.adrc_omegas = adrc_omegas;
    plan.duration = duration;
    // As `ddfl study`: with the exact-FL reference where the plant gives α and β.
    plan.exact_fl = true;
    let rows = py
        .allow_threads(|| plan.run(&|| {}))
        .map_err(PyValueError::new_err)?;
    let out = PyList::empty(py);
    for r in &rows {
        let v = pythonize::pythonize(py, &ddfl_sim::rows::StudyRow(r))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        out.append(v)?;
    }
    Ok(out)
}

/// The supported shapes (rho, m).
#[pyfunction]
fn shapes() -> Vec<(usize, usize)> {
    SHAPES.to_vec()
}

#[pymodule]
fn _ddfl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Controller>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(study, m)?)?;
    m.add_function(wrap_pyfunction!(shapes, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
