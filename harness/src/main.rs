//! The core on an emulated Cortex-M4F: QEMU's `mps2-an386` with
//! `-icount shift=7` advances virtual time by 2^7 ns per instruction, and
//! SysTick, clocked by the 25 MHz system clock, counts 3.2 ticks per
//! instruction (checked by the calibration loop printed first). Results go
//! out by semihosting; `scripts/target.sh` runs it and compares the hash
//! with the host's.
#![no_std]
#![no_main]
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
    let r = run_probe(|f| {
        // Reload before each call so that the 24-bit counter cannot wrap.
        syst.clear_current();
        ticks(f)
    });
    for (name, c) in PHASE_NAMES.iter().zip(r.phases.iter()) {
        hprintln!(
            "phase {} calls={} max={} median={}",
            name,
            c.calls,
            c.max,
            c.median
        );
    }
    hprintln!("hash {:016x} samples {}", r.hash, r.samples);
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}
