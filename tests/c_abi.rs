//! Issue 6: the C ABI. Builds `ffi/` (its own workspace, panic = abort) as a
//! host staticlib, compiles `ffi/c/closed_loop.c` with the host gcc against
//! it and `ffi/include/ddfl.h`, and runs it: struct layouts against Rust's,
//! error codes, closed loops (f32 ρ = 2 with a NaN fault, gain and reference
//! swaps and a bit-identical reset; f64 ρ = 1).
use std::path::Path;
use std::process::Command;

#[test]
fn c_program_runs_a_closed_loop_through_the_abi() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ffi = root.join("ffi");
    let status = Command::new(env!("CARGO"))
        .args(["build", "--release", "--manifest-path"])
        .arg(ffi.join("Cargo.toml"))
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building ddfl-ffi failed");
    let out_dir = std::env::temp_dir().join(format!("ddfl-c-abi-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).unwrap();
    let exe = out_dir.join("closed_loop");
    let gcc = Command::new("gcc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-O2", "-I"])
        .arg(ffi.join("include"))
        .arg(ffi.join("c/closed_loop.c"))
        .arg(ffi.join("target/release/libddfl_ffi.a"))
        .args(["-lm", "-Wl,--gc-sections", "-o"])
        .arg(&exe)
        .output()
        .expect("gcc runs");
    assert!(
        gcc.status.success(),
        "gcc failed:\n{}",
        String::from_utf8_lossy(&gcc.stderr)
    );
    let run = Command::new(&exe).output().expect("the C program runs");
    let stdout = String::from_utf8_lossy(&run.stdout);
    eprintln!("{stdout}");
    assert!(
        run.status.success() && stdout.lines().last() == Some("ok"),
        "C checks failed:\n{stdout}"
    );
}
