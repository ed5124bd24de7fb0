//! The identification certificate refuses data that cannot determine β̂,
//! and refuses a β̂ of the wrong sign; f32 and f64 agree; every invalid
//! setting is a typed error; the certificate's fields match a batch SVD/QR.
mod common;
use common::*;
use ddfl::core_ctl::internals::Model;
use ddfl::core_ctl::{
    ConfigError, Controller, ControllerR2M3, Excitation, Phase, Refusal, Settings, Sign,
};
use nalgebra::{DMatrix, DVector};

type Paper = ControllerR2M3<f64>;

/// The paper's settings (l = 8) with gains `k`.
fn paper(k: [f64; 2]) -> Settings<f64> {
    let mut s = Settings::new(0.02, &k);
    s.l = Some(8);
    s
}

fn run(mut ctl: Paper, samples: usize) -> (Paper, Vec<f64>) {
    let model = Model::<f64, 2, 3, 3>::new(0.02).unwrap();
    let mut plant = ExactPlant::<3>::new(&model, [0.5, -0.3, 1.3], 2.0);
    let mut us = Vec::new();
    for _ in 0..samples {
        let out = ctl.step(plant.y());
        assert!(out.u.is_finite());
        us.push(out.u);
        plant.advance(out.u);
    }
    (ctl, us)
}

#[test]
fn constant_excitation_is_refused_for_rank() {
    let mut cfg = paper([-20.0, -10.0]);
    // One PRBS bit held over the whole window: a constant input.
    cfg.excitation = Excitation::Prbs {
        mean: 0.0,
        amplitude: 1.0,
        hold: 1000,
    };
    cfg.safe_u = Some(0.0);
    let (ctl, us) = run(Paper::new(&cfg).unwrap(), 40);
    match ctl.phase() {
        Phase::Refused(Refusal::RankDeficient { rank, columns }) => {
            assert_eq!(columns, 6);
            assert!(rank < 6);
        }
        p => panic!("expected a rank refusal, got {p:?}"),
    }
    let cert = ctl.certificate().unwrap();
    assert!(cert.rank < cert.columns && cert.condition.is_infinite());
    // After the refusal the safe output is applied.
    assert!(us[20..].iter().all(|&u| u == 0.0));
}

#[test]
fn wrong_sign_is_refused_and_restart_recovers() {
    let mut cfg = paper([-20.0, -10.0]);
    cfg.beta_sign = Some(Sign::Negative);
    let (ctl, _) = run(Paper::new(&cfg).unwrap(), 30);
    assert_eq!(ctl.phase(), Phase::Refused(Refusal::SignMismatch));
    assert!(ctl.beta_hat().is_none());
    assert!((ctl.certificate().unwrap().beta_hat - 2.0).abs() < 1e-9);
    // Declared positive → accepted.
    cfg.beta_sign = Some(Sign::Positive);
    let (ctl, _) = run(Paper::new(&cfg).unwrap(), 30);
    assert_eq!(ctl.phase(), Phase::Running);
    // A refused controller restarts its excitation on request.
    let mut cfg2 = paper([-20.0, -10.0]);
    cfg2.beta_min = 10.0;
    let (mut c2, _) = run(Paper::new(&cfg2).unwrap(), 30);
    assert_eq!(c2.phase(), Phase::Refused(Refusal::BetaTooSmall));
    c2.restart_excitation();
    assert_eq!(c2.phase(), Phase::Exciting);
}

#[test]
fn f32_and_f64_agree_on_beta() {
    // Same plant, same seed: the excitation and hence the identification
    // data are the same (up to f32 rounding of y and u).
    let t = 0.02;
    let x0 = [1.0, 0.0, 1.3];
    let r64 = exactness::<f64, 2, 3, 3, 8>(t, x0, 2.0, 5);
    let r32 = exactness::<f32, 2, 3, 3, 8>(t, x0, 2.0, 5);
    let b64 = 2.0 * (1.0 + r64.beta_rel);
    eprintln!(
        "beta rel err f64 {:.2e}, f32 {:.2e}",
        r64.beta_rel, r32.beta_rel
    );
    assert!((r32.beta_rel - r64.beta_rel).abs() * 2.0 / b64 < 0.01);
}

