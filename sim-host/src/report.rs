//! Output of a run: CSV traces, SVG figures, `summary.json` and the printed
//! tables. Everything is written into a staging folder that is renamed onto
//! the output folder only when complete, so a failed run leaves nothing
//! half-written.

use crate::metrics::Metrics;
use crate::reproduce::{Reproduction, SweepPoint};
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

/// Writes a trace as CSV: t, y (true), y_meas, u, ξ, η, α, β, ξ̂, α̂, β̂,
/// phase, fault.
pub fn write_trace_csv(path: &Path, trace: &Trace, n_eta: usize) -> Result<()> {
    let rho = trace.rho;
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("writing {}", path.display()))?;
    let mut header: Vec<String> = vec!["t".into(), "y".into(), "y_meas".into(), "u".into()];
    header.extend((1..=rho).map(|i| format!("xi{i}")));
    header.extend((1..=n_eta).map(|i| format!("eta{i}")));
    header.extend(["alpha".into(), "beta".into()]);
    header.extend((1..=rho).map(|i| format!("xi{i}_hat")));
    header.extend([
        "alpha_hat".into(),
        "beta_hat".into(),
        "phase".into(),
        "fault".into(),
    ]);
    w.write_record(&header)?;
    let opt = |v: Option<f64>| v.map(|x| format!("{x:e}")).unwrap_or_default();
    for r in &trace.records {
        let mut row: Vec<String> = vec![
            format!("{}", r.t),
            format!("{:e}", r.y_true),
            opt(r.y_meas),
            format!("{:e}", r.rep.u),
        ];
        row.extend(r.truth.xi[..rho].iter().map(|x| format!("{x:e}")));
        row.extend(r.truth.eta[..n_eta].iter().map(|x| format!("{x:e}")));
        row.push(format!("{:e}", r.truth.alpha));
        row.push(format!("{:e}", r.truth.beta));
        row.extend((0..rho).map(|i| opt(r.rep.xi_hat.map(|x| x[i]))));
        row.push(opt(r.rep.alpha_hat));
        row.push(opt(r.rep.beta_hat));
        row.push(r.rep.phase.map(|p| p.as_str()).unwrap_or("").into());
        row.push(r.rep.fault.map(|f| format!("{f:?}")).unwrap_or_default());
        w.write_record(&row)?;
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
/// On a log axis only the decades and their 2× and 5× multiples are
/// labelled ([`log_tick`]), so that labels of 8e-3, 9e-3 and 0.01 do not
/// run into each other.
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

/// [`tick`] on a log axis: empty except at 1, 2 and 5 × 10^k.
fn log_tick(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let mantissa = v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0, 10.0]
        .iter()
        .any(|m| (mantissa - m).abs() < 1e-6 * m)
    {
        tick(v)
    } else {
        String::new()
    }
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
                .x_label_formatter(&|v| if log.0 { log_tick(*v) } else { tick(*v) })
                .y_label_formatter(&|v| if log.1 { log_tick(*v) } else { tick(*v) })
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
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70);
    match log {
        (false, false) => draw!(builder.build_cartesian_2d(x0..x1, y0..y1)?),
        (false, true) => draw!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?),
        (true, false) => draw!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?),
        (true, true) => {
            draw!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?)
        }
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

