//! A run that diverges is reported as diverged (its state metrics are +∞,
//! not the maximum of the samples before it stopped); `ddfl sweep` writes
//! one checkable row per (value, seed); ADRC can be given a fixed b0.
mod common;
use common::tmp_dir;
use ddfl::sim::cli::{run, Cli, Command, SweepParam};
use ddfl::sim::scenario::{Role, Scenario};

/// Positive gains make the linearized chain unstable (poles of
/// s² − 10s − 20 at 11.7 and −1.7): ξ grows like e^{11.7 t} and leaves the
/// 1e6 bound within the 15 s.
#[test]
fn an_unstable_loop_is_reported_as_diverged() {
    let mut s = Scenario::paper_case(2, 0.02, 1);
    s.controller.settings.gains = [20.0, 10.0].into_iter().collect();
    let m = s.run_ddfl().unwrap().metrics;
    assert!(m.diverged && !m.refused, "{m:?}");
    assert_eq!(m.xi_norm_max_last_third, f64::INFINITY);
    assert_eq!(m.eta_norm_min_last_half, f64::INFINITY);
    let nominal = Scenario::paper_case(2, 0.02, 1).run_ddfl().unwrap().metrics;
    assert!(!nominal.diverged && nominal.xi_norm_max_last_third < 1e-6);
}

/// A refused identification holds the last input; the paper's plant is
/// open-loop unstable (α contains +2ξ₂), so the run then also diverges, and
/// both are reported.
#[test]
fn a_refused_identification_is_reported_as_refused() {
    let mut s = Scenario::paper_case(1, 0.02, 1);
    s.controller.settings.beta_sign = Some(ddfl::core_ctl::Sign::Negative);
    let m = s.run_ddfl().unwrap().metrics;
    assert!(m.refused && m.beta_hat.is_nan(), "{m:?}");
    assert!(m.diverged && m.xi_norm_max_last_third == f64::INFINITY);
}

const CASE1: &str = r#"
name = "c1"
duration = 6.0
[plant]
name = "paper"
delta = 1.0
perturbation = "0.3sin"
[controller]
rho = 2
m = 3
l = 8
T = 0.02
gains = [-20.0, -10.0]
[baselines]
oracle = false
adrc_omega_o = 20.0
adrc_b0 = 2.0
"#;

#[test]
fn sweep_writes_one_row_per_value_and_seed() {
    let dir = tmp_dir("div-sweep");
    let file = dir.join("c1.toml");
    std::fs::write(&file, CASE1).unwrap();
    let out = dir.join("out");
    run(Cli {
        out: out.clone(),
        command: Some(Command::Sweep {
            file,
            over: SweepParam::Noise,
            values: vec![0.0, 1e-4],
            seeds: 3,
        }),
    })
    .unwrap();
    let mut rd = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    for required in [
        "value",
        "seed",
        "beta_hat",
        "beta_true",
        "beta_rel_error",
        "refused",
        "diverged",
        "xi_norm_max_last_third",
        "chatter",
        "u_abs_max",
    ] {
        assert!(header.iter().any(|h| h == required), "{required}");
    }
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 6);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for (i, r) in rows.iter().enumerate() {
        let f = |name: &str| r[col(name)].parse::<f64>().unwrap();
        assert_eq!(f("value"), [0.0, 1e-4][i / 3]);
        assert_eq!(r[col("seed")].parse::<u64>().unwrap(), 1 + (i % 3) as u64);
        // Case 1: β = 2 + 0.3 sin ξ₁ ∈ [1.7, 2.3] at the final state.
        assert!((1.7..=2.3).contains(&f("beta_true")));
        let rel = ((f("beta_hat") - f("beta_true")) / f("beta_true")).abs();
        assert!((rel - f("beta_rel_error")).abs() <= 1e-12 * (1.0 + rel));
        assert_eq!(&r[col("diverged")], "false");
        assert!(f("chatter").is_finite() && f("chatter") >= 0.0);
    }
}

/// The twin given the true b0 = 2 closes the loop from the first sample
/// (no excitation window) and holds ξ near 0 like the others.
#[test]
fn adrc_can_be_given_a_fixed_b0() {
    let s = Scenario::from_toml(CASE1).unwrap();
    let r = s.run_all().unwrap();
    let roles: Vec<Role> = r.iter().map(|x| x.role).collect();
    assert_eq!(roles, [Role::Ddfl, Role::Adrc, Role::AdrcB0]);
    let twin = &r[2];
    assert!(twin.controller.contains("b0=2"), "{}", twin.controller);
    assert_eq!(twin.metrics.beta_hat, 2.0);
    assert_eq!(twin.metrics.handover_t, 0.0);
    assert!(!twin.metrics.diverged && twin.metrics.xi_norm_max_last_third < 0.2);
    let bad = CASE1.replace("adrc_b0 = 2.0", "adrc_b0 = 0.0");
    assert!(Scenario::from_toml(&bad)
        .unwrap_err()
        .contains("baselines.adrc_b0"));
}
