//! Names for the paper's and the common controller shapes (as nalgebra's
//! `alias.rs` names its matrix sizes). `ControllerR{ρ}M{m}<F>` is
//! `Controller<F, ρ, ρ + 1, m>`.

use crate::Controller;

/// ρ = 1, m = 2 (the smallest window).
pub type ControllerR1M2<F> = Controller<F, 1, 2, 2>;
/// ρ = 1, m = 4.
pub type ControllerR1M4<F> = Controller<F, 1, 2, 4>;
/// ρ = 2, m = 3: the paper's shape (use it with l = 8 for the paper's
/// window).
pub type ControllerR2M3<F> = Controller<F, 2, 3, 3>;
/// ρ = 2, m = 6 (m = 2ρ + 2).
pub type ControllerR2M6<F> = Controller<F, 2, 3, 6>;
/// ρ = 2, m = 16.
pub type ControllerR2M16<F> = Controller<F, 2, 3, 16>;
/// ρ = 3, m = 4.
pub type ControllerR3M4<F> = Controller<F, 3, 4, 4>;
/// ρ = 3, m = 8 (m = 2ρ + 2).
pub type ControllerR3M8<F> = Controller<F, 3, 4, 8>;
/// ρ = 4, m = 5.
pub type ControllerR4M5<F> = Controller<F, 4, 5, 5>;
/// ρ = 4, m = 10 (m = 2ρ + 2).
pub type ControllerR4M10<F> = Controller<F, 4, 5, 10>;