/// Writes every file of the reproduction into `stage`.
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
    let tr = |i: usize| &rep.cases[i].ddfl().trace;
    let pts = |t: &Trace, f: &dyn Fn(&crate::sampled_loop::Record) -> f64| -> Vec<(f64, f64)> {
        t.records.iter().map(|r| (r.t, f(r))).collect()
    };
    let c1 = tr(0);
    let c2 = tr(1);
    chart(
        &stage.path("fig_internal_states.svg"),
        "Internal states (case 1): convergence to the Van der Pol limit cycle",
        ("t (s)", "eta"),
        &[
            Series {
                name: "eta1",
                points: pts(c1, &|r| r.truth.eta[0]),
                color: BLUE_,
                markers: false,
            },
            Series {
                name: "eta2",
                points: pts(c1, &|r| r.truth.eta[1]),
                color: ORANGE_,
                markers: false,
            },
        ],
        (false, false),
    )?;
    chart(
        &stage.path("fig_phase_portrait.svg"),
        "Phase portrait of the internal states",
        ("eta1", "eta2"),
        &[
            Series {
                name: "case 1",
                points: c1
                    .records
                    .iter()
                    .map(|r| (r.truth.eta[0], r.truth.eta[1]))
                    .collect(),
                color: BLUE_,
                markers: false,
            },
            Series {
                name: "case 2",
                points: c2
                    .records
                    .iter()
                    .map(|r| (r.truth.eta[0], r.truth.eta[1]))
                    .collect(),
                color: ORANGE_,
                markers: false,
            },
        ],
        (false, false),
    )?;
    chart(
        &stage.path("fig_xi_case1_vs_case2.svg"),
        "Controllable states: case 1 (alpha depends on eta) vs case 2",
        ("t (s)", "xi"),
        &[
            Series {
                name: "xi1 case 1",
                points: pts(c1, &|r| r.truth.xi[0]),
                color: BLUE_,
                markers: false,
            },
            Series {
                name: "xi2 case 1",
                points: pts(c1, &|r| r.truth.xi[1]),
                color: ORANGE_,
                markers: false,
            },
            Series {
                name: "xi1 case 2",
                points: pts(c2, &|r| r.truth.xi[0]),
                color: GREEN_,
                markers: false,
            },
            Series {
                name: "xi2 case 2",
                points: pts(c2, &|r| r.truth.xi[1]),
                color: RED_,
                markers: false,
            },
        ],
        (false, false),
    )?;
    let xin =
        |r: &crate::sampled_loop::Record| (r.truth.xi[0].powi(2) + r.truth.xi[1].powi(2)).sqrt();
    chart(
        &stage.path("fig_xi_norm.svg"),
        "||xi||: an O(T) neighbourhood (case 1) vs convergence to 0 (case 2)",
        ("t (s)", "||xi||"),
        &[
            Series {
                name: "case 1",
                points: pts(c1, &xin),
                color: BLUE_,
                markers: false,
            },
            Series {
                name: "case 2",
                points: pts(c2, &xin),
                color: GREEN_,
                markers: false,
            },
        ],
        (false, true),
    )?;
    let sweep = |pert: &str, f: fn(&SweepPoint) -> f64| -> Vec<(f64, f64)> {
        rep.sweep
            .iter()
            .filter(|p| p.perturbation == pert)
            .map(|p| (p.t, f(p)))
            .collect()
    };
    chart(
        &stage.path("fig_beta_error_vs_T.svg"),
        "|beta - beta_hat| against T (median of 5 seeds)",
        ("T (s)", "|beta - beta_hat|"),
        &[
            Series {
                name: "delta_beta = 0",
                points: sweep("none", |p| p.beta_error_median),
                color: RED_,
                markers: true,
            },
            Series {
                name: "delta_beta = 0.3 sin xi1",
                points: sweep("0.3sin", |p| p.beta_error_median),
                color: PURPLE_,
                markers: true,
            },
        ],
        (true, true),
    )?;
    chart(
        &stage.path("fig_reconstruction_error_vs_T.svg"),
        "Reconstruction errors against T (median over the closed loop, 5 seeds)",
        ("T (s)", "error"),
        &[
            Series {
                name: "||xi - xi_hat|| case 2",
                points: sweep("none", |p| p.xi_error_median),
                color: BLUE_,
                markers: true,
            },
            Series {
                name: "|alpha - alpha_hat| case 2",
                points: sweep("none", |p| p.alpha_error_median),
                color: GREEN_,
                markers: true,
            },
            Series {
                name: "||xi - xi_hat|| case 1",
                points: sweep("0.3sin", |p| p.xi_error_median),
                color: ORANGE_,
                markers: true,
            },
            Series {
                name: "|alpha - alpha_hat| case 1",
                points: sweep("0.3sin", |p| p.alpha_error_median),
                color: RED_,
                markers: true,
            },
        ],
        (true, true),
    )?;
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
    use crate::noise_study::{table, Contender, Sensor};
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
            "Noise study, case 1: band (median max ||xi|| over the last third, 20 seeds)",
            "band",
            (&|c: &crate::noise_study::Cell| c.band) as &dyn Fn(&crate::noise_study::Cell) -> f64,
        ),
        (
            "fig_noise_chatter.svg",
            "Noise study, case 1: chatter (median RMS of u(k) - u(k-1), last third)",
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
            title,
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
        "Noise study, case 2: median |beta_hat - beta|/beta at 30 s (20 seeds)",
        ("noise sigma on y (0 drawn at 1e-5)", "relative error"),
        &beta,
        (true, true),
    )?;
    Ok(())
}
