//! The RAM footprint of the controller (a design invariant, not a
//! timing): the paper's shape in f32 (ρ = 2, m = 3; l is a setting and takes
//! no storage) fits in 736 bytes, robust mode's filter and estimator
//! included (the mode is a run-time setting). The budget and its history:
//! docs/performance.md, "RAM".
use ddfl::core_ctl::ControllerR2M3;

#[test]
fn paper_controller_in_f32_fits_736_bytes() {
    let n = std::mem::size_of::<ControllerR2M3<f32>>();
    eprintln!("size_of ControllerR2M3<f32> = {n}");
    assert!(n <= 736, "{n} bytes");
}
