//! Fuzzes the per-sample entry points with arbitrary sample streams.
//!
//! The first byte selects the configuration (scalar, ρ, limits, safe
//! action); every following 9-byte record is one sample: a flag byte (bit 0:
//! missed, bit 1: split output/update form, bit 2: reset, bit 3:
//! restart_excitation, bit 4: new reference, bit 5: new gains) and a y
//! value (an f64's bits, or a 4-byte f32 with special values). Checks: no
//! panic; every u finite and inside the limits; the rate limit holds.
#![no_main]
use ddfl_core::{Controller, Gains, Real, Reference, Settings};
use libfuzzer_sys::fuzz_target;

fn run<F: Real, const RHO: usize, const N: usize, const M: usize>(sel: u8, data: &[u8], l: u16) {
    let f = F::from_f64;
    let mut k = [f(0.0); RHO];
    for (i, x) in k.iter_mut().enumerate() {
        *x = f(-(2.0 + i as f64));
    }
    let mut cfg = Settings::new(f(0.01), &k);
    cfg.l = Some(l);
    let limited = sel & 0x10 != 0;
    if limited {
        cfg.u_min = f(-5.0);
        cfg.u_max = f(5.0);
        cfg.rate_limit = Some(f(200.0));
    }
    if sel & 0x20 != 0 {
        cfg.safe_u = Some(f(0.5));
    }
    if sel & 0x40 != 0 {
        cfg.y_min = f(-1e3);
        cfg.y_max = f(1e3);
    }
    let mut c = Controller::<F, RHO, N, M>::new(&cfg).expect("valid configuration");
    let mut u_prev = f(0.0);
    for rec in data.chunks_exact(9) {
        let flags = rec[0];
        let bits = u64::from_le_bytes(rec[1..9].try_into().unwrap());
        let y = if flags & 0x80 != 0 {
            F::from_f64(f32::from_bits(bits as u32) as f64)
        } else {
            F::from_f64(f64::from_bits(bits))
        };
        if flags & 0x04 != 0 {
            c.reset();
            u_prev = f(0.0);
        }
        if flags & 0x08 != 0 {
            c.restart_excitation();
        }
        if flags & 0x10 != 0 {
            let _ = c.set_reference(Reference::setpoint(y));
        }
        if flags & 0x20 != 0 {
            let _ = c.set_gains(Gains(k.map(|g| g * y)));
        }
        let u = match (flags & 0x01 != 0, flags & 0x02 != 0) {
            (true, false) => c.step_missed().u,
            (true, true) => {
                let u = c.output_missed();
                c.update();
                u
            }
            (false, false) => c.step(y).u,
            (false, true) => {
                let u = c.output(y);
                c.update();
                u
            }
        };
        assert!(u.is_finite(), "non-finite u");
        if limited {
            assert!(u >= f(-5.0) && u <= f(5.0), "u outside the limits");
            if flags & 0x04 == 0 {
                assert!((u - u_prev).abs() <= f(2.0) * f(1.0 + 1e-5), "rate limit");
            }
        }
        u_prev = u;
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else { return };
    match sel & 0x07 {
        0 => run::<f64, 1, 2, 2>(sel, rest, 4),
        1 => run::<f64, 2, 3, 3>(sel, rest, 8),
        2 => run::<f64, 3, 4, 4>(sel, rest, 8),
        3 => run::<f32, 1, 2, 2>(sel, rest, 4),
        4 => run::<f32, 2, 3, 3>(sel, rest, 8),
        5 => run::<f32, 3, 4, 4>(sel, rest, 8),
        6 => run::<f64, 2, 3, 6>(sel, rest, 8),
        _ => run::<f32, 2, 3, 6>(sel, rest, 8),
    }
});