#[test]
fn invalid_configurations_are_typed_errors() {
    let good = paper([-20.0, -10.0]);
    assert!(Paper::new(&good).is_ok());
    let with = |f: &dyn Fn(&mut Settings<f64>)| {
        let mut c = good.clone();
        f(&mut c);
        c
    };
    let cases: Vec<(Settings<f64>, ConfigError)> = vec![
        (with(&|c| c.sample_period = 0.0), ConfigError::SamplePeriod),
        (with(&|c| c.sample_period = -0.1), ConfigError::SamplePeriod),
        (
            with(&|c| c.sample_period = f64::NAN),
            ConfigError::SamplePeriod,
        ),
        (
            with(&|c| c.sample_period = f64::INFINITY),
            ConfigError::SamplePeriod,
        ),
        (
            with(&|c| c.sample_period = 1e-300),
            ConfigError::SamplePeriod,
        ),
        (paper([f64::NAN, -10.0]), ConfigError::Gains),
        (paper([-20.0, f64::INFINITY]), ConfigError::Gains),
        (with(&|c| c.gains.truncate(1)), ConfigError::Gains),
        (
            with(&|c| c.gains = [-1.0, -2.0, -3.0].into_iter().collect()),
            ConfigError::Gains,
        ),
        (with(&|c| c.l = Some(5)), ConfigError::Columns),
        (with(&|c| c.l = Some(60_001)), ConfigError::Columns),
        (
            with(&|c| {
                c.u_min = 1.0;
                c.u_max = 1.0;
            }),
            ConfigError::ActuatorLimits,
        ),
        (with(&|c| c.u_min = f64::NAN), ConfigError::ActuatorLimits),
        (
            with(&|c| c.rate_limit = Some(0.0)),
            ConfigError::ActuatorLimits,
        ),
        (
            with(&|c| {
                c.u_min = -5.0;
                c.u_max = 5.0;
                c.u_initial = Some(6.0);
            }),
            ConfigError::ActuatorLimits,
        ),
        (
            with(&|c| {
                c.u_min = -3.0;
                c.u_max = 3.0; // the default excitation spans ±4
            }),
            ConfigError::Excitation,
        ),
        (with(&|c| c.beta_min = 0.0), ConfigError::BetaMin),
        (with(&|c| c.beta_min = -1.0), ConfigError::BetaMin),
        (
            with(&|c| c.safe_u = Some(f64::NAN)),
            ConfigError::SafeOutput,
        ),
        (
            with(&|c| {
                c.y_min = 1.0;
                c.y_max = -1.0;
            }),
            ConfigError::OutputBounds,
        ),
        (
            with(&|c| {
                c.excitation = Excitation::Gaussian {
                    mean: 0.0,
                    std_dev: -1.0,
                    bound: 1.0,
                }
            }),
            ConfigError::Excitation,
        ),
        (
            with(&|c| c.max_excitation_samples = 5),
            ConfigError::Acceptance,
        ),
        (
            with(&|c| c.rank_tolerance = Some(1.5)),
            ConfigError::Acceptance,
        ),
        (
            with(&|c| c.reference = [0.0, 0.0, f64::NAN].into_iter().collect()),
            ConfigError::Reference,
        ),
        (
            with(&|c| c.reference = [0.5].into_iter().collect()),
            ConfigError::Reference,
        ),
    ];
    for (cfg, err) in cases {
        let got = Paper::new(&cfg).err();
        assert_eq!(got, Some(err), "{cfg:?}");
        // Display is a sentence, not a debug dump.
        assert!(err.to_string().len() > 10);
    }
    // Without a setting for l, the default is 2·(2ρ + 2); with u_initial
    // unset, 0 clamped into the limits.
    let mut d = Settings::new(0.02, &[-20.0, -10.0]);
    assert_eq!(Paper::new(&d).unwrap().config().columns(), 12);
    d.u_min = 0.5;
    d.u_max = 10.0;
    d.excitation = Excitation::Prbs {
        mean: 5.0,
        amplitude: 1.0,
        hold: 1,
    };
    assert_eq!(Paper::new(&d).unwrap().last_input(), 0.5);
}

/// ∇^i y(k) = Σ_q (−1)^q·C(i, q)·y(k−q).
fn nabla(ys: &[f64], k: usize, i: usize) -> f64 {
    let mut c = 1.0;
    let mut s = 0.0;
    for q in 0..=i {
        s += if q % 2 == 0 { c } else { -c } * ys[k - q];
        c = c * (i - q) as f64 / (q + 1) as f64;
    }
    s
}

