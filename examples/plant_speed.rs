//! The paper's case 1 (15 s, ddfl only) on the built-in Rust plant and on
//! the same plant typed in as equations (`scenarios/case1_expr.toml`):
//! prints the wall time of each (best of `N` runs) and their ratio.
//!
//! `cargo run --release --example plant_speed [builtin|expr]` (an argument
//! runs only that one, once: for instruction counts under callgrind).
use ddfl::sim::scenario::Scenario;
use std::time::Instant;

const N: usize = 30;

fn main() {
    let builtin = Scenario::paper_case(1, 0.02, 1);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/case1_expr.toml");
    let typed = Scenario::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap();
    match std::env::args().nth(1).as_deref() {
        Some("builtin") => {
            builtin.run_ddfl().unwrap();
            return;
        }
        Some("expr") => {
            typed.run_ddfl().unwrap();
            return;
        }
        _ => {}
    }
    let best = |s: &Scenario| {
        (0..N)
            .map(|_| {
                let t0 = Instant::now();
                std::hint::black_box(s.run_ddfl().unwrap());
                t0.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let (a, b) = (best(&builtin), best(&typed));
    println!(
        "case 1, 15 s: built-in plant {:.2} ms, typed-in plant {:.2} ms, ratio {:.2} (best of {N})",
        a * 1e3,
        b * 1e3,
        b / a
    );
}
