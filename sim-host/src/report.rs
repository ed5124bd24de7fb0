//! Output of a run: CSV traces, SVG figures, `summary.json` and the printed
//! tables. Everything is written into a staging folder that is renamed onto
//! the output folder only when complete, so a failed run leaves nothing
//! half-written.

use crate::metrics::Metrics;
use crate::reproduce::{Reproduction, SweepPoint, SWEEP_SEEDS};
use crate::sampled_loop::{RecordSink, Trace};
use crate::scenario::Role;
use anyhow::{Context, Result};
use plotters::prelude::*;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A staging folder beside `out`, renamed onto it by [`Staging::commit`].
pub struct Staging {
    dir: PathBuf,
    out: PathBuf,
}

impl Staging {
    /// Creates `<out>.partial-<pid>`.
    pub fn new(out: &Path) -> Result<Self> {
        let name = out
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let dir = out.with_file_name(format!(".{name}.partial-{}", std::process::id()));
        if dir.exists() {
            std::fs::remove_dir_all(&dir)?;
        }
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(Self {
            dir,
            out: out.to_path_buf(),
        })
    }
    /// A path inside the staging folder.
    pub fn path(&self, file: &str) -> PathBuf {
        self.dir.join(file)
    }
    /// Replaces `out` with the staged files.
    pub fn commit(self) -> Result<PathBuf> {
        if self.out.exists() {
            std::fs::remove_dir_all(&self.out)
                .with_context(|| format!("replacing {}", self.out.display()))?;
        }
        std::fs::rename(&self.dir, &self.out)
            .with_context(|| format!("renaming onto {}", self.out.display()))?;
        Ok(self.out.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if self.dir.exists() {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// Writes a trace as CSV, one [`crate::rows::TraceRow`] per sample.
pub fn write_trace_csv(path: &Path, trace: &Trace, n_eta: usize) -> Result<()> {
    let mut w = TraceCsv::create(path, trace.rho, n_eta)?;
    for r in &trace.records {
        w.record(r);
    }
    w.finish()
}

/// A trace CSV written as the run produces it (a [`RecordSink`]): nothing
/// is kept in memory. A write error is kept and reported by
/// [`TraceCsv::finish`].
pub struct TraceCsv {
    w: csv::Writer<std::io::BufWriter<std::fs::File>>,
    rho: usize,
    n_eta: usize,
    error: Option<csv::Error>,
}

impl TraceCsv {
    /// Creates `path` for a plant of relative degree `rho` with `n_eta`
    /// internal states.
    pub fn create(path: &Path, rho: usize, n_eta: usize) -> Result<Self> {
        let f =
            std::fs::File::create(path).with_context(|| format!("writing {}", path.display()))?;
        Ok(Self {
            w: csv::Writer::from_writer(std::io::BufWriter::new(f)),
            rho,
            n_eta,
            error: None,
        })
    }

    /// Flushes the file; the first write error, if any.
    pub fn finish(mut self) -> Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e.into());
        }
        self.w.flush()?;
        Ok(())
    }
}

impl RecordSink for TraceCsv {
    fn record(&mut self, record: &crate::sampled_loop::Record) {
        if self.error.is_none() {
            let row = crate::rows::TraceRow {
                record,
                rho: self.rho,
                n_eta: self.n_eta,
            };
            if let Err(e) = self.w.serialize(row) {
                self.error = Some(e);
            }
        }
    }
}

/// A series of points for a chart.
pub struct Series<'a> {
    /// Legend.
    pub name: &'a str,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Draw markers instead of a line only.
    pub markers: bool,
}

fn bounds(series: &[Series], log: (bool, bool)) -> ((f64, f64), (f64, f64)) {
    let mut xb = (f64::INFINITY, f64::NEG_INFINITY);
    let mut yb = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(x, y) in &s.points {
            if !(x.is_finite() && y.is_finite()) || (log.0 && x <= 0.0) || (log.1 && y <= 0.0) {
                continue;
            }
            xb = (xb.0.min(x), xb.1.max(x));
            yb = (yb.0.min(y), yb.1.max(y));
        }
    }
    let pad = |b: (f64, f64), lg: bool| {
        if !(b.0.is_finite() && b.1.is_finite()) {
            return (1.0, 10.0);
        }
        if lg {
            (b.0 / 1.5, b.1 * 1.5)
        } else {
            let d = (b.1 - b.0).max(1e-12) * 0.05;
            (b.0 - d, b.1 + d)
        }
    };
    (pad(xb, log.0), pad(yb, log.1))
}

