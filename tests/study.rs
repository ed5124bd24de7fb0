//! `ddfl study`: the family of plants in `scenarios/family/` under robust
//! mode (the safety of every plant it covers), the same numbers as the
//! reproduction's noise study, the exact-FL reference, clear errors before
//! any run, and memory bounded by the scenario's length.
//!
//! Statistical model of the family check: each seed is an independent draw
//! of the excitation, the dither and the noise, and a run's safety (it
//! does not diverge, the law's β has the plant's sign) is a per-run event.
//! The 20-seed study (docs/robust-mode.md, "The family") has no such event
//! in the covered cells (a lost run: diverged, or ended with ‖ξ‖ above
//! `LOST_Y_SCALES` × the y scale), so any in the 3 seeds here fails.
mod common;
use common::tmp_dir;
use ddfl::sim::cli::{run, Cli, Command};
use ddfl::sim::study::{cells, Contender, Plan, Sensor, StudyScenario};
use std::path::{Path, PathBuf};

/// The family's cells (plant, σ in units of its y scale) in which robust
/// mode does not yet hold every seed of 1–20 in f64 and f32 (the
/// robust-mode issue empties this list): the micro stage at σ = 1e-2 (3 of
/// 20 lost) and the two-mass system at 1e-4 and 1e-2 (seeds 17 and 12,
/// oscillations that end the 30 s run with ‖ξ‖ above 10⁴).
const NOT_YET_COVERED: &[(&str, f64)] = &[
    ("r2_micro_stage", 1e-2),
    ("r4_two_masses", 1e-4),
    ("r4_two_masses", 1e-2),
];

/// The family's plants whose β is not constant (their files' `beta`).
const MOVING_BETA: &[&str] = &["r2_drifting_gain", "r2_gain_step", "r2_state_gain"];

fn family() -> Vec<(String, PathBuf)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/family");
    let mut files: Vec<(String, PathBuf)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| (p.file_stem().unwrap().to_string_lossy().into_owned(), p))
        .collect();
    files.sort();
    files
}

#[test]
fn robust_mode_is_safe_on_every_covered_plant_of_the_family() {
    let files = family();
    assert!(files.len() >= 10, "the family has {} plants", files.len());
    let scenarios: Vec<StudyScenario> = files
        .iter()
        .map(|(_, p)| StudyScenario::from_toml(&std::fs::read_to_string(p).unwrap()).unwrap())
        .collect();
    let sensors = [0.0, 1e-4, 1e-3, 1e-2].map(Sensor::Noise).to_vec();
    let plan = Plan {
        only: vec![Contender::Robust, Contender::RobustF32],
        ..Plan::new(scenarios, sensors, 3)
    };
    let cells = cells(&plan.run(&|| {}).unwrap());
    let mut failed = Vec::new();
    for c in &cells {
        // The study's β targets follow the plant: the constant-β target
        // where its β is one number, the tracking target where it moves
        // with time (the drift, the step at 30 s) or with the state.
        let moves = MOVING_BETA.contains(&c.scenario.as_str());
        assert_eq!(c.beta_constant, !moves, "{}: β constant", c.scenario);
        let covered = !NOT_YET_COVERED
            .iter()
            .any(|&(name, sigma)| c.scenario == name && c.sensor == Sensor::Noise(sigma));
        eprintln!(
            "{}, band {:.3e}{}",
            c.safety(),
            c.band,
            if covered { "" } else { " (not yet covered)" }
        );
        if covered && !c.is_safe() {
            failed.push(c.safety());
        }
    }
    for (name, _) in NOT_YET_COVERED {
        assert!(
            files.iter().any(|(n, _)| n == name),
            "{name} is not a family plant"
        );
    }
    assert!(failed.is_empty(), "unsafe cells: {failed:?}");
}

/// The micro stage (`r2_micro_stage`, not yet covered above at σ = 1e-2:
/// its window cannot fix β and it loses 3 of 20 runs) is held at every
/// σ ≤ 1e-3 on seeds 1–20, f64 and f32: no divergence and no wrong sign.
/// The open-loop-unstable stage (a pole at +20 rad/s, T = 2 ms) needs the
/// law off the prior's upper end within a few unstable time constants;
/// the IV's gate at 20 samples for ρ ≤ 2 (`min_iv_samples`) gives it that
/// at σ = 1e-3, where the window is refused on every seed. The 20-seed
/// study has no safety event in these cells, so any here fails. With the
/// gate at 50 (before) seed 4 at σ = 1e-3 is lost in f64 and f32, failing
/// it.
/// Robust mode, f64 and f32, on the micro stage at the noise levels
/// `sigmas`, seeds 1–20: a cell per contender and level.
fn micro_stage_cells(sigmas: &[f64]) -> Vec<ddfl::sim::study::Cell> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/family/r2_micro_stage.toml");
    let sc = StudyScenario::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap();
    let plan = Plan {
        only: vec![Contender::Robust, Contender::RobustF32],
        ..Plan::new(
            vec![sc],
            sigmas.iter().map(|&s| Sensor::Noise(s)).collect(),
            20,
        )
    };
    let cells = cells(&plan.run(&|| {}).unwrap());
    assert_eq!(cells.len(), 2 * sigmas.len());
    cells
}

