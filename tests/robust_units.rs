//! Robust mode's defaults carry no units (issue 21, item 1): the paper's
//! case 1 with u in units c times larger (u × c: β and its prior ÷ c, the
//! excitation and the u limits × c) and, separately, with y in units c
//! times larger (every ξᵢ, α, β, its prior, σ, the y bounds × c), every
//! other setting at its default, gives the same trajectory in scaled units.
//!
//! Model of the tolerance: the scaled loop performs the same operations on
//! operands scaled by c, so each rounding differs by at most half an ulp
//! of the scaled value; over a closed loop the differences grow with the
//! loop's sensitivity. A power of two scales every operand exactly: the
//! runs are bit-identical. For c = 0.1 and 10 the runs are compared to
//! 1e-9 relative to the trajectory's peak (the bar the issue sets), over
//! 20 s with σ = 1e-3 (the noise scaled alike, the same normal draws).
use ddfl::core_ctl::Controller;
use ddfl::sim::integrate::Rk4;
use ddfl::sim::scenario::Scenario;
use rand::SeedableRng;
use rand_distr::Distribution;

/// The paper's case 1 with ξ (and α, β) in units `cy` times larger and u
/// in units `cu` times larger, typed in as equations.
fn plant(cy: f64, cu: f64) -> String {
    let (bmin, bmax) = (0.2 * cy / cu, 20.0 * cy / cu);
    format!(
        r#"
name = "units"
duration = 20.0
[plant]
name = "expr"
states = ["x1", "x2", "e1", "e2"]
relative_degree = 2
rhs = ["x2", "{cy:e}*(-sin(x1/{cy:e}) + 2*(x2/{cy:e}) + e1^2) + {cy:e}*(2 + 0.3*sin(x1/{cy:e}))*(u/{cu:e})", "e2", "-e1 + 0.5*(1 - e1^2)*e2 + x1/{cy:e}"]
output = "x1"
initial = [{cy:e}, 0.0, 2.5, 0.0]
[controller]
rho = 2
T = 0.02
gains = [-20.0, -10.0]
mode = "robust"
beta_sign = 1
beta_min = {bmin:e}
beta_max = {bmax:e}
"#
    )
}

/// y(k), u(k) of 20 s of robust mode (f64) on the scaled plant, with noise
/// σ = 1e-3·cy from seed 7.
fn run(cy: f64, cu: f64) -> (Vec<f64>, Vec<f64>) {
    let sc = Scenario::from_toml(&plant(cy, cu)).expect("scenario");
    let mut s = sc.controller.settings.clone();
    s.excitation = ddfl::core_ctl::Excitation::Gaussian {
        mean: 0.0,
        std_dev: cu,
        bound: 4.0 * cu,
    };
    s.u_min = -50.0 * cu;
    s.u_max = 50.0 * cu;
    let mut ctl = Controller::<f64, 2, 3, 3>::new(&s).expect("settings");
    let (p, mut z) = sc.plant.build().expect("plant");
    let t = 0.02;
    let mut rk = Rk4::new(z.len(), 10);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut ys, mut us) = (Vec::new(), Vec::new());
    for _ in 0..1000 {
        let n: f64 = rand_distr::StandardNormal.sample(&mut rng);
        let y = p.output(&z) + 1e-3 * cy * n;
        let u = ctl.step(y).u;
        ys.push(y);
        us.push(u);
        rk.advance(p.as_ref(), &mut z, u, t);
    }
    // The loop ran closed in robust mode, with β̂ near β = 2 (cy/cu).
    let b = ctl.beta_hat().expect("robust mode running") * cu / cy;
    assert!((b - 2.0).abs() < 0.2, "β̂ = {b}");
    (ys, us)
}

/// The largest difference of `a/scale` from `b`, relative to b's peak.
fn relative_gap(a: &[f64], b: &[f64], scale: f64) -> f64 {
    let peak = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let gap = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x / scale - y).abs()));
    gap / peak
}

/// The runs with units scaled by `scales(c)` = (c_y, c_u) against the
/// unscaled run: within 1e-9 for c = 0.1 and 10, bit-identical for 2⁻⁵.
fn same_in_units(what: &str, scales: impl Fn(f64) -> (f64, f64)) {
    let (y0, u0) = run(1.0, 1.0);
    for c in [0.1, 10.0] {
        let (cy, cu) = scales(c);
        let (y, u) = run(cy, cu);
        let (gy, gu) = (relative_gap(&y, &y0, cy), relative_gap(&u, &u0, cu));
        eprintln!("{what} × {c}: y {gy:.2e}, u {gu:.2e}");
        assert!(gy < 1e-9 && gu < 1e-9, "{what} × {c}: y {gy:e}, u {gu:e}");
    }
    let (cy, cu) = scales(2f64.powi(-5));
    let (y, u) = run(cy, cu);
    for (name, a, b, c) in [("y", &y, &y0, cy), ("u", &u, &u0, cu)] {
        for (a, b) in a.iter().zip(b) {
            assert_eq!(
                (a / c).to_bits(),
                b.to_bits(),
                "{what} × 2⁻⁵: {name} not bit-identical"
            );
        }
    }
}

#[test]
fn robust_mode_is_the_same_in_any_units_of_u() {
    same_in_units("u", |c| (1.0, c));
}

#[test]
fn robust_mode_is_the_same_in_any_units_of_y() {
    same_in_units("y", |c| (c, 1.0));
}
