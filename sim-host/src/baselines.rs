//! Baselines on the same plant, T and K:
//!
//! * [`Oracle`]: exact feedback linearization that knows α and β at every
//!   sample (u = (−α + K·ξ)/β with the true ξ): the best any sampled-data
//!   feedback linearization with this K can do.
//! * [`Adrc`]: linear active-disturbance-rejection control, a discrete
//!   extended-state observer of order ρ + 1 (the same extended chain model,
//!   poles at exp(−ω_o·T)) with u = (−ẑ_{ρ+1} + K·ẑ_{1..ρ})/b0. It shares the
//!   ddfl excitation window: b0 = β̂ and the observer's initial state are
//!   taken from the same data, so the comparison isolates the estimator.
//!   [`Adrc::with_b0`] is its twin given a fixed b0 (e.g. the true β), the
//!   usual ADRC practice, closed-loop from the first sample.

use crate::controllers::{PhaseTag, SampledController, StepReport};
use crate::plant::{Truth, MAX_PART};
use ddfl_core::internals::{chain_a_bar, chain_b_bar};
use nalgebra::{DMatrix, DVector};
use std::time::Instant;

/// Exact feedback linearization with the true α, β and ξ.
pub struct Oracle {
    k: Vec<f64>,
}

impl Oracle {
    /// With gains `k` (ρ entries).
    pub fn new(k: Vec<f64>) -> Self {
        Self { k }
    }
}

impl SampledController for Oracle {
    fn name(&self) -> String {
        "oracle FL".into()
    }
    fn step(&mut self, _y: Option<f64>, truth: &Truth) -> StepReport {
        let v: f64 = self.k.iter().zip(truth.xi.iter()).map(|(k, x)| k * x).sum();
        StepReport {
            u: (-truth.alpha + v) / truth.beta,
            ..StepReport::default()
        }
    }
}

/// Linear ESO-based ADRC of order ρ + 1.
pub struct Adrc {
    k: Vec<f64>,
    omega_o: f64,
    /// The ddfl front end whose window gives b0 and the initial state;
    /// `None` for the twin given a fixed b0.
    ident: Option<Box<dyn SampledController>>,
    a: DMatrix<f64>,
    b: DVector<f64>,
    lc: DVector<f64>,
    /// Predicted extended state x̄(k|k−1) once running.
    xbar: Option<DVector<f64>>,
    b0: f64,
}

impl Adrc {
    /// ADRC with gains `k`, sample period `t`, observer bandwidth `omega_o`
    /// (rad/s), identifying b0 with `ident` (a ddfl controller).
    pub fn new(k: Vec<f64>, t: f64, omega_o: f64, ident: Box<dyn SampledController>) -> Self {
        Self::build(k, t, omega_o, Some(ident), 0.0)
    }

    /// The "fair twin": ADRC given a fixed `b0` (e.g. the true β). It needs
    /// no identification window: the loop closes at the first sample, with
    /// the observer started at (y(0), 0, …, 0).
    pub fn with_b0(k: Vec<f64>, t: f64, omega_o: f64, b0: f64) -> Self {
        Self::build(k, t, omega_o, None, b0)
    }

    fn build(
        k: Vec<f64>,
        t: f64,
        omega_o: f64,
        ident: Option<Box<dyn SampledController>>,
        b0: f64,
    ) -> Self {
        let rho = k.len();
        let n = rho + 1;
        // The core's extended chain model (ρ is known here only at run time).
        let a = DMatrix::from_fn(n, n, |i, j| chain_a_bar(t, i, j));
        let b = DVector::from_fn(n, |i, _| chain_b_bar(t, rho, i));
        // Ackermann for the predictor gain L' of (A, C), poles p = exp(−ω_o T);
        // the current-estimator gain is Lc = A⁻¹L'.
        let p = (-omega_o * t).exp();
        let mut phi = DMatrix::identity(n, n);
        let shifted = &a - DMatrix::identity(n, n) * p;
        for _ in 0..n {
            phi = &phi * &shifted;
        }
        let mut obs = DMatrix::zeros(n, n);
        let mut row = nalgebra::RowDVector::from_fn(n, |_, j| if j == 0 { 1.0 } else { 0.0 });
        for i in 0..n {
            obs.set_row(i, &row);
            row = &row * &a;
        }
        let mut en = DVector::zeros(n);
        en[n - 1] = 1.0;
        let obs_inv = obs
            .try_inverse()
            .expect("the chain of integrators is observable");
        let lp = phi * obs_inv * en;
        let a_inv = a.clone().try_inverse().expect("A is unit upper triangular");
        let lc = a_inv * lp;
        Self {
            k,
            omega_o,
            ident,
            a,
            b,
            lc,
            xbar: None,
            b0,
        }
    }
}

impl SampledController for Adrc {
    fn name(&self) -> String {
        match self.ident {
            Some(_) => format!("ADRC (ESO, omega_o={} rad/s)", self.omega_o),
            None => format!("ADRC (ESO, omega_o={} rad/s, b0={})", self.omega_o, self.b0),
        }
    }
    fn step(&mut self, y: Option<f64>, truth: &Truth) -> StepReport {
        let rho = self.k.len();
        if self.xbar.is_none() && self.ident.is_none() {
            let mut x = DVector::zeros(rho + 1);
            x[0] = y.filter(|v| v.is_finite()).unwrap_or(0.0);
            self.xbar = Some(x);
        }
        let Some(xbar) = self.xbar.as_ref() else {
            let Some(ident) = self.ident.as_mut() else {
                return StepReport::default();
            };
            // Identification window of the shared ddfl front end.
            let rep = ident.step(y, truth);
            if let (Some(PhaseTag::Running), Some(xi), Some(alpha), Some(b0)) =
                (rep.phase, rep.xi_hat, rep.alpha_hat, rep.beta_hat)
            {
                let mut x = DVector::zeros(rho + 1);
                for i in 0..rho {
                    x[i] = xi[i];
                }
                x[rho] = alpha;
                self.b0 = b0;
                self.xbar = Some(&self.a * x + &self.b * (b0 * rep.u));
            }
            return rep;
        };
        let t0 = Instant::now();
        let x = match y.filter(|v| v.is_finite()) {
            Some(y) => xbar + &self.lc * (y - xbar[0]),
            None => xbar.clone(),
        };
        let v: f64 = self.k.iter().enumerate().map(|(i, k)| k * x[i]).sum();
        let u = (-x[rho] + v) / self.b0;
        self.xbar = Some(&self.a * &x + &self.b * (self.b0 * u));
        let ns = t0.elapsed().as_nanos() as u64;
        let mut xi = [0.0; MAX_PART];
        for i in 0..rho {
            xi[i] = x[i];
        }
        StepReport {
            u,
            phase: Some(PhaseTag::Running),
            xi_hat: Some(xi),
            alpha_hat: Some(x[rho]),
            beta_hat: Some(self.b0),
            beta_law: Some(self.b0),
            ns,
            ..StepReport::default()
        }
    }
}
