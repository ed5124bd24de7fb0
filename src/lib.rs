//! The `ddfl` facade: re-exports the controller core and the simulator, for
//! the workspace's integration tests, benches and the reproduction binary.
#![forbid(unsafe_code)]
pub use ddfl_core as core_ctl;
pub use ddfl_sim as sim;

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
