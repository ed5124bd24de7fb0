//! Criterion benches (issue 4).
fn main() {}