/// A compact tick label: 3 significant digits, scientific when small/large.
fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-2..1e4).contains(&a) {
        let s = format!("{v:.1e}");
        s.replace(".0e", "e")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// The grid of a log axis over [lo, hi]: the labelled (bold) lines and the
/// light ones. Up to 3 decades: labels at 1, 2 and 5 × 10^k and light lines
/// at every integer multiple; up to 8 decades: labels at each decade and
/// light lines at the multiples; beyond: a label every
/// ⌈decades/8⌉ decades and light lines at the other decades. Every decade
/// in range thus has a label or a light line, and labels never crowd.
fn log_grid(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let decades = (k1 - k0).max(1);
    let step = ((decades + 7) / 8).max(1);
    let (mut bold, mut light) = (Vec::new(), Vec::new());
    for k in k0..=k1 {
        let p = 10f64.powi(k);
        for m in 1..=9 {
            let v = m as f64 * p;
            if !(lo..=hi).contains(&v) {
                continue;
            }
            let labelled = if decades <= 3 {
                matches!(m, 1 | 2 | 5)
            } else {
                m == 1 && (k - k0) % step == 0
            };
            if labelled {
                bold.push(v);
            } else if decades <= 8 || m == 1 {
                light.push(v);
            }
        }
    }
    (bold, light)
}

/// Draws an SVG line chart (log axes optional).
pub fn chart(
    path: &Path,
    title: &str,
    labels: (&str, &str),
    series: &[Series],
    log: (bool, bool),
) -> Result<()> {
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    draw_chart(&root, title, labels, series, log)?;
    root.present()?;
    Ok(())
}

/// A chart in each of two panels side by side, under one file: (title,
/// axis labels, series) each, with the same log axes.
pub fn chart_pair(
    path: &Path,
    panels: [(&str, (&str, &str), &[Series]); 2],
    log: (bool, bool),
) -> Result<()> {
    let root = SVGBackend::new(path, (1500, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((1, 2));
    for (area, (title, labels, series)) in areas.iter().zip(panels) {
        draw_chart(area, title, labels, series, log)?;
    }
    root.present()?;
    Ok(())
}

/// Draws one chart onto `root`.
fn draw_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    labels: (&str, &str),
    series: &[Series],
    log: (bool, bool),
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let ((x0, x1), (y0, y1)) = bounds(series, log);
    macro_rules! draw {
        ($chart:expr) => {{
            let mut ch = $chart;
            ch.configure_mesh()
                .x_desc(labels.0)
                .y_desc(labels.1)
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v))
                .draw()?;
            for s in series {
                let pts: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .copied()
                    .filter(|&(x, y)| {
                        x.is_finite() && y.is_finite() && (!log.0 || x > 0.0) && (!log.1 || y > 0.0)
                    })
                    .collect();
                let color = s.color;
                ch.draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?
                    .label(s.name)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                if s.markers {
                    ch.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
                }
            }
            ch.configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()?;
        }};
    }
    let logx = || {
        let (bold, light) = log_grid(x0, x1);
        (x0..x1)
            .log_scale()
            .with_key_points(bold)
            .with_light_points(light)
    };
    let logy = || {
        let (bold, light) = log_grid(y0, y1);
        (y0..y1)
            .log_scale()
            .with_key_points(bold)
            .with_light_points(light)
    };
    let mut builder = ChartBuilder::on(root);
    builder
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70);
    match log {
        (false, false) => draw!(builder.build_cartesian_2d(x0..x1, y0..y1)?),
        (false, true) => draw!(builder.build_cartesian_2d(x0..x1, logy())?),
        (true, false) => draw!(builder.build_cartesian_2d(logx(), y0..y1)?),
        (true, true) => draw!(builder.build_cartesian_2d(logx(), logy())?),
    }
    Ok(())
}

