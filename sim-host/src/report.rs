//! Output of a run: CSV traces, SVG figures, `summary.json` and the printed
//! tables. Everything is written into a staging folder that is renamed onto
//! the output folder only when complete, so a failed run leaves nothing
//! half-written.

use crate::metrics::Metrics;
use crate::reproduce::{Reproduction, SweepPoint, SWEEP_SEEDS};
use crate::sampled_loop::Trace;
use crate::scenario::{Role, RunResult};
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
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
    for record in &trace.records {
        w.serialize(crate::rows::TraceRow {
            record,
            rho: trace.rho,
            n_eta,
        })?;
    }
    w.flush()?;
    Ok(())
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
    let mut builder = ChartBuilder::on(&root);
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
    root.present()?;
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

/// The printed comparison table of one case.
pub fn case_table(name: &str, results: &[RunResult]) -> String {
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
    for r in results {
        let m = &r.metrics;
        let ns = m
            .step_ns
            .get("running")
            .map(|t| t.median.to_string())
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            s,
            "  {:<34} {:>8} {:>11.3e} {:>11.3e} {:>6.3}..{:<5.3} {:>8.3} {:>8.4} {:>10}",
            r.controller,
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
    write_noise_study(stage, &rep.noise)?;
    let summary = summary_json(rep);
    std::fs::write(
        stage.path("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    Ok(())
}

/// The noise study's table (`noise_study.md`) and figures: band and chatter
/// against σ in case 1, β̂'s error against σ in case 2 (σ = 0 is drawn at
/// 1e-5 on the log axis; a median over diverged runs is infinite and not
/// drawn).
pub fn write_noise_study(stage: &Staging, cells: &[crate::noise_study::Cell]) -> Result<()> {
    use crate::noise_study::{table, Contender, Sensor, DURATION, SEEDS};
    std::fs::write(stage.path("noise_study.md"), table(cells))?;
    let curve = |case: u8, who: Contender, f: &dyn Fn(&crate::noise_study::Cell) -> f64| {
        let mut pts: Vec<(f64, f64)> = cells
            .iter()
            .filter(|c| c.case == case && c.contender == who)
            .filter_map(|c| match c.sensor {
                Sensor::Noise(s) => Some((if s > 0.0 { s } else { 1e-5 }, f(c))),
                Sensor::Adc12 => None,
            })
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts
    };
    let who = [
        ("paper mode", Contender::Paper, BLUE_),
        ("robust mode", Contender::Robust, GREEN_),
        ("ADRC, true b0, omega_o = 20", Contender::Adrc20, ORANGE_),
        ("ADRC, true b0, omega_o = 50", Contender::Adrc50, RED_),
    ];
    for (file, title, ylabel, f) in [
        (
            "fig_noise_band.svg",
            format!("Noise study, case 1: band (median max ||xi|| over the last third, {SEEDS} seeds)"),
            "band",
            (&|c: &crate::noise_study::Cell| c.band) as &dyn Fn(&crate::noise_study::Cell) -> f64,
        ),
        (
            "fig_noise_chatter.svg",
            format!("Noise study, case 1: chatter (median RMS of u(k) - u(k-1), last third, {SEEDS} seeds)"),
            "chatter",
            &|c: &crate::noise_study::Cell| c.chatter,
        ),
    ] {
        let series: Vec<Series> = who
            .iter()
            .map(|(name, w, color)| Series {
                name,
                points: curve(1, *w, f),
                color: *color,
                markers: true,
            })
            .collect();
        chart(
            &stage.path(file),
            &title,
            ("noise sigma on y (0 drawn at 1e-5)", ylabel),
            &series,
            (true, true),
        )?;
    }
    let beta: Vec<Series> = who[..2]
        .iter()
        .map(|(name, w, color)| Series {
            name,
            points: curve(2, *w, &|c| c.beta_error_median),
            color: *color,
            markers: true,
        })
        .collect();
    chart(
        &stage.path("fig_noise_beta_error.svg"),
        &format!(
            "Noise study, case 2: median |beta_hat - beta|/beta at {DURATION} s ({SEEDS} seeds)"
        ),
        ("noise sigma on y (0 drawn at 1e-5)", "relative error"),
        &beta,
        (true, true),
    )?;
    Ok(())
}
