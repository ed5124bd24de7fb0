//! The target harness's probe (`harness/src/probe.rs`) on the host: prints
//! the bit-identity hash that `scripts/target.sh` compares with the
//! emulated Cortex-M4F's. `cargo run --release --example target_probe`
#![allow(missing_docs)]

// The probe's phase names and costs are the target's business.
#[allow(dead_code)]
mod probe {
    include!("../harness/src/probe.rs");
}

fn main() {
    for (index, name) in probe::SHAPES.iter().enumerate() {
        for (stream_name, stream) in probe::STREAMS {
            let r = probe::run_shape(index, stream, |f| {
                f();
                0
            });
            println!(
                "shape {name}:{stream_name} hash {:016x} samples {}",
                r.hash, r.samples
            );
        }
    }
}
