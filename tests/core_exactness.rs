//! Issue 2: on the model the estimator assumes (the exact discrete chain of
//! integrators with constant α), β̂, ξ̂ and α̂ equal the true values up to
//! rounding.
//!
//! Where the rounding comes from: O and 𝒵₀ have condition numbers that grow
//! like T^{−ρ}, so a relative rounding ε of y becomes ≈ ε·|y|·2^{ρ+1}·ρ!/
//! (T^ρ·|β|·σ_u) in β̂ and ≈ ε·|y|·‖P_α‖ in α̂ — whatever the formulation.
//! The bounds below are the issue's; each run also checks that the true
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

fn check(label: &str, r: &Exactness, tol: f64) {
    eprintln!(
        "{label}: beta_rel={:.2e} state_rel={:.2e} error_bound={:.2e} condition={:.2e}",
        r.beta_rel, r.state_rel, r.error_bound, r.condition
    );
    assert!(
        r.beta_rel <= tol,
        "{label}: beta_rel {:e} > {:e}",
        r.beta_rel,
        tol
    );
    assert!(
        r.state_rel <= tol,
        "{label}: state_rel {:e} > {:e}",
        r.state_rel,
        tol
    );
    assert!(
        r.beta_rel <= r.error_bound,
        "{label}: the certificate's bound {:e} does not cover the error {:e}",
        r.error_bound,
        r.beta_rel
    );
}

macro_rules! exact_case {
    ($name:ident, $f:ty, $rho:literal, $n:literal, $m:literal, $l:literal, $scale:expr, $tol:expr) => {
        #[test]
        fn $name() {
            let r = exactness::<$f, $rho, $n, $m, $l>(T, x0::<$n>($scale), BETA, 50);
            check(stringify!($name), &r, $tol);
        }
    };
}

// f64, m ∈ {ρ+1, 2ρ+2}, l = 2ρ+2 (ρ = 2: the paper's l = 8).
exact_case!(f64_r1_m2, f64, 1, 2, 2, 4, 1.0, 1e-10);
exact_case!(f64_r1_m4, f64, 1, 2, 4, 4, 1.0, 1e-10);
exact_case!(f64_r2_m3, f64, 2, 3, 3, 8, 1.0, 1e-10);
exact_case!(f64_r2_m6, f64, 2, 3, 6, 8, 1.0, 1e-10);
exact_case!(f64_r3_m4, f64, 3, 4, 4, 8, 1.0, 1e-8);
exact_case!(f64_r3_m8, f64, 3, 4, 8, 8, 1.0, 1e-8);
exact_case!(f64_r4_m5, f64, 4, 5, 5, 10, 1.0, 1e-6);
exact_case!(f64_r4_m10, f64, 4, 5, 10, 10, 1.0, 1e-6);
// f32, ρ ≤ 2. For ρ = 2 the f32 rounding of y itself limits β̂ to
// ≈ 6e-8·|y|·8/(2e-4·2) ≈ 4e-4 at |y| = 0.5 (see `f32_is_lossless`), so the
// 1e-4 bound is checked where |y| ≲ 0.05 and f32 data carry it.
exact_case!(f32_r1_m2, f32, 1, 2, 2, 4, 1.0, 1e-4);
exact_case!(f32_r1_m4, f32, 1, 2, 4, 4, 1.0, 1e-4);
exact_case!(f32_r2_m3, f32, 2, 3, 3, 8, 0.1, 1e-4);
exact_case!(f32_r2_m6, f32, 2, 3, 6, 8, 0.1, 1e-4);

/// The f32 controller loses nothing beyond the rounding of its input: on
/// the same f32-rounded measurements, the f64 controller is no more
/// accurate (within a factor 1.5 and a few f32 ulps).
#[test]
fn f32_is_lossless() {
    let round = |y: f64| y as f32 as f64;
    for scale in [1.0, 0.3, 0.1] {
        let x = x0::<3>(scale);
        let r32 = exactness_measured::<f32, 2, 3, 3, 8>(T, x, BETA, 50, round).unwrap();
        let r64 = exactness_measured::<f64, 2, 3, 3, 8>(T, x, BETA, 50, round).unwrap();
        eprintln!(
            "scale {scale}: f32 beta_rel={:.2e} state_rel={:.2e}; f64 on f32 data beta_rel={:.2e} state_rel={:.2e}",
            r32.beta_rel, r32.state_rel, r64.beta_rel, r64.state_rel
        );
        let slack = 4.0 * f32::EPSILON as f64;
        assert!(r32.beta_rel <= 1.5 * r64.beta_rel + slack);
        assert!(r32.state_rel <= 1.5 * r64.state_rel + slack);
    }
}
