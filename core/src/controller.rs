//! The controller: its changing state beside the fixed [`Config`], phases (exciting → running, refused) and
//! the per-sample entry points that firmware calls.

use crate::real::{all_finite, sum_finite};
use crate::{
    Certificate, Config, ConfigError, ExcitationSource, Gains, Identification, Model, Observer,
    Real, Reconstruction, Reference, Refusal, SafeAction, SampleFault, Settings, Window,
};

/// The controller's phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Phase {
    /// Applying the persistently exciting input and identifying β̂.
    Exciting,
    /// Closed loop: u = β̂⁻¹(−α̂ + v).
    Running,
    /// Closed loop suspended after rejected samples: the safe action is
    /// applied until the window holds `m` consecutive valid outputs again.
    Recovering,
    /// Identification refused: the safe action is applied until
    /// [`Controller::restart_excitation`].
    Refused(Refusal),
}

/// The reconstructed extended state at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate<F, const RHO: usize> {
    /// ξ̂(k) = (ξ̂₁ … ξ̂_ρ): y and its first ρ−1 derivatives.
    pub xi: [F; RHO],
    /// α̂(k) = ξ̂_{ρ+1}(k): the lumped nonlinearity (includes (β − β̂)u).
    pub alpha: F,
}

impl<F: Real, const RHO: usize> Estimate<F, RHO> {
    /// From the extended state x̄̂ = (ξ̂₁ … ξ̂_ρ, α̂) (`N = ρ + 1` entries).
    #[inline(always)]
    fn from_extended<const N: usize>(x: &[F; N]) -> Self {
        let mut xi = [F::zero(); RHO];
        for (a, b) in xi.iter_mut().zip(x.iter()) {
            *a = *b;
        }
        Self {
            xi,
            alpha: x[N - 1],
        }
    }
}

/// What one sample produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<F, const RHO: usize> {
    /// The applied input u(k): always finite and inside the limits.
    pub u: F,
    /// The phase after this sample.
    pub phase: Phase,
    /// ξ̂(k), α̂(k) when the closed loop ran on this sample.
    pub estimate: Option<Estimate<F, RHO>>,
    /// Why this sample was rejected or fell back to the safe action.
    pub fault: Option<SampleFault>,
}

/// Counters of what the controller did with bad input (saturating).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct Diagnostics {
    /// Samples rejected as NaN/±∞ or implausible.
    pub rejected: u32,
    /// Samples reported missed by the caller.
    pub missed: u32,
    /// Non-finite intermediates (each gave the safe output).
    pub anomalies: u32,
    /// Latched when an anomaly occurred; cleared only by
    /// [`Controller::clear_anomaly`] or [`Controller::reset`].
    pub anomaly_latched: bool,
    /// Samples whose u was clipped by the limits or the rate limit.
    pub saturated: u32,
    /// Robust mode: the last window was refused (the certificate says why);
    /// the closed loop started from its β̂ clamped into the prior, and the
    /// closed-loop estimator took over from there.
    pub beta_from_prior: bool,
}

impl Diagnostics {
    /// Counts a non-finite intermediate and latches the flag.
    #[inline(always)]
    fn note_anomaly(&mut self) {
        self.anomalies = self.anomalies.saturating_add(1);
        self.anomaly_latched = true;
    }
}

#[derive(Clone, Copy, Debug)]
enum Stage<F, const N: usize, const M: usize> {
    Exciting {
        ident: Identification<F, N>,
        samples: u32,
        next_u: F,
        /// All l rows are in; the next update certifies.
        complete: bool,
    },
    Running(Reconstruction<F, N, M>),
    /// Robust mode's closed loop: the Kalman filter on the extended chain.
    Observing(Observer<F, N>),
    Refused(Refusal),
}

impl<F: Real, const N: usize, const M: usize> Stage<F, N, M> {
    /// `*stage = Observing(Observer::EMPTY)`, out of line: alone in its
    /// function the constant is stored in place (a memset) at opt-level 3
    /// and "s", where other forms built the value on the stack first and
    /// broke the stack target (docs/decisions.md, "The filter's empty
    /// state").
    #[inline(never)]
    fn enter_observing(stage: &mut Self) {
        *stage = Stage::Observing(Observer::EMPTY);
    }
}

