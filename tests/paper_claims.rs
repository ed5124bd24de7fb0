//! The claims of the paper's Theorem 1, Discussion and simulation
//! section, pinned on the simulator. Tolerances come from the math:
//! Theorem 1 gives ‖ξ‖ = O(√T·‖η‖) when α depends on η and ξ → 0 when it
//! does not; Proposition 1 gives e_β = O(T) (a floor where β is not
//! constant), ξ̂ = ξ + O(T²) and α̂ = α + O(T).
use ddfl::sim::controllers::DdflSpec;
use ddfl::sim::plants::BetaPerturbation;
use ddfl::sim::reproduce::{slopes, sweep, SWEEP_T};
use ddfl::sim::scenario::{PlantSpec, Scenario};

fn case(c: u8) -> ddfl::sim::metrics::Metrics {
    Scenario::paper_case(c, 0.02, 1).run_ddfl().unwrap().metrics
}

#[test]
fn case2_xi_converges_to_zero() {
    let m = case(2);
    assert!(m.xi_norm_final < 1e-6, "‖ξ(15 s)‖ = {:e}", m.xi_norm_final);
    assert!(!m.u_non_finite);
}

#[test]
fn case1_xi_settles_in_a_neighbourhood_that_does_not_vanish() {
    let m = case(1);
    let x = m.xi_norm_max_last_third;
    assert!(
        (1e-3..=0.05).contains(&x),
        "max ‖ξ‖ over the last third = {x:e}"
    );
    // β̂ carries the perturbation Δβ = 0.3 sin ξ₁ of the excitation window
    // (ξ₁ ≈ 1: 0.3 sin 1 = 0.25); the paper reports 2.302.
    assert!((2.2..2.35).contains(&m.beta_hat), "β̂ = {}", m.beta_hat);
}

#[test]
fn internal_states_approach_the_limit_cycle() {
    for c in [1, 2] {
        let m = case(c);
        assert!(
            m.eta_norm_min_last_half >= 1.7,
            "case {c}: min ‖η‖ = {}",
            m.eta_norm_min_last_half
        );
        assert!(
            m.eta_norm_max_last_half <= 2.5,
            "case {c}: max ‖η‖ = {}",
            m.eta_norm_max_last_half
        );
    }
}

#[test]
fn beta_error_is_linear_in_t_and_levels_off_with_perturbation() {
    let none = sweep(BetaPerturbation::None, &SWEEP_T, 5);
    let s = slopes(&none);
    assert!(
        (s.beta_error_none - 1.0).abs() <= 0.15,
        "slope {}",
        s.beta_error_none
    );
    // Reconstruction error orders of Proposition 1 / Theorem 1 (case 2).
    assert!(
        s.xi_error_case2 >= 1.7,
        "‖ξ − ξ̂‖ slope {}",
        s.xi_error_case2
    );
    assert!(
        s.alpha_error_case2 >= 0.8,
        "|α − α̂| slope {}",
        s.alpha_error_case2
    );
    let sin = sweep(BetaPerturbation::Sin, &[0.00125], 5);
    let e = sin[0].beta_error_median;
    assert!((0.2..=0.3).contains(&e), "e_β at T = 0.00125 with Δβ: {e}");
}

#[test]
fn minimum_phase_plant_converges_to_zero() {
    let mut s = Scenario::paper_case(1, 0.02, 1);
    s.plant = PlantSpec::MinimumPhase { initial: None };
    let r = s.run_ddfl().unwrap();
    let m = &r.metrics;
    assert!(m.xi_norm_final < 1e-6, "‖ξ(15 s)‖ = {:e}", m.xi_norm_final);
    let eta: f64 = r.trace.z_final[2..]
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt();
    // η̇ = [[0, 1], [−1, −1]]η + (0, ξ₁): eigenvalues −1/2 ± i√3/2, so
    // ‖η(t)‖ ≲ 2·‖η(0)‖·e^{−t/2} once ξ ≈ 0 (factor 2: the non-normal
    // transient).
    let bound = 2.0 * 2.5 * (-0.5f64 * 15.0).exp();
    assert!(eta < bound, "‖η(15 s)‖ = {eta:e} > {bound:e}");
}

#[test]
fn rho3_and_rho1_plants_are_held_near_zero() {
    let mut s = Scenario::paper_case(1, 0.01, 1);
    s.plant = PlantSpec::Rho3 { initial: None };
    s.controller = DdflSpec {
        rho: 3,
        m: 4,
        ..DdflSpec::paper(0.01, 1)
    };
    s.controller.settings.gains = [-24.0, -26.0, -9.0].into_iter().collect(); // poles −2, −3, −4
    let m = s.run_ddfl().unwrap().metrics;
    assert!(!m.u_non_finite);
    assert!(
        m.xi_norm_max_last_third < 0.05,
        "ρ = 3: max ‖ξ‖ = {:e}",
        m.xi_norm_max_last_third
    );
    let mut s = Scenario::paper_case(1, 0.02, 1);
    s.plant = PlantSpec::Rho1 { initial: None };
    s.controller = DdflSpec {
        rho: 1,
        m: 2,
        ..DdflSpec::paper(0.02, 1)
    };
    s.controller.settings.l = Some(4);
    s.controller.settings.gains = [-5.0].into_iter().collect();
    let m = s.run_ddfl().unwrap().metrics;
    assert!(
        m.xi_norm_max_last_third < 0.05,
        "ρ = 1: max ‖ξ‖ = {:e}",
        m.xi_norm_max_last_third
    );
}

/// The paper's β̂ computed by the streamed, differenced QR equals the batch
/// pseudo-inverse (SVD) of the paper's 𝒵₀ on the same data from the
/// nonlinear plant (case 1, non-zero residual).
#[test]
fn streamed_beta_matches_batch_pseudo_inverse_on_paper_data() {
    for c in [1u8, 2] {
        let r = Scenario::paper_case(c, 0.02, 1).run_ddfl().unwrap();
        let recs = &r.trace.records;
        let (n, l) = (3, 8);
        let ys: Vec<f64> = recs[..l + n].iter().map(|x| x.y_meas.unwrap()).collect();
        let us: Vec<f64> = recs[..l + n - 1].iter().map(|x| x.rep.u).collect();
        let (batch, kappa) = common::batch_beta(&ys, &us, 2, l, 0.02);
        let streamed = r.metrics.beta_hat;
        let rel = (streamed - batch).abs() / batch.abs();
        eprintln!("case {c}: streamed {streamed} batch {batch} rel {rel:e} kappa(Z0) {kappa:e}");
        assert!(rel <= 1e-9, "case {c}: relative difference {rel:e}");
    }
}

#[test]
fn f32_and_f64_agree_on_paper_data() {
    for c in [1u8, 2] {
        let mut s = Scenario::paper_case(c, 0.02, 1);
        let b64 = s.run_ddfl().unwrap().metrics.beta_hat;
        s.controller.scalar = ddfl::sim::controllers::Scalar::F32;
        let r32 = s.run_ddfl().unwrap();
        let b32 = r32.metrics.beta_hat;
        assert!(
            ((b32 - b64) / b64).abs() < 0.01,
            "case {c}: f32 {b32} vs f64 {b64}"
        );
        // And the f32 loop reproduces the case's behaviour.
        assert!(r32.metrics.xi_norm_max_last_third < 0.05);
    }
}

mod common;