fn metrics_json(m: &Metrics) -> Value {
    let mut v = serde_json::to_value(m).unwrap_or(Value::Null);
    if let Some(obj) = v.as_object_mut() {
        let running = m.step_ns.get("running").copied().unwrap_or_default();
        let by_phase = obj.remove("step_ns").unwrap_or(Value::Null);
        obj.insert(
            "step_ns".into(),
            json!({"median": running.median, "p99": running.p99, "max": running.max}),
        );
        obj.insert("step_ns_by_phase".into(), by_phase);
    }
    v
}

/// `summary.json` of the reproduction.
pub fn summary_json(rep: &Reproduction) -> Value {
    let cases: Vec<Value> = rep
        .cases
        .iter()
        .map(|c| {
            let ddfl = c.ddfl();
            let mut v = metrics_json(&ddfl.metrics);
            let o = v.as_object_mut().expect("object");
            o.insert("name".into(), json!(c.scenario.name));
            o.insert("T".into(), json!(c.scenario.controller.t()));
            o.insert("controller".into(), json!(ddfl.controller));
            let baselines: Vec<Value> = c
                .results
                .iter()
                .filter(|r| r.role != Role::Ddfl)
                .map(|r| {
                    let mut b = metrics_json(&r.metrics);
                    b.as_object_mut()
                        .expect("object")
                        .insert("controller".into(), json!(r.controller));
                    b
                })
                .collect();
            o.insert("baselines".into(), json!(baselines));
            v
        })
        .collect();
    json!({
        "cases": cases,
        "beta_sweep": rep.sweep,
        "slopes": rep.slopes,
        "noise_study": rep.noise,
    })
}

/// The printed comparison table of one case: a row per (controller name,
/// metrics).
pub fn case_table<'a>(
    name: &str,
    results: impl IntoIterator<Item = (&'a str, &'a Metrics)>,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{name}:");
    let _ = writeln!(
        s,
        "  {:<34} {:>8} {:>11} {:>11} {:>13} {:>8} {:>8} {:>10}",
        "controller",
        "beta_hat",
        "|xi| final",
        "max|xi| 3/3",
        "|eta| 2/2",
        "max|u|",
        "IAE(y)",
        "step ns"
    );
    for (controller, m) in results {
        let ns = m
            .step_ns
            .get("running")
            .map(|t| t.median.to_string())
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            s,
            "  {:<34} {:>8} {:>11.3e} {:>11.3e} {:>6.3}..{:<5.3} {:>8.3} {:>8.4} {:>10}",
            controller,
            if m.beta_hat.is_finite() {
                format!("{:.4}", m.beta_hat)
            } else {
                "-".into()
            },
            m.xi_norm_final,
            m.xi_norm_max_last_third,
            m.eta_norm_min_last_half,
            m.eta_norm_max_last_half,
            m.u_abs_max,
            m.iae_y,
            ns
        );
    }
    s
}

/// The printed sweep table.
pub fn sweep_table(points: &[SweepPoint]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "sampling-time sweep (medians over seeds):");
    let _ = writeln!(
        s,
        "  {:>8} {:>16} {:>16} {:>14} {:>14}",
        "T", "|b-b^| none", "|b-b^| 0.3sin", "|xi-xi^| c2", "|a-a^| c2"
    );
    let none: Vec<&SweepPoint> = points.iter().filter(|p| p.perturbation == "none").collect();
    for p in &none {
        let sin = points
            .iter()
            .find(|q| q.perturbation != "none" && q.t == p.t);
        let _ = writeln!(
            s,
            "  {:>8} {:>16.4e} {:>16.4e} {:>14.4e} {:>14.4e}",
            p.t,
            p.beta_error_median,
            sin.map(|q| q.beta_error_median).unwrap_or(f64::NAN),
            p.xi_error_median,
            p.alpha_error_median
        );
    }
    s
}

const BLUE_: RGBColor = RGBColor(31, 119, 180);
const ORANGE_: RGBColor = RGBColor(255, 127, 14);
const GREEN_: RGBColor = RGBColor(44, 160, 44);
const RED_: RGBColor = RGBColor(214, 39, 40);
const PURPLE_: RGBColor = RGBColor(148, 103, 189);

