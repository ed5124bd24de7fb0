//! On the model the estimator assumes (the exact discrete chain of
//! integrators with constant α), β̂, ξ̂ and α̂ equal the true values up to
//! rounding.
//!
//! Where the rounding comes from: O and 𝒵₀ have condition numbers that grow
//! like T^{−ρ}, so a relative rounding ε of y becomes ≈ ε·|y|·2^{ρ+1}·ρ!/
//! (T^ρ·|β|·σ_u) in β̂ and ≈ ε·|y|·‖P_α‖ in α̂ — whatever the formulation.
//! The bounds below are the accuracy targets (f64: 1e-10 for ρ ≤ 2, 1e-8
//! for ρ = 3, 1e-6 for ρ = 4; f32: 1e-4); each run also checks that the true
//! error is inside the certificate's first-order `error_bound`.
mod common;
use common::*;

const T: f64 = 0.02;
const BETA: f64 = 2.0;

/// ξ(0) = scale·(0.5, −0.3, 0.2, −0.1), α = 1.3.
fn x0<const N: usize>(scale: f64) -> [f64; N] {
    let base = [0.5, -0.3, 0.2, -0.1];
    let mut x = [0.0; N];
    for i in 0..N - 1 {
        x[i] = scale * base[i];
    }
    x[N - 1] = 1.3;
    x
}

fn check(label: &str, r: &Exactness, tol: f64, state_within_rounding: bool) {
    eprintln!(
        "{label}: beta_rel={:.2e} state_rel={:.2e} rounding_ratio={:.2} error_bound={:.2e} condition={:.2e}",
        r.beta_rel, r.state_rel, r.rounding_ratio, r.error_bound, r.condition
    );
    assert!(
        r.beta_rel <= tol,
        "{label}: beta_rel {:e} > {:e}",
        r.beta_rel,
        tol
    );
    if state_within_rounding {
        // x̂ = x up to the rounding of Y and of β̂, propagated through P, PM.
        assert!(
            r.rounding_ratio <= 1.0,
            "{label}: ‖x̂ − x‖ is {} × the propagated rounding",
            r.rounding_ratio
        );
    } else {
        assert!(
            r.state_rel <= tol,
            "{label}: state_rel {:e} > {:e}",
            r.state_rel,
            tol
        );
    }
    assert!(
        r.beta_rel <= r.error_bound,
        "{label}: the certificate's bound {:e} does not cover the error {:e}",
        r.error_bound,
        r.beta_rel
    );
}

/// Four excitation seeds per case: the bound must hold for the draws, not
/// for one lucky sequence.
macro_rules! exact_case {
    ($name:ident, $f:ty, $rho:literal, $n:literal, $m:literal, $l:literal, $scale:expr, $tol:expr, $rounding:expr) => {
        #[test]
        fn $name() {
            for seed in 1..=4 {
                let r =
                    exactness_seeded::<$f, $rho, $n, $m, $l>(T, x0::<$n>($scale), BETA, 50, seed);
                check(
                    &format!("{} seed {seed}", stringify!($name)),
                    &r,
                    $tol,
                    $rounding,
                );
            }
        }
    };
}

// f64, m ∈ {ρ+1, 2ρ+2}. l: the paper's 8 for ρ ≤ 2, 12 for ρ = 3 and 16 for
// ρ = 4 — at the minimum l = 2ρ+2 the regression is square and its error
// depends on the smallest singular value of one draw (up to 5e-5 at ρ = 4
// over 8 seeds, against ≤ 3e-8 with l = 16).
exact_case!(f64_r1_m2, f64, 1, 2, 2, 8, 1.0, 1e-10, false);
exact_case!(f64_r1_m4, f64, 1, 2, 4, 8, 1.0, 1e-10, false);
exact_case!(f64_r2_m3, f64, 2, 3, 3, 8, 1.0, 1e-10, false);
exact_case!(f64_r2_m6, f64, 2, 3, 6, 8, 1.0, 1e-10, false);
exact_case!(f64_r3_m4, f64, 3, 4, 4, 12, 1.0, 1e-8, false);
exact_case!(f64_r3_m8, f64, 3, 4, 8, 12, 1.0, 1e-8, false);
exact_case!(f64_r4_m5, f64, 4, 5, 5, 16, 1.0, 1e-6, false);
exact_case!(f64_r4_m10, f64, 4, 5, 10, 16, 1.0, 1e-6, false);
// f32, ρ ≤ 2. The f32 rounding of y itself limits β̂ to ≈ ε₃₂·|y|·2^{ρ+1}·
// ρ!/(T^ρ·β·σ_u) — 1e-4…1e-3 at |y| = 0.5, ρ = 2 (see `f32_is_lossless`), so
// β̂'s 1e-4 is checked where |y| ≲ 0.05 and f32 data carry it. The state
// is checked against the rounding propagated through the estimator: its
// β̂-driven part scales with |u|, and at ρ = 2 it reaches 1.1e-4 relative
// for one of the four seeds.
exact_case!(f32_r1_m2, f32, 1, 2, 2, 8, 1.0, 1e-4, true);
exact_case!(f32_r1_m4, f32, 1, 2, 4, 8, 1.0, 1e-4, true);
exact_case!(f32_r2_m3, f32, 2, 3, 3, 8, 0.1, 1e-4, true);
exact_case!(f32_r2_m6, f32, 2, 3, 6, 8, 0.1, 1e-4, true);

