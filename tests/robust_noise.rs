//! Robust mode on noisy measurements, Monte Carlo on the paper's plant (the
//! noise study of `cargo run --release` with fewer seeds): configured as a
//! user would (`beta_sign = 1`, prior [0.2, 20], the noise level not given,
//! m and l left to the robust mode), T = 0.02, 30 s, seeds 1..=8.
//!
//! Statistical model: each seed is an independent draw of the excitation,
//! the dither and the noise; a run's safety (divergence, the law's sign)
//! is a per-run event. Over seeds 1–1000 (`cargo run --release --example
//! robust_safety_survey -- --seeds 1000`) it occurs in no cell but two:
//! case 1 at σ = 1e-2 diverges in 1 run of 1000 and the 12-bit ADC in f32
//! in 3 of 1000; the law's sign is never wrong. So any occurrence in the
//! 8 seeds here, or in seeds 1–400 (the last test), fails: a check of those
//! seeds, sensitive to a rate of a few % (16 of 400 before the slower
//! acceptance; README, "Beyond the study's 20 seeds"). β̂'s relative error at 30 s has, over 20
//! seeds (case 2), the median 0.70 % (σ = 1e-4) and 1.26 % (σ = 1e-3) and
//! the 95th percentile 1.6 % and 2.5 %: the 8-seed median is asserted against the
//! issue's targets (1 % and 3 %) and every run against 10 %. Band and
//! chatter are compared with ADRC given the true b0 on the same seeds
//! with a 25 % margin for the 8-seed medians (the 20-seed ratios are at
//! most 0.94 for the band and 0.93 for the chatter). At σ = 1e-2 no window
//! fixes β (every one is refused) and the loop starts from the prior: the
//! safety events are asserted as above (the 20-seed study: 0 of 20 in
//! every cell; 10 of 20 diverged in case 1 when the filter started from
//! the window's β̂ clamped into the whole prior), and band and chatter
//! against ADRC as above (20-seed ratios 0.90 and 0.19).
//!
//! With 20 % of the samples missed at random from t = 5 s (each a
//! prediction step of the filter), case 1: no run may diverge (7 of 20 did
//! at σ = 0 while the gain stayed frozen through a miss), and the band's
//! 8-seed median may grow by at most the 2× over the same seeds
//! without misses (20 seeds: 1.73, 1.29, 1.10, 1.22 × at σ = 0, 1e-4, 1e-3,
//! 1e-2; seed blocks 21–100 at most 1.85 ×; 2.66 × at σ = 0 while a miss
//! held α̂ constant; README, "Measurement noise: robust mode").
use ddfl::sim::metrics::median_skipping_nonfinite;
use ddfl::sim::noise_study::{
    cell, scenario, scenario_with_misses, Cell, Contender, Sensor, ADC12,
};

const SEEDS: u64 = 8;

fn check_safe(c: &Cell) {
    assert_eq!(c.diverged, 0, "{c:?}");
    assert_eq!(c.wrong_sign, 0, "{c:?}");
}

#[test]
fn robust_mode_is_safe_and_finds_beta_at_sigma_1e_4_and_1e_3() {
    for (sigma, median_target) in [(1e-4, 0.01), (1e-3, 0.03)] {
        for who in [Contender::Robust, Contender::RobustF32] {
            for case in [1u8, 2] {
                let c = cell(case, who, Sensor::Noise(sigma), SEEDS);
                eprintln!(
                    "case {case} {who:?} σ {sigma:e}: band {:.3e} chatter {:.3e} β̂ error median {:.3} % max {:.3} %",
                    c.band,
                    c.chatter,
                    100.0 * c.beta_error_median,
                    100.0 * c.beta_error_max
                );
                check_safe(&c);
                if case == 2 {
                    assert!(c.beta_error_median <= median_target, "{c:?}");
                    assert!(c.beta_error_max <= 0.10, "{c:?}");
                }
            }
        }
    }
}

#[test]
fn robust_mode_beats_adrc_given_the_true_b0_on_band_and_chatter() {
    for (sigma, chatter_ref) in [
        (1e-4, Contender::AdrcB0 { omega_o: 50.0 }),
        (1e-3, Contender::AdrcB0 { omega_o: 20.0 }),
    ] {
        let s = Sensor::Noise(sigma);
        let robust = cell(1, Contender::Robust, s, SEEDS);
        let a20 = cell(1, Contender::AdrcB0 { omega_o: 20.0 }, s, SEEDS);
        let a50 = cell(1, Contender::AdrcB0 { omega_o: 50.0 }, s, SEEDS);
        let best_band = a20.band.min(a50.band);
        let chatter = if chatter_ref == (Contender::AdrcB0 { omega_o: 50.0 }) {
            a50.chatter
        } else {
            a20.chatter
        };
        eprintln!(
            "σ {sigma:e}: band {:.3e} (ADRC best {best_band:.3e}), chatter {:.3e} (ADRC {chatter:.3e})",
            robust.band, robust.chatter
        );
        check_safe(&robust);
        assert!(robust.band <= 1.25 * best_band, "{robust:?}");
        assert!(robust.chatter <= 1.25 * chatter, "{robust:?}");
    }
}

#[test]
fn robust_mode_is_safe_with_a_12_bit_adc_in_f32() {
    for case in [1u8, 2] {
        let c = cell(case, Contender::RobustF32, ADC12, SEEDS);
        check_safe(&c);
        assert!(c.beta_error_max <= 0.10, "{c:?}");
    }
}

