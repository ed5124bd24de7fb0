use super::{truth_from, van_der_pol};
use crate::plant::{Plant, Truth};

/// A ρ = 1 plant with Van der Pol zero dynamics, n = 3, z = (ξ₁, η₁, η₂):
///
/// ξ̇₁ = sin ξ₁ + 0.5η₁ + 1.0u,
/// η̇₁ = η₂, η̇₂ = −η₁ + 0.5(1 − η₁²)η₂ + ξ₁, y = ξ₁.
///
/// α = sin ξ₁ + 0.5η₁ (unstable open loop, coupled to η), β = 1.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rho1Plant;

impl Rho1Plant {
    fn alpha(z: &[f64]) -> f64 {
        z[0].sin() + 0.5 * z[1]
    }
}

impl Plant for Rho1Plant {
    fn name(&self) -> &'static str {
        "rho1"
    }
    fn dim(&self) -> usize {
        3
    }
    fn relative_degree(&self) -> usize {
        1
    }
    fn rhs(&self, z: &[f64], u: f64, dz: &mut [f64]) {
        let (e1, e2) = van_der_pol(0.5, z[1], z[2], z[0]);
        dz[0] = Self::alpha(z) + u;
        dz[1] = e1;
        dz[2] = e2;
    }
    fn output(&self, z: &[f64]) -> f64 {
        z[0]
    }
    fn truth(&self, z: &[f64]) -> Truth {
        truth_from(z, 1, Self::alpha(z), 1.0)
    }
    fn initial_state(&self) -> Vec<f64> {
        vec![1.0, 2.0, 0.0]
    }
}