/// The f32 controller loses nothing beyond the rounding of its input: its
/// β̂ error, and that of the f64 controller fed the same f32-rounded
/// measurements, both lie inside the first-order rounding floor that the
/// f32 certificate computes from the data.
#[test]
fn f32_is_lossless() {
    let round = |y: f64| y as f32 as f64;
    for scale in [1.0, 0.3, 0.1] {
        let x = x0::<3>(scale);
        let r32 = exactness_measured::<f32, 2, 3, 3, 8>(T, x, BETA, 50, round).unwrap();
        let r64 = exactness_measured::<f64, 2, 3, 3, 8>(T, x, BETA, 50, round).unwrap();
        eprintln!(
            "scale {scale}: f32 beta_rel={:.2e} state_rel={:.2e} bound={:.2e}; f64 on f32 data beta_rel={:.2e} state_rel={:.2e}",
            r32.beta_rel, r32.state_rel, r32.error_bound, r64.beta_rel, r64.state_rel
        );
        assert!(r32.beta_rel <= r32.error_bound);
        assert!(
            r64.beta_rel <= r32.error_bound,
            "the f32 data's floor must bound f64 on them too"
        );
    }
}

/// l is a run-time setting: the same controller type identifies β exactly
/// with the minimum l = 2ρ + 2, with l = 50 and with l = 10 000 (a window of
/// 200 s). The open-loop chain drifts to |y| ≈ 1e2…1e3 over the long
/// window, so the rounding floor grows with it; the certificate's
/// first-order bound covers the error in every case, and the f64 ρ ≤ 2
/// bound of 1e-10 holds for β̂ and the state.
#[test]
fn l_is_a_run_time_setting_from_the_minimum_to_ten_thousand() {
    use ddfl::core_ctl::internals::Model;
    use ddfl::core_ctl::{ControllerR2M3, Phase, Settings};
    let model = Model::<f64, 2, 3, 3>::new(T).unwrap();
    for l in [6u16, 50, 10_000] {
        let mut s = Settings::new(T, &gains_for::<2>());
        s.l = Some(l);
        s.max_excitation_samples = u32::from(l) + 10;
        let mut ctl = ControllerR2M3::<f64>::new(&s).unwrap();
        assert_eq!(ctl.config().columns(), usize::from(l));
        let mut plant = ExactPlant::<3>::new(&model, [0.5, -0.3, 0.01], BETA);
        let mut exciting = 0usize;
        let mut state_rel = 0.0f64;
        let mut checked = 0;
        while checked < 5 {
            let out = ctl.step(plant.y());
            if out.phase == Phase::Exciting {
                exciting += 1;
            }
            if let Some(e) = out.estimate {
                let xh = [e.xi[0], e.xi[1], e.alpha];
                let err: f64 = (0..3)
                    .map(|i| (xh[i] - plant.x[i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                state_rel = state_rel.max(err / plant.x.norm());
                checked += 1;
            }
            plant.advance(out.u);
            assert!(exciting < usize::from(l) + 10, "l = {l}: no hand-over");
        }
        // Samples 0 … l + ρ report the excitation phase; the update of
        // sample l + ρ + 1 certifies and hands over (ρ = 2).
        assert_eq!(exciting, usize::from(l) + 2 + 1, "l = {l}");
        let cert = ctl.certificate().unwrap();
        assert_eq!(usize::from(cert.rows), usize::from(l));
        let rel = (ctl.beta_hat().unwrap() - BETA).abs() / BETA;
        eprintln!(
            "l = {l}: beta_rel {rel:.2e} (bound {:.2e}), state_rel {state_rel:.2e}",
            cert.error_bound
        );
        assert!(
            rel <= cert.error_bound,
            "l = {l}: {rel:e} outside the certificate"
        );
        assert!(
            rel < 1e-10 && state_rel < 1e-10,
            "l = {l}: {rel:e}, {state_rel:e}"
        );
    }
}
