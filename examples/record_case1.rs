//! Records the measured outputs y(k) of the paper's case 1 closed loop (the
//! f64 paper controller, T = 0.02, seed 1, 15 s) as little-endian f32 into
//! `harness/data/case1_y.f32`, the recorded stream of the target harness.
//! `cargo run --release --example record_case1` (tests/target_data.rs
//! checks that the committed file is what this writes).
use ddfl::sim::scenario::Scenario;

/// The recorded outputs as f32 little-endian bytes.
pub fn case1_bytes() -> Vec<u8> {
    let run = Scenario::paper_case(1, 0.02, 1)
        .run_ddfl()
        .expect("the built-in scenario runs");
    run.trace
        .records
        .iter()
        .flat_map(|r| (r.y_meas.unwrap_or(f64::NAN) as f32).to_le_bytes())
        .collect()
}

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/harness/data/case1_y.f32");
    let bytes = case1_bytes();
    std::fs::write(path, &bytes).expect("writing the recording");
    println!("wrote {} samples to {path}", bytes.len() / 4);
}
