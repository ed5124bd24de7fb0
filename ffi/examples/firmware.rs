//! A firmware-shaped example (build only, no board support): a timer
//! interrupt steps the controller through the critical-section handle; the
//! main loop reads its status and installs new gains between samples.
//!
//! `cargo build --release --target thumbv7em-none-eabihf --example firmware`
//! (a staticlib: link it with your vector table, `memory.x` and HAL; the
//! handler below is named as a Cortex-M vector entry, e.g. TIM2 on STM32).
#![no_std]

use core::sync::atomic::{AtomicBool, AtomicU32, Ordering};
#[cfg(target_arch = "arm")]
use cortex_m as _; // provides the single-core critical-section implementation
use ddfl_core::{ControllerR2M3, Gains, Phase, Settings, Shared};
use ddfl_ffi as _; // the panic handler

/// The paper's shape, ρ = 2, m = 3, in f32 (the M4F's FPU).
type Ddfl = ControllerR2M3<f32>;

/// The controller, shared between the interrupt and the main loop.
static CONTROLLER: Shared<f32, 2, 3, 3> = Shared::new();

/// Stand-ins for the ADC data register and the DAC/PWM compare register
/// (on a board: the HAL's peripheral accesses).
static ADC: AtomicU32 = AtomicU32::new(0);
static DAC: AtomicU32 = AtomicU32::new(0);
/// Set by a button handler: switch to the faster gains.
static FAST_GAINS: AtomicBool = AtomicBool::new(false);

/// Converts the 12-bit ADC code to y in volts (0…3.3 V, centred).
fn adc_to_y(code: u32) -> f32 {
    (code as f32 - 2048.0) * (3.3 / 4096.0)
}

/// Converts u (−12…12) to the 12-bit DAC code.
fn u_to_dac(u: f32) -> u32 {
    ((u / 24.0 + 0.5) * 4095.0) as u32
}

/// The control interrupt, every T = 20 ms. Deadline: it must finish within
/// T; the step is bounded (at most 5.1 k instructions, in the one hand-over
/// sample, and 218 per running sample, counted for f32 on x86-64 by
/// `scripts/instructions.sh`), needs at most 240 bytes of stack here (see
/// the README's footprint section) and never panics.
#[no_mangle]
pub extern "C" fn TIM2() {
    let y = adc_to_y(ADC.load(Ordering::Relaxed));
    if let Some(out) = CONTROLLER.step(y) {
        DAC.store(u_to_dac(out.u), Ordering::Relaxed);
    }
}

/// The firmware's main: build the controller (all validation here), hand it
/// to the interrupt, then supervise.
#[no_mangle]
pub extern "C" fn firmware_main() -> ! {
    // T = 20 ms: in f32 the identification needs T^ρ well above the
    // resolution of y (see the README's f32/f64 table).
    let mut cfg = Settings::new(0.02, &[-20.0, -10.0]);
    cfg.l = Some(8);
    cfg.u_min = -12.0;
    cfg.u_max = 12.0;
    cfg.rate_limit = Some(500.0);
    cfg.y_min = -1.6;
    cfg.y_max = 1.6;
    cfg.safe_u = Some(0.0);
    let ctl = match Ddfl::new(&cfg) {
        Ok(c) => c,
        Err(_) => loop {
            wait_for_interrupt();
        },
    };
    CONTROLLER.install(ctl);
    let mut fast = false;
    loop {
        wait_for_interrupt();
        if let Some((phase, diagnostics)) = CONTROLLER.status() {
            if let Phase::Refused(_) = phase {
                // Report, then try a new excitation window.
                CONTROLLER.with(|c| c.restart_excitation());
            }
            let _ = diagnostics.rejected; // e.g. to a telemetry frame
        }
        let want = FAST_GAINS.load(Ordering::Relaxed);
        if want != fast {
            // Swapped atomically between two samples, without re-identification.
            let k = if want { [-80.0, -18.0] } else { [-20.0, -10.0] };
            if let Some(Ok(())) = CONTROLLER.set_gains(Gains(k)) {
                fast = want;
            }
        }
    }
}

fn wait_for_interrupt() {
    #[cfg(target_arch = "arm")]
    cortex_m::asm::wfi();
    #[cfg(not(target_arch = "arm"))]
    core::hint::spin_loop();
}
