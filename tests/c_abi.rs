//! The C ABI. Builds `ffi/` (its own workspace, panic = abort) as a host
//! staticlib, compiles `ffi/c/closed_loop.c` with the host gcc against it
//! and `ffi/include/ddfl.h` — with the plain link line the README shows and
//! with `--gc-sections` — and runs it: struct layouts against Rust's, error
//! codes, closed loops (f32 ρ = 2 with a NaN fault, gain and reference swaps
//! and a bit-identical reset; f64 ρ = 1; robust mode through the ρ = 3,
//! m = 12 variant, whose every u is compared with ddfl-core's, bit for
//! bit, for both link lines). The staticlib is found where cargo says its target directory is
//! (`CARGO_TARGET_DIR` is honoured).
mod common;
use std::path::Path;

#[test]
fn c_program_runs_a_closed_loop_through_the_abi() {
    let lib = common::ffi_staticlib();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("ffi/c/closed_loop.c");
    let core = core_rho3_m12_hash();
    // The README's link line, gcc main.c libddfl_ffi.a -lm, and with
    // --gc-sections.
    for extra in [&[][..], &["-Wl,--gc-sections"][..]] {
        let dir = common::tmp_dir(&format!("c-abi-{}", extra.len()));
        let copy = dir.join("closed_loop.c");
        std::fs::copy(&src, &copy).unwrap();
        let out = common::run_c_program(&copy, &lib, extra);
        eprintln!("{extra:?}: {out}");
        let line = out
            .lines()
            .find(|l| l.starts_with("f32_r3_m12:"))
            .expect("the C program reports the rho = 3, m = 12 loop");
        assert!(
            line.ends_with(&format!("u hash {core:016x}")),
            "the C variant differs from Controller<f32, 3, 4, 12> ({extra:?}): {line} (core: {core:016x})"
        );
    }
}

/// The C program's ρ = 3, m = 12 robust loop (`closed_loop_f32_r3_m12` in
/// `ffi/c/closed_loop.c`) run on ddfl-core's `Controller<f32, 3, 4, 12>`:
/// the same plant, substeps and FNV-1a hash over the bits of every u, so
/// that the C variant is that shape and mode, bit for bit.
fn core_rho3_m12_hash() -> u64 {
    use ddfl::core_ctl::{Controller, Mode, Settings, Sign};
    let mut s = Settings::new(0.01f32, &[-24.0, -26.0, -9.0]);
    s.mode = Mode::Robust;
    s.beta_sign = Some(Sign::Positive);
    s.beta_min = 0.15;
    s.beta_max = Some(15.0);
    let mut c = Controller::<f32, 3, 4, 12>::new(&s).unwrap();
    let mut x = [0.5f64, 0.0, 0.0];
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for _ in 0..4000 {
        let u = c.step(x[0] as f32).u;
        for b in u.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        let (dt, u) = (0.01 / 50.0, f64::from(u));
        for _ in 0..50 {
            let a = -x[0] + 0.5 * x[2] + 1.5 * u;
            x[0] += dt * x[1];
            x[1] += dt * x[2];
            x[2] += dt * a;
        }
    }
    h
}