#[derive(Clone, Copy, Debug)]
struct Pending<F> {
    y: Option<F>,
    u: F,
    fault: Option<SampleFault>,
}

/// Everything of a controller that changes from sample to sample: the
/// windows of y and u, the phase with its identification or reconstruction,
/// the excitation generator, the certificate, the last input and the
/// counters. The fixed part is the [`Config`]; [`Controller::reset`]
/// rebuilds only this.
#[derive(Clone, Copy, Debug)]
pub(crate) struct State<F, const N: usize, const M: usize> {
    window: Window<F, M>,
    source: ExcitationSource<F>,
    stage: Stage<F, N, M>,
    certificate: Option<Certificate<F>>,
    pending: Option<Pending<F>>,
    /// Last applied u.
    u_last: F,
    diagnostics: Diagnostics,
    /// Robust mode: the next update starts the filter — from
    /// `observer_start` after the hand-over, or afresh after the filter
    /// turned non-finite. One flag, so that the running phase's dispatch
    /// tests one byte.
    observer_restart: bool,
    /// Robust mode: the start of the filter, certified at the hand-over
    /// and applied by the next update (the two costs fall on two samples).
    observer_start: Option<crate::observer::Start<F>>,
}

impl<F: Real, const N: usize, const M: usize> State<F, N, M> {
    /// The state right after construction for `config` (same seed: same
    /// excitation sequence). O(m); no model is built.
    fn new<const RHO: usize>(config: &Config<F, RHO, N, M>) -> Self {
        let mut source = ExcitationSource::new(config.seed);
        let next_u = source.next_sample(&config.excitation);
        Self {
            window: Window::new(config.limits.u_initial),
            source,
            stage: Stage::Exciting {
                ident: Identification::new(),
                samples: 0,
                next_u,
                complete: false,
            },
            certificate: None,
            pending: None,
            u_last: config.limits.u_initial,
            diagnostics: Diagnostics::default(),
            observer_restart: false,
            observer_start: None,
        }
    }
}

/// The data-driven feedback-linearizing controller: a fixed [`Config`]
/// (the validated settings and the model) and its changing state (windows,
/// phase, identification or reconstruction, counters).
///
/// Const parameters (storage sizes): `RHO` = relative degree ρ, `N` = ρ + 1
/// (the extended state dimension; a compile error if different), `M` =
/// reconstruction window m ≥ ρ + 1. The number of identification columns l
/// is a setting ([`Settings::l`]). The paper's configuration is
/// `Controller<f64, 2, 3, 3>` with l = 8 ([`crate::ControllerR2M3`]).
///
/// Timeline (no rejected samples): the l regression rows need l + ρ + 1
/// outputs, so the last row enters in the update of sample l + ρ; sample
/// l + ρ + 1 still applies the excitation and its update certifies β̂ and
/// folds the law (two samples share the work); the first closed-loop input
/// is u(l + ρ + 2), reconstructed from the inputs actually applied
/// (bumpless).
#[derive(Clone, Copy, Debug)]
pub struct Controller<F, const RHO: usize, const N: usize, const M: usize> {
    config: Config<F, RHO, N, M>,
    state: State<F, N, M>,
}

impl<F: Real, const RHO: usize, const N: usize, const M: usize> Controller<F, RHO, N, M> {
    const SHAPE: () = {
        assert!(M <= 1024, "m is limited to 1024");
    };

    /// Validates `settings` and builds the controller: the model matrices
    /// (depending on T, ρ, m only) are computed here, once.
    ///
    /// Errors: the first invalid group of settings as a [`ConfigError`]
    /// (see [`Config::new`]). Never panics.
    pub fn new(settings: &Settings<F>) -> Result<Self, ConfigError> {
        Config::new(settings).map(Self::from_config)
    }