/// Every field of the certificate against a batch computation on the same
/// data: the differenced regression of the module docs (an exact
/// re-parameterisation of 𝒵₀), solved by nalgebra's SVD. An output
/// disturbance gives the fit a residual, so that the residual and its
/// term in the error bound are exercised.
#[test]
fn certificate_matches_batch_computation() {
    let t = 0.02;
    let mut s = Settings::new(t, &gains_for::<2>());
    s.l = Some(8);
    let mut ctl = Paper::new(&s).unwrap();
    let model = Model::<f64, 2, 3, 3>::new(t).unwrap();
    let mut plant = ExactPlant::<3>::new(&model, [0.5, -0.3, 1.3], 2.0);
    let (mut ys, mut us) = (Vec::new(), Vec::new());
    while ctl.phase() == Phase::Exciting && ys.len() < 100 {
        let y = plant.y() + 1e-3 * (1.7 * ys.len() as f64).sin();
        let u = ctl.step(y).u;
        ys.push(y);
        us.push(u);
        plant.advance(u);
    }
    let cert = *ctl.certificate().expect("the window completed");
    let (n, l) = (3, 8);
    assert_eq!((cert.rank, cert.columns, cert.rows), (6, 6, 8));
    // Row c of the regression is j = n + c (the rows of `hankel`).
    let a = DMatrix::from_fn(l, 2 * n, |c, r| {
        let j = n + c;
        if r < n {
            nabla(&ys, j - 1, r)
        } else {
            us[j - n + (r - n)]
        }
    });
    let target = DVector::from_fn(l, |c, _| nabla(&ys, n + c, n));
    let theta = a.clone().svd(true, true).solve(&target, 0.0).unwrap();
    let resid = &target - &a * &theta;
    let rel = |x: f64, reference: f64| ((x - reference) / reference).abs();
    // β̂ = θ_last·ρ!/T^ρ; the rounding of the two solvers is ~κ·ε ≈ 1e-12.
    let beta_batch = theta[2 * n - 1] * 2.0 / (t * t);
    assert!(
        rel(cert.beta_hat, beta_batch) < 1e-9,
        "{} {beta_batch}",
        cert.beta_hat
    );
    // The streamed residual (Σ w·t² of the rotations) against r = t − Aθ.
    let rms = resid.norm() / (l as f64).sqrt();
    assert!(
        resid.norm() > 1e-6 * target.norm(),
        "the disturbance leaves a residual"
    );
    assert!(
        rel(cert.residual_rms, rms) < 1e-6,
        "{} {rms}",
        cert.residual_rms
    );
    let relative = resid.norm() / target.norm();
    assert!(rel(cert.residual_relative, relative) < 1e-6);
    // ‖Ã‖_F·‖Ã⁺‖_F of the column-equilibrated matrix lies in [κ₂, (2ρ+2)·κ₂].
    let mut eq = a.clone();
    for mut col in eq.column_iter_mut() {
        let norm = col.norm();
        col /= norm;
    }
    // Both Frobenius norms follow from the singular values.
    let sv = eq.svd(false, false).singular_values;
    let kappa = sv.max() / sv.min();
    let frob = sv.norm() * sv.map(|s| 1.0 / s).norm();
    assert!(
        rel(cert.condition, frob) < 1e-6,
        "{} {frob}",
        cert.condition
    );
    assert!(frob >= kappa * (1.0 - 1e-12) && frob <= 6.0 * kappa);
    // The error bound against its documented formula, from the batch QR:
    // (‖δt‖ + Σ|θ_c|·‖δA_c‖ + ‖R⁻¹e_last‖·‖δA‖_F·‖r‖) / |z_last|, with
    // δy = ε·max|y| (over the y(j−1), y(j) of the rows) amplified by 2^i in
    // ∇^i, and (2ρ+2)·ε per column norm.
    let eps = f64::EPSILON;
    let ne = eps * (2 * n) as f64;
    let y_max = ys[n - 1..n + l].iter().fold(0.0f64, |m, y| m.max(y.abs()));
    let dy = eps * y_max * (l as f64).sqrt();
    let (mut data, mut da2) = (ne * target.norm() + dy * 2f64.powi(n as i32), 0.0);
    for c in 0..2 * n {
        let da = if c < n { dy * 2f64.powi(c as i32) } else { 0.0 } + ne * a.column(c).norm();
        data += theta[c].abs() * da;
        da2 += da * da;
    }
    let r = a.clone().qr().r();
    let mut e_last = DVector::zeros(2 * n);
    e_last[2 * n - 1] = 1.0;
    let w = r.solve_upper_triangular(&e_last).unwrap();
    let z_last = (r[(2 * n - 1, 2 * n - 1)] * theta[2 * n - 1]).abs();
    let bound = (data + w.norm() * da2.sqrt() * resid.norm()) / z_last;
    assert!(
        rel(cert.error_bound, bound) < 1e-6,
        "{} {bound}",
        cert.error_bound
    );
    assert!(cert.error_bound >= rel(cert.beta_hat, beta_batch));
    assert_eq!(ctl.phase(), Phase::Running);
}

/// Outputs so large that the squared row weights of the square-root-free
/// rotations overflow f32 (|y| ≈ 1e25, squares 1e50) cannot give a β̂: the
/// window is refused, u stays finite, and a restart on sane data is exact.
#[test]
fn overflowing_regression_is_refused_then_recovers() {
    let t = 0.02f32;
    let mut s = Settings::new(t, &[-20.0f32, -10.0]);
    s.l = Some(8);
    let mut ctl = Controller::<f32, 2, 3, 3>::new(&s).unwrap();
    for k in 0..40 {
        let o = ctl.step(1e25 * (k as f32 * 0.7).sin());
        assert!(o.u.is_finite());
    }
    assert!(
        matches!(ctl.phase(), Phase::Refused(_)),
        "phase {:?}",
        ctl.phase()
    );
    ctl.restart_excitation();
    let model = Model::<f64, 2, 3, 3>::new(f64::from(t)).unwrap();
    let mut plant = ExactPlant::<3>::new(&model, [0.05, -0.03, 0.13], 2.0);
    for _ in 0..40 {
        let u = ctl.step(plant.y() as f32).u;
        plant.advance(f64::from(u));
    }
    let beta = f64::from(ctl.beta_hat().expect("accepted after the restart"));
    assert!((beta - 2.0).abs() < 2e-3, "beta_hat {beta}");
}
