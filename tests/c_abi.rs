//! The C ABI. Builds `ffi/` (its own workspace, panic = abort) as a host
//! staticlib, compiles `ffi/c/closed_loop.c` with the host gcc against it
//! and `ffi/include/ddfl.h` — with the plain link line the README shows and
//! with `--gc-sections` — and runs it: struct layouts against Rust's, error
//! codes, closed loops (f32 ρ = 2 with a NaN fault, gain and reference swaps
//! and a bit-identical reset; f64 ρ = 1). The staticlib is found where cargo
//! says its target directory is (`CARGO_TARGET_DIR` is honoured).
mod common;
use std::path::Path;

#[test]
fn c_program_runs_a_closed_loop_through_the_abi() {
    let lib = common::ffi_staticlib();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("ffi/c/closed_loop.c");
    // The README's link line, gcc main.c libddfl_ffi.a -lm, and with
    // --gc-sections.
    for extra in [&[][..], &["-Wl,--gc-sections"][..]] {
        let dir = common::tmp_dir(&format!("c-abi-{}", extra.len()));
        let copy = dir.join("closed_loop.c");
        std::fs::copy(&src, &copy).unwrap();
        eprintln!("{extra:?}: {}", common::run_c_program(&copy, &lib, extra));
    }
}
