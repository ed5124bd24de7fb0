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
//!    ([`Excitation`]) and identifies β̂ from the Hankel data of y and u
//!    (Proposition 1 of the paper), with a data-quality [`Certificate`];
//! 2. at every sample reconstructs ξ̂ and α̂ from the last `m` outputs and
//!    `m − 1` inputs with the backward-observability estimator
//!    (ERRATA item 4);
//! 3. applies u = β̂⁻¹(−α̂ + K(ξ̂ − ξ_ref) + y_ref^(ρ)) ([`Gains`],
//!    [`Reference`]).
//!
//! Every user-facing parameter is a field of the plain-data [`Settings`];
//! [`Config::new`] validates them once and computes every matrix that
//! depends only on `T`, `ρ` and `m` ([`Model`]). The per-sample entry points
//! ([`Controller::step`], or the split [`Controller::output`] /
//! [`Controller::update`]) run in bounded time, allocate nothing and never
//! panic; every validation happens in [`Controller::new`].
//!
//! ```
//! use ddfl_core::{PaperController, Phase, Settings};
//!
//! // The paper's configuration: ρ = 2, m = 3, l = 8.
//! let mut settings = Settings::new(0.02, &[-20.0, -10.0]);
//! settings.l = Some(8);
//! let mut ctl = PaperController::<f64>::new(&settings).unwrap();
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
//!
//! With the `serde` feature (off by default; `no_std`), [`Settings`] and
//! [`Excitation`] read and write the scenario files' `[controller]` table.
#![cfg_attr(not(test), no_std)]
// The one exception, feature `vsqrt` (the FPU's square root on hard-float
// Arm, real.rs), is audited there; without the feature `unsafe` is
// forbidden.
#![cfg_attr(not(feature = "vsqrt"), forbid(unsafe_code))]
#![cfg_attr(feature = "vsqrt", deny(unsafe_code))]

mod alias;
mod config;
mod controller;
mod error;
mod excitation;
mod identification;
mod law;
mod model;
mod observer;
mod real;
mod reconstruction;
mod settings;
mod shapes;
mod shared;

pub use alias::{
    ControllerR1M2, ControllerR1M4, ControllerR2M16, ControllerR2M3, ControllerR2M6,
    ControllerR3M4, ControllerR3M8, ControllerR4M10, ControllerR4M5, PaperController,
};
pub use config::{Config, MAX_COLUMNS};
pub use controller::{Controller, Diagnostics, Estimate, Output, Phase};
pub use error::{ConfigError, Refusal, SampleFault};
pub use excitation::Excitation;
pub use identification::Certificate;
pub use law::{Gains, Reference};
pub use model::{chain_a_bar, chain_b_bar, Model};
#[doc(hidden)]
pub use real::sqrt_f32_integer;
pub use real::Real;
pub use settings::{GainList, Mode, ReferenceList, Settings, Sign, MAX_RHO};
pub use shapes::{shape_supported, ShapeTable, SHAPES};
pub use shared::Shared;

pub(crate) use excitation::ExcitationSource;
pub(crate) use identification::{Acceptance, Identification};
pub(crate) use law::{Limits, SafeAction};
pub(crate) use observer::{Observer, ObserverModel};
pub(crate) use reconstruction::{Reconstruction, Window};