/// A curve of a reproduction figure: legend, colour, markers, and its
/// points taken from the reproduction.
type Curve = (
    &'static str,
    RGBColor,
    bool,
    fn(&Reproduction) -> Vec<(f64, f64)>,
);

/// A figure of the reproduction: file, title, axis labels, log axes and
/// curves. [`write_reproduction`] draws every entry of `FIGURES`.
struct Figure {
    file: &'static str,
    title: fn() -> String,
    axes: (&'static str, &'static str),
    log: (bool, bool),
    curves: &'static [Curve],
}

/// A trace's (t, f(record)) points: the ddfl run of case `i` (0: case 1).
fn case_points(
    rep: &Reproduction,
    i: usize,
    f: impl Fn(&crate::sampled_loop::Record) -> f64,
) -> Vec<(f64, f64)> {
    rep.cases[i]
        .ddfl()
        .trace
        .records
        .iter()
        .map(|r| (r.t, f(r)))
        .collect()
}

/// The (T, f(point)) points of the sampling-time sweep with perturbation
/// `pert` ("none" or "0.3sin").
fn sweep_points(rep: &Reproduction, pert: &str, f: fn(&SweepPoint) -> f64) -> Vec<(f64, f64)> {
    rep.sweep
        .iter()
        .filter(|p| p.perturbation == pert)
        .map(|p| (p.t, f(p)))
        .collect()
}

/// ‖ξ‖ of a record of the paper's plant (ρ = 2).
fn xi_norm(r: &crate::sampled_loop::Record) -> f64 {
    crate::metrics::norm(&r.truth.xi[..2])
}

/// The reproduction's figures.
const FIGURES: &[Figure] = &[
    Figure {
        file: "fig_internal_states.svg",
        title: || "Internal states (case 1): convergence to the Van der Pol limit cycle".into(),
        axes: ("t (s)", "eta"),
        log: (false, false),
        curves: &[
            ("eta1", BLUE_, false, |r| {
                case_points(r, 0, |x| x.truth.eta[0])
            }),
            ("eta2", ORANGE_, false, |r| {
                case_points(r, 0, |x| x.truth.eta[1])
            }),
        ],
    },
    Figure {
        file: "fig_phase_portrait.svg",
        title: || "Phase portrait of the internal states".into(),
        axes: ("eta1", "eta2"),
        log: (false, false),
        curves: &[
            ("case 1", BLUE_, false, |r| eta_portrait(r, 0)),
            ("case 2", ORANGE_, false, |r| eta_portrait(r, 1)),
        ],
    },
    Figure {
        file: "fig_xi_case1_vs_case2.svg",
        title: || "Controllable states: case 1 (alpha depends on eta) vs case 2".into(),
        axes: ("t (s)", "xi"),
        log: (false, false),
        curves: &[
            ("xi1 case 1", BLUE_, false, |r| {
                case_points(r, 0, |x| x.truth.xi[0])
            }),
            ("xi2 case 1", ORANGE_, false, |r| {
                case_points(r, 0, |x| x.truth.xi[1])
            }),
            ("xi1 case 2", GREEN_, false, |r| {
                case_points(r, 1, |x| x.truth.xi[0])
            }),
            ("xi2 case 2", RED_, false, |r| {
                case_points(r, 1, |x| x.truth.xi[1])
            }),
        ],
    },
    Figure {
        file: "fig_xi_norm.svg",
        title: || "||xi||: an O(T) neighbourhood (case 1) vs convergence to 0 (case 2)".into(),
        axes: ("t (s)", "||xi||"),
        log: (false, true),
        curves: &[
            ("case 1", BLUE_, false, |r| case_points(r, 0, xi_norm)),
            ("case 2", GREEN_, false, |r| case_points(r, 1, xi_norm)),
        ],
    },
    Figure {
        file: "fig_beta_error_vs_T.svg",
        title: || format!("|beta - beta_hat| against T (median of {SWEEP_SEEDS} seeds)"),
        axes: ("T (s)", "|beta - beta_hat|"),
        log: (true, true),
        curves: &[
            ("delta_beta = 0", RED_, true, |r| {
                sweep_points(r, "none", |p| p.beta_error_median)
            }),
            ("delta_beta = 0.3 sin xi1", PURPLE_, true, |r| {
                sweep_points(r, "0.3sin", |p| p.beta_error_median)
            }),
        ],
    },
    Figure {
        file: "fig_reconstruction_error_vs_T.svg",
        title: || {
            format!(
                "Reconstruction errors against T (median over the closed loop, {SWEEP_SEEDS} seeds)"
            )
        },
        axes: ("T (s)", "error"),
        log: (true, true),
        curves: &[
            ("||xi - xi_hat|| case 2", BLUE_, true, |r| {
                sweep_points(r, "none", |p| p.xi_error_median)
            }),
            ("|alpha - alpha_hat| case 2", GREEN_, true, |r| {
                sweep_points(r, "none", |p| p.alpha_error_median)
            }),
            ("||xi - xi_hat|| case 1", ORANGE_, true, |r| {
                sweep_points(r, "0.3sin", |p| p.xi_error_median)
            }),
            ("|alpha - alpha_hat| case 1", RED_, true, |r| {
                sweep_points(r, "0.3sin", |p| p.alpha_error_median)
            }),
        ],
    },
];

