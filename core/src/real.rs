//! The scalar type the controller computes in.

/// A floating-point scalar: `f32` or `f64`.
///
/// Construction-time quantities are computed in `f64` and converted once with
/// [`Real::from_f64`]; the per-sample path uses only `+ − ×`, comparisons and
/// (during excitation) division, and `ln` and `sqrt` in the tails of the
/// Gaussian excitation; `sqrt` and division in the certificate, once per window.
pub trait Real:
    num_traits::Float + Default + core::fmt::Debug + core::fmt::Display + Send + Sync + 'static
{
    /// Rounds an `f64` to this type (nearest).
    fn from_f64(x: f64) -> Self;
    /// Widens to `f64` (exact).
    fn to_f64(self) -> f64;
    /// Converts an integer (exact below 2^24 in f32), without going through
    /// `f64` (software arithmetic on a single-precision FPU).
    fn from_u32(x: u32) -> Self;
    /// |x| by clearing the sign bit (`core`'s inline `abs`; num-traits'
    /// `abs` goes through a libm call in `no_std` builds).
    fn fabs(self) -> Self;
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
    #[inline(always)]
    fn from_u32(x: u32) -> Self {
        x as f32
    }
    #[inline(always)]
    fn fabs(self) -> Self {
        f32::abs(self)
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
    #[inline(always)]
    fn from_u32(x: u32) -> Self {
        f64::from(x)
    }
    #[inline(always)]
    fn fabs(self) -> Self {
        f64::abs(self)
    }
}
