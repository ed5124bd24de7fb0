//! Robust mode with a prior whose upper bound is far above β, on the
//! paper's open-loop unstable plant (case 1) at σ = 1e-2, where every
//! identification window is refused and the law starts on β_max.
//!
//! Before the IV's estimate fixes the sign it already bounds β: the law's β
//! comes down towards the upper confidence bound and the filter's β_f into
//! the estimate's interval (docs/decisions.md, "The law on the IV's
//! confidence interval"). With the law held on β_max until the sign was
//! fixed by 4 standard errors (as before that change) the prior [0.5, 50]
//! (β_max = 25·β) lost 20 of 60 runs of `cargo run --release --example
//! robust_prior_margin -- --seeds 60`; with it, 0 of 60.
//!
//! Statistical model: each seed an independent Bernoulli trial. At the old
//! rate (1/3) the chance that at most 1 of 20 seeds diverges is 0.3 %; at
//! a rate of 1 in 100 the chance that 2 or more do is 1.7 %.
use ddfl::sim::noise_study::{scenario, Contender, Sensor};

#[test]
fn a_prior_reaching_25_times_beta_keeps_the_unstable_plant_at_high_noise() {
    let lost: Vec<u64> = (1..=20u64)
        .filter(|&seed| {
            let mut s = scenario(1, Contender::Robust, Sensor::Noise(1e-2), seed);
            s.controller.settings.beta_min = 0.5;
            s.controller.settings.beta_max = Some(50.0);
            s.run_ddfl()
                .expect("valid scenario")
                .metrics
                .lost(s.study.y_scale)
        })
        .collect();
    eprintln!("diverged: {lost:?}");
    assert!(lost.len() <= 1, "seeds lost: {lost:?}");
}