/// (η₁, η₂) along the ddfl run of case `i`.
fn eta_portrait(rep: &Reproduction, i: usize) -> Vec<(f64, f64)> {
    rep.cases[i]
        .ddfl()
        .trace
        .records
        .iter()
        .map(|r| (r.truth.eta[0], r.truth.eta[1]))
        .collect()
}

/// Writes every file of the reproduction into `stage`: the traces, the
/// figures (one table, `FIGURES`), the noise study and `summary.json`.
pub fn write_reproduction(stage: &Staging, rep: &Reproduction) -> Result<()> {
    for c in &rep.cases {
        for r in &c.results {
            write_trace_csv(
                &stage.path(&format!("{}{}.csv", c.scenario.name, r.role.file_suffix())),
                &r.trace,
                2,
            )?;
        }
    }
    for f in FIGURES {
        let series: Vec<Series> = f
            .curves
            .iter()
            .map(|(name, color, markers, points)| Series {
                name,
                points: points(rep),
                color: *color,
                markers: *markers,
            })
            .collect();
        chart(&stage.path(f.file), &(f.title)(), f.axes, &series, f.log)?;
    }
    write_noise_study(stage, &rep.noise_rows, &rep.noise)?;
    let summary = summary_json(rep);
    std::fs::write(
        stage.path("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    Ok(())
}

/// The reproduction's noise study: the study's files ([`write_study`]) and
/// β̂'s error against σ in case 2 (`fig_noise_beta_error.svg`; σ = 0 drawn
/// at 1e-5).
pub fn write_noise_study(
    stage: &Staging,
    rows: &[crate::study::Row],
    cells: &[crate::study::Cell],
) -> Result<()> {
    use crate::study::{Contender, Sensor};
    write_study(stage, rows, cells)?;
    let curve = |who: Contender| -> Vec<(f64, f64)> {
        let mut pts: Vec<(f64, f64)> = cells
            .iter()
            .filter(|c| c.scenario == "noise_case2" && c.contender == who)
            .filter_map(|c| match c.sensor {
                Sensor::Noise(s) => Some((if s > 0.0 { s } else { 1e-5 }, c.beta_error_median)),
                Sensor::Adc { .. } => None,
            })
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts
    };
    let seeds = cells.first().map_or(0, |c| c.seeds);
    let beta: Vec<Series> = [
        ("paper mode", Contender::Paper),
        ("robust mode", Contender::Robust),
    ]
    .iter()
    .map(|(name, who)| Series {
        name,
        points: curve(*who),
        color: contender_color(*who),
        markers: true,
    })
    .collect();
    chart(
        &stage.path("fig_noise_beta_error.svg"),
        &format!(
            "Noise study, case 2: median |beta_hat - beta|/beta at {} s ({seeds} seeds)",
            crate::noise_study::duration()
        ),
        ("noise sigma on y (0 drawn at 1e-5)", "relative error"),
        &beta,
        (true, true),
    )
}

/// The colour of a study contender in the figures.
fn contender_color(c: crate::study::Contender) -> RGBColor {
    use crate::study::Contender::*;
    match c {
        Paper => BLUE_,
        Robust => GREEN_,
        RobustF32 => RGBColor(23, 190, 207),
        AdrcB0 { omega_o } if omega_o <= 10.0 => ORANGE_,
        AdrcB0 { omega_o } if omega_o <= 20.0 => RED_,
        AdrcB0 { omega_o } if omega_o <= 50.0 => PURPLE_,
        AdrcB0 { .. } => RGBColor(140, 86, 75),
        ExactFl => RGBColor(64, 64, 64),
    }
}

/// A study's files: `study.csv` (one row per run), `study.md` (a table per
/// scenario) and `study_<scenario>.svg` (band and chatter against σ for
/// each contender, log axes; σ = 0 is drawn a decade below the smallest
/// σ > 0, and an ADC is not drawn).
pub fn write_study(
    stage: &Staging,
    rows: &[crate::study::Row],
    cells: &[crate::study::Cell],
) -> Result<()> {
    let mut w = csv::Writer::from_path(stage.path("study.csv"))?;
    for r in rows {
        w.serialize(crate::rows::StudyRow(r))?;
    }
    w.flush()?;
    let mut md = format!(
        "### Robust mode against the best ADRC\n\n{}\n",
        crate::study::comparison(cells)
    );
    for name in crate::study::scenario_names(cells) {
        let _ = writeln!(md, "### {name}\n\n{}", crate::study::table(cells, &name));
        study_figure(stage, cells, &name)?;
    }
    let _ = writeln!(
        md,
        "### Steady state over the last half\n\n{}",
        crate::study::steady_state_table(cells)
    );
    std::fs::write(stage.path("study.md"), md)?;
    Ok(())
}

/// `study_<scenario>.svg`.
fn study_figure(stage: &Staging, cells: &[crate::study::Cell], scenario: &str) -> Result<()> {
    use crate::study::Sensor;
    let mine: Vec<&crate::study::Cell> = cells.iter().filter(|c| c.scenario == scenario).collect();
    let smallest = mine
        .iter()
        .filter_map(|c| match c.sensor {
            Sensor::Noise(s) if s > 0.0 => Some(s),
            _ => None,
        })
        .fold(f64::INFINITY, f64::min);
    let zero_at = if smallest.is_finite() {
        smallest / 10.0
    } else {
        1e-5
    };
    let mut contenders: Vec<crate::study::Contender> = Vec::new();
    for c in &mine {
        if !contenders.contains(&c.contender) {
            contenders.push(c.contender);
        }
    }
    let labels: Vec<String> = contenders.iter().map(|c| c.label()).collect();
    let series = |f: fn(&crate::study::Cell) -> f64| -> Vec<Series> {
        contenders
            .iter()
            .zip(&labels)
            .map(|(who, name)| {
                let mut points: Vec<(f64, f64)> = mine
                    .iter()
                    .filter(|c| c.contender == *who)
                    .filter_map(|c| match c.sensor {
                        Sensor::Noise(s) => Some((if s > 0.0 { s } else { zero_at }, f(c))),
                        Sensor::Adc { .. } => None,
                    })
                    .collect();
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                Series {
                    name,
                    points,
                    color: contender_color(*who),
                    markers: true,
                }
            })
            .collect()
    };
    let seeds = mine.first().map_or(0, |c| c.seeds);
    let x = format!("noise sigma / y_scale (0 drawn at {zero_at:e})");
    let (band, chatter) = (series(|c| c.band), series(|c| c.chatter));
    let band_title = format!("{scenario}: band (median max ||xi||, last third, {seeds} seeds)");
    let chatter_title = format!("{scenario}: chatter (median RMS of u(k) - u(k-1), last third)");
    chart_pair(
        &stage.path(&format!("study_{scenario}.svg")),
        [
            (&band_title, (&x, "band"), &band),
            (&chatter_title, (&x, "chatter"), &chatter),
        ],
        (true, true),
    )
}
