use super::{truth_from, van_der_pol};
use crate::plant::{Plant, Truth};

/// The perturbation Δβ(ξ, η) of the input gain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BetaPerturbation {
    /// Δβ = 0.
    None,
    /// Δβ = 0.3·sin ξ₁.
    #[serde(rename = "0.3sin")]
    Sin,
}

/// The paper's example (§Simulations), ρ = 2, n = 4, z = (ξ₁, ξ₂, η₁, η₂):
///
/// η̇₁ = η₂, η̇₂ = −η₁ + 0.5(1 − η₁²)η₂ + ξ₁,
/// ξ̇₁ = ξ₂, ξ̇₂ = −sin ξ₁ + 2ξ₂ + δ·η₁² + (2 + Δβ(ξ, η))·u, y = ξ₁,
///
/// so α = −sin ξ₁ + 2ξ₂ + δη₁², β = 2 + Δβ. Case 1: δ = 1, Δβ = 0.3 sin ξ₁
/// (α depends on η: ξ reaches an O(T) neighbourhood of 0); case 2: δ = 0,
/// Δβ = 0 (ξ → 0). The zero dynamics is a Van der Pol oscillator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperPlant {
    /// Coupling δ of η into α.
    pub delta: f64,
    /// Δβ.
    pub perturbation: BetaPerturbation,
}

impl PaperPlant {
    /// Case 1 of the paper.
    pub fn case1() -> Self {
        Self {
            delta: 1.0,
            perturbation: BetaPerturbation::Sin,
        }
    }
    /// Case 2 of the paper.
    pub fn case2() -> Self {
        Self {
            delta: 0.0,
            perturbation: BetaPerturbation::None,
        }
    }
    fn alpha_beta(&self, z: &[f64]) -> (f64, f64) {
        let alpha = -z[0].sin() + 2.0 * z[1] + self.delta * z[2] * z[2];
        let dbeta = match self.perturbation {
            BetaPerturbation::None => 0.0,
            BetaPerturbation::Sin => 0.3 * z[0].sin(),
        };
        (alpha, 2.0 + dbeta)
    }
}

impl Plant for PaperPlant {
    fn name(&self) -> &'static str {
        "paper"
    }
    fn dim(&self) -> usize {
        4
    }
    fn relative_degree(&self) -> usize {
        2
    }
    fn rhs(&self, z: &[f64], u: f64, dz: &mut [f64]) {
        let (alpha, beta) = self.alpha_beta(z);
        let (e1, e2) = van_der_pol(0.5, z[2], z[3], z[0]);
        dz[0] = z[1];
        dz[1] = alpha + beta * u;
        dz[2] = e1;
        dz[3] = e2;
    }
    fn output(&self, z: &[f64]) -> f64 {
        z[0]
    }
    fn truth(&self, z: &[f64]) -> Truth {
        let (alpha, beta) = self.alpha_beta(z);
        truth_from(z, 2, alpha, beta)
    }
    fn initial_state(&self) -> Vec<f64> {
        vec![1.0, 0.0, 2.5, 0.0]
    }
}
