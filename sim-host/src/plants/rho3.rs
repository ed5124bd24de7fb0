use super::{truth_from, van_der_pol};
use crate::plant::{Plant, Truth};

/// A ρ = 3 plant with a stable limit cycle in its zero dynamics, n = 5,
/// z = (ξ₁, ξ₂, ξ₃, η₁, η₂):
///
/// ξ̇₁ = ξ₂, ξ̇₂ = ξ₃, ξ̇₃ = −sin ξ₁ + ξ₂ + 0.5ξ₃ + 0.5η₁² + 1.5u,
/// η̇₁ = η₂, η̇₂ = −η₁ + 0.5(1 − η₁²)η₂ + ξ₁, y = ξ₁.
///
/// α = −sin ξ₁ + ξ₂ + 0.5ξ₃ + 0.5η₁², β = 1.5: α depends on η, so ξ is held
/// in an O(T) neighbourhood of 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rho3Plant;

impl Rho3Plant {
    fn alpha(z: &[f64]) -> f64 {
        -z[0].sin() + z[1] + 0.5 * z[2] + 0.5 * z[3] * z[3]
    }
}

impl Plant for Rho3Plant {
    fn name(&self) -> &'static str {
        "rho3"
    }
    fn dim(&self) -> usize {
        5
    }
    fn relative_degree(&self) -> usize {
        3
    }
    fn rhs(&self, z: &[f64], u: f64, dz: &mut [f64]) {
        let (e1, e2) = van_der_pol(0.5, z[3], z[4], z[0]);
        dz[0] = z[1];
        dz[1] = z[2];
        dz[2] = Self::alpha(z) + 1.5 * u;
        dz[3] = e1;
        dz[4] = e2;
    }
    fn output(&self, z: &[f64]) -> f64 {
        z[0]
    }
    fn truth(&self, z: &[f64]) -> Truth {
        truth_from(z, 3, Self::alpha(z), 1.5)
    }
    fn initial_state(&self) -> Vec<f64> {
        vec![0.5, 0.0, 0.0, 2.0, 0.0]
    }
}
