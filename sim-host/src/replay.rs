//! Replay of logged rig data through the core: each sample's y is fed to
//! the controller and the logged u is recorded as the applied input, so the
//! identification uses the logged excitation and the reconstruction the
//! inputs the plant really received.

use crate::controllers::DdflSpec;
use anyhow::{anyhow, bail, Context, Result};
use std::path::Path;

/// One logged sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoggedSample {
    /// Time (s).
    pub t: f64,
    /// Measured output (`None`: empty cell, a missed sample).
    pub y: Option<f64>,
    /// Applied input.
    pub u: f64,
}

/// Relative tolerance on the sampling period.
pub const PERIOD_TOLERANCE: f64 = 1e-3;

fn parse_cell(cell: &str, col: &str, line: u64, allow_empty: bool) -> Result<Option<f64>> {
    let c = cell.trim();
    if c.is_empty() && allow_empty {
        return Ok(None);
    }
    c.parse::<f64>()
        .map(Some)
        .map_err(|_| anyhow!("line {line}: column `{col}`: `{c}` is not a number"))
}

/// Reads a log with columns `t`, `y`, `u` (any order, extra columns
/// ignored). Errors name the line: a missing column, a non-numeric cell,
/// a non-uniform sampling period (relative deviation > [`PERIOD_TOLERANCE`]).
/// An empty `y` cell is a missed sample. Returns the samples and T.
pub fn read_log(text: &str) -> Result<(Vec<LoggedSample>, f64)> {
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let header = rd
        .headers()
        .context("line 1: cannot read the header")?
        .clone();
    let col = |name: &str| {
        header.iter().position(|h| h == name).ok_or_else(|| {
            anyhow!(
                "line 1: missing column `{name}` (expected columns t, y, u; found: {})",
                header.iter().collect::<Vec<_>>().join(", ")
            )
        })
    };
    let (it, iy, iu) = (col("t")?, col("y")?, col("u")?);
    let mut out: Vec<LoggedSample> = Vec::new();
    let mut period = None;
    for rec in rd.records() {
        let rec = rec.map_err(|e| anyhow!("{e}"))?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        let get = |i: usize, name: &str| {
            rec.get(i)
                .ok_or_else(|| anyhow!("line {line}: missing value in column `{name}`"))
        };
        let t = parse_cell(get(it, "t")?, "t", line, false)?.unwrap_or(f64::NAN);
        let y = parse_cell(get(iy, "y")?, "y", line, true)?;
        let u = parse_cell(get(iu, "u")?, "u", line, false)?.unwrap_or(f64::NAN);
        if !t.is_finite() || !u.is_finite() {
            bail!("line {line}: t and u must be finite");
        }
        if let Some(prev) = out.last() {
            let dt = t - prev.t;
            match period {
                None => {
                    if !(dt > 0.0) {
                        bail!("line {line}: time does not increase ({} -> {t})", prev.t);
                    }
                    period = Some(dt);
                }
                Some(p) => {
                    if ((dt - p) / p).abs() > PERIOD_TOLERANCE {
                        bail!(
                            "line {line}: non-uniform sampling: interval {dt} s differs from the period {p} s of the first interval"
                        );
                    }
                }
            }
        }
        out.push(LoggedSample { t, y, u });
    }
    let t = period.ok_or_else(|| anyhow!("the log needs at least two samples"))?;
    // The period as the mean interval (robust to rounding in the log).
    let t = if out.len() > 2 {
        (out[out.len() - 1].t - out[0].t) / (out.len() - 1) as f64
    } else {
        t
    };
    Ok((out, t))
}

/// Replays `log_path` through the controller `spec` (its T is replaced by
/// the log's period if `spec` is `None`: the paper's controller) and writes
/// the per-sample results to `out_path`.
pub fn replay(log_path: &Path, spec: Option<DdflSpec>, out_path: &Path) -> Result<usize> {
    let text = std::fs::read_to_string(log_path)
        .with_context(|| format!("reading {}", log_path.display()))?;
    let (samples, t) = read_log(&text).map_err(|e| anyhow!("{}: {e}", log_path.display()))?;
    let spec = match spec {
        Some(s) => {
            if ((s.t() - t) / t).abs() > PERIOD_TOLERANCE {
                bail!(
                    "controller.T = {} does not match the log's sampling period {t}",
                    s.t()
                );
            }
            s
        }
        None => DdflSpec::paper(t, 1),
    };
    let mut ctl = spec.build().map_err(|e| anyhow!(e))?;
    let rho = spec.rho;
    let tmp = out_path.with_extension("csv.partial");
    {
        let mut w =
            csv::Writer::from_path(&tmp).with_context(|| format!("writing {}", tmp.display()))?;
        for s in &samples {
            let (u_commanded, report) = ctl
                .replay(s.y, s.u)
                .ok_or_else(|| anyhow!("controller cannot replay"))?;
            w.serialize(crate::rows::ReplayRow {
                t: s.t,
                y: s.y,
                u_applied: s.u,
                u_commanded,
                report,
                rho,
            })?;
        }
        w.flush()?;
    }
    std::fs::rename(&tmp, out_path)?;
    Ok(samples.len())
}
