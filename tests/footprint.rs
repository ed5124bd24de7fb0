//! The RAM footprint of the controller (a design invariant, not a
//! timing): the paper's shape in f32 (ρ = 2, m = 3; l is a setting and takes
//! no storage) fits in 512 bytes.
use ddfl::core_ctl::PaperController;

#[test]
fn paper_controller_in_f32_fits_512_bytes() {
    let n = std::mem::size_of::<PaperController<f32>>();
    eprintln!("size_of PaperController<f32> = {n}");
    assert!(n <= 512, "{n} bytes");
}
