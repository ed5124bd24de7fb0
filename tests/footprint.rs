//! The RAM footprint of the controller (a design invariant, not a
//! timing): the paper's shape in f32 (ρ = 2, m = 3; l is a setting and takes
//! no storage) fits in 768 bytes. The budget was 512 bytes before robust
//! mode; its Kalman filter (state, gain, covariance) and closed-loop
//! instrumental-variable estimator (parameters, P, the instruments' Gram
//! matrix, two 3 × 3 sensitivity matrices, the dither's model) take 256
//! more, for any mode (the mode is a run-time setting). README, "Footprint".
use ddfl::core_ctl::PaperController;

#[test]
fn paper_controller_in_f32_fits_768_bytes() {
    let n = std::mem::size_of::<PaperController<f32>>();
    eprintln!("size_of PaperController<f32> = {n}");
    assert!(n <= 768, "{n} bytes");
}
