//! The C ABI. Builds `ffi/` (its own workspace, panic = abort) as a host
//! staticlib, compiles `ffi/c/closed_loop.c` with the host gcc against it
//! and `ffi/include/ddfl.h` — with the plain link line the README shows and
//! with `--gc-sections` — and runs it: struct layouts against Rust's, error
//! codes, closed loops (f32 ρ = 2 with a NaN fault, gain and reference swaps
//! and a bit-identical reset; f64 ρ = 1). The staticlib is found where cargo
//! says its target directory is (`CARGO_TARGET_DIR` is honoured).
use std::path::{Path, PathBuf};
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
    let lib = target_dir(&ffi).join("release/libddfl_ffi.a");
    let out_dir = std::env::temp_dir().join(format!("ddfl-c-abi-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).unwrap();
    for (name, extra) in [
        ("plain", &[][..]),
        ("gc-sections", &["-Wl,--gc-sections"][..]),
    ] {
        let exe = out_dir.join(format!("closed_loop_{name}"));
        // The README's link line: gcc main.c libddfl_ffi.a -lm.
        let gcc = Command::new("gcc")
            .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-O2", "-I"])
            .arg(ffi.join("include"))
            .arg(ffi.join("c/closed_loop.c"))
            .arg(&lib)
            .arg("-lm")
            .args(extra)
            .arg("-o")
            .arg(&exe)
            .output()
            .expect("gcc runs");
        assert!(
            gcc.status.success(),
            "gcc ({name} link) failed:\n{}",
            String::from_utf8_lossy(&gcc.stderr)
        );
        let run = Command::new(&exe).output().expect("the C program runs");
        let stdout = String::from_utf8_lossy(&run.stdout);
        eprintln!("{name}: {stdout}");
        assert!(
            run.status.success() && stdout.lines().last() == Some("ok"),
            "C checks failed ({name} link):\n{stdout}"
        );
    }
}

/// The target directory cargo uses for the `ffi/` workspace.
fn target_dir(ffi: &Path) -> PathBuf {
    let out = Command::new(env!("CARGO"))
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--manifest-path",
        ])
        .arg(ffi.join("Cargo.toml"))
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "cargo metadata failed");
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata is JSON");
    PathBuf::from(
        meta["target_directory"]
            .as_str()
            .expect("metadata names the target directory"),
    )
}
