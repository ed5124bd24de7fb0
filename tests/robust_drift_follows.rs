//! Robust mode's α drift follows the innovations after the exploration
//! time (`core/src/observer.rs`, `KAPPA_SLOW`): the filter steps down
//! while the innovations' low-frequency power κ̂ shows α moving less than
//! the derived α drift assumes, holds while κ̂ is moderate, and steps back
//! up while it is large.
//!
//! Statistical model: each seed is an independent draw of the excitation,
//! the dither and the noise; the band (max ‖ξ‖ over the last third) is a
//! per-run figure and each check is on the median of 5 seeds against the
//! ADRC given the true b0 in the same runs. Each bound sits near the
//! geometric mean of the figure with the rule and without the part of it
//! under test (measured with 5 seeds unless said; the 20-seed family table
//! is docs/family.md):
//! - the 1 kHz motor (α = −10·x₂ + 5·sin 4x₁, small near ξ = 0), σ = 1e-3:
//!   0.74× the ADRC's at ω_o = 10 with the steps (0.68× over 20 seeds),
//!   30× with the derived filter alone (`KAPPA_SLOW` = 0); bound 5;
//! - the strong fast plant (β = 25, T = 5 ms; the derived filter far
//!   faster than its α needs at σ = 1e-4), σ = 1e-4: 0.74× the ADRC's at
//!   ω_o = 10 with two steps at once while κ̂ < KAPPA_SLOW/DRIFT_STEP
//!   (0.70× over 20 seeds), 1.86× with one step per period (1.85× over 20
//!   seeds: the steps reach the floor only late in the 30 s run); bound
//!   1.2;
//! - the gain step (α moves with its Van der Pol internal state), σ =
//!   1e-3: 0.87× the ADRC's at ω_o = 20, 120× when the filter steps down
//!   at every period (`KAPPA_SLOW` = ∞: no hold); bound 1.4;
//! - the motor with a load oscillation 300·sin 15t added to α from
//!   t = 20 s, after the steps have taken the filter down: 0.47× the ADRC's
//!   at ω_o = 100 with the steps back up (0.47× over 20 seeds), 5.14×
//!   without them (`KAPPA_FAST` = ∞); bound 1.4;
//! - the same load case, β̂'s error at the end against the motor's without
//!   the load (the same seeds): the IV pauses while the filter is slower
//!   than the derived one, so the load does not reach β̂: 1.03× (median
//!   of 5 seeds), 66× without the pause (`settled_p00` never −∞; the
//!   band then 2.59×, failing the check above); bound 2, room for the
//!   seeds' spread once the IV resumes.
//! - the motor with a constant load (α + 300 from t = 20 s), σ = 1e-3:
//!   0.73× the ADRC's at ω_o = 10 with the law's β on β̂ once β̂ is
//!   precise (`PRECISE_SE`), 3.23× with the law on its upper bound
//!   (`PRECISE_SE` = 0: the offset); bound 1.5.
use ddfl::sim::metrics::Metrics;
use ddfl::sim::study::{Contender, Sensor, StudyScenario};
use std::path::Path;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn scenario(file: &str) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join(file)).unwrap()
}

/// The runs of `who` at σ (in the file's y scale), seeds 1..=5; none may
/// diverge.
fn runs(sc: &StudyScenario, who: Contender, sigma: f64) -> Vec<Metrics> {
    (1..=5)
        .map(|seed| {
            let m = sc.run(who, Sensor::Noise(sigma), seed, None).unwrap();
            assert!(!m.lost(sc.scenario.study.y_scale), "{who:?} seed {seed}");
            m
        })
        .collect()
}

/// The median band of robust mode over that of ADRC (true b0, ω_o) at σ
/// (in the file's y scale), seeds 1..=5.
fn band_ratio(toml: &str, sigma: f64, omega_o: f64) -> f64 {
    let sc = StudyScenario::from_toml(toml).unwrap();
    let band = |who| {
        median(
            runs(&sc, who, sigma)
                .iter()
                .map(|m| m.xi_norm_max_last_third)
                .collect(),
        )
    };
    let ratio = band(Contender::Robust) / band(Contender::AdrcB0 { omega_o });
    eprintln!("{}: {ratio:.2}× ADRC w{omega_o}", sc.scenario.name);
    ratio
}

#[test]
fn the_filter_steps_down_where_alpha_moves_little() {
    let motor = scenario("scenarios/family/r2_motor_1khz.toml");
    assert!(band_ratio(&motor, 1e-3, 10.0) <= 5.0);
}

#[test]
fn the_filter_steps_down_two_at_a_time_where_kappa_is_far_below() {
    let strong = scenario("scenarios/family/r2_strong_fast.toml");
    assert!(band_ratio(&strong, 1e-4, 10.0) <= 1.2);
}

#[test]
fn the_filter_stops_stepping_down_where_alpha_moves() {
    let step = scenario("scenarios/family/r2_gain_step.toml");
    assert!(band_ratio(&step, 1e-3, 20.0) <= 1.4);
}

/// The motor with the load oscillation from t = 20 s (see the module's
/// list).
fn motor_load() -> String {
    motor_with("300*sin(15*t)*min(1, max(0, (t - 20)*1e9))")
}

/// The motor with `load` added to α, 45 s.
fn motor_with(load: &str) -> String {
    let motor = scenario("scenarios/family/r2_motor_1khz.toml")
        .replace("name = \"r2_motor_1khz\"", "name = \"motor_load\"")
        .replace("duration = 30.0", "duration = 45.0")
        .replace(
            "5*sin(4*x1) + 100*u",
            &format!("5*sin(4*x1) + {load} + 100*u"),
        )
        .replace(
            "alpha = \"-10*x2 + 5*sin(4*x1)\"",
            &format!("alpha = \"-10*x2 + 5*sin(4*x1) + {load}\""),
        );
    // Both replacements took (the plant and its α), and the longer run.
    assert!(motor.matches(load).count() == 2 && motor.contains("duration = 45.0"));
    motor
}

#[test]
fn the_filter_steps_back_up_when_alpha_starts_moving() {
    assert!(band_ratio(&motor_load(), 1e-3, 100.0) <= 1.4);
}

#[test]
fn beta_holds_while_the_filter_is_slower() {
    // The load appears while the filter is slower than the derived one:
    // the IV pauses, and β̂ at the end is as good as on the same seeds
    // without the load.
    let error = |toml: &str| {
        let sc = StudyScenario::from_toml(toml).unwrap();
        median(
            runs(&sc, Contender::Robust, 1e-3)
                .iter()
                .map(|m| ((m.beta_hat - m.beta_true) / m.beta_true).abs())
                .collect(),
        )
    };
    let ratio = error(&motor_load()) / error(&scenario("scenarios/family/r2_motor_1khz.toml"));
    eprintln!("motor_load: β̂'s error {ratio:.2}× the motor's without the load");
    assert!(ratio <= 2.0);
}

#[test]
fn a_constant_load_leaves_no_offset() {
    // A step of α from t = 20 s: the law's β follows β̂ once it is
    // precise, so that the law cancels the filter's α̂ in full; with its
    // upper bound β̂ + SE instead, y settles at (β_f − β_law)/β·α/|K₀|.
    let step = motor_with("300*min(1, max(0, (t - 20)*1e9))");
    assert!(band_ratio(&step, 1e-3, 10.0) <= 1.5);
}
