//! # ddfl-ffi
//!
//! The C ABI of `ddfl-core` (header: `include/ddfl.h`). No allocation: the
//! caller provides the storage of each controller (`ddfl_f32_r2 ctl;` in a
//! static or on the stack), and every function returns an error code.
//!
//! Variants: `f32`/`f64` × ρ ∈ {1, 2, 3} with m = ρ + 1, and ρ = 3 with
//! m = 12 (`*_r3_m12`, robust mode's default window for ρ = 3); a subset of
//! the core's shape table, checked at compile time. l is the config's `l`.
#![no_std]

mod abi;
pub use abi::*;

/// A panic cannot happen on the per-sample path (proven by the main
/// workspace's no-panic check); should one happen elsewhere, halt.
#[cfg(all(not(test), feature = "panic-handler"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}

/// The host's precompiled `core` refers to the unwinding personality even
/// with `panic = "abort"`; nothing unwinds here, so an empty one lets a C
/// program link the plain way (`gcc main.c libddfl_ffi.a -lm`, no
/// `--gc-sections`). Not needed on thumbv7em, whose `core` is built for
/// abort.
#[cfg(all(not(test), feature = "panic-handler", not(target_arch = "arm")))]
#[no_mangle]
pub extern "C" fn rust_eh_personality() {}
