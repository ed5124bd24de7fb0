//! Robust mode on the family's ρ = 3 and ρ = 4 plants (`r3_vdp`,
//! `r4_two_masses`), where every identification window is refused from
//! σ = 1e-4 on and the closed loop starts from the prior: seeds 1–20 at
//! σ = 1e-4, 1e-3 and 1e-2, f64 and f32, never divide by a β of the wrong
//! sign; `r3_vdp` loses no run, and `r4_two_masses` at most 5 of its 120
//! (issue 21's safety target is 0; its two lost seeds are a known miss,
//! docs/robust-mode.md, "The family").
//!
//! What it guards: the hand-over's reconstruction over 3ρ + 3 samples (the
//! default m from ρ = 3) and β_f moved to within one standard error of an
//! unaccepted β̂ (docs/decisions.md, "The hand-over's reconstruction
//! window"). Statistical model: each seed an independent draw of the
//! excitation, the dither and the noise, a lost run (diverged, or ended
//! with ‖ξ‖ above `LOST_Y_SCALES` × the y scale) a per-run event. Measured
//! over seeds 1–60 (`cargo run --release -- study
//! scenarios/family/r3_vdp.toml scenarios/family/r4_two_masses.toml
//! --seeds 60 --sigmas 1e-4,1e-3,1e-2`): `r3_vdp` 1 of 360 runs lost (f64,
//! σ = 1e-3, seed 59), `r4_two_masses` 5 of 360 (seeds 17 at 1e-4 and 12
//! at 1e-2 in f64 and f32, 31 at 1e-4 in f32). At that rate, 1.4 %, the
//! two-mass system's 120 runs here lose 1.7 on average and more than 5
//! with a probability under 1 %; over seeds 1–20 they lose 4 (seeds 17 and
//! 12) and `r3_vdp` none. With β_f moved to β̂ itself rather than into
//! β̂ ± 1·SE (`FILTER_BOUND` = 0, which lost 39 family runs when it was
//! measured) `r3_vdp` loses runs here and the test fails.
use ddfl::sim::study::{cells, Contender, Plan, Sensor, StudyScenario};
use std::path::Path;

#[test]
fn robust_mode_holds_the_rho_3_and_4_plants_of_the_family() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/family");
    let scenarios: Vec<StudyScenario> = ["r3_vdp", "r4_two_masses"]
        .iter()
        .map(|n| StudyScenario::from_file(&dir.join(format!("{n}.toml"))).unwrap())
        .collect();
    let sensors = [1e-4, 1e-3, 1e-2].map(Sensor::Noise).to_vec();
    let plan = Plan {
        only: vec![Contender::Robust, Contender::RobustF32],
        ..Plan::new(scenarios, sensors, 20)
    };
    let cells = cells(&plan.run(&|| {}).unwrap());
    assert_eq!(cells.len(), 2 * 3 * 2);
    for c in &cells {
        eprintln!("{}", c.safety());
    }
    let wrong_sign: Vec<String> = cells
        .iter()
        .filter(|c| c.wrong_sign > 0)
        .map(|c| c.safety())
        .collect();
    assert!(wrong_sign.is_empty(), "wrong sign: {wrong_sign:?}");
    let lost = |name: &str| -> usize {
        cells
            .iter()
            .filter(|c| c.scenario == name)
            .map(|c| c.diverged)
            .sum()
    };
    assert_eq!(lost("r3_vdp"), 0, "r3_vdp: runs lost of 120");
    let r4 = lost("r4_two_masses");
    assert!(r4 <= 5, "r4_two_masses: {r4} of 120 runs lost");
}
