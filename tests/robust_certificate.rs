//! The noise-aware certificate (robust mode): its standard error of β̂ has
//! the statistical meaning it states, checked against the truth by Monte
//! Carlo; a window that does not fix the sign is never accepted; robust
//! mode then closes the loop inside the prior instead of holding an open
//! loop on an unstable plant, and identifies β in closed loop.
mod common;
use common::*;
use ddfl::core_ctl::internals::Model;
use ddfl::core_ctl::{ControllerR2M3, Mode, Phase, Refusal, Settings, Sign};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const T: f64 = 0.02;
const BETA: f64 = 2.0;

/// One window on the exact chain (ρ = 2, α = 0.5) with white noise σ on y;
/// returns (β̂, standard error, noise_rms, accepted).
fn window(l: u16, sigma: f64, seed: u64, robust: bool) -> (f64, f64, f64, bool) {
    let model = Model::<f64, 2, 3, 3>::new(T).unwrap();
    let mut plant = ExactPlant::<3>::new(&model, [0.1, 0.0, 0.5], BETA);
    let mut s = Settings::new(T, &[-20.0, -10.0]);
    s.l = Some(l);
    s.seed = seed;
    if robust {
        s.mode = Mode::Robust;
        s.beta_sign = Some(Sign::Positive);
        s.beta_min = 0.2;
        s.beta_max = Some(20.0);
    }
    let mut ctl = ControllerR2M3::<f64>::new(&s).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1000 + seed);
    let noise = Normal::new(0.0, sigma.max(1e-300)).unwrap();
    while ctl.certificate().is_none() {
        let y = plant.y()
            + if sigma > 0.0 {
                noise.sample(&mut rng)
            } else {
                0.0
            };
        let out = ctl.step(y);
        plant.advance(out.u);
    }
    let c = *ctl.certificate().unwrap();
    let accepted = ctl.phase() == Phase::Running && !ctl.diagnostics().beta_from_prior;
    (c.beta_hat, c.beta_std_error(), c.noise_rms(), accepted)
}

/// Statistical model: with white noise on y the residuals of the differenced
/// regression are (nearly) independent of the inputs, so (β̂ − β)/se is
/// approximately standard normal — apart from the O(T) model error of the
/// paper (zero here: the plant is the exact chain) and the errors-in-
/// variables bias of the noisy lagged outputs, which is small when the
/// input signature dominates (σ = 1e-5 against βT²u/2 ≈ 4e-4·u). Over 200
/// seeds a 2-standard-error interval must cover the truth in at least 85 %
/// (95 % for a normal; 85 % is 5 binomial standard deviations below), and
/// the estimated noise level of the target ∇³y must match its true
/// σ·√20 (Σ C(3,k)² = 20) within 25 % in median.
#[test]
fn the_standard_error_covers_the_truth_at_its_stated_rate() {
    let sigma = 1e-5;
    let n = 200;
    let mut covered = 0;
    let mut ratios = Vec::new();
    for seed in 1..=n {
        let (b, se, rms, _) = window(50, sigma, seed, false);
        assert!(se.is_finite() && se > 0.0);
        if (b - BETA).abs() <= 2.0 * se {
            covered += 1;
        }
        ratios.push(rms / (sigma * 20f64.sqrt()));
    }
    ratios.sort_by(f64::total_cmp);
    let median_ratio = ratios[ratios.len() / 2];
    let rate = covered as f64 / n as f64;
    eprintln!("2-se coverage {rate:.3}, median noise_rms ratio {median_ratio:.3}");
    assert!(rate >= 0.85, "coverage {rate}");
    assert!(
        (median_ratio - 1.0).abs() < 0.25,
        "noise_rms ratio {median_ratio}"
    );
    // Without noise the standard error collapses to the rounding level.
    let (b, se, _, _) = window(50, 0.0, 1, false);
    assert!((b - BETA).abs() < 1e-10 && se < 1e-9, "{b} {se}");
}

