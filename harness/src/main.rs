//! The core on an emulated Cortex-M4F: QEMU's `mps2-an386` with
//! `-icount shift=7` advances virtual time by 2^7 ns per instruction, and
//! SysTick, clocked by the 25 MHz system clock, counts 3.2 ticks per
//! instruction (checked by the calibration loop printed first). Results go
//! out by semihosting; `scripts/target.sh` runs it and compares the hash
//! with the host's.
#![no_std]
#![no_main]
// Numerical code indexes matrices by (row, column), as in the workspace.
#![allow(clippy::needless_range_loop)]
use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};

include!("probe.rs");

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

#[inline(never)]
fn nops(n: u32) {
    for _ in 0..n {
        cortex_m::asm::nop();
    }
}

fn ticks(f: &mut dyn FnMut()) -> u32 {
    let a = SYST::get_current();
    f();
    let b = SYST::get_current();
    a.wrapping_sub(b) & 0x00FF_FFFF
}

/// The painted region below the stack pointer (bytes) and its pattern.
const PAINT: usize = 2048;
const PATTERN: u32 = 0xDEAD_BEEF;

/// Paints the `PAINT` bytes below the current stack pointer (leaving 64
/// bytes for this function's own frame).
#[inline(always)]
fn paint() {
    let sp = cortex_m::register::msp::read() as usize;
    let mut a = sp - PAINT;
    while a < sp - 64 {
        // Note(unsafe): [sp − PAINT, sp − 64) is unused stack below the
        // current frame (the RAM region is 4 MiB, the program's stack needs
        // a few KiB), word-aligned; nothing lives there until the next call.
        unsafe { core::ptr::write_volatile(a as *mut u32, PATTERN) };
        a += 4;
    }
}

/// Bytes below the stack pointer that the last call wrote (the lowest word
/// that lost the pattern).
#[inline(always)]
fn high_water() -> usize {
    let sp = cortex_m::register::msp::read() as usize;
    let mut a = sp - PAINT;
    // Note(unsafe): the same painted, word-aligned region as `paint`.
    while a < sp - 64 && unsafe { core::ptr::read_volatile(a as *const u32) } == PATTERN {
        a += 4;
    }
    sp - a
}

#[entry]
fn main() -> ! {
    let Some(mut p) = cortex_m::Peripherals::take() else {
        debug::exit(debug::EXIT_FAILURE);
        loop {
            cortex_m::asm::wfi();
        }
    };
    p.SCB.enable_fpu();
    p.SYST.set_clock_source(SystClkSource::Core);
    p.SYST.set_reload(0x00FF_FFFF);
    p.SYST.clear_current();
    p.SYST.enable_counter();
    p.SYST.clear_current();
    let empty = ticks(&mut || {});
    p.SYST.clear_current();
    let loop1000 = ticks(&mut || nops(1000));
    hprintln!("calibration empty={} nop1000={}", empty, loop1000);
    let syst = &mut p.SYST;
    // The M4F build probes the f32 shapes, the M7 build (feature `m7`, with
    // -C target-cpu=cortex-m7 for its double-precision FPU) the f64 ones.
    let scalar = if cfg!(feature = "m7") { "f64" } else { "f32" };
    for (index, shape) in SHAPES.iter().enumerate() {
        if !shape.starts_with(scalar) {
            continue;
        }
        for (stream_name, stream) in STREAMS {
            let name = (shape, stream_name);
            let mut stack = 0usize;
            let r = run_shape(index, stream, |f| {
                paint();
                // Reload before each call so that the 24-bit counter cannot wrap.
                syst.clear_current();
                let t = ticks(f);
                stack = stack.max(high_water());
                t
            });
            let phases = PHASE_NAMES.iter().copied().zip(r.phases.iter());
            for (phase, c) in phases.chain(core::iter::once(("all", &r.all))) {
                hprintln!(
                    "shape {}:{} phase {} calls={} max={} median={}",
                    name.0,
                    name.1,
                    phase,
                    c.calls,
                    c.max,
                    c.median
                );
            }
            hprintln!(
                "shape {}:{} hash {:016x} samples {} stack {}",
                name.0,
                name.1,
                r.hash,
                r.samples,
                stack
            );
        }
    }
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}
