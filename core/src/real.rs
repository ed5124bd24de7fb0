//! The scalar type the controller computes in.

/// A floating-point scalar: `f32` or `f64`.
///
/// Construction-time quantities are computed in `f64` and converted once with
/// [`Real::from_f64`]; the per-sample path uses only `+ − ×`, comparisons and
/// (during excitation) `hypot`, `sqrt`, `ln` and `cos`.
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
}
