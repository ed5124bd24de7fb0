//! The recorded stream of the target harness (`harness/data/case1_y.f32`)
//! is exactly what `examples/record_case1.rs` writes from the paper's case 1
//! today: a change to the simulator or the controller that changes the
//! recording shows up here (regenerate with
//! `cargo run --release --example record_case1`).
#[allow(dead_code)]
#[path = "../examples/record_case1.rs"]
mod record;

#[test]
fn committed_recording_is_the_current_case1_run() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/harness/data/case1_y.f32");
    let committed = std::fs::read(path).expect("the recording is committed");
    let now = record::case1_bytes();
    assert_eq!(committed.len(), now.len(), "sample count");
    assert!(
        committed == now,
        "the recording differs from today's case 1 run"
    );
    // It is the paper's initial output and a settled loop.
    assert_eq!(f32::from_le_bytes(committed[..4].try_into().unwrap()), 1.0);
}