    /// A controller in its initial state for an already validated `config`.
    pub fn from_config(config: Config<F, RHO, N, M>) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::SHAPE;
        Self {
            state: State::new(&config),
            config,
        }
    }

    /// One control period, the one-call form: takes y(k), returns u(k) and
    /// the status. Equivalent to [`Controller::output`] followed by
    /// [`Controller::update`].
    ///
    /// Contract: bounded time (no data-dependent loop; at most one
    /// square-root-free Givens row of the regression, or, at the hand-over,
    /// the certificate and one O(ρ·m) fold), no allocation, no panic. A
    /// NaN/±∞ or implausible `y` is rejected: the safe action is output and
    /// the window is not polluted. The returned u is always finite and
    /// inside the limits.
    #[inline]
    pub fn step(&mut self, y: F) -> Output<F, RHO> {
        self.output(y);
        self.update()
    }

    /// [`Controller::step`] for a sample the caller knows is missing (e.g.
    /// ADC overrun): handled like a rejected sample.
    #[inline]
    pub fn step_missed(&mut self) -> Output<F, RHO> {
        self.output_missed();
        self.update()
    }

    /// The minimum-latency half of a step: u(k) from y(k). Costs one
    /// subtraction, one multiply-add, the limits and the validity check;
    /// everything else was prepared by the previous [`Controller::update`].
    /// Call [`Controller::update`] after writing u to the actuator (if it is
    /// not called, the next `output` runs it first).
    #[inline]
    pub fn output(&mut self, y: F) -> F {
        if self.state.pending.is_some() {
            self.update();
        }
        let sample = self.classify(y);
        self.output_sample(sample)
    }

    /// The minimum-latency half of [`Controller::step_missed`].
    #[inline]
    pub fn output_missed(&mut self) -> F {
        if self.state.pending.is_some() {
            self.update();
        }
        self.output_sample(Err(SampleFault::Missed))
    }

    /// The u that [`Controller::output`] would apply for `y` now, without
    /// recording anything: the pure y(k)→u(k) path (classification, one
    /// multiply-add, validity check, limits). Meaningful after
    /// [`Controller::update`]; with a sample still pending it returns the
    /// last applied u.
    #[inline]
    pub fn command(&self, y: F) -> F {
        if self.state.pending.is_some() {
            return self.state.u_last;
        }
        let (wanted, _, _) = self.decide(self.classify(y));
        self.limited(wanted).0
    }

    /// A non-finite y is `NonFinite`, a finite one outside the bounds
    /// `Implausible`. The plausible case is tested first, as one chain of
    /// comparisons (a NaN fails the first), and the fault is told apart
    /// only off that path.
    #[inline(always)]
    fn classify(&self, y: F) -> Result<F, SampleFault> {
        let b = &self.config.bounds;
        if y >= b.y_min && y <= b.y_max && y.is_finite() {
            Ok(y)
        } else if !y.is_finite() {
            Err(SampleFault::NonFinite)
        } else {
            Err(SampleFault::Implausible)
        }
    }

    /// The wanted (unlimited) u, the fault, and the y to record.
    #[inline(always)]
    fn decide(&self, sample: Result<F, SampleFault>) -> (F, Option<SampleFault>, Option<F>) {
        let (u, fault, y) = match (&self.state.stage, sample) {
            (Stage::Exciting { next_u, .. }, Ok(y)) => (Some(*next_u), None, Some(y)),
            (Stage::Running(r), Ok(y)) if r.ready => {
                let u = r.law_value(y, self.state.window.y[0]);
                if u.is_finite() {
                    (Some(u), None, Some(y))
                } else {
                    (None, Some(SampleFault::Anomaly), None)
                }
            }
            // The sample after the hand-over: the filter starts in this
            // sample's update; the safe action bridges the one sample.
            (Stage::Observing(_), Ok(y)) if self.state.observer_start.is_some() => {
                (None, None, Some(y))
            }
            (Stage::Observing(o), Ok(y)) => {
                let u = o.law_value(y);
                if u.is_finite() {
                    (Some(u), None, Some(y))
                } else {
                    (None, Some(SampleFault::Anomaly), None)
                }
            }
            // Robust mode: a missing output is a prediction step, and the
            // law runs on the prediction.
            (Stage::Observing(o), Err(f)) => {
                let u = o.law_predicted();
                (u.is_finite().then_some(u), Some(f), None)
            }
            (_, Ok(y)) => (None, None, Some(y)),
            (_, Err(f)) => (None, Some(f), None),
        };
        let wanted = match (u, self.config.safe) {
            (Some(u), _) => u,
            (None, SafeAction::Hold) => self.state.u_last,
            (None, SafeAction::Fixed(v)) => v,
        };
        (wanted, fault, y)
    }

    /// Clamps to the limits and the rate limit around the last applied u;
    /// the flag says whether it clamped (the branch taken, not a second
    /// comparison).
    #[inline(always)]
    fn limited(&self, u: F) -> (F, bool) {
        // `u` and `u_last` are finite here; plain comparisons (not the
        // NaN-aware max/min) keep this path short.
        let lim = &self.config.limits;
        let (a, b) = (
            self.state.u_last - self.config.rate_step,
            self.state.u_last + self.config.rate_step,
        );
        let lo = if a > lim.u_min { a } else { lim.u_min };
        let hi = if b < lim.u_max { b } else { lim.u_max };
        if u < lo {
            (lo, true)
        } else if u > hi {
            (hi, true)
        } else {
            (u, false)
        }
    }

    #[inline(always)]
    fn output_sample(&mut self, sample: Result<F, SampleFault>) -> F {
        let (wanted, fault, y) = self.decide(sample);
        let d = &mut self.state.diagnostics;
        match fault {
            Some(SampleFault::Missed) => d.missed = d.missed.saturating_add(1),
            Some(SampleFault::Anomaly) => {
                d.note_anomaly();
            }
            Some(_) => d.rejected = d.rejected.saturating_add(1),
            None => {}
        }
        let (u, saturated) = self.limited(wanted);
        if saturated {
            self.state.diagnostics.saturated = self.state.diagnostics.saturated.saturating_add(1);
        }
        self.state.u_last = u;
        self.state.pending = Some(Pending { y, u, fault });
        u
    }

    /// The rest of a step, after u(k) has been written: records y(k) and
    /// u(k) in the window, reconstructs ξ̂(k), α̂(k), advances the
    /// identification, and prepares the next sample. Bounded time, no panic.
    /// Without a preceding [`Controller::output`] it only reports the status.
    #[inline(always)]
    pub fn update(&mut self) -> Output<F, RHO> {
        if self.state.pending.is_none() {
            return Output {
                u: self.state.u_last,
                phase: self.phase(),
                estimate: None,
                fault: None,
            };
        }
        // The pending sample is taken by the phase's function, so that the
        // caller's frame holds no copy of it.
        match self.state.stage {
            Stage::Running(_) => self.update_running(),
            Stage::Observing(_) if self.state.observer_restart => self.restart_observer(),
            Stage::Observing(_) => self.update_observing(),
            Stage::Exciting { complete: true, .. } => self.hand_over(),
            _ => self.update_identifying(),
        }
    }

    /// Takes the pending sample (the three callers run only with one).
    #[inline(always)]
    fn take_pending(&mut self) -> Pending<F> {
        self.state.pending.take().unwrap_or(Pending {
            y: None,
            u: self.state.u_last,
            fault: None,
        })
    }

    /// [`Controller::update`] in the running (or recovering) phase: ξ̂, α̂
    /// and the terms of the next sample.
    #[inline(never)]
    fn update_running(&mut self) -> Output<F, RHO> {
        let p = self.take_pending();
        let mut fault = p.fault;
        let mut estimate = None;
        let mut y = p.y;
        // The phase follows from the stage known here (no second dispatch).
        let mut phase = Phase::Recovering;
        if let Stage::Running(r) = &mut self.state.stage {
            if let (Some(yk), true) = (y, r.ready && fault.is_none()) {
                let x = r.estimate(&self.config.model, yk, self.state.window.y[0]);
                if all_finite(&x) {
                    estimate = Some(Estimate::from_extended(&x));
                } else {
                    fault = Some(SampleFault::Anomaly);
                    self.state.diagnostics.note_anomaly();
                    y = None;
                }
            }
            self.state.window.push(y, p.u);
            r.prepare(&self.config.model, &self.state.window);
            if r.ready {
                phase = Phase::Running;
            }
        }
        Output {
            u: p.u,
            phase,
            estimate,
            fault,
        }
    }

    /// [`Controller::update`] in robust mode's closed loop: the filter's
    /// correction (or prediction only, for a missing output), one Riccati
    /// step until the gain has settled, the prediction of the next sample.
    #[inline(never)]
    fn update_observing(&mut self) -> Output<F, RHO> {
        let p = self.take_pending();
        let mut fault = p.fault;
        let mut estimate = None;
        let y = if fault.is_none() { p.y } else { None };
        // The filter carries the past: the window is not kept up to date
        // in this phase (its run of valid samples was cleared when the
        // filter started; a restart of the excitation starts it afresh, a
        // restart of the filter from the current output alone).
        if let Stage::Observing(o) = &mut self.state.stage {
            let om = &self.config.observer;
            let d_next = match self.config.dither {
                Some((amplitude, hold)) => {
                    let a = amplitude * o.dither_scale;
                    if self.state.source.prbs_bit(hold) {
                        a
                    } else {
                        -a
                    }
                }
                None => F::zero(),
            };
            let d = o.dither;
            let z_post = o.update(om, y, p.u, d, d_next);
            let x = Observer::estimate(om, z_post);
            if sum_finite(o.pre + o.w, &x) {
                if y.is_some() {
                    estimate = Some(Estimate::from_extended(&x));
                }
            } else {
                // The filter starts afresh at the next update
                // ([`Self::restart_observer`], out of this frame).
                fault = Some(SampleFault::Anomaly);
                self.state.diagnostics.note_anomaly();
                self.state.observer_restart = true;
            }
        }
        Output {
            u: p.u,
            phase: Phase::Running,
            estimate,
            fault,
        }
    }

    /// [`Controller::update`] on the sample after the hand-over, and after a
    /// non-finite filter state: records the sample and starts the filter
    /// (bounded, O(N²·M)) — from the window and the hand-over's start, or,
    /// after an anomaly, from the current output alone (the running phase
    /// does not keep the window), keeping the noise level: the filter
    /// predicts with the last β_law, and the law restarts from the prior's
    /// safe side, β_max (the start's variance is the prior's width), as
    /// after a refused window. Cold and out of line, so that its frame is
    /// not stacked on the running phase's.
    #[cold]
    #[inline(never)]
    fn restart_observer(&mut self) -> Output<F, RHO> {
        let p = self.take_pending();
        let y = if p.fault.is_none() { p.y } else { None };
        self.state.window.push(y, p.u);
        self.state.observer_restart = false;
        let (q, c) = law_coefficients(&self.config, F::one());
        let first = self.state.observer_start.take();
        if let Stage::Observing(o) = &mut self.state.stage {
            let om = &self.config.observer;
            let start = first.unwrap_or(crate::observer::Start {
                beta: o.beta_law,
                beta_variance: om.beta_max * om.beta_max,
                residual_variance: o.r * o.unit * om.residual_per_sigma2(),
                unit: o.unit,
            });
            o.init(om, &self.config.model, &self.state.window, start, (&q, c));
        }
        // The running phase does not keep the window up to date (it is not
        // pushed there): its run of valid samples ends here, once, so that a
        // later restart starts from the current output alone.
        self.state.window.valid_run = 0;
        Output {
            u: p.u,
            phase: Phase::Running,
            estimate: None,
            fault: p.fault,
        }
    }

    /// [`Controller::update`] while exciting (one regression row, the phase
    /// transitions, the hand-over) or refused. Out of line: its temporaries
    /// stay off the stack of the running phase, and the running phase's
    /// stay off its own.
    #[inline(never)]
    fn update_identifying(&mut self) -> Output<F, RHO> {
        let p = self.take_pending();
        if let Stage::Exciting { ident, samples, .. } = &mut self.state.stage {
            if ident.rows() < self.config.l {
                let inputs = self.state.window.inputs_oldest_first::<N>();
                ident.push(p.y, &inputs, usize::from(self.state.window.inputs) >= N);
            }
            *samples = samples.saturating_add(1);
        }
        self.state.window.push(p.y, p.u);
        self.advance();
        Output {
            u: p.u,
            phase: self.phase(),
            estimate: None,
            fault: p.fault,
        }
    }

    /// [`Controller::update`] when the input actually applied differs from the
    /// one [`Controller::output`] commanded (manual override, an external
    /// limiter, or replaying logged data): the window records `u_applied`,
    /// so reconstruction and identification stay consistent with the plant.
    /// A non-finite `u_applied` is ignored (the commanded u is recorded).
    pub fn update_applied(&mut self, u_applied: F) -> Output<F, RHO> {
        if let Some(p) = self.state.pending.as_mut() {
            if u_applied.is_finite() {
                p.u = u_applied;
                self.state.u_last = u_applied;
            }
        }
        self.update()
    }

    /// Phase transitions of the identification window.
    #[inline(always)]
    fn advance(&mut self) {
        match &mut self.state.stage {
            Stage::Exciting {
                ident,
                samples,
                next_u,
                complete,
            } => {
                // The sample that completes the l rows keeps exciting; the next
                // one certifies and folds ([`Self::hand_over`]), so the two
                // costs fall on two samples.
                if ident.rows() >= self.config.l && !*complete {
                    *complete = true;
                    *next_u = self.state.source.next_sample(&self.config.excitation);
                } else if *samples >= self.config.acceptance.max_excitation_samples {
                    self.state.stage = Stage::Refused(Refusal::ExcitationTimeout);
                } else {
                    *next_u = self.state.source.next_sample(&self.config.excitation);
                }
            }
            Stage::Running(_) | Stage::Observing(_) | Stage::Refused(_) => {}
        }
    }

    /// [`Controller::update`] of the sample after the window completed:
    /// records it, certifies β̂ and switches to running (or refused). Out of
    /// line and cold: it runs once per window, and its stages run one after
    /// the other, so the stack holds one at a time.
    #[cold]
    #[inline(never)]
    fn hand_over(&mut self) -> Output<F, RHO> {
        let p = self.take_pending();
        if let Stage::Exciting { samples, .. } = &mut self.state.stage {
            *samples = samples.saturating_add(1);
        }
        self.state.window.push(p.y, p.u);
        let fault = p.fault;
        if let Some(beta_hat) = self.certify() {
            self.fold(beta_hat);
        }
        Output {
            // The u just recorded (read back, so that no float is held
            // across the stages).
            u: self.state.window.u[0],
            phase: self.phase(),
            estimate: None,
            fault,
        }
    }

    /// The certificate of the completed window; β̂ if accepted, otherwise
    /// the controller is left refused.
    #[inline(always)]
    fn certify(&mut self) -> Option<F> {
        let Stage::Exciting { ident, .. } = &mut self.state.stage else {
            return None;
        };
        let cert = self.state.certificate.insert(Certificate::empty());
        let refusal = ident.certify(self.config.model.inv_gamma0, &self.config.acceptance, cert);
        self.state.diagnostics.beta_from_prior = false;
        match (refusal, self.config.beta_prior) {
            (None, _) => Some(cert.beta_hat),
            // Robust mode never holds an open loop: the conservative prior.
            (Some(_), Some(prior)) => {
                self.state.diagnostics.beta_from_prior = true;
                Some(prior)
            }
            (Some(r), None) => {
                self.state.stage = Stage::Refused(r);
                None
            }
        }
    }

    /// Switches to running with the law folded for `beta_hat` and the terms
    /// of the next sample prepared.
    #[inline(never)]
    fn fold(&mut self, beta_hat: F) {
        if self.config.beta_prior.is_some() {
            Stage::enter_observing(&mut self.state.stage);
            self.state.observer_start = Some(self.robust_start(beta_hat));
            self.state.observer_restart = true;
            return;
        }
        let (q, c) = law_coefficients(&self.config, beta_hat);
        self.state.stage = Stage::Running(Reconstruction::empty());
        if let Stage::Running(r) = &mut self.state.stage {
            r.init(&self.config.model, beta_hat, &q, c);
            r.prepare(&self.config.model, &self.state.window);
        }
    }

    /// Robust mode's start of the filter: an accepted window's β̂ and its
    /// statistical variance; for a refused window, its β̂ clamped into
    /// [β_min, √(β_min·β_max)] with the window's variance (the prior's width
    /// when that is not finite). The residual variance sets the noise gain.
    fn robust_start(&self, beta_hat: F) -> crate::observer::Start<F> {
        let om = &self.config.observer;
        let (b, var, res) = match self.state.certificate {
            Some(c) => (c.beta_hat, c.beta_variance, c.noise_variance),
            None => (beta_hat, F::infinity(), F::infinity()),
        };
        let wide = om.beta_max * om.beta_max;
        if !self.state.diagnostics.beta_from_prior {
            return crate::observer::Start {
                beta: beta_hat,
                beta_variance: if var.is_finite() { var } else { wide },
                residual_variance: res,
                unit: om.unit_for(beta_hat * self.config.excitation.level()),
            };
        }
        // The filter's input gain is clamped into the lower half of the prior
        // in log scale, [β_min, √(β_min·β_max)]; the law's, below, starts
        // from the upper confidence bound clamped into the whole prior.
        // Over-estimating β is the safe side for the law, not for the
        // filter: its extended state absorbs (β − β_f)·u, and with β_f near
        // β_max (where half of the σ = 1e-2 windows of the noise study were
        // clamped, 10·β) the lag of that large term diverged. A window's β̂
        // that noise has shrunk towards 0 (errors in variables) stays
        // usable (docs/robust-mode.md).
        let signed = b * om.sign;
        let m = if signed.is_finite() && signed > om.beta_min {
            if signed < om.beta_center {
                signed
            } else {
                om.beta_center
            }
        } else {
            om.beta_min
        };
        crate::observer::Start {
            beta: m * om.sign,
            beta_variance: if var.is_finite() && var < wide {
                var
            } else {
                wide
            },
            residual_variance: res,
            unit: om.unit_for(om.beta_center * self.config.excitation.level()),
        }
    }

    /// Restarts the identification window (after a refusal, or to
    /// re-identify β̂): the excitation continues the seeded sequence.
    /// Window and limits are kept (in robust mode's closed loop, which does
    /// not keep the window, the window starts empty); the loop opens until
    /// the new window completes.
    pub fn restart_excitation(&mut self) {
        self.state.pending = None;
        if matches!(self.state.stage, Stage::Observing(_)) {
            // Robust mode's running phase does not keep the window.
            self.state.window = Window::new(self.state.u_last);
        }
        self.state.observer_start = None;
        self.state.observer_restart = false;
        let next_u = self.state.source.next_sample(&self.config.excitation);
        self.state.stage = Stage::Exciting {
            ident: Identification::new(),
            samples: 0,
            next_u,
            complete: false,
        };
    }

    /// Back to the state right after construction (same seed), with the
    /// configuration in force — gains and reference installed by
    /// [`Controller::set_gains`] / [`Controller::set_reference`] are kept.
    /// With the same configuration in force, the same inputs then give
    /// bit-identical outputs.
    ///
    /// Cost: the state only, O(m); the model is not rebuilt.
    pub fn reset(&mut self) {
        self.state = State::new(&self.config);
    }

    /// Clears the latched anomaly flag.
    pub fn clear_anomaly(&mut self) {
        self.state.diagnostics.anomaly_latched = false;
    }

    /// Installs new gains between samples, without re-identification or a
    /// reset of the window: the law is re-folded (O(ρ·m)) and takes effect
    /// at the next sample. Errors leave the controller unchanged.
    pub fn set_gains(&mut self, gains: Gains<F, RHO>) -> Result<(), ConfigError> {
        gains.validate()?;
        self.config.gains = gains;
        self.refold();
        Ok(())
    }

    /// Installs a new reference between samples (see [`Controller::set_gains`]).
    pub fn set_reference(&mut self, reference: Reference<F, RHO>) -> Result<(), ConfigError> {
        reference.validate()?;
        self.config.reference = reference;
        self.refold();
        Ok(())
    }

    fn refold(&mut self) {
        if let Stage::Observing(o) = &mut self.state.stage {
            let (q, c) = law_coefficients(&self.config, F::one());
            o.set_law(&self.config.observer, &q, c);
            o.prepare();
        }
        if let Stage::Running(r) = &mut self.state.stage {
            let (q, c) = law_coefficients(&self.config, r.beta_hat);
            r.fold_law(&self.config.model, &q, c);
            r.prepare(&self.config.model, &self.state.window);
        }
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        match &self.state.stage {
            Stage::Exciting { .. } => Phase::Exciting,
            Stage::Running(r) if r.ready => Phase::Running,
            Stage::Running(_) => Phase::Recovering,
            Stage::Observing(_) => Phase::Running,
            Stage::Refused(r) => Phase::Refused(*r),
        }
    }

    /// β̂ once the identification has been accepted.
    pub fn beta_hat(&self) -> Option<F> {
        match &self.state.stage {
            Stage::Running(r) => Some(r.beta_hat),
            Stage::Observing(o) => Some(o.beta_estimate(&self.config.observer)),
            _ => None,
        }
    }

    /// Robust mode: the measurement-noise level σ̂ (units of y) the filter
    /// was set from — the identification window's residual (re-measured
    /// from the innovations at the end of the exploration time), floored by
    /// `y_resolution`/√12 and, with the derived α drift, capped where the
    /// filter would be slower than 2·ω_c.
    pub fn noise_level(&self) -> Option<F> {
        match &self.state.stage {
            Stage::Observing(o) => Some((o.r * o.unit).root()),
            _ => None,
        }
    }

    /// Robust mode: the Kalman gain in force on the unscaled extended state
    /// (ξ̂₁ … ξ̂_ρ, c), and whether it has settled.
    pub fn filter_gain(&self) -> Option<([F; N], bool)> {
        match &self.state.stage {
            Stage::Observing(o) => {
                let mut g = o.gain;
                for (x, s) in g.iter_mut().zip(self.config.observer.inv_t_pow.iter()) {
                    *x = *x * *s;
                }
                Some((g, o.frozen))
            }
            _ => None,
        }
    }

    /// The β the law divides by: β̂ in paper mode; in robust mode the
    /// filter's upper confidence bound clamped into the prior (see
    /// [`Settings::mode`]), which approaches β̂ as its standard error shrinks.
    pub fn beta_law(&self) -> Option<F> {
        match &self.state.stage {
            Stage::Running(r) => Some(r.beta_hat),
            Stage::Observing(o) => Some(o.beta_law),
            _ => None,
        }
    }

    /// Robust mode: the β the filter predicts with, β_f = ζ_f/T^ρ (signed):
    /// it moves towards an accepted β̂ by a fixed fraction per sample; after
    /// a refused window it starts from the window's β̂ clamped into the
    /// lower half of the prior (in log scale). `None` in paper mode and
    /// before the closed loop.
    pub fn beta_filter(&self) -> Option<F> {
        match &self.state.stage {
            Stage::Observing(o) => Some(o.zeta_f * self.config.observer.inv_t_rho()),
            _ => None,
        }
    }

    /// Robust mode: the amplitude of the dither's next draw (the PRBS added
    /// to u; units of u, ≥ 0): the full amplitude
    /// ([`crate::Settings::dither_amplitude`]) while β̂ is not yet accurate,
    /// shrinking with its standard error, and after the exploration time
    /// the tail sized by the noise (its closed-loop effect on y at DC,
    /// |β|·d/|K₀|, half of σ̂). `None` in paper mode, before the closed loop
    /// and without a dither.
    pub fn dither_amplitude(&self) -> Option<F> {
        match (&self.state.stage, self.config.dither) {
            (Stage::Observing(o), Some((amplitude, _))) => Some(amplitude * o.dither_scale),
            _ => None,
        }
    }

    /// The certificate of the last completed identification window.
    pub fn certificate(&self) -> Option<&Certificate<F>> {
        self.state.certificate.as_ref()
    }

    /// Counters of rejected, missed and anomalous samples.
    pub fn diagnostics(&self) -> Diagnostics {
        self.state.diagnostics
    }

    /// The fixed configuration (with the gains and reference in force).
    pub fn config(&self) -> &Config<F, RHO, N, M> {
        &self.config
    }

    /// The model matrices built at construction (internal: see
    /// [`crate::internals`]).
    #[doc(hidden)]
    pub fn model(&self) -> &Model<F, RHO, N, M> {
        &self.config.model
    }

    /// The last applied input.
    pub fn last_input(&self) -> F {
        self.state.u_last
    }
}

/// The law u = β̂⁻¹(−α̂ + K(ξ̂ − ξ_ref) + y_ref^(ρ)) as q·x̄̂ + c.
fn law_coefficients<F: Real, const RHO: usize, const N: usize, const M: usize>(
    config: &Config<F, RHO, N, M>,
    beta_hat: F,
) -> ([F; N], F) {
    let inv = F::one() / beta_hat;
    let mut q = [F::zero(); N];
    let mut c = config.reference.feedforward;
    for ((qi, k), r) in q
        .iter_mut()
        .zip(config.gains.0.iter())
        .zip(config.reference.xi.iter())
    {
        *qi = *k * inv;
        c = c - *k * *r;
    }
    q[N - 1] = -inv;
    (q, c * inv)
}