/// Robust mode never accepts a window whose sign is uncertain. At σ = 1e-3
/// the 10-sample signature βT²u/2 ≈ 4e-4·u is below the noise: every
/// window must be refused or, if accepted, have the declared sign and fix
/// it by 4 standard errors. Paper mode on the same data accepts some
/// windows on its rounding certificate alone.
#[test]
fn robust_mode_never_accepts_an_uncertain_sign() {
    for sigma in [1e-4, 1e-3] {
        let mut accepted = 0;
        for seed in 1..=40 {
            let (b, se, _, ok) = window(12, sigma, seed, true);
            if ok {
                accepted += 1;
                assert!(
                    b > 0.0 && b > 4.0 * se,
                    "σ {sigma} seed {seed}: β̂ {b} se {se}"
                );
            }
        }
        eprintln!("σ = {sigma:e}: {accepted}/40 windows accepted");
    }
}

/// A refused window in robust mode does not hold an open loop: it says so,
/// starts the closed loop from the window's β̂ clamped into the prior with
/// the law on the upper confidence bound, and the closed-loop estimator then
/// finds β. On the exact chain (α constant, no noise, β = 2) the dither's
/// information fixes β̂ to well under 1 % within the 15 s of exploration
/// (measured: the error is below 1e-6); the law's β converges to it from
/// above, and y settles to the dither's tail response (|y| < 1e-3).
#[test]
fn a_refused_window_closes_the_loop_inside_the_prior_and_finds_beta() {
    let model = Model::<f64, 2, 3, 3>::new(T).unwrap();
    let mut plant = ExactPlant::<3>::new(&model, [0.1, 0.0, 0.5], BETA);
    let mut s = Settings::new(T, &[-20.0, -10.0]);
    s.l = Some(6); // square: no degree of freedom, so the sign cannot be certified
    s.mode = Mode::Robust;
    s.beta_sign = Some(Sign::Positive);
    s.beta_min = 0.2;
    s.beta_max = Some(20.0);
    let mut ctl = ControllerR2M3::<f64>::new(&s).unwrap();
    for _ in 0..1500 {
        let out = ctl.step(plant.y());
        assert!(out.u.is_finite());
        plant.advance(out.u);
    }
    assert_eq!(ctl.phase(), Phase::Running);
    assert!(ctl.diagnostics().beta_from_prior);
    assert!(ctl.certificate().unwrap().beta_std_error().is_infinite());
    let b = ctl.beta_hat().unwrap();
    assert!((b - BETA).abs() < 0.01 * BETA, "closed-loop β̂ = {b}");
    let law = ctl.beta_law().unwrap();
    assert!(law >= b && law < 1.05 * BETA, "law's β = {law}");
    assert!(
        plant.y().abs() < 1e-3,
        "regulated in closed loop: y = {}",
        plant.y()
    );
    // Robust mode needs a sign and an upper bound; paper mode refuses as before.
    s.beta_max = None;
    assert!(ControllerR2M3::<f64>::new(&s).is_err());
    s.mode = Mode::Paper;
    let mut paper = ControllerR2M3::<f64>::new(&s).unwrap();
    for _ in 0..20 {
        paper.step(0.0);
    }
    assert!(!matches!(
        paper.phase(),
        Phase::Refused(Refusal::SignUncertain)
    ));
}

/// In robust mode `m` and `l` may be left out of the `[controller]` table:
/// m = ρ + 1 (for ρ ≤ 2; 3ρ + 3 from ρ = 3) and l = 2·(2ρ + 2) (documented
/// rules); paper mode needs m.
#[test]
fn robust_mode_chooses_m_and_l_when_left_out() {
    use ddfl::sim::scenario::Scenario;
    let text = r#"
name = "r"
duration = 3.0
[plant]
name = "paper"
delta = 0.0
perturbation = "none"
[controller]
rho = 2
T = 0.02
gains = [-20.0, -10.0]
mode = "robust"
beta_sign = 1
beta_min = 0.2
beta_max = 20.0
"#;
    let s = Scenario::from_toml(text).unwrap();
    assert_eq!(s.controller.m, 3);
    // From ρ = 3 the hand-over's fit is over 3ρ + 3 samples.
    let rule: Vec<usize> = (1..=4)
        .map(ddfl::sim::controllers::robust_default_m)
        .collect();
    assert_eq!(rule, [2, 3, 12, 15]);
    let r = s.run_ddfl().unwrap();
    assert!(r.controller.contains("m=3, l=12"), "{}", r.controller);
    let paper = text.replace("mode = \"robust\"", "mode = \"paper\"");
    assert!(Scenario::from_toml(&paper)
        .unwrap_err()
        .contains("controller.m"));
}