#[test]
fn the_micro_stage_is_safe_up_to_sigma_1e_3() {
    let cells = micro_stage_cells(&[0.0, 1e-4, 1e-3]);
    let failed: Vec<String> = cells
        .iter()
        .inspect(|c| eprintln!("{}", c.safety()))
        .filter(|c| !c.is_safe())
        .map(|c| c.safety())
        .collect();
    assert!(failed.is_empty(), "unsafe cells: {failed:?}");
}

/// The micro stage at σ = 1e-2 (10 µm of noise), where every window is
/// refused and the law starts on β_max = 10·β, too weak for the unstable
/// stage: no wrong sign, and at most 8 of seeds 1–20 lost in f64 and in f32.
/// The law's fast descent before acceptance (`START_DESCENT`: e^{−2} per
/// closed-loop time constant down to β̂ + 2·SE) loses 3 of 20 (seeds 2, 4
/// and 10, f64 and f32: the stage leaves while β_f, the filter's gain,
/// sits at β/10 — information the window and the first 20 IV samples do
/// not have, docs/robust-mode.md); with the slew alone, 2.5 % per sample
/// (before), 17 of 20 fail it. At a per-run rate of 3/20 more than 8
/// losses have probability 0.2 %: the bound separates the two designs, it
/// is not the target (0).
#[test]
fn the_micro_stage_at_sigma_1e_2_is_mostly_held() {
    for c in &micro_stage_cells(&[1e-2]) {
        eprintln!("{}", c.safety());
        assert_eq!(c.wrong_sign, 0, "{}", c.safety());
        assert!(c.diverged <= 8, "{}", c.safety());
    }
}

/// The exact-FL reference (`exact_fl`) on the 1 kHz motor, whose α the
/// law cancels exactly: the noise does not reach it (the same metrics at
/// every σ and seed), and its start is the closed
/// loop ξ̈ = K·ξ's. From ξ(0) = (x₀, 0) with K's poles λ₁ = −20, λ₂ = −30
/// that loop is x(t) = x₀·(λ₂·e^{λ₁t} − λ₁·e^{λ₂t})/(λ₂ − λ₁); the
/// sampled loop holds u over each T = 1 ms, a lag of T/2 on a response of
/// rate ω_c = √600 ≈ 24.5 rad/s, so its peak of ‖ξ‖ differs by O(ω_c·T)
/// ≈ 2.4 % relative: allowed 2·ω_c·T (a wrong gain or a lost cancellation
/// moves it by more: with α not cancelled, the peak is 13 % smaller).
#[test]
fn the_exact_fl_reference_is_the_closed_loop_of_k() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sc = StudyScenario::from_file(&root.join("scenarios/family/r2_motor_1khz.toml")).unwrap();
    assert!(sc.contenders(&[], true).contains(&Contender::ExactFl));
    assert!(!sc.contenders(&[], false).contains(&Contender::ExactFl));
    let runs: Vec<_> = [
        (Sensor::Noise(0.0), 1),
        (Sensor::Noise(1e-2), 1),
        (Sensor::Noise(1e-2), 7),
    ]
    .iter()
    .map(|&(sensor, seed)| {
        sc.run(Contender::ExactFl, sensor, seed, Some(10.0))
            .unwrap()
    })
    .collect();
    for m in &runs[1..] {
        assert_eq!(
            m.xi_norm_max_first_10s.to_bits(),
            runs[0].xi_norm_max_first_10s.to_bits()
        );
        assert_eq!(
            m.xi_norm_max_last_third.to_bits(),
            runs[0].xi_norm_max_last_third.to_bits()
        );
    }
    let (x0, l1, l2) = (0.2_f64, -20.0_f64, -30.0_f64);
    let peak = (0..200_000)
        .map(|i| {
            let t = i as f64 * 1e-6;
            let x = x0 * (l2 * (l1 * t).exp() - l1 * (l2 * t).exp()) / (l2 - l1);
            let v = x0 * l1 * l2 * ((l1 * t).exp() - (l2 * t).exp()) / (l2 - l1);
            x.hypot(v)
        })
        .fold(0.0, f64::max);
    let rel = (runs[0].xi_norm_max_first_10s - peak).abs() / peak;
    let allowed = 2.0 * 600f64.sqrt() * 1e-3;
    assert!(
        rel <= allowed,
        "start peak {} against {peak}: {rel:.4} > {allowed:.4}",
        runs[0].xi_norm_max_first_10s
    );
}

