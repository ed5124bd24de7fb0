//! The reproduction's noise study: [`crate::study`] on the paper's plant
//! (`scenarios/noise_case1.toml` and `noise_case2.toml`, compiled in), at
//! σ ∈ {0, 1e-4, 1e-3, 1e-2} and with a 12-bit ADC over ±5, 20 seeds per
//! cell. `ddfl study` on the same files gives the same numbers.
//!
//! Robust mode is configured as a user would: `beta_sign = 1`,
//! `beta_min = 0.2`, `beta_max = 20`, the noise level not given, m and l
//! left to robust mode; ADRC is given the true b0 = 2.

use crate::metrics::Metrics;
use crate::scenario::Scenario;
pub use crate::study::{Cell, Contender, Sensor};
use crate::study::{Plan, StudyScenario};

/// The noise levels of the study (σ of white noise on y).
pub const SIGMAS: [f64; 4] = [0.0, 1e-4, 1e-3, 1e-2];
/// Seeds 1..=SEEDS of the full study.
pub const SEEDS: u64 = 20;
/// The 12-bit ADC over ±5 of the study.
pub const ADC12: Sensor = Sensor::Adc {
    bits: 12,
    lo: -5.0,
    hi: 5.0,
};

/// The scenario file of the paper's case 1 or 2.
pub fn case(case: u8) -> StudyScenario {
    let text = if case == 1 {
        include_str!("../../scenarios/noise_case1.toml")
    } else {
        include_str!("../../scenarios/noise_case2.toml")
    };
    StudyScenario::from_toml(text).expect("the shipped noise-study scenarios are valid")
}

/// The duration of each run (s).
pub fn duration() -> f64 {
    case(1).scenario.duration
}

/// The scenario of one run.
pub fn scenario(c: u8, who: Contender, sensor: Sensor, seed: u64) -> Scenario {
    case(c).run_scenario(who, sensor, seed, None)
}

/// When missed samples start in [`scenario_with_misses`] (s).
pub const MISSES_START: f64 = 5.0;

/// [`scenario`] with each sample from [`MISSES_START`] on missed with
/// `probability` (reported to the controller as missed).
pub fn scenario_with_misses(
    c: u8,
    who: Contender,
    sensor: Sensor,
    seed: u64,
    probability: f64,
) -> Scenario {
    let mut s = scenario(c, who, sensor, seed);
    s.simulation.injections = vec![crate::sampled_loop::Injection::Drop {
        start: MISSES_START,
        probability,
    }];
    s
}

/// One run's metrics.
pub fn run(c: u8, who: Contender, sensor: Sensor, seed: u64) -> Metrics {
    case(c)
        .run(who, sensor, seed, None)
        .expect("the study's scenarios are valid")
}

/// One cell over seeds 1..=seeds.
pub fn cell(c: u8, who: Contender, sensor: Sensor, seeds: u64) -> Cell {
    let plan = Plan {
        only: vec![who],
        ..Plan::new(vec![case(c)], vec![sensor], seeds)
    };
    let rows = plan.run(&|| {}).expect("the study's scenarios are valid");
    crate::study::cell(&rows.iter().collect::<Vec<_>>())
}

/// The whole study: both cases, every contender, σ ∈ [`SIGMAS`] and the
/// 12-bit ADC, `seeds` seeds per cell.
pub fn study(seeds: u64) -> Vec<Cell> {
    crate::study::cells(&rows(seeds))
}

/// The study's rows (one per run).
pub fn rows(seeds: u64) -> Vec<crate::study::Row> {
    let mut sensors: Vec<Sensor> = SIGMAS.iter().map(|&s| Sensor::Noise(s)).collect();
    sensors.push(ADC12);
    Plan::new(vec![case(1), case(2)], sensors, seeds)
        .run(&|| {})
        .expect("the study's scenarios are valid")
}

/// The study as Markdown tables, one per case.
pub fn table(cells: &[Cell]) -> String {
    let mut out = String::new();
    for name in crate::study::scenario_names(cells) {
        out.push_str(&format!(
            "### {name}\n\n{}\n",
            crate::study::table(cells, &name)
        ));
    }
    out
}
