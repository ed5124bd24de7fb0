//! # ddfl-ffi
//!
//! The C ABI of `ddfl-core` (header: `include/ddfl.h`). No allocation: the
//! caller provides the storage of each controller (`ddfl_f32_r2 ctl;` in a
//! static or on the stack), and every function returns an error code.
//!
//! Variants: `f32`/`f64` × ρ ∈ {1, 2, 3}, with m = ρ + 1 and l = 2ρ + 2
//! (ρ = 2 uses the paper's l = 8).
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
