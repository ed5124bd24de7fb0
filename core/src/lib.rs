//! # ddfl-core
//!
//! A `no_std`, allocation-free implementation of *data-driven feedback
//! linearization* for SISO plants in normal form whose zero dynamics may have
//! periodic orbits (the paper in `shared/paper/paper.tex`, read with its
//! errata).
//!
//! The plant ξ̇ᵢ = ξᵢ₊₁ (i < ρ), ξ̇_ρ = α(ξ, η) + β u, y = ξ₁ is sampled every
//! `T` seconds behind a zero-order hold. α and β are unknown. The
//! [`Controller`]
//!
//! 1. drives the plant with a persistently exciting input for a short window
//!    ([`excitation`]) and identifies β̂ from the Hankel data of y and u
//!    ([`identification`], Proposition 1 of the paper);
//! 2. at every sample reconstructs ξ̂ and α̂ from the last `m` outputs and
//!    `m − 1` inputs with the backward-observability estimator
//!    ([`reconstruction`], ERRATA item 4);
//! 3. applies u = β̂⁻¹(−α̂ + K(ξ̂ − ξ_ref) + y_ref^(ρ)) ([`law`]).
//!
//! Every matrix that depends only on `T`, `ρ` and `m` is computed once, at
//! construction ([`model`]). The per-sample entry points
//! ([`Controller::step`], or the split [`Controller::output`] /
//! [`Controller::update`]) run in bounded time, allocate nothing and never
//! panic; every validation happens in [`Controller::new`].
//!
//! ```
//! use ddfl_core::{Config, Controller, Phase};
//!
//! // The paper's configuration: ρ = 2 (N = ρ + 1 = 3), m = 3, l = 8.
//! let config = Config::<f64, 2>::new(0.02, [-20.0, -10.0]);
//! let mut ctl = Controller::<f64, 2, 3, 3, 8>::new(config).unwrap();
//!
//! // A discrete double integrator with β = 2, α = 0.5, as a stand-in plant.
//! let (mut x1, mut x2) = (0.3_f64, 0.0_f64);
//! let mut u = 0.0;
//! for _ in 0..400 {
//!     let out = ctl.step(x1);
//!     u = out.u;
//!     let a = 0.5 + 2.0 * u;
//!     x1 += 0.02 * x2 + 0.0002 * a;
//!     x2 += 0.02 * a;
//! }
//! assert_eq!(ctl.phase(), Phase::Running);
//! assert!((ctl.beta_hat().unwrap() - 2.0).abs() < 1e-9);
//! assert!(x1.abs() < 1e-3 && u.is_finite());
//! ```
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]

pub mod controller;
pub mod error;
pub mod excitation;
pub mod identification;
pub mod law;
pub mod model;
pub mod real;
pub mod reconstruction;
pub mod shared;

pub use controller::*;
pub use error::*;
pub use excitation::*;
pub use identification::*;
pub use law::*;
pub use model::*;
pub use real::*;
pub use reconstruction::*;
pub use shared::*;
