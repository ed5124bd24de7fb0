//! # ddfl-sim
//!
//! The sampled-data simulator of `ddfl-core`: continuous plants integrated
//! by RK4 between samples, the loop that drives the controller exactly as
//! firmware would, baselines, scenarios, reports and the CLI.
//!
//! The data's way through a simulation: [`plant`] and [`plants`] →
//! [`integrate`] → [`sampled_loop`] (driving a [`controllers::SampledController`])
//! → [`report`].
#![forbid(unsafe_code)]

pub mod baselines;
pub mod cli;
pub mod controllers;
pub mod integrate;
pub mod metrics;
pub mod noise_study;
pub mod plant;
pub mod plants;
pub mod reliability;
pub mod replay;
pub mod report;
pub mod reproduce;
pub mod rows;
pub mod sampled_loop;
pub mod scenario;
pub mod study;
