//! Issue 2: the excitation is reproducible from its seed and has the
//! statistics it claims (n = 200 000: the standard error of the mean is
//! 1/√n ≈ 0.0022 and of the variance √(2/n) ≈ 0.0032; bounds are ~4.5 σ).
use ddfl::core_ctl::{Excitation, ExcitationSource};

#[test]
fn gaussian_is_standard_normal_and_reproducible() {
    let shape = Excitation::Gaussian {
        mean: 0.0,
        std_dev: 1.0,
        bound: 10.0,
    };
    let n = 200_000;
    let mut s = ExcitationSource::<f64>::new(42);
    let v: Vec<f64> = (0..n).map(|_| s.next_sample(&shape)).collect();
    let mean = v.iter().sum::<f64>() / n as f64;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    let tail = v.iter().filter(|x| x.abs() > 1.96).count() as f64 / n as f64;
    assert!(mean.abs() < 0.01, "mean {mean}");
    assert!((var - 1.0).abs() < 0.015, "variance {var}");
    assert!((tail - 0.05).abs() < 0.003, "P(|n| > 1.96) = {tail}");
    let mut again = ExcitationSource::<f64>::new(42);
    assert!(v.iter().take(100).all(|&x| x == again.next_sample(&shape)));
    let mut other = ExcitationSource::<f64>::new(43);
    assert!(v.iter().take(100).any(|&x| x != other.next_sample(&shape)));
    // f32 draws the same uniforms: the same sequence up to f32 rounding. The
    // rational's coefficients (up to ≈ 3e2) cancel to O(1), so f32 loses
    // ≈ 3e2·ε₃₂·|x| ≈ 1e-4 at |x| ≈ 5.
    let mut s32 = ExcitationSource::<f32>::new(42);
    let d = v
        .iter()
        .take(1000)
        .map(|&x| {
            (x - f64::from(s32.next_sample(&Excitation::Gaussian {
                mean: 0.0,
                std_dev: 1.0,
                bound: 10.0,
            })))
            .abs()
        })
        .fold(0.0, f64::max);
    assert!(d < 1e-3, "max |f32 - f64| = {d:e}");
}

#[test]
fn prbs_is_balanced_and_holds_its_bits() {
    let shape = Excitation::Prbs {
        mean: 0.5,
        amplitude: 2.0,
        hold: 3,
    };
    let mut s = ExcitationSource::<f64>::new(7);
    let v: Vec<f64> = (0..30_000).map(|_| s.next_sample(&shape)).collect();
    assert!(v.iter().all(|&x| x == 2.5 || x == -1.5));
    let high = v.iter().filter(|&&x| x > 0.5).count() as f64 / v.len() as f64;
    assert!((high - 0.5).abs() < 0.02, "{high}");
    for chunk in v.chunks_exact(3) {
        assert!(
            chunk[0] == chunk[1] && chunk[1] == chunk[2],
            "bit not held for 3 samples"
        );
    }
}
