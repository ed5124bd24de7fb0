//! The README's C and TOML examples, as the README shows them (its Rust
//! example is a doctest of `src/lib.rs`). The C block is compiled with the
//! host gcc against the C ABI, between a prelude that simulates the plant
//! behind `read_adc`/`write_dac` and a `main` that calls `setup` and the
//! interrupt handler; the TOML block is run as a scenario.
mod common;
use common::tmp_dir;
use ddfl::sim::scenario::Scenario;
use std::path::Path;

/// The first fenced block of `lang` in the README.
fn readme_block(lang: &str) -> String {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"))
        .expect("README.md");
    let open = format!("```{lang}\n");
    let start = readme.find(&open).expect("the README has the block") + open.len();
    let len = readme[start..].find("```").expect("the block is closed");
    readme[start..start + len].to_string()
}

/// The plant behind the README's `read_adc`/`write_dac`: the exact
/// zero-order-hold discretization of ÿ = α + β·u with β = 2, α = 0.5 at
/// T = 0.02 s, from y = 0.3 at rest.
const PRELUDE: &str = r#"
#include <math.h>
#include <stdio.h>
static double x1 = 0.3, x2 = 0.0;
static float read_adc(void) { return (float)x1; }
static void write_dac(float u) {
    const double t = 0.02, a = 0.5 + 2.0 * (double)u;
    x1 += t * x2 + 0.5 * t * t * a;
    x2 += t * a;
}
"#;

/// 400 periods (8 s): the paper's window (l = 8: 12 samples) then the
/// closed loop, which takes the chain to 0 with poles −2.8 and −7.2 (e^{−2.8·7.7}
/// ≈ 4e-10 of the start).
const MAIN: &str = r#"
int main(void) {
    setup();
    for (int k = 0; k < 400; k++) TIM2_IRQHandler();
    ddfl_status_f32 st;
    if (ddfl_f32_r2_status(&ctl, &st) != DDFL_OK) return 2;
    printf("phase %d beta_hat %g y %g\n", (int)st.phase, (double)st.beta_hat, x1);
    if (st.phase != DDFL_PHASE_RUNNING || fabs(x1) > 1e-4 || fabs(st.beta_hat - 2.0) > 1e-3) return 1;
    puts("ok");
    return 0;
}
"#;

#[test]
fn the_readme_c_example_compiles_and_runs_a_closed_loop() {
    let lib = common::ffi_staticlib();
    let src = tmp_dir("readme-c").join("readme.c");
    std::fs::write(&src, format!("{PRELUDE}{}{MAIN}", readme_block("c"))).unwrap();
    eprintln!("{}", common::run_c_program(&src, &lib, &[]));
}

/// The README's scenario runs as shown: robust mode keeps the typed-in
/// plant bounded and near 0 at σ = 1e-3 (how near, against ADRC, is the
/// family study's business: docs/robust-mode.md). ‖ξ‖ < 0.3 over the last
/// third is far inside the plant's open-loop escape (the −x1³ term lets y
/// grow past 1e3 within seconds when the loop is lost).
#[test]
fn the_readme_scenario_runs() {
    let s = Scenario::from_toml(&readme_block("toml")).unwrap();
    let r = s.run_ddfl().unwrap();
    eprintln!("{:?}", r.metrics);
    assert!(!r.metrics.diverged && !r.metrics.u_non_finite);
    assert!(r.metrics.xi_norm_max_last_third < 0.3, "{:?}", r.metrics);
}
