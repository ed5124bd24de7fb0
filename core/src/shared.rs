//! Interrupt-safe sharing of one controller between a control interrupt
//! (which steps it) and a main loop (which reads its status and installs
//! new gains or references), built on `critical-section`.
//!
//! The library enables no `critical-section` implementation: the firmware
//! provides one (e.g. `cortex-m`'s `critical-section-single-core`), host
//! tests use its `std` feature.

use crate::{ConfigError, Controller, Diagnostics, Gains, Output, Phase, Real, Reference};
use core::cell::RefCell;
use critical_section::Mutex;

/// A controller behind a critical-section mutex, e.g. in a `static`.
///
/// Every method takes the critical section for its whole duration, so a
/// gain or reference change is installed atomically between two samples:
/// a step sees either the old or the new law, never a mix. [`Shared::step`]
/// takes it twice, once for each half of the step: [`Controller::output`]
/// (y(k) → u(k), a few dozen operations) and [`Controller::update`] (the
/// state's update); an interrupt of higher priority can run between the two
/// and finds a consistent controller with the sample pending.
pub struct Shared<F, const RHO: usize, const N: usize, const M: usize> {
    inner: Mutex<RefCell<Option<Controller<F, RHO, N, M>>>>,
    last: Mutex<RefCell<Option<Output<F, RHO>>>>,
}

impl<F: Real, const RHO: usize, const N: usize, const M: usize> Default for Shared<F, RHO, N, M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<F: Real, const RHO: usize, const N: usize, const M: usize> Shared<F, RHO, N, M> {
    /// An empty slot (usable in a `static`).
    pub const fn new() -> Self {
        Self {
            inner: Mutex::new(RefCell::new(None)),
            last: Mutex::new(RefCell::new(None)),
        }
    }

    /// Installs `controller` (replacing any previous one).
    pub fn install(&self, controller: Controller<F, RHO, N, M>) {
        critical_section::with(|cs| {
            self.inner.borrow(cs).replace(Some(controller));
            self.last.borrow(cs).replace(None);
        });
    }

    /// Steps the controller with y(k) (from the control interrupt) and
    /// records the output for [`Shared::latest`]. `None` if no controller is
    /// installed. Never panics (the `RefCell` is only borrowed inside a
    /// critical section, which cannot be re-entered).
    pub fn step(&self, y: F) -> Option<Output<F, RHO>> {
        self.with(|c| c.output(y))?;
        critical_section::with(|cs| {
            let mut slot = self.inner.borrow(cs).try_borrow_mut().ok()?;
            let out = slot.as_mut()?.update();
            if let Ok(mut last) = self.last.borrow(cs).try_borrow_mut() {
                *last = Some(out);
            }
            Some(out)
        })
    }

    /// The output of the latest step.
    pub fn latest(&self) -> Option<Output<F, RHO>> {
        critical_section::with(|cs| self.last.borrow(cs).try_borrow().ok().and_then(|o| *o))
    }

    /// Runs `f` on the controller inside one critical section.
    pub fn with<R>(&self, f: impl FnOnce(&mut Controller<F, RHO, N, M>) -> R) -> Option<R> {
        critical_section::with(|cs| {
            let mut slot = self.inner.borrow(cs).try_borrow_mut().ok()?;
            slot.as_mut().map(f)
        })
    }

    /// Installs new gains atomically between samples.
    pub fn set_gains(&self, gains: Gains<F, RHO>) -> Option<Result<(), ConfigError>> {
        self.with(|c| c.set_gains(gains))
    }

    /// Installs a new reference atomically between samples.
    pub fn set_reference(&self, reference: Reference<F, RHO>) -> Option<Result<(), ConfigError>> {
        self.with(|c| c.set_reference(reference))
    }

    /// The phase and diagnostics, read together.
    pub fn status(&self) -> Option<(Phase, Diagnostics)> {
        self.with(|c| (c.phase(), c.diagnostics()))
    }
}
