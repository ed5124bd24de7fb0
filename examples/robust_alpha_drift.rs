//! How the default `alpha_drift` (q, the intensity of α's random walk in
//! robust mode's Kalman filter) was chosen: the noise study's case-1 rows
//! (the paper's plant, T = 0.02, 30 s, seeds 1–20, robust mode as a user
//! configures it) with q = 3, 3.5, 4 and 5, against ADRC given the true b0 in
//! the same runs. A larger q tracks α faster (a smaller band) at a higher
//! noise gain (more chatter). The targets: band no worse than ADRC's
//! better ω_o on every row, chatter no more than ADRC's ω_o = 50 at
//! σ = 1e-4 and ω_o = 20 at σ = 1e-3 and 1e-2. README, "Measurement noise:
//! robust mode". A second table repeats the two tightest cells (the ADC's
//! band, σ = 1e-3's chatter) on seeds 21–100 in blocks of 20, with ADRC's
//! on the same seeds: how far the 20-seed medians move with the seeds.
//!
//! `cargo run --release --example robust_alpha_drift`
use ddfl::sim::metrics::median_nonfinite_as_inf;
use ddfl::sim::noise_study::{run, scenario, Contender, Sensor, ADC12, SEEDS};

const SENSORS: [Sensor; 4] = [
    Sensor::Noise(1e-4),
    Sensor::Noise(1e-3),
    Sensor::Noise(1e-2),
    ADC12,
];

/// Medians over the seeds of (band, chatter) for robust mode with `q`.
fn robust(who: Contender, sensor: Sensor, q: f64) -> (f64, f64) {
    robust_on(who, sensor, q, 1..=SEEDS)
}

/// The same on the given seeds.
fn robust_on(
    who: Contender,
    sensor: Sensor,
    q: f64,
    seeds: std::ops::RangeInclusive<u64>,
) -> (f64, f64) {
    let (mut band, mut chatter) = (Vec::new(), Vec::new());
    for seed in seeds {
        let mut s = scenario(1, who, sensor, seed);
        s.controller.settings.alpha_drift = Some(q);
        let m = s.run_ddfl().expect("valid scenario").metrics;
        let (b, c) = if m.diverged {
            (f64::INFINITY, f64::INFINITY)
        } else {
            (m.xi_norm_max_last_third, m.chatter)
        };
        band.push(b);
        chatter.push(c);
    }
    (
        median_nonfinite_as_inf(band),
        median_nonfinite_as_inf(chatter),
    )
}

fn main() {
    let qs = [3.0, 3.5, 4.0, 5.0];
    // Every (q, sensor) cell on its own thread; the ADRC references first.
    let rows: Vec<String> = std::thread::scope(|scope| {
        let adrc: Vec<_> = SENSORS
            .iter()
            .map(|&sensor| {
                scope.spawn(move || {
                    [
                        Contender::AdrcB0 { omega_o: 20.0 },
                        Contender::AdrcB0 { omega_o: 50.0 },
                    ]
                    .map(|who| {
                        let (b, c): (Vec<f64>, Vec<f64>) = (1..=SEEDS)
                            .map(|seed| {
                                let m = run(1, who, sensor, seed);
                                (m.xi_norm_max_last_third, m.chatter)
                            })
                            .unzip();
                        (median_nonfinite_as_inf(b), median_nonfinite_as_inf(c))
                    })
                })
            })
            .collect();
        let cells: Vec<_> = qs
            .iter()
            .flat_map(|&q| SENSORS.iter().map(move |&sensor| (q, sensor)))
            .map(|(q, sensor)| {
                scope.spawn(move || {
                    (
                        q,
                        sensor,
                        robust(Contender::Robust, sensor, q),
                        robust(Contender::RobustF32, sensor, q),
                    )
                })
            })
            .collect();
        let adrc: Vec<_> = adrc
            .into_iter()
            .map(|h| h.join().expect("ADRC runs"))
            .collect();
        let mut rows = vec![
            "| q | sensor | band f64 | band f32 | ADRC band (ω_o = 20, 50) | chatter f64 | chatter f32 | ADRC chatter (20, 50) |".to_string(),
            "|---|---|---|---|---|---|---|---|".to_string(),
        ];
        for h in cells {
            let (q, sensor, (b64, c64), (b32, c32)) = h.join().expect("robust runs");
            let i = SENSORS
                .iter()
                .position(|s| *s == sensor)
                .expect("a study sensor");
            let [(b20, c20), (b50, c50)] = adrc[i];
            rows.push(format!(
                "| {q} | {} | {b64:.4} | {b32:.4} | {b20:.4}, {b50:.4} | {c64:.4} | {c32:.4} | {c20:.4}, {c50:.4} |",
                sensor.label()
            ));
        }
        rows
    });
    for r in rows {
        println!("{r}");
    }
    println!();
    println!("| seeds | q | ADC band f64 | ADC band f32 | ADRC ω_o = 50 | σ = 1e-3 chatter f64 | f32 | ADRC ω_o = 20 |");
    println!("|---|---|---|---|---|---|---|---|");
    let blocks: Vec<(u64, f64)> = (0..5u64)
        .flat_map(|b| [3.0, 4.0].map(move |q| (b, q)))
        .collect();
    let lines: Vec<String> = std::thread::scope(|scope| {
        let handles: Vec<_> = blocks
            .iter()
            .map(|&(b, q)| {
                scope.spawn(move || {
                    let seeds = 20 * b + 1..=20 * b + 20;
                    let adc = ADC12;
                    let noisy = Sensor::Noise(1e-3);
                    let (b64, _) = robust_on(Contender::Robust, adc, q, seeds.clone());
                    let (b32, _) = robust_on(Contender::RobustF32, adc, q, seeds.clone());
                    let (_, c64) = robust_on(Contender::Robust, noisy, q, seeds.clone());
                    let (_, c32) = robust_on(Contender::RobustF32, noisy, q, seeds.clone());
                    let a50: Vec<f64> = seeds
                        .clone()
                        .map(|s| run(1, Contender::AdrcB0 { omega_o: 50.0 }, adc, s).xi_norm_max_last_third)
                        .collect();
                    let a20: Vec<f64> = seeds
                        .clone()
                        .map(|s| run(1, Contender::AdrcB0 { omega_o: 20.0 }, noisy, s).chatter)
                        .collect();
                    format!(
                        "| {}–{} | {q} | {b64:.4} | {b32:.4} | {:.4} | {c64:.4} | {c32:.4} | {:.4} |",
                        seeds.start(),
                        seeds.end(),
                        median_nonfinite_as_inf(a50),
                        median_nonfinite_as_inf(a20)
                    )
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("runs"))
            .collect()
    });
    for l in lines {
        println!("{l}");
    }
}
