//! Robust mode on the family's ρ = 3 and ρ = 4 plants (`r3_vdp`,
//! `r4_two_masses`), where every identification window is refused from
//! σ = 1e-4 on and the closed loop starts from the prior: seeds 1–20 at
//! σ = 1e-4, 1e-3 and 1e-2, f64 and f32, lose no run and never divide by a
//! β of the wrong sign (issue 21's safety target).
//!
//! What it guards: the hand-over's reconstruction over 3ρ + 3 samples (the
//! default m from ρ = 3) and β_f moved to within one standard error of an
//! unaccepted β̂ (docs/decisions.md, "The hand-over's reconstruction
//! window"). Statistical model: each seed an independent draw of the
//! excitation, the dither and the noise, a lost run a per-run event.
//! Measured over seeds 1–60 (`cargo run --release -- study
//! scenarios/family/r3_vdp.toml scenarios/family/r4_two_masses.toml
//! --seeds 60`): 0 of 360 runs lost; with the minimal window (m = ρ + 1) and
//! β_f within two standard errors, 7 of 360 — over these 120 runs, 3
//! (`r4_two_masses` seeds 15 and 16), so the test fails on that design.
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
    let unsafe_cells: Vec<String> = cells
        .iter()
        .filter(|c| !c.is_safe())
        .map(|c| c.safety())
        .collect();
    assert!(unsafe_cells.is_empty(), "unsafe cells: {unsafe_cells:?}");
}