#[test]
fn robust_mode_is_safe_at_sigma_1e_2_from_the_prior() {
    let s = Sensor::Noise(1e-2);
    for who in [Contender::Robust, Contender::RobustF32] {
        for case in [1u8, 2] {
            let c = cell(case, who, s, SEEDS);
            eprintln!(
                "case {case} {who:?} σ 1e-2: diverged {} band {:.3e} chatter {:.3e} on prior {}",
                c.diverged, c.band, c.chatter, c.refused
            );
            check_safe(&c);
        }
    }
    let robust = cell(1, Contender::Robust, s, SEEDS);
    let a20 = cell(1, Contender::AdrcB0 { omega_o: 20.0 }, s, SEEDS);
    let a50 = cell(1, Contender::AdrcB0 { omega_o: 50.0 }, s, SEEDS);
    let best_band = a20.band.min(a50.band);
    eprintln!(
        "σ 1e-2: band {:.3e} (ADRC best {best_band:.3e}), chatter {:.3e} (ADRC ω_o = 20 {:.3e})",
        robust.band, robust.chatter, a20.chatter
    );
    assert!(robust.band <= 1.25 * best_band, "{robust:?}");
    assert!(robust.chatter <= 1.25 * a20.chatter, "{robust:?}");
}

#[test]
fn robust_mode_is_safe_with_20_percent_of_samples_missed() {
    for sigma in [0.0, 1e-4, 1e-3, 1e-2] {
        let bound = 2.0;
        for who in [Contender::Robust, Contender::RobustF32] {
            let (mut nominal, mut dropped) = (Vec::new(), Vec::new());
            for seed in 1..=SEEDS {
                let s = scenario(1, who, Sensor::Noise(sigma), seed);
                let d = scenario_with_misses(1, who, Sensor::Noise(sigma), seed, 0.2);
                let m0 = s.run_ddfl().expect("valid scenario").metrics;
                let m1 = d.run_ddfl().expect("valid scenario").metrics;
                assert!(
                    !m0.lost(s.study.y_scale) && !m1.lost(d.study.y_scale),
                    "{who:?} σ {sigma:e} seed {seed}"
                );
                nominal.push(m0.xi_norm_max_last_third);
                dropped.push(m1.xi_norm_max_last_third);
            }
            let (b0, b1) = (
                median_skipping_nonfinite(nominal),
                median_skipping_nonfinite(dropped),
            );
            eprintln!(
                "{who:?} σ {sigma:e}: band {b0:.3e}, with 20 % missed {b1:.3e} ({:.2} ×)",
                b1 / b0
            );
            assert!(
                b1 <= bound * b0,
                "{who:?} σ {sigma:e}: {b1:e} > {bound} × {b0:e}"
            );
        }
    }
}

/// The safety events over many seeds (README, "Beyond the study's 20
/// seeds"): seeds 1–400 of every f64 cell and of the ADC in f32 hold no
/// divergence and no wrong-sign law. Over seeds 1–1000 the measured counts
/// are 0 except the ADC in f32 (1 of 1000, seed 845; case 1 at
/// σ = 1e-2 lost seed 748 before issue 21), so this checks those seeds
/// rather than bounding a rate; with the acceptance's slew at 5 % per sample (before) case 1 at
/// σ = 1e-2 fails it at 16 of 400.
#[test]
fn robust_mode_is_safe_on_400_seeds() {
    let mut cells: Vec<(u8, Contender, Sensor)> = Vec::new();
    for case in [1u8, 2] {
        for sigma in [0.0, 1e-4, 1e-3, 1e-2] {
            cells.push((case, Contender::Robust, Sensor::Noise(sigma)));
        }
        cells.push((case, Contender::RobustF32, ADC12));
    }
    for (case, who, sensor) in cells {
        let c = cell(case, who, sensor, 400);
        eprintln!(
            "case {case} {who:?} {sensor:?}: diverged {}, wrong sign {} (seeds: robust_safety_survey)",
            c.diverged, c.wrong_sign
        );
        check_safe(&c);
    }
}

/// Outages (issue 21, item 6): every sample NaN for 0.3 s and for 1 s from
/// t = 20 s, case 1, seeds 1–20 (`examples/robust_missed_samples.rs`'s
/// third table), at σ = 0 and 1e-3: robust mode loses no run that paper
/// mode keeps. (Paper mode keeps all 20 noise-free runs; at σ = 1e-3 it
/// loses 11 of 20 before any outage.) Seen failing without the IV's pause
/// after an outage: 2 of 20 noise-free runs lost after 1 s.
#[test]
fn an_outage_loses_no_run_that_paper_mode_keeps() {
    use ddfl::sim::sampled_loop::Injection;
    for sigma in [0.0, 1e-3] {
        for duration in [0.3, 1.0] {
            for seed in 1..=20 {
                let run = |who| {
                    let mut s = scenario(1, who, Sensor::Noise(sigma), seed);
                    s.simulation.injections = vec![Injection::NanBurst {
                        start: 20.0,
                        duration,
                    }];
                    s.run_ddfl()
                        .expect("valid scenario")
                        .metrics
                        .lost(s.study.y_scale)
                };
                if !run(Contender::Paper) {
                    assert!(
                        !run(Contender::Robust),
                        "σ {sigma:e}, {duration} s outage, seed {seed}: robust mode lost a run paper mode kept"
                    );
                }
            }
        }
    }
}
