//! In closed loop on the paper's case 1: injected sensor faults and
//! actuator saturation keep the loop bounded and finite, and once a fault is
//! over the loop returns to the nominal trajectory; f32 either agrees with
//! f64 within its certificate's bound or refuses.
use ddfl::sim::reliability::{fault_cases, precision, run_faults};

#[test]
fn injected_faults_keep_the_loop_bounded_and_it_returns_to_nominal() {
    let cases = fault_cases();
    for f in run_faults() {
        eprintln!("{f:?}");
        assert!(!f.u_non_finite, "{}: non-finite u", f.name);
        // Bounded: ‖ξ(0)‖ = 1; a diverging loop would leave every fixed
        // bound (and end in ∞/NaN), a recovering one stays O(‖ξ(0)‖).
        assert!(
            f.xi_max_during < 10.0,
            "{}: ‖ξ‖ reached {}",
            f.name,
            f.xi_max_during
        );
        if f.deviation_after.is_finite() {
            // Two seconds after the fault the window holds only valid data
            // again and the perturbation has decayed with the closed-loop
            // poles (slowest −2.76 s⁻¹: e^{−5.5} ≈ 4e-3 of an O(1) excursion).
            assert!(
                f.deviation_after < 1e-2,
                "{}: deviation from nominal {}",
                f.name,
                f.deviation_after
            );
            assert!(f.xi_max_last_third <= 0.05);
        }
    }
    // The saturated loop respects its limits and still settles like case 1.
    let limited = cases.iter().find(|c| c.name == "actuator-limit").unwrap();
    let r = limited.scenario.run_ddfl().unwrap();
    let lim = limited.scenario.controller.settings.u_max;
    assert!(r.trace.records.iter().all(|x| x.rep.u.abs() <= lim));
    assert!(r.metrics.xi_norm_max_last_third <= 0.05);
}

#[test]
fn f32_agrees_with_f64_within_its_bound_or_refuses() {
    let prec = precision(5);
    for p in &prec {
        for &(b64, b32, bound) in &p.per_seed {
            if b32.is_finite() {
                let rel = ((b32 - b64) / b64).abs();
                assert!(
                    rel <= bound,
                    "T = {}: f32 β̂ {b32} vs f64 {b64} ({rel:e}) outside its bound {bound:e}",
                    p.t
                );
                assert!(
                    bound <= 0.05,
                    "accepted with a bound above the acceptance threshold"
                );
            }
        }
    }
    // The paper's configuration works in f32.
    let p = prec.iter().find(|p| p.t == 0.02).unwrap();
    assert_eq!(p.f32_refused, 0);
}
