//! The RAM footprint of the controller (a design invariant, not a
//! timing): the paper's shape in f32 (ρ = 2, m = 3; l is a setting and takes
//! no storage) fits in 704 bytes. The budget was 512 bytes before robust
//! mode; its Kalman filter (state, gain, covariance) and closed-loop
//! instrumental-variable estimator (the sensitivities, the dither's model)
//! brought it to 688 (`cargo run --release --example sizes`), for any mode:
//! the mode is a run-time setting. README, "Footprint on
//! Cortex-M4F".
use ddfl::core_ctl::PaperController;

#[test]
fn paper_controller_in_f32_fits_704_bytes() {
    let n = std::mem::size_of::<PaperController<f32>>();
    eprintln!("size_of PaperController<f32> = {n}");
    assert!(n <= 704, "{n} bytes");
}
