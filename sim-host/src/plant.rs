//! The plant interface: continuous-time dynamics ż = f(z, u), y = h(z),
//! plus the ground truth (ξ, η, α, β) used only for reporting and by the
//! oracle baseline. The controller under test never sees it.

/// Largest ρ and n − ρ a plant may have (sizes of [`Truth`]).
pub const MAX_PART: usize = 4;

/// The normal-form quantities at one state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Truth {
    /// ξ = (y, ẏ, …, y^(ρ−1)); entries ≥ ρ are 0.
    pub xi: [f64; MAX_PART],
    /// The internal state η; entries ≥ n − ρ are 0.
    pub eta: [f64; MAX_PART],
    /// α(ξ, η) = L_f^ρ h.
    pub alpha: f64,
    /// β(ξ, η) = L_g L_f^{ρ−1} h.
    pub beta: f64,
}

/// An equation of the plant that turned non-finite during a run.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantFailure {
    /// What failed, where and when (names the field).
    pub message: String,
    /// The largest |entry| of the state (and input) it failed at: beyond the
    /// run's divergence bound the loop had already diverged (an x³ overflowing
    /// during a finite escape), within it the equation itself is at fault
    /// (ln of a negative, a division by zero).
    pub state_abs_max: f64,
}

impl PlantFailure {
    /// Whether this failure is the plant's own fault in a run whose
    /// divergence bound is `bound` (see [`PlantFailure::state_abs_max`]).
    pub fn is_error(&self, bound: f64) -> bool {
        self.state_abs_max <= bound
    }
}

/// A continuous-time SISO plant. `rhs` and `truth` write into their
/// arguments and must not allocate: they are called four times per RK4
/// substep.
pub trait Plant: Send + Sync {
    /// A short name (used in scenario files and reports).
    fn name(&self) -> &'static str;
    /// State dimension n.
    fn dim(&self) -> usize;
    /// Relative degree ρ.
    fn relative_degree(&self) -> usize;
    /// ż = f(z, u), written into `dz` (`dz.len() == z.len() == dim()`).
    fn rhs(&self, z: &[f64], u: f64, dz: &mut [f64]);
    /// y = h(z).
    fn output(&self, z: &[f64]) -> f64;
    /// ξ, η, α and β at state z.
    fn truth(&self, z: &[f64]) -> Truth;
    /// The default initial state.
    fn initial_state(&self) -> Vec<f64>;
    /// The number of internal states n − ρ (the η of [`Truth`]); plants with
    /// auxiliary states (e.g. the time of an expression plant) override it.
    fn internal_dim(&self) -> usize {
        self.dim() - self.relative_degree()
    }
    /// What went wrong in the plant's own equations during a run (e.g. an
    /// expression that turned non-finite from finite inputs), if anything.
    fn failure(&self) -> Option<PlantFailure> {
        None
    }
    /// Whether [`Plant::truth`] knows α and β (the oracle needs them).
    fn has_truth(&self) -> bool {
        true
    }
}
