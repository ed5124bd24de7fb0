//! Arbitrary measurement streams — NaN, ±∞, subnormals, ±1e30,
//! long runs of bad or missed samples between good ones — never make the
//! controller panic or emit a non-finite, out-of-limit or rate-violating u;
//! `reset` replays bit-identically; and after the stream, a restarted
//! identification on clean data is exact again (nothing was corrupted).
mod common;
use common::ExactPlant;
use ddfl::core_ctl::internals::Model;
use ddfl::core_ctl::{Controller, Phase, Real, Settings};
use proptest::prelude::*;

#[derive(Clone, Copy, Debug)]
enum Sample {
    Value(f64),
    Missed,
}

fn sample() -> impl Strategy<Value = Sample> {
    prop_oneof![
        6 => (-2.0f64..2.0).prop_map(Sample::Value),
        1 => Just(Sample::Value(f64::NAN)),
        1 => Just(Sample::Value(f64::INFINITY)),
        1 => Just(Sample::Value(f64::NEG_INFINITY)),
        1 => prop_oneof![Just(f64::MIN_POSITIVE / 3.0), Just(-5e-324), Just(1e-310)].prop_map(Sample::Value),
        1 => prop_oneof![Just(1e30), Just(-1e30), Just(3e38), Just(f64::MAX)].prop_map(Sample::Value),
        1 => Just(Sample::Missed),
    ]
}

/// Segments of one sample repeated 1…40 times: long runs of bad data.
fn stream() -> impl Strategy<Value = Vec<Sample>> {
    prop::collection::vec((sample(), 1usize..40), 1..30).prop_map(|segs| {
        segs.into_iter()
            .flat_map(|(s, n)| std::iter::repeat_n(s, n))
            .collect()
    })
}

const U_MAX: f64 = 50.0;
const RATE: f64 = 2000.0; // units/s: 40 per sample at T = 0.02

fn check<F: Real, const RHO: usize, const N: usize, const M: usize, const L: usize>(
    samples: &[Sample],
    bounded_y: bool,
) -> Result<(), TestCaseError> {
    let t = 0.02;
    let mut k = [0.0; RHO];
    for (i, g) in k.iter_mut().enumerate() {
        *g = -[4.0, 6.0, 6.0][i] * (1.0 + i as f64) / 2.0;
    }
    let f = F::from_f64;
    let mut cfg = Settings::new(f(t), &k.map(f));
    cfg.l = Some(L as u16);
    cfg.u_min = f(-U_MAX);
    cfg.u_max = f(U_MAX);
    cfg.rate_limit = Some(f(RATE));
    cfg.u_initial = Some(f(0.0));
    if bounded_y {
        cfg.y_min = f(-100.0);
        cfg.y_max = f(100.0);
    }
    let mut c = Controller::<F, RHO, N, M>::new(&cfg).unwrap();
    let run = |c: &mut Controller<F, RHO, N, M>| -> Result<Vec<u64>, TestCaseError> {
        let mut out = Vec::with_capacity(samples.len());
        let mut prev = 0.0;
        for s in samples {
            let o = match *s {
                Sample::Value(y) => c.step(f(y)),
                Sample::Missed => c.step_missed(),
            };
            let u = o.u.to_f64();
            prop_assert!(u.is_finite(), "non-finite u");
            prop_assert!(u.abs() <= U_MAX, "u = {u} outside the limits");
            prop_assert!(
                (u - prev).abs() <= RATE * t * (1.0 + 1e-6),
                "rate limit: {prev} -> {u}"
            );
            if let Some(e) = o.estimate {
                prop_assert!(e.alpha.is_finite() && e.xi.iter().all(|x| x.is_finite()));
            }
            prev = u;
            out.push(u.to_bits());
        }
        Ok(out)
    };
    let first = run(&mut c)?;
    c.reset();
    let second = run(&mut c)?;
    prop_assert_eq!(first, second, "reset() must replay bit-identically");

    // Clean data after the stream: a restarted identification is exact.
    c.restart_excitation();
    let model = Model::<f64, RHO, N, M>::new(t).unwrap();
    let mut x0 = [0.0; N];
    x0[0] = 0.05;
    x0[N - 1] = 0.5;
    let mut plant = ExactPlant::<N>::new(&model, x0, 2.0);
    for _ in 0..(L + RHO + 2 + M + 10) {
        let o = c.step(f(plant.y()));
        plant.advance(o.u.to_f64());
    }
    prop_assert_eq!(c.phase(), Phase::Running);
    let tol = if F::epsilon().to_f64() > 1e-10 {
        1e-2
    } else {
        1e-8
    };
    let b = c.beta_hat().unwrap().to_f64();
    prop_assert!((b - 2.0).abs() / 2.0 < tol, "β̂ = {b} after recovery");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]
    #[test]
    fn f64_rho1(s in stream(), b in any::<bool>()) { check::<f64, 1, 2, 2, 4>(&s, b)?; }
    #[test]
    fn f64_rho2(s in stream(), b in any::<bool>()) { check::<f64, 2, 3, 3, 8>(&s, b)?; }
    #[test]
    fn f64_rho3(s in stream(), b in any::<bool>()) { check::<f64, 3, 4, 4, 8>(&s, b)?; }
    #[test]
    fn f32_rho1(s in stream(), b in any::<bool>()) { check::<f32, 1, 2, 2, 4>(&s, b)?; }
    #[test]
    fn f32_rho2(s in stream(), b in any::<bool>()) { check::<f32, 2, 3, 3, 8>(&s, b)?; }
}
