//! Robust mode's dither after the exploration time is sized by the noise
//! (core/src/observer.rs, `NOISE_TAIL`): its amplitude d is such that its
//! closed-loop effect on y at DC, |β|·d/|K₀|, is half of σ̂ (σ̂ measured
//! from the innovations at the end of the exploration time), times the factor
//! min(1, SE/(0.5 %·β̂)) by which a β̂ more accurate than `beta_accuracy`
//! shrinks it further.
//!
//! Model and tolerances. On the paper's plant (case 1, β = 2, K₀ = −20,
//! T = 0.02; exploration time 70/ω_c = 15.65 s) β̂'s standard error stays
//! above 0.5 % at σ ≥ 1e-4, so the factor is 1 and, at 25 s, the ratio
//! |β_law|·d/(|K₀|·σ̂) with the controller's own β_law and σ̂
//! (`noise_level`) is ½ but for β_law's movement since the end of the
//! exploration time (the gate's slew; measured 0.49–0.52 on seeds 1–5 at
//! σ = 1e-4, 1e-3, 1e-2): asserted within [0.45, 0.55]. Against the true σ
//! the ratio |β|·d/(|K₀|·σ) is σ̂/(2σ): σ̂ is the innovations' variance less
//! the filter's prediction variance, and the innovations also carry what
//! α's random walk does not predict, more so the smaller the noise (σ̂/σ
//! measured 1.8–2.9 at σ = 1e-4, 1.3–1.7 at 1e-3, 1.08–1.20 at 1e-2):
//! asserted within [0.4, 2]. The former fixed tail, 1 % of the full
//! amplitude 1, gives own ratios of about 4.7 and 0.1 at σ = 1e-4 and
//! 1e-2, and true ratios 10 and 0.1: it fails both; the tail at one σ̂
//! (before the change) fails the first (own ratios 0.99–1.04).
//!
//! Noise-free, the tail vanishes with σ̂ (at its floor, y_resolution²/12 =
//! 0), so case 2, whose α depends on ξ alone, converges as the paper says
//! (ξ → 0): ‖ξ‖ at 30 s ≤ 1e-5 on seeds 1–5 (measured 3e-20 to 8e-18: the
//! exploration dither's response has decayed at the closed loop's slowest
//! pole, −2.76 rad/s, over the 14 s after it). With the fixed 1 % tail the
//! dither moved y by |β|·0.01/|K₀| = 1e-3 at DC, and the band over the
//! last third was 8.2e-4 (`cargo run --release -- study
//! scenarios/noise_case2.toml --sigmas 0`, before the change).
use ddfl::sim::sampled_loop::Record;
use ddfl::sim::study::{Contender, Sensor, StudyScenario};

const SEEDS: u64 = 5;

fn scenario(file: &str) -> StudyScenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    StudyScenario::from_file(&path).expect("scenario")
}

fn run(st: &StudyScenario, sigma: f64, seed: u64, seconds: f64) -> Vec<Record> {
    let mut rec: Vec<Record> = Vec::new();
    st.run_recording(
        Contender::Robust,
        Sensor::Noise(sigma),
        seed,
        Some(seconds),
        &mut rec,
    )
    .expect("run");
    rec
}

#[test]
fn the_tail_moves_y_by_half_the_noise_level() {
    let st = scenario("scenarios/noise_case1.toml");
    // The plant's β and |K₀| (noise_case1.toml).
    let (beta, k0) = (2.0, 20.0);
    for sigma in [1e-4, 1e-3, 1e-2] {
        for seed in 1..=SEEDS {
            let rec = run(&st, sigma, seed, 25.0);
            let last = rec.last().expect("samples");
            let d = last.rep.dither_amplitude.expect("robust mode's dither");
            let beta_law = last.rep.beta_law.expect("the law's β").abs();
            let sigma_hat = last.rep.noise_level.expect("σ̂");
            let own = beta_law * d / (k0 * sigma_hat);
            let true_ratio = beta * d / (k0 * sigma);
            eprintln!(
                "σ = {sigma:e}, seed {seed}: |β_law|·d/(|K₀|·σ̂) = {own:.4}, |β|·d/(|K₀|·σ) = {true_ratio:.3}"
            );
            assert!(
                (0.45..=0.55).contains(&own),
                "σ = {sigma:e}, seed {seed}: {own:.4}"
            );
            assert!(
                (0.4..=2.0).contains(&true_ratio),
                "σ = {sigma:e}, seed {seed}: {true_ratio:.3}"
            );
        }
    }
}

