#![doc = include_str!("../README.md")]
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
    ControllerR3M4, ControllerR3M8, ControllerR4M10, ControllerR4M5,
};
pub use config::{Config, MAX_COLUMNS};
pub use controller::{Controller, Diagnostics, Estimate, Output, Phase};
pub use error::{ConfigError, Refusal, SampleFault};
pub use excitation::Excitation;
pub use identification::Certificate;
pub use law::{Gains, Reference};
pub use real::Real;
pub use settings::{GainList, Mode, ReferenceList, Settings, Sign, MAX_RHO};
pub use shapes::{shape_supported, ShapeTable, SHAPES};
pub use shared::Shared;

/// The model matrices and numerical helpers behind the controller, for the
/// workspace's simulator, C ABI, benches and tests. Not part of the public
/// API: it may change in any release.
#[doc(hidden)]
pub mod internals {
    pub use crate::model::{chain_a_bar, chain_b_bar, Model};
    pub use crate::real::{root, sqrt_f32_integer};
}

pub(crate) use excitation::ExcitationSource;
pub(crate) use identification::{Acceptance, Identification};
pub(crate) use law::{Limits, SafeAction};
pub(crate) use model::Model;
pub(crate) use observer::{Observer, ObserverModel};
pub(crate) use reconstruction::{Reconstruction, Window};
