use super::truth_from;
use crate::plant::{Plant, Truth};

/// A minimum-phase variant of the paper's plant (the paper's Discussion),
/// ρ = 2, n = 4, z = (ξ₁, ξ₂, η₁, η₂), with asymptotically stable zero
/// dynamics:
///
/// η̇₁ = η₂, η̇₂ = −η₁ − η₂ + ξ₁,
/// ξ̇₁ = ξ₂, ξ̇₂ = −sin ξ₁ + 2ξ₂ + η₁² + 2u, y = ξ₁.
///
/// α = −sin ξ₁ + 2ξ₂ + η₁² depends on η, but η → 0, so ξ → 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MinimumPhase;

impl MinimumPhase {
    fn alpha(z: &[f64]) -> f64 {
        -z[0].sin() + 2.0 * z[1] + z[2] * z[2]
    }
}

impl Plant for MinimumPhase {
    fn name(&self) -> &'static str {
        "minimum-phase"
    }
    fn dim(&self) -> usize {
        4
    }
    fn relative_degree(&self) -> usize {
        2
    }
    fn rhs(&self, z: &[f64], u: f64, dz: &mut [f64]) {
        dz[0] = z[1];
        dz[1] = Self::alpha(z) + 2.0 * u;
        dz[2] = z[3];
        dz[3] = -z[2] - z[3] + z[0];
    }
    fn output(&self, z: &[f64]) -> f64 {
        z[0]
    }
    fn truth(&self, z: &[f64]) -> Truth {
        truth_from(z, 2, Self::alpha(z), 2.0)
    }
    fn initial_state(&self) -> Vec<f64> {
        vec![1.0, 0.0, 2.5, 0.0]
    }
}