#[test]
fn noise_free_the_tail_vanishes_and_xi_goes_to_zero() {
    let st = scenario("scenarios/noise_case2.toml");
    for seed in 1..=SEEDS {
        let rec = run(&st, 0.0, seed, 30.0);
        let last = rec.last().expect("samples");
        let xi = last
            .truth
            .xi
            .iter()
            .take(2)
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt();
        eprintln!("seed {seed}: ‖ξ(30 s)‖ = {xi:.3e}");
        assert!(xi <= 1e-5, "seed {seed}: ‖ξ(30 s)‖ = {xi:.3e}");
    }
}

/// An exploration time longer than the sample counter (here 100 s at
/// T = 1 ms: 100,000 samples, counted up to 65,534) ends once, at the
/// counter's limit: σ̂ is measured there and then held (the Riccati
/// recursion settles on it), rather than re-measured on every sample once
/// the closed-loop sample count saturates. The plant: ξ₂' = 0.5 − 0.1·ξ₁ +
/// 2u behind the hold, measured with ±1e-4 of uniform noise (a fixed
/// xorshift sequence); checked 2,400 and 5,400 samples after the limit,
/// where the noise level must be the same to the bit and the gain settled.
#[test]
fn an_exploration_time_past_the_counter_ends_once() {
    use ddfl::core_ctl::{Controller, Mode, Settings, Sign};
    let mut s = Settings::new(1e-3f64, &[-600.0, -50.0]);
    s.mode = Mode::Robust;
    s.beta_sign = Some(Sign::Positive);
    s.beta_min = 0.2;
    s.beta_max = Some(20.0);
    s.exploration_time = Some(100.0);
    let mut c = Controller::<f64, 2, 3, 3>::new(&s).expect("settings");
    let (mut x, mut seed) = ([0.2f64, 0.0], 0x9E37_79B9_7F4A_7C15u64);
    let mut levels = Vec::new();
    for k in 0..71_000u32 {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        let v = ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e-4;
        let u = c.step(x[0] + v).u;
        let h = 1e-3 / 5.0;
        for _ in 0..5 {
            let a = 0.5 - 0.1 * x[0] + 2.0 * u;
            x[0] += h * x[1];
            x[1] += h * a;
        }
        if k == 68_000 || k == 70_999 {
            levels.push((
                c.noise_level().expect("σ̂"),
                c.filter_gain().expect("gain").1,
            ));
        }
    }
    eprintln!("noise level and settled at +2,400 and +5,400: {levels:?}");
    assert!(x[0].abs() < 0.01, "regulated: y = {}", x[0]);
    assert_eq!(
        levels[0].0, levels[1].0,
        "σ̂ re-measured after the exploration time"
    );
    assert!(levels[1].1, "the gain has not settled");
}

/// Noise-free, the exploration's dither dies off once β̂ is known to
/// `beta_accuracy` (0.5 %): past the aim it shrinks as (SE/(0.5 %·β̂))⁸
/// (core/src/observer.rs, the dither's scale), so that a plant whose
/// exploration time reaches into the measured part of a run does not carry
/// its dither there. The plant: `r3_vdp` (ρ = 3, β = 1.5, K₀ = −24,
/// T = 0.01; exploration time 70/ω_c = 24 s), noise-free, seeds 1–5. At
/// 20 s, inside the exploration time, the dither's closed-loop effect on y
/// at DC, |β|·d/|K₀|, must be below 1 % of the band max ‖ξ‖ over the last
/// third (20–30 s): the band is then the Van der Pol orbit's residual in α,
/// not the dither. Measured: 0.9–5.6e-4 of it (d = 4e-6 to 2e-5: β̂'s
/// relative SE there about a quarter of the aim). Shrinking in proportion
/// to SE (before) gave 28 % on seed 1 (the band 3.3e-2), and (SE/aim)⁴
/// 5.7 %: both fail.
#[test]
fn noise_free_the_exploration_dither_dies_once_beta_is_known() {
    let st = scenario("scenarios/family/r3_vdp.toml");
    // The plant's β and |K₀| (r3_vdp.toml), the last third's start.
    let (beta, k0, from) = (1.5, 24.0, 20.0);
    for seed in 1..=SEEDS {
        let rec = run(&st, 0.0, seed, 30.0);
        let at = rec.iter().find(|r| r.t >= from).expect("a sample at 20 s");
        let d = at.rep.dither_amplitude.expect("robust mode's dither");
        let band = rec
            .iter()
            .filter(|r| r.t >= from)
            .map(|r| r.truth.xi.iter().take(3).map(|x| x * x).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        let share = beta * d / k0 / band;
        eprintln!("seed {seed}: d(20 s) = {d:.3e}, band = {band:.3e}, share = {share:.3e}");
        assert!(share <= 1e-2, "seed {seed}: the dither's share {share:.3e}");
    }
}
