//! The plants, one per file, each with its equations in its doc comment.
//! All are written directly in normal-form coordinates z = (ξ, η); an
//! [`ExprPlant`] is typed into a scenario file.

mod expr;
mod minimum_phase;
mod paper;
mod rho1;
mod rho3;

pub use expr::{ExprPlant, ExprSpec, Expression, FUNCTIONS};
pub use minimum_phase::MinimumPhase;
pub use paper::{BetaPerturbation, PaperPlant};
pub use rho1::Rho1Plant;
pub use rho3::Rho3Plant;

use crate::plant::Truth;

/// The Van der Pol zero dynamics of the paper driven by ξ₁:
/// η̇₁ = η₂, η̇₂ = −η₁ + μ(1 − η₁²)η₂ + ξ₁. Its limit cycle has amplitude ≈ 2.
pub(crate) fn van_der_pol(mu: f64, eta1: f64, eta2: f64, xi1: f64) -> (f64, f64) {
    (eta2, -eta1 + mu * (1.0 - eta1 * eta1) * eta2 + xi1)
}

pub(crate) fn truth_from(z: &[f64], rho: usize, alpha: f64, beta: f64) -> Truth {
    let mut t = Truth {
        alpha,
        beta,
        ..Truth::default()
    };
    t.xi[..rho].copy_from_slice(&z[..rho]);
    let n_eta = z.len() - rho;
    t.eta[..n_eta].copy_from_slice(&z[rho..]);
    t
}
