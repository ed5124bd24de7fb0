//! The rows of every CSV file the simulator writes. Each file has one row
//! type whose `Serialize` impl is the one definition of its columns: the
//! header is the field names of the first row (csv's serde support), so a
//! header cannot drift from its rows.

use crate::metrics::Metrics;
use crate::sampled_loop::Record;
use serde::ser::{Serialize, SerializeStruct, Serializer};

/// Column names of the per-index entries (ρ ≤ 4 and n − ρ ≤ 4:
/// [`crate::plant::MAX_PART`]).
const XI: [&str; 4] = ["xi1", "xi2", "xi3", "xi4"];
const ETA: [&str; 4] = ["eta1", "eta2", "eta3", "eta4"];
const XI_HAT: [&str; 4] = ["xi1_hat", "xi2_hat", "xi3_hat", "xi4_hat"];

/// One sample of a trace (`NAME.csv`, `NAME_oracle.csv`, …): t, y (the true
/// output), y_meas (what the controller was given; empty when missed), u,
/// ξ₁…ξ_ρ, η₁…η_{n−ρ}, α, β (the plant's truth), ξ̂₁…ξ̂_ρ, α̂, β̂ (the
/// controller's estimates; empty when it has none), phase, fault.
pub struct TraceRow<'a> {
    /// The sample.
    pub record: &'a Record,
    /// The plant's relative degree ρ.
    pub rho: usize,
    /// The plant's internal states n − ρ.
    pub n_eta: usize,
}

impl Serialize for TraceRow<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let (r, rho, n_eta) = (self.record, self.rho.min(4), self.n_eta.min(4));
        let mut st = s.serialize_struct("trace", 10 + 2 * rho + n_eta)?;
        st.serialize_field("t", &r.t)?;
        st.serialize_field("y", &r.y_true)?;
        st.serialize_field("y_meas", &r.y_meas)?;
        st.serialize_field("u", &r.rep.u)?;
        for (i, name) in XI.iter().enumerate().take(rho) {
            st.serialize_field(name, &r.truth.xi[i])?;
        }
        for (i, name) in ETA.iter().enumerate().take(n_eta) {
            st.serialize_field(name, &r.truth.eta[i])?;
        }
        st.serialize_field("alpha", &r.truth.alpha)?;
        st.serialize_field("beta", &r.truth.beta)?;
        for (i, name) in XI_HAT.iter().enumerate().take(rho) {
            st.serialize_field(name, &r.rep.xi_hat.map(|x| x[i]))?;
        }
        st.serialize_field("alpha_hat", &r.rep.alpha_hat)?;
        st.serialize_field("beta_hat", &r.rep.beta_hat)?;
        st.serialize_field("phase", &r.rep.phase.map(|p| p.as_str()))?;
        st.serialize_field("fault", &r.rep.fault.map(|f| format!("{f:?}")))?;
        st.end()
    }
}

/// The metric columns of one run, shared by `sweep.csv` and `study.csv`
/// (after their own leading columns): β̂, the plant's β at the end,
/// |β̂ − β|/|β|, refused, diverged, the band (max ‖ξ‖ over the last third),
/// chatter, max |u|, ‖ξ‖ at the end, the median reconstruction errors and
/// the certificate's error bound.
fn metric_fields<S: SerializeStruct>(st: &mut S, m: &Metrics) -> Result<(), S::Error> {
    st.serialize_field("beta_hat", &m.beta_hat)?;
    st.serialize_field("beta_true", &m.beta_true)?;
    st.serialize_field("beta_rel_error", &m.beta_rel_error())?;
    st.serialize_field("refused", &m.refused)?;
    st.serialize_field("diverged", &m.diverged)?;
    st.serialize_field("xi_norm_max_last_third", &m.xi_norm_max_last_third)?;
    st.serialize_field("chatter", &m.chatter)?;
    st.serialize_field("u_abs_max", &m.u_abs_max)?;
    st.serialize_field("xi_norm_final", &m.xi_norm_final)?;
    st.serialize_field("xi_error_median", &m.xi_error_median)?;
    st.serialize_field("alpha_error_median", &m.alpha_error_median)?;
    st.serialize_field("beta_error_bound", &m.beta_error_bound)?;
    Ok(())
}

/// The number of [`metric_fields`].
const METRIC_FIELDS: usize = 12;

/// One row of `sweep.csv`: the swept value, the seed, then the metrics.
pub struct SweepRow<'a> {
    /// The value of the swept parameter.
    pub value: f64,
    /// The seed (excitation and noise).
    pub seed: u64,
    /// The run's metrics.
    pub metrics: &'a Metrics,
}

impl Serialize for SweepRow<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("sweep", 2 + METRIC_FIELDS)?;
        st.serialize_field("value", &self.value)?;
        st.serialize_field("seed", &self.seed)?;
        metric_fields(&mut st, self.metrics)?;
        st.end()
    }
}

/// One row of `NAME_replay.csv`: the logged sample (t, y, the applied u),
/// what the core commanded for it, its phase, β̂, ξ̂, α̂ and the fault.
pub struct ReplayRow {
    /// Time (s).
    pub t: f64,
    /// The logged output (empty: missed).
    pub y: Option<f64>,
    /// The logged, applied input.
    pub u_applied: f64,
    /// The input the core commanded.
    pub u_commanded: f64,
    /// The step's report.
    pub report: crate::controllers::StepReport,
    /// ρ.
    pub rho: usize,
}

impl Serialize for ReplayRow {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let rep = &self.report;
        let rho = self.rho.min(4);
        let mut st = s.serialize_struct("replay", 8 + rho)?;
        st.serialize_field("t", &self.t)?;
        st.serialize_field("y", &self.y)?;
        st.serialize_field("u_applied", &self.u_applied)?;
        st.serialize_field("u_commanded", &self.u_commanded)?;
        st.serialize_field("phase", &rep.phase.map(|p| p.as_str()))?;
        st.serialize_field("beta_hat", &rep.beta_hat)?;
        for (i, name) in XI_HAT.iter().enumerate().take(rho) {
            st.serialize_field(name, &rep.xi_hat.map(|x| x[i]))?;
        }
        st.serialize_field("alpha_hat", &rep.alpha_hat)?;
        st.serialize_field("fault", &rep.fault.map(|f| format!("{f:?}")))?;
        st.end()
    }
}

/// One row of `study.csv`: the scenario, the contender, the sensor, σ (in
/// the units of y), the seed, the metrics of `sweep.csv`, and the β
/// tracking error.
pub struct StudyRow<'a>(pub &'a crate::study::Row);

impl Serialize for StudyRow<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let r = self.0;
        let mut st = s.serialize_struct("study", 6 + METRIC_FIELDS)?;
        st.serialize_field("scenario", &r.scenario)?;
        st.serialize_field("contender", &r.contender.label())?;
        st.serialize_field("sensor", &r.sensor.label())?;
        st.serialize_field("value", &r.sigma)?;
        st.serialize_field("seed", &r.seed)?;
        metric_fields(&mut st, &r.metrics)?;
        st.serialize_field("beta_tracking_error", &r.metrics.beta_tracking_error)?;
        st.end()
    }
}
