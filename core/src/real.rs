//! The scalar type the controller computes in.

/// A floating-point scalar: `f32` or `f64` (sealed: no other type can
/// implement it).
///
/// Construction-time quantities are computed in `f64` and converted once with
/// [`Real::from_f64`]; the per-sample path uses only `+ − ×`, comparisons and
/// (during excitation) division, and `ln` and `sqrt` in the tails of the
/// Gaussian excitation; `sqrt` and division in the certificate, once per window.
pub trait Real:
    sealed::Sealed
    + num_traits::Float
    + Default
    + core::fmt::Debug
    + core::fmt::Display
    + Send
    + Sync
    + 'static
{
    /// Rounds an `f64` to this type (nearest).
    fn from_f64(x: f64) -> Self;
    /// Widens to `f64` (exact).
    fn to_f64(self) -> f64;
}

/// The helpers the core's arithmetic needs beyond [`Real`]'s public
/// conversions. The module is private, so no type outside this crate can
/// implement [`Real`], and the helpers are not part of the public API.
pub(crate) mod sealed {
    /// See the module.
    pub trait Sealed: Sized + Copy {
        /// 0, as a constant (for constant initializers).
        const ZERO: Self;
        /// Converts an integer (exact below 2^24 in f32), without going
        /// through `f64` (software arithmetic on a single-precision FPU).
        fn from_u32(x: u32) -> Self;
        /// |x| by clearing the sign bit (`core`'s inline `abs`; num-traits'
        /// `abs` goes through a libm call in `no_std` builds).
        fn fabs(self) -> Self;
        /// √x, correctly rounded (as IEEE 754 `sqrt`): √(±0) = ±0,
        /// √(+∞) = +∞, NaN for x < 0 and for NaN. `f32` on a core without
        /// a hardware square root: computed inline, bit by bit in integer
        /// arithmetic ([`super::sqrt_f32_integer`]: no call, no
        /// data-dependent loop), because a call forces its callers to save
        /// floating-point registers. `f64`: libm's `sqrt`.
        fn root(self) -> Self;
        /// 1/n! from a constant table (n ≤ 16; 0 beyond): no conversion and
        /// no division at run time.
        fn inv_factorial(n: usize) -> Self;
    }
}

/// √x as the controller computes it ([`sealed::Sealed::root`]): for tests
/// of the firmware's square root on the host.
#[doc(hidden)]
pub fn root<F: Real>(x: F) -> F {
    x.root()
}

/// √x out of line: one copy of the square root for the paths that run
/// once per window (the certificate's 2ρ + 9 roots at the hand-over), in
/// place of an inlined copy (on the Cortex-M4F the integer square root is
/// about 140 bytes of code). The per-sample path and the filter's start
/// keep theirs: a call there costs the caller register saves, and the
/// start's frame is the step's deepest (the stack target).
#[inline(never)]
pub(crate) fn root_cold<F: Real>(x: F) -> F {
    x.root()
}

/// 1/n!, n = 0..=16, in f64 (evaluated at compile time).
const INV_FACTORIAL_F64: [f64; 17] = {
    let mut t = [1.0f64; 17];
    let mut n = 1;
    while n < 17 {
        t[n] = t[n - 1] / n as f64;
        n += 1;
    }
    t
};

/// The same table rounded to f32.
const INV_FACTORIAL_F32: [f32; 17] = {
    let mut t = [1.0f32; 17];
    let mut n = 0;
    while n < 17 {
        t[n] = INV_FACTORIAL_F64[n] as f32;
        n += 1;
    }
    t
};

/// Correctly rounded √x of an `f32` in integer arithmetic: fdlibm's
/// `e_sqrtf.c` in round-to-nearest, with the subnormal normalization done
/// by `leading_zeros` instead of a loop.
///
/// A 32-bit integer loop, because it keeps the step's code and stack small
/// on thumbv7em (docs/decisions.md: the Newton variant that was not kept).
///
/// Public (hidden) so that the host tests check the code the firmware runs:
/// on hosts the controller's root is the hardware instruction instead.
#[doc(hidden)]
#[inline(always)]
pub fn sqrt_f32_integer(x: f32) -> f32 {
    let bits = x.to_bits();
    if bits & 0x7f80_0000 == 0x7f80_0000 {
        // NaN → NaN, +∞ → +∞, −∞ → NaN.
        return x * x + x;
    }
    if bits & 0x7fff_ffff == 0 {
        return x; // ±0
    }
    if bits & 0x8000_0000 != 0 {
        return f32::NAN;
    }
    let mut exp = (bits >> 23) as i32;
    let mut ix = bits & 0x007f_ffff;
    if exp == 0 {
        // Subnormal: shift the leading one into the implicit-bit position.
        let shift = ix.leading_zeros() - 8;
        ix <<= shift;
        exp = 1 - shift as i32;
    }
    exp -= 127;
    ix = (ix & 0x007f_ffff) | 0x0080_0000;
    if exp & 1 != 0 {
        ix += ix;
    }
    exp >>= 1;
    // q = √ix bit by bit, 25 result bits (one guard bit for the rounding).
    ix += ix;
    let (mut q, mut s) = (0u32, 0u32);
    let mut r = 0x0100_0000u32;
    while r != 0 {
        let t = s + r;
        if t <= ix {
            s = t + r;
            ix -= t;
            q += r;
        }
        ix += ix;
        r >>= 1;
    }
    // Round to nearest (a square root is never exactly halfway).
    if ix != 0 {
        q += q & 1;
    }
    let out = (q >> 1) as i32 + 0x3f00_0000 + (exp << 23);
    f32::from_bits(out as u32)
}

