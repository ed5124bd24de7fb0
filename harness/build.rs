use std::io::Write;
fn main() {
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let mut f = std::fs::File::create(out.join("memory.x")).unwrap();
    // MPS2-AN386: 4 MiB ZBT SSRAM1 at 0 (code), 4 MiB SSRAM2/3 at 0x20000000.
    writeln!(f, "MEMORY {{ FLASH : ORIGIN = 0x00000000, LENGTH = 4M\n RAM : ORIGIN = 0x20000000, LENGTH = 4M }}").unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=build.rs");
}
