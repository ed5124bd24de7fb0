//! Issue 2: the identification certificate refuses data that cannot
//! determine β̂, and refuses a β̂ of the wrong sign; f32 and f64 agree.
mod common;
use common::*;
use ddfl::core_ctl::{
    Config, ConfigError, Controller, Excitation, Model, Phase, Refusal, SafeAction, Sign,
};

type Paper = Controller<f64, 2, 3, 3, 8>;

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
    let mut cfg = Config::<f64, 2>::new(0.02, [-20.0, -10.0]);
    // One PRBS bit held over the whole window: a constant input.
    cfg.excitation = Excitation::Prbs {
        mean: 0.0,
        amplitude: 1.0,
        hold: 1000,
    };
    cfg.safe = SafeAction::Fixed(0.0);
    let (ctl, us) = run(Paper::new(cfg).unwrap(), 40);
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
    let mut cfg = Config::<f64, 2>::new(0.02, [-20.0, -10.0]);
    cfg.acceptance.beta_sign = Some(Sign::Negative);
    let (ctl, _) = run(Paper::new(cfg).unwrap(), 30);
    assert_eq!(ctl.phase(), Phase::Refused(Refusal::SignMismatch));
    assert!(ctl.beta_hat().is_none());
    assert!((ctl.certificate().unwrap().beta_hat - 2.0).abs() < 1e-9);
    // Declared positive → accepted.
    cfg.acceptance.beta_sign = Some(Sign::Positive);
    let (ctl, _) = run(Paper::new(cfg).unwrap(), 30);
    assert_eq!(ctl.phase(), Phase::Running);
    // A refused controller restarts its excitation on request.
    let mut cfg2 = Config::<f64, 2>::new(0.02, [-20.0, -10.0]);
    cfg2.acceptance.beta_min = 10.0;
    let (mut c2, _) = run(Paper::new(cfg2).unwrap(), 30);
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
    let good = Config::<f64, 2>::new(0.02, [-20.0, -10.0]);
    assert!(Paper::new(good).is_ok());
    let cases: Vec<(Config<f64, 2>, ConfigError)> = vec![
        (
            Config {
                sample_period: 0.0,
                ..good
            },
            ConfigError::SamplePeriod,
        ),
        (
            Config {
                sample_period: -0.1,
                ..good
            },
            ConfigError::SamplePeriod,
        ),
        (
            Config {
                sample_period: f64::NAN,
                ..good
            },
            ConfigError::SamplePeriod,
        ),
        (
            Config {
                sample_period: f64::INFINITY,
                ..good
            },
            ConfigError::SamplePeriod,
        ),
        (
            Config {
                sample_period: 1e-300,
                ..good
            },
            ConfigError::SamplePeriod,
        ),
        (Config::new(0.02, [f64::NAN, -10.0]), ConfigError::Gains),
        (
            Config::new(0.02, [-20.0, f64::INFINITY]),
            ConfigError::Gains,
        ),
        (
            {
                let mut c = good;
                c.limits.u_min = 1.0;
                c.limits.u_max = 1.0;
                c
            },
            ConfigError::ActuatorLimits,
        ),
        (
            {
                let mut c = good;
                c.limits.u_min = f64::NAN;
                c
            },
            ConfigError::ActuatorLimits,
        ),
        (
            {
                let mut c = good;
                c.limits.rate = Some(0.0);
                c
            },
            ConfigError::ActuatorLimits,
        ),
        (
            {
                let mut c = good;
                c.limits.u_min = -3.0;
                c.limits.u_max = 3.0; // the default excitation spans ±4
                c
            },
            ConfigError::Excitation,
        ),
        (
            {
                let mut c = good;
                c.acceptance.beta_min = 0.0;
                c
            },
            ConfigError::BetaMin,
        ),
        (
            {
                let mut c = good;
                c.acceptance.beta_min = -1.0;
                c
            },
            ConfigError::BetaMin,
        ),
        (
            {
                let mut c = good;
                c.safe = SafeAction::Fixed(f64::NAN);
                c
            },
            ConfigError::SafeOutput,
        ),
        (
            {
                let mut c = good;
                c.y_min = 1.0;
                c.y_max = -1.0;
                c
            },
            ConfigError::OutputBounds,
        ),
        (
            {
                let mut c = good;
                c.excitation = Excitation::Gaussian {
                    mean: 0.0,
                    std_dev: -1.0,
                    bound: 1.0,
                };
                c
            },
            ConfigError::Excitation,
        ),
        (
            {
                let mut c = good;
                c.acceptance.max_excitation_samples = 5;
                c
            },
            ConfigError::Acceptance,
        ),
        (
            {
                let mut c = good;
                c.reference.feedforward = f64::NAN;
                c
            },
            ConfigError::Reference,
        ),
    ];
    for (cfg, err) in cases {
        let got = Paper::new(cfg).err();
        assert_eq!(got, Some(err), "{cfg:?}");
        // Display is a sentence, not a debug dump.
        assert!(err.to_string().len() > 10);
    }
}
