//! Robust mode's derived α drift keeps the filter at least 2·ω_c fast
//! (core/src/observer.rs, `FILTER_BANDWIDTH_MIN`): with a prior centred far
//! below the plant's β the derived q is small, and at a high noise the
//! filter would be slower than the loop.
//!
//! Model: the steady-state filter on the chain of ρ + 1 integrators (α a
//! random walk of intensity q, white noise σ² sampled at T) has, for
//! ω·T ≪ 1, its poles on a Butterworth circle of radius
//! ω_f = (q/(σ²·T))^{1/(2ρ+2)}. The floor caps r = σ²/(q·T^{2ρ+1}) at
//! (2·ω_c·T)^{−(2ρ+2)}, i.e. ω_f ≥ 2·ω_c; for ρ = 2 the slowest of the
//! three poles decays at ω_f·cos 60° ≥ ω_c. The paper's gains (ω_c = √20,
//! T = 0.02, ω_f·T ≈ 0.18) keep the continuous approximation within a few
//! per cent (measured: the slowest mode decays at 1.0000·ω_c), so the test
//! asserts at least 0.9·ω_c for the prediction error's slowest mode, read
//! from the settled gain. With `alpha_drift` given (the same small q) the
//! setting is used as given and the filter runs on the window's noise
//! estimate uncapped: 0.62·ω_c here (the estimate is biased low, so faster
//! than the 0.42·ω_c the true σ would give); asserted below 0.75·ω_c.
//!
//! The filter's gain depends on r and q only, not on the data, so the
//! controller is fed pure noise (the window is refused and the loop starts
//! from the prior) for 8 s, within the exploration time (70/ω_c = 15.7 s,
//! before σ² is re-measured).
use ddfl::core_ctl::{Controller, Mode, Settings, Sign};
use nalgebra::Matrix3;
use rand::SeedableRng;
use rand_distr::Distribution;

const T: f64 = 0.02;
const SIGMA: f64 = 1e-2;

/// The slowest decay rate (1/s) of the filter's prediction error,
/// e⁻(k+1) = A·(I − L·e₀ᵀ)·e⁻(k), A the chain's zero-order-hold step, after
/// 400 samples of noise; `alpha_drift` as given.
fn slowest_rate(alpha_drift: Option<f64>) -> f64 {
    let mut s = Settings::<f64>::new(T, &[-20.0, -10.0]);
    s.mode = Mode::Robust;
    s.beta_sign = Some(Sign::Positive);
    s.beta_min = 0.002;
    s.beta_max = Some(2.5);
    s.alpha_drift = alpha_drift;
    let mut ctl = Controller::<f64, 2, 3, 3>::new(&s).expect("settings");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..400 {
        let n: f64 = rand_distr::StandardNormal.sample(&mut rng);
        ctl.step(SIGMA * n);
    }
    let (l, settled) = ctl.filter_gain().expect("robust mode's closed loop");
    assert!(settled, "the gain has settled");
    let a = Matrix3::new(1.0, T, T * T / 2.0, 0.0, 1.0, T, 0.0, 0.0, 1.0);
    let mut c = Matrix3::identity();
    for i in 0..3 {
        c[(i, 0)] -= l[i];
    }
    let radius = (a * c)
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    -radius.ln() / T
}

#[test]
fn the_derived_filter_is_no_slower_than_the_loop() {
    let omega_c = 20f64.sqrt();
    let rate = slowest_rate(None);
    assert!(
        rate >= 0.9 * omega_c,
        "slowest filter mode {rate:.3} rad/s, ω_c = {omega_c:.3}"
    );
    // The derived q for this prior: 0.2·(√(β_min·β_max)·a)²·ω_c, a = 1.
    let q = 0.2 * (0.002 * 2.5) * omega_c;
    let given = slowest_rate(Some(q));
    assert!(
        given < 0.75 * omega_c,
        "with alpha_drift = {q:.3e} given: {given:.3} rad/s"
    );
}
