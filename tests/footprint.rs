//! Issue 4: the RAM footprint of the controller (a design invariant, not a
//! timing): f32, ρ = 2, m = 3, l = 8 fits in 512 bytes.
use ddfl::core_ctl::Controller;

#[test]
fn paper_controller_in_f32_fits_512_bytes() {
    let n = std::mem::size_of::<Controller<f32, 2, 3, 3, 8>>();
    eprintln!("size_of Controller<f32, 2, 3, 3, 8> = {n}");
    assert!(n <= 512, "{n} bytes");
}
