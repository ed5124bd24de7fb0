//! The target harness's probe (`harness/src/probe.rs`) on the host: prints
//! the bit-identity hash that `scripts/target.sh` compares with the
//! emulated Cortex-M4F's. `cargo run --release --example target_probe`
#![allow(missing_docs)]

mod probe {
    include!("../harness/src/probe.rs");
}

fn main() {
    let r = probe::run_probe(|f| {
        f();
        0
    });
    for (name, c) in probe::PHASE_NAMES.iter().zip(r.phases.iter()) {
        println!("phase {name} calls={}", c.calls);
    }
    println!("hash {:016x} samples {}", r.hash, r.samples);
}