/// √x by the FPU's VSQRT.F32 (feature `vsqrt`, hard-float Arm targets
/// only): 14 cycles on a Cortex-M4F, correctly rounded in round-to-nearest
/// like the integer root it replaces, so bit for bit the same on every
/// finite input (scripts/target.sh compares the hashes; a NaN operand may
/// come out with another payload, which no output of the controller
/// carries).
///
/// The crate's one use of `unsafe`, audited: three register-to-register
/// instructions (VMOV in, VSQRT.F32, VMOV out) that touch no memory and no
/// stack and leave the condition flags alone (VSQRT sets only FPSCR's
/// cumulative exception bits). The reason: the certificate's thirteen
/// integer roots are most of the hand-over sample's cost on the M4F
/// (docs/performance.md, "vsqrt", measured by scripts/target.sh).
#[cfg(all(feature = "vsqrt", target_arch = "arm", target_abi = "eabihf"))]
#[allow(unsafe_code)]
#[inline(always)]
fn sqrt_f32(x: f32) -> f32 {
    let r: u32;
    // SAFETY: register-to-register instructions only. The operands pass in
    // core registers because stable Rust allows an S-register operand only
    // with the `vfp2` (double-precision) feature, which the M4F lacks; s14
    // is declared clobbered. The options state what the code does not do.
    unsafe {
        core::arch::asm!(
            "vmov s14, {x}",
            "vsqrt.f32 s14, s14",
            "vmov {r}, s14",
            x = in(reg) x.to_bits(),
            r = lateout(reg) r,
            out("s14") _,
            options(pure, nomem, nostack, preserves_flags)
        );
    }
    f32::from_bits(r)
}

/// √x of an `f32`: the integer root where no instruction does it.
#[cfg(not(any(
    all(feature = "vsqrt", target_arch = "arm", target_abi = "eabihf"),
    target_feature = "sse2",
    all(target_arch = "aarch64", target_feature = "neon")
)))]
#[inline(always)]
fn sqrt_f32(x: f32) -> f32 {
    sqrt_f32_integer(x)
}

/// √x by libm's `sqrtf` where that is one hardware instruction (x86 and
/// x86-64 with SSE2: SQRTSS; AArch64 with NEON: FSQRT), as `f64` uses
/// libm's `sqrt` everywhere. Correctly rounded like the integer root, so
/// the results are the same bits (scripts/target.sh compares the host's
/// run with the Cortex-M4F's).
#[cfg(all(
    not(all(feature = "vsqrt", target_arch = "arm", target_abi = "eabihf")),
    any(
        target_feature = "sse2",
        all(target_arch = "aarch64", target_feature = "neon")
    )
))]
#[inline(always)]
fn sqrt_f32(x: f32) -> f32 {
    libm::sqrtf(x)
}

impl Real for f32 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
}

impl sealed::Sealed for f32 {
    const ZERO: Self = 0.0;
    #[inline(always)]
    fn from_u32(x: u32) -> Self {
        x as f32
    }
    #[inline(always)]
    fn fabs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn root(self) -> Self {
        sqrt_f32(self)
    }
    #[inline(always)]
    fn inv_factorial(n: usize) -> Self {
        INV_FACTORIAL_F32.get(n).copied().unwrap_or(0.0)
    }
}

impl Real for f64 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
}

impl sealed::Sealed for f64 {
    const ZERO: Self = 0.0;
    #[inline(always)]
    fn from_u32(x: u32) -> Self {
        f64::from(x)
    }
    #[inline(always)]
    fn fabs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn root(self) -> Self {
        libm::sqrt(self)
    }
    #[inline(always)]
    fn inv_factorial(n: usize) -> Self {
        INV_FACTORIAL_F64.get(n).copied().unwrap_or(0.0)
    }
}

/// Whether every entry of `v` is finite, in floating-point arithmetic: the
/// sum of the differences x − x is +0 exactly when all are finite and NaN
/// otherwise (∞ − ∞ and NaN − NaN are NaN). One subtraction and one
/// addition per entry and a single comparison, instead of a bit test and a
/// branch per entry.
#[inline(always)]
#[allow(clippy::eq_op)] // x − x is the point: +0 for finite x, NaN otherwise.
pub(crate) fn all_finite<F: Real>(v: &[F]) -> bool {
    v.iter().fold(F::zero(), |acc, &x| acc + (x - x)) == F::zero()
}

/// Whether `init` plus the sum of the entries of `v` is finite: true when
/// `init` and every entry are finite and the sum does not overflow (a sum
/// beyond the largest finite value counts as not finite). One addition per
/// entry, one subtraction and one comparison: cheaper than [`all_finite`]
/// where a value near the overflow threshold is a fault anyway. A plain
/// loop (an iterator adapter's `fold` is not inlined at opt-level "s").
#[inline(always)]
#[allow(clippy::eq_op)] // s − s is the point: +0 for finite s, NaN otherwise.
pub(crate) fn sum_finite<F: Real>(init: F, v: &[F]) -> bool {
    let mut s = init;
    for x in v {
        s = s + *x;
    }
    s - s == F::zero()
}
