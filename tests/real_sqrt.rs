//! The core's f32 square roots are correctly rounded: bit-identical to the
//! IEEE 754 `sqrt` of the host (`f32::sqrt`, SSE `sqrtss` on x86-64). Both
//! are checked: `Real::root` as the host builds it (libm's `sqrtf`, the
//! hardware instruction) and the inline integer root that a Cortex-M4F
//! build without the `vsqrt` feature runs (`sqrt_f32_integer`, used by the
//! identification certificate and the robust mode's standard error).
use ddfl::core_ctl::internals::{root, sqrt_f32_integer};

/// `ours` (the root called `name`) of `x` equals IEEE `sqrt(x)` bit for bit,
/// or both are NaN.
fn assert_root(name: &str, x: f32, ours: f32) {
    let ieee = x.sqrt();
    assert!(
        ours.to_bits() == ieee.to_bits() || (ours.is_nan() && ieee.is_nan()),
        "{name} sqrt({x:e}) [{:#010x}]: {ours:e} [{:#010x}] against {ieee:e} [{:#010x}]",
        x.to_bits(),
        ours.to_bits(),
        ieee.to_bits()
    );
}

fn check(bits: u32) {
    let x = f32::from_bits(bits);
    assert_root("integer", x, sqrt_f32_integer(x));
    assert_root("Real::root", x, root(x));
}

/// Every 61st bit pattern (a prime stride: all exponents, both signs, NaNs
/// and a spread of mantissas), all subnormals and the exponent boundaries.
#[test]
fn f32_root_is_correctly_rounded() {
    let mut bits = 0u32;
    loop {
        check(bits);
        match bits.checked_add(61) {
            Some(b) => bits = b,
            None => break,
        }
    }
    for b in 0..0x0080_0000u32 {
        check(b); // +0 and every positive subnormal
    }
    for e in 0..=255u32 {
        for m in [0, 1, 2, 0x3f_ffff, 0x40_0000, 0x7f_fffe, 0x7f_ffff] {
            check((e << 23) | m);
            check(0x8000_0000 | (e << 23) | m);
        }
    }
}

/// All 2^32 patterns of the integer root, the one a Cortex-M build without
/// `vsqrt` runs (about two minutes of one core in release, split over the
/// available cores; CI runs it):
/// `cargo test --release --test real_sqrt -- --ignored`. (`Real::root` on
/// the host is the instruction `f32::sqrt` compiles to; the sampled test
/// above checks it.)
#[test]
#[ignore]
fn f32_root_is_correctly_rounded_exhaustive() {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    let patterns = 1u64 << 32;
    let chunk = patterns.div_ceil(threads);
    std::thread::scope(|s| {
        for t in 0..threads {
            s.spawn(move || {
                let end = ((t + 1) * chunk).min(patterns);
                for bits in t * chunk..end {
                    let x = f32::from_bits(bits as u32);
                    assert_root("integer", x, sqrt_f32_integer(x));
                }
            });
        }
    });
}