/// `ddfl study` on the noise study's files gives the reproduction's numbers
/// (the same code, the same seeds): every row of study.csv equals the
/// corresponding run of `noise_study::rows`.
#[test]
fn ddfl_study_gives_the_reproductions_noise_study() {
    let dir = tmp_dir("study-noise");
    let out = dir.join("out");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    run(Cli {
        out: out.clone(),
        command: Some(Command::Study {
            files: vec![
                root.join("scenarios/noise_case1.toml"),
                root.join("scenarios/noise_case2.toml"),
            ],
            sigmas: ddfl::sim::noise_study::SIGMAS.to_vec(),
            seeds: 2,
            duration: None,
            adc: vec!["12:-5:5".into()],
            adrc_omegas: ddfl::sim::study::ADRC_OMEGAS.to_vec(),
        }),
    })
    .unwrap();
    let mut rd = csv::Reader::from_path(out.join("study.csv")).unwrap();
    let header = rd.headers().unwrap().clone();
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let rows = ddfl::sim::noise_study::rows(2);
    // `ddfl study` adds the exact-FL reference, which the reproduction's
    // noise study leaves out (its summary.json keeps its contenders).
    let (exact, csv_rows): (Vec<csv::StringRecord>, Vec<csv::StringRecord>) = rd
        .records()
        .map(Result::unwrap)
        .partition(|r| &r[col("contender")] == "exact_fl");
    assert_eq!(
        exact.len(),
        2 * 2 * (ddfl::sim::noise_study::SIGMAS.len() + 1)
    );
    assert_eq!(csv_rows.len(), rows.len());
    for (rec, r) in csv_rows.iter().zip(&rows) {
        assert_eq!(&rec[col("scenario")], r.scenario);
        assert_eq!(&rec[col("contender")], r.contender.label());
        assert_eq!(rec[col("seed")].parse::<u64>().unwrap(), r.seed);
        for (name, value) in [
            ("beta_hat", r.metrics.beta_hat),
            ("xi_norm_max_last_third", r.metrics.xi_norm_max_last_third),
            ("chatter", r.metrics.chatter),
            ("beta_tracking_error", r.metrics.beta_tracking_error),
        ] {
            let got: f64 = rec[col(name)].parse().unwrap();
            assert!(
                got.to_bits() == value.to_bits() || (got.is_nan() && value.is_nan()),
                "{} {} seed {} {name}: {got} vs {value}",
                r.scenario,
                r.contender.label(),
                r.seed
            );
        }
    }
}

/// A bad file gives the error `ddfl scenario` gives, and nothing is
/// written; a run too long for the machine is refused before it starts.
#[test]
fn a_bad_study_is_refused_before_any_run_and_writes_nothing() {
    let dir = tmp_dir("study-bad");
    let good = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/family/r2_state_gain.toml"),
    )
    .unwrap();
    let bad = good.replace("T = 0.01", "T = -0.01");
    let file = dir.join("bad.toml");
    std::fs::write(&file, &bad).unwrap();
    let out = dir.join("out");
    let study = |file: PathBuf| Cli {
        out: out.clone(),
        command: Some(Command::Study {
            files: vec![file],
            sigmas: vec![0.0],
            seeds: 1,
            duration: None,
            adc: vec![],
            adrc_omegas: vec![20.0],
        }),
    };
    let scenario = |file: PathBuf| Cli {
        out: out.clone(),
        command: Some(Command::Scenario { file }),
    };
    let e_study = format!("{:#}", run(study(file.clone())).unwrap_err());
    let e_scenario = format!("{:#}", run(scenario(file)).unwrap_err());
    assert_eq!(e_study, e_scenario);
    assert!(e_study.contains("controller.T"), "{e_study}");
    assert!(!out.exists());
    // A duration of 1e9 s: about 1e11 samples, refused with the memory it
    // would need, before any run (and by `ddfl scenario` too).
    let long = dir.join("long.toml");
    std::fs::write(&long, good.replace("duration = 30.0", "duration = 1e9")).unwrap();
    for cli in [study(long.clone()), scenario(long.clone())] {
        let e = format!("{:#}", run(cli).unwrap_err());
        assert!(e.contains("duration") && e.contains("available"), "{e}");
        assert!(!out.exists());
    }
}
