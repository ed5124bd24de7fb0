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
/// `vsqrt` runs (about two minutes in release; CI runs it):
/// `cargo test --release --test real_sqrt -- --ignored`. (`Real::root` on
/// the host is the instruction `f32::sqrt` compiles to; the sampled test
/// above checks it.)
#[test]
#[ignore]
fn f32_root_is_correctly_rounded_exhaustive() {
    for bits in 0..=u32::MAX {
        let x = f32::from_bits(bits);
        assert_root("integer", x, sqrt_f32_integer(x));
    }
}
