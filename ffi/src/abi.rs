//! The `extern "C"` functions and `repr(C)` types of `include/ddfl.h`.

use core::mem::{align_of, size_of};
use ddfl_core::{
    shape_supported, ConfigError, Controller, Excitation, Gains, Mode, Output, Phase, Real,
    Reference, Refusal, SampleFault, Settings, Sign,
};

/// The ABI of `include/ddfl.h` (its `DDFL_ABI_VERSION`): a struct's
/// layout, a function's signature or meaning, or an error code changes only
/// with a new number.
pub const DDFL_ABI_VERSION: u32 = 2;

/// [`DDFL_ABI_VERSION`], for a C program to check against the header it
/// was compiled with.
#[no_mangle]
pub extern "C" fn ddfl_abi_version() -> u32 {
    DDFL_ABI_VERSION
}

/// Success.
pub const DDFL_OK: i32 = 0;
/// A pointer argument was NULL.
pub const DDFL_E_NULL: i32 = -1;
/// The storage is not aligned to 8 bytes.
pub const DDFL_E_ALIGN: i32 = -2;
/// The storage was not initialized by `ddfl_*_init`.
pub const DDFL_E_UNINIT: i32 = -3;
/// An enumeration field of the configuration (safe_mode, excitation_kind,
/// beta_sign) has an unknown value.
pub const DDFL_E_FIELD: i32 = -4;

/// A phase, refusal or fault that this ABI does not name (the core's status
/// enums are `#[non_exhaustive]`).
pub const DDFL_UNKNOWN: i32 = 99;

/// The error code of a configuration error (−10 … −23).
pub fn config_error_code(e: ConfigError) -> i32 {
    -10 - match e {
        ConfigError::SamplePeriod => 0,
        ConfigError::Gains => 1,
        ConfigError::Poles => 2,
        ConfigError::Reference => 3,
        ConfigError::ActuatorLimits => 4,
        ConfigError::OutputBounds => 5,
        ConfigError::Excitation => 6,
        ConfigError::SafeOutput => 7,
        ConfigError::BetaMin => 8,
        ConfigError::Acceptance => 9,
        ConfigError::Columns => 10,
        ConfigError::Model => 11,
        ConfigError::Prior => 12,
        ConfigError::Robust => 13,
        // A variant newer than this ABI: the generic field error's range.
        _ => 14,
    }
}

/// `ddfl_config_f32` / `ddfl_config_f64`: the C view of
/// [`ddfl_core::Settings`], field by field ([`to_settings`] and
/// [`from_settings`] are the one mapping; the defaults are the core's). Fill
/// it with `ddfl_*_config_default`, then set the fields.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DdflConfig<F> {
    /// T in seconds.
    pub sample_period: F,
    /// K (the first ρ entries are used).
    pub gains: [F; 3],
    /// y_ref, its first ρ−1 derivatives, then y_ref^(ρ) at index ρ.
    pub reference: [F; 4],
    /// Actuator limits (±INFINITY for none).
    pub u_min: F,
    /// Actuator limits.
    pub u_max: F,
    /// Rate limit (units/s); ≤ 0 for none.
    pub rate_limit: F,
    /// The input before the first sample.
    pub u_initial: F,
    /// Plausibility bounds on y (±INFINITY for none).
    pub y_min: F,
    /// Plausibility bounds on y.
    pub y_max: F,
    /// The fixed safe output (safe_mode = 1).
    pub safe_u: F,
    /// 0: hold the last u; 1: apply safe_u.
    pub safe_mode: i32,
    /// 0: Gaussian; 1: PRBS.
    pub excitation_kind: i32,
    /// Excitation offset.
    pub excitation_mean: F,
    /// σ (Gaussian) or amplitude (PRBS).
    pub excitation_amplitude: F,
    /// Clip half-width of the Gaussian.
    pub excitation_bound: F,
    /// Samples per PRBS bit.
    pub prbs_hold: u32,
    /// Excitation seed.
    pub seed: u64,
    /// Minimum |β̂|.
    pub beta_min: F,
    /// −1, 0 (unknown) or +1.
    pub beta_sign: i32,
    /// Maximum accepted error bound of β̂.
    pub max_error_bound: F,
    /// Excitation timeout in samples.
    pub max_excitation_samples: u32,
    /// Identification columns l (0: the core's default 2·(2ρ+2)).
    pub l: u32,
    /// Resolution of y for the certificate (0: the scalar's rounding only).
    pub y_resolution: F,
    /// Rank tolerance of the certificate (≤ 0: the core's default).
    pub rank_tolerance: F,
    /// 0: the paper's method; 1: robust (noise-aware acceptance with the
    /// conservative prior; needs beta_sign and beta_max).
    pub mode: i32,
    /// The prior's upper bound on |β| (≤ 0: none).
    pub beta_max: F,
    /// Robust mode: intensity of α's random walk in the Kalman filter
    /// (NaN: derived, the default).
    pub alpha_drift: F,
    /// Robust mode: memory of the closed-loop β estimator (s; NaN:
    /// derived, the default).
    pub forgetting_time: F,
    /// Robust mode: relative standard error of β̂ the dither aims at.
    pub beta_accuracy: F,
    /// Robust mode: seconds of full dither after the hand-over (NaN:
    /// derived, the default).
    pub exploration_time: F,
    /// Robust mode: dither amplitude (0: off; NaN: the excitation's level,
    /// the default).
    pub dither_amplitude: F,
    /// Robust mode: samples per dither bit.
    pub dither_hold: u32,
}

/// `ddfl_status_f32` / `ddfl_status_f64`: the latest sample's result.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DdflStatus<F> {
    /// The applied u.
    pub u: F,
    /// 0 exciting, 1 running, 2 recovering, 3 refused.
    pub phase: i32,
    /// 0 none, 1 rank deficient, 2 ill-conditioned, 3 not finite, 4 |β̂| too
    /// small, 5 wrong sign, 6 excitation timeout, 7 sign uncertain, 8 above
    /// beta_max.
    pub refusal: i32,
    /// Fault of the latest sample: 0 none, 1 non-finite, 2 implausible,
    /// 3 missed, 4 anomaly.
    pub fault: i32,
    /// 1 if xi_hat and alpha_hat are valid.
    pub has_estimate: i32,
    /// ξ̂ (first ρ entries).
    pub xi_hat: [F; 3],
    /// α̂.
    pub alpha_hat: F,
    /// β̂ (NaN until identified).
    pub beta_hat: F,
    /// Counters.
    pub rejected: u32,
    /// Counters.
    pub missed: u32,
    /// Counters.
    pub anomalies: u32,
    /// Counters.
    pub saturated: u32,
    /// 1 if an anomaly has been latched.
    pub anomaly_latched: i32,
    /// Robust mode: 1 if the last window was refused (the loop then
    /// started from the window's β̂ clamped into the prior).
    pub beta_from_prior: i32,
    /// The β the law divides by (robust mode: the accepted upper confidence
    /// bound; NaN until running).
    pub beta_law: F,
    /// Robust mode: the measurement-noise level σ̂ the filter runs on (NaN
    /// otherwise).
    pub noise_level: F,
}

const MAGIC: u32 = 0xDDF1_C0DE;

/// What lives in the caller's storage.
#[repr(C)]
pub struct Slot<F, const RHO: usize, const N: usize, const M: usize> {
    magic: u32,
    last: Option<Output<F, RHO>>,
    ctl: Controller<F, RHO, N, M>,
}

/// A C value that means "not set" when it is `<= 0` (NaN is passed on, so
/// that the core's validation refuses it).
fn positive_or_none<F: Real>(x: F) -> Option<F> {
    if x.is_nan() || x > F::zero() {
        Some(x)
    } else {
        None
    }
}

/// The C form of `s` (unset options as the C config's "none" values).
pub fn from_settings<F: Real>(s: &Settings<F>) -> DdflConfig<F> {
    let mut gains = [F::zero(); 3];
    for (g, k) in gains.iter_mut().zip(s.gains.iter()) {
        *g = *k;
    }
    let mut reference = [F::zero(); 4];
    for (r, v) in reference.iter_mut().zip(s.reference.iter()) {
        *r = *v;
    }
    let (kind, mean, amplitude, bound, hold) = match s.excitation {
        Excitation::Gaussian {
            mean,
            std_dev,
            bound,
        } => (0, mean, std_dev, bound, 1),
        Excitation::Prbs {
            mean,
            amplitude,
            hold,
        } => (1, mean, amplitude, F::zero(), u32::from(hold)),
    };
    DdflConfig {
        sample_period: s.sample_period,
        gains,
        reference,
        u_min: s.u_min,
        u_max: s.u_max,
        rate_limit: s.rate_limit.unwrap_or(F::zero()),
        u_initial: s.u_initial.unwrap_or(F::zero()),
        y_min: s.y_min,
        y_max: s.y_max,
        safe_u: s.safe_u.unwrap_or(F::zero()),
        safe_mode: i32::from(s.safe_u.is_some()),
        excitation_kind: kind,
        excitation_mean: mean,
        excitation_amplitude: amplitude,
        excitation_bound: bound,
        prbs_hold: hold,
        seed: s.seed,
        beta_min: s.beta_min,
        beta_sign: match s.beta_sign {
            None => 0,
            Some(Sign::Positive) => 1,
            Some(Sign::Negative) => -1,
        },
        max_error_bound: s.max_error_bound,
        max_excitation_samples: s.max_excitation_samples,
        l: s.l.map_or(0, u32::from),
        y_resolution: s.y_resolution,
        rank_tolerance: s.rank_tolerance.unwrap_or(F::zero()),
        mode: match s.mode {
            Mode::Robust => 1,
            _ => 0,
        },
        beta_max: s.beta_max.unwrap_or(F::zero()),
        alpha_drift: s.alpha_drift.unwrap_or(F::nan()),
        forgetting_time: s.forgetting_time.unwrap_or(F::nan()),
        beta_accuracy: s.beta_accuracy,
        exploration_time: s.exploration_time.unwrap_or(F::nan()),
        dither_amplitude: s.dither_amplitude.unwrap_or(F::nan()),
        dither_hold: u32::from(s.dither_hold),
    }
}

/// The core's defaults (`Settings::new`) in C form, gains and reference zero.
pub fn default_config<F: Real>(t: F) -> DdflConfig<F> {
    from_settings(&Settings::new(t, &[]))
}

/// The settings of a C configuration for relative degree `RHO` (the first
/// ρ gains and ρ + 1 reference values). Errors: [`DDFL_E_FIELD`] for an
/// enumeration out of range or an l or PRBS hold too large; everything
/// else is validated by the core.
pub fn to_settings<F: Real, const RHO: usize>(c: &DdflConfig<F>) -> Result<Settings<F>, i32> {
    let mut s = Settings::new(c.sample_period, &c.gains[..RHO]);
    s.reference = c.reference[..=RHO].iter().copied().collect();
    s.l = match c.l {
        0 => None,
        l => Some(u16::try_from(l).map_err(|_| DDFL_E_FIELD)?),
    };
    s.u_min = c.u_min;
    s.u_max = c.u_max;
    s.rate_limit = positive_or_none(c.rate_limit);
    s.u_initial = Some(c.u_initial);
    s.y_min = c.y_min;
    s.y_max = c.y_max;
    s.safe_u = match c.safe_mode {
        0 => None,
        1 => Some(c.safe_u),
        _ => return Err(DDFL_E_FIELD),
    };
    s.excitation = match c.excitation_kind {
        0 => Excitation::Gaussian {
            mean: c.excitation_mean,
            std_dev: c.excitation_amplitude,
            bound: c.excitation_bound,
        },
        1 => Excitation::Prbs {
            mean: c.excitation_mean,
            amplitude: c.excitation_amplitude,
            hold: u16::try_from(c.prbs_hold).map_err(|_| DDFL_E_FIELD)?,
        },
        _ => return Err(DDFL_E_FIELD),
    };
    s.seed = c.seed;
    s.beta_sign = match c.beta_sign {
        0 => None,
        1 => Some(Sign::Positive),
        -1 => Some(Sign::Negative),
        _ => return Err(DDFL_E_FIELD),
    };
    s.beta_min = c.beta_min;
    s.y_resolution = c.y_resolution;
    s.max_error_bound = c.max_error_bound;
    s.rank_tolerance = positive_or_none(c.rank_tolerance);
    s.mode = match c.mode {
        0 => Mode::Paper,
        1 => Mode::Robust,
        _ => return Err(DDFL_E_FIELD),
    };
    s.beta_max = positive_or_none(c.beta_max);
    s.max_excitation_samples = c.max_excitation_samples;
    // NaN: derived by the core (None).
    let derived = |x: F| (!x.is_nan()).then_some(x);
    s.alpha_drift = derived(c.alpha_drift);
    s.forgetting_time = derived(c.forgetting_time);
    s.beta_accuracy = c.beta_accuracy;
    s.exploration_time = derived(c.exploration_time);
    s.dither_amplitude = derived(c.dither_amplitude);
    s.dither_hold = u16::try_from(c.dither_hold).map_err(|_| DDFL_E_FIELD)?;
    Ok(s)
}

fn status<F: Real, const RHO: usize, const N: usize, const M: usize>(
    s: &Slot<F, RHO, N, M>,
) -> DdflStatus<F> {
    let c = &s.ctl;
    let d = c.diagnostics();
    let (phase, refusal) = match c.phase() {
        Phase::Exciting => (0, 0),
        Phase::Running => (1, 0),
        Phase::Recovering => (2, 0),
        Phase::Refused(r) => (
            3,
            match r {
                Refusal::RankDeficient { .. } => 1,
                Refusal::IllConditioned => 2,
                Refusal::NotFinite => 3,
                Refusal::BetaTooSmall => 4,
                Refusal::SignMismatch => 5,
                Refusal::ExcitationTimeout => 6,
                Refusal::SignUncertain => 7,
                Refusal::OutsidePrior => 8,
                _ => DDFL_UNKNOWN,
            },
        ),
        _ => (DDFL_UNKNOWN, 0),
    };
    let mut st = DdflStatus {
        u: c.last_input(),
        phase,
        refusal,
        fault: 0,
        has_estimate: 0,
        xi_hat: [F::zero(); 3],
        alpha_hat: F::zero(),
        beta_hat: c.beta_hat().unwrap_or(F::nan()),
        rejected: d.rejected,
        missed: d.missed,
        anomalies: d.anomalies,
        saturated: d.saturated,
        anomaly_latched: i32::from(d.anomaly_latched),
        beta_from_prior: i32::from(d.beta_from_prior),
        beta_law: c.beta_law().unwrap_or(F::nan()),
        noise_level: c.noise_level().unwrap_or(F::nan()),
    };
    if let Some(o) = s.last {
        st.fault = match o.fault {
            None => 0,
            Some(SampleFault::NonFinite) => 1,
            Some(SampleFault::Implausible) => 2,
            Some(SampleFault::Missed) => 3,
            Some(SampleFault::Anomaly) => 4,
            Some(_) => DDFL_UNKNOWN,
        };
        if let Some(e) = o.estimate {
            st.has_estimate = 1;
            st.xi_hat[..RHO].copy_from_slice(&e.xi);
            st.alpha_hat = e.alpha;
        }
    }
    st
}

/// The initialized slot behind `p`, or the error code.
///
/// # Safety
/// `p` is NULL or points to at least `size_of::<Slot>()` bytes owned by the
/// caller for the duration of the borrow, not accessed concurrently.
unsafe fn slot<'a, F: Real, const RHO: usize, const N: usize, const M: usize>(
    p: *mut u8,
) -> Result<&'a mut Slot<F, RHO, N, M>, i32> {
    if p.is_null() {
        return Err(DDFL_E_NULL);
    }
    if !(p as usize).is_multiple_of(align_of::<Slot<F, RHO, N, M>>()) {
        return Err(DDFL_E_ALIGN);
    }
    // Note(unsafe): `p` is non-null, aligned and (caller contract) points to
    // the storage; reading the first 4 bytes as a u32 is valid for any bits.
    let magic = unsafe { core::ptr::read(p as *const u32) };
    if magic != MAGIC {
        return Err(DDFL_E_UNINIT);
    }
    // Note(unsafe): the magic word is only written by `init` together with a
    // valid `Slot`, so the storage holds one; the caller guarantees exclusive
    // access for the call.
    Ok(unsafe { &mut *(p as *mut Slot<F, RHO, N, M>) })
}

/// Runs `op` on the initialized slot behind `p`; the error code otherwise.
///
/// # Safety
/// As [`slot`].
unsafe fn with_slot<F: Real, const RHO: usize, const N: usize, const M: usize>(
    p: *mut u8,
    op: impl FnOnce(&mut Slot<F, RHO, N, M>) -> i32,
) -> i32 {
    // Note(unsafe): forwarded caller contract.
    match unsafe { slot::<F, RHO, N, M>(p) } {
        Ok(s) => op(s),
        Err(e) => e,
    }
}

/// One sample through `sample` (step or step_missed): records the output
/// for the status and writes u.
///
/// # Safety
/// As [`slot`]; `u` is NULL or writable.
unsafe fn sample<F: Real, const RHO: usize, const N: usize, const M: usize>(
    p: *mut u8,
    u: *mut F,
    sample: impl FnOnce(&mut Controller<F, RHO, N, M>) -> Output<F, RHO>,
) -> i32 {
    if u.is_null() {
        return DDFL_E_NULL;
    }
    // Note(unsafe): forwarded caller contract.
    unsafe {
        with_slot::<F, RHO, N, M>(p, |s| {
            let o = sample(&mut s.ctl);
            s.last = Some(o);
            // Note(unsafe): `u` is non-null and writable (contract).
            *u = o.u;
            DDFL_OK
        })
    }
}

/// # Safety
/// As [`slot`]; `cfg` is NULL or points to a valid `DdflConfig<F>`.
unsafe fn init<F: Real, const RHO: usize, const N: usize, const M: usize>(
    p: *mut u8,
    cfg: *const DdflConfig<F>,
) -> i32 {
    if p.is_null() || cfg.is_null() {
        return DDFL_E_NULL;
    }
    if !(p as usize).is_multiple_of(align_of::<Slot<F, RHO, N, M>>()) {
        return DDFL_E_ALIGN;
    }
    // Note(unsafe): non-null, and the caller passes a valid config struct.
    let c = unsafe { &*cfg };
    let settings = match to_settings::<F, RHO>(c) {
        Ok(s) => s,
        Err(e) => return e,
    };
    match Controller::<F, RHO, N, M>::new(&settings) {
        Ok(ctl) => {
            let s = Slot {
                magic: MAGIC,
                last: None,
                ctl,
            };
            // Note(unsafe): `p` is aligned and points to storage of at least
            // size_of::<Slot>() bytes (the header's size constant, checked at
            // compile time below); `write` does not read the old contents.
            unsafe { core::ptr::write(p as *mut Slot<F, RHO, N, M>, s) };
            DDFL_OK
        }
        Err(e) => config_error_code(e),
    }
}

macro_rules! variant {
    ($f:ty, $rho:literal, $n:literal, $m:literal, $size:ident = $sz:literal,
     $size_fn:ident, $init:ident, $step:ident, $missed:ident, $status:ident, $reset:ident,
     $gains:ident, $reference:ident, $restart:ident) => {
        /// Storage size in bytes (the header's constant; 8-byte alignment).
        pub const $size: usize = $sz;
        const _: () = assert!(
            shape_supported($rho, $m),
            "a C variant outside the shape table"
        );
        const _: () = assert!(
            size_of::<Slot<$f, $rho, $n, $m>>() <= $size
                && align_of::<Slot<$f, $rho, $n, $m>>() <= 8,
            "the header's storage size is too small"
        );

        /// Storage size in bytes actually used (≤ the header's constant).
        #[no_mangle]
        pub extern "C" fn $size_fn() -> usize {
            size_of::<Slot<$f, $rho, $n, $m>>()
        }

        /// Builds a controller in `storage` from `cfg`.
        ///
        /// # Safety
        /// `storage` points to a `ddfl_*` storage struct (or is NULL), `cfg`
        /// to a config struct (or is NULL); not accessed concurrently.
        #[no_mangle]
        pub unsafe extern "C" fn $init(storage: *mut u8, cfg: *const DdflConfig<$f>) -> i32 {
            // Note(unsafe): forwarded caller contract.
            unsafe { init::<$f, $rho, $n, $m>(storage, cfg) }
        }

        /// One sample: y(k) in, u(k) out (written to `*u`).
        ///
        /// # Safety
        /// As init; `u` is NULL or writable.
        #[no_mangle]
        pub unsafe extern "C" fn $step(storage: *mut u8, y: $f, u: *mut $f) -> i32 {
            // Note(unsafe): forwarded caller contract.
            unsafe { sample::<$f, $rho, $n, $m>(storage, u, |c| c.step(y)) }
        }

        /// One sample the caller knows is missing.
        ///
        /// # Safety
        /// As step.
        #[no_mangle]
        pub unsafe extern "C" fn $missed(storage: *mut u8, u: *mut $f) -> i32 {
            // Note(unsafe): forwarded caller contract.
            unsafe { sample::<$f, $rho, $n, $m>(storage, u, |c| c.step_missed()) }
        }

        /// The status of the latest sample.
        ///
        /// # Safety
        /// As init; `out` is NULL or writable.
        #[no_mangle]
        pub unsafe extern "C" fn $status(storage: *mut u8, out: *mut DdflStatus<$f>) -> i32 {
            if out.is_null() {
                return DDFL_E_NULL;
            }
            // Note(unsafe): forwarded caller contract.
            unsafe {
                with_slot::<$f, $rho, $n, $m>(storage, |s| {
                    // Note(unsafe): `out` is non-null and writable (contract).
                    *out = status(s);
                    DDFL_OK
                })
            }
        }

        /// Back to the state after init (bit-identical replays).
        ///
        /// # Safety
        /// As init.
        #[no_mangle]
        pub unsafe extern "C" fn $reset(storage: *mut u8) -> i32 {
            // Note(unsafe): forwarded caller contract.
            unsafe {
                with_slot::<$f, $rho, $n, $m>(storage, |s| {
                    s.ctl.reset();
                    s.last = None;
                    DDFL_OK
                })
            }
        }

        /// Installs ρ new gains between samples.
        ///
        /// # Safety
        /// As init; `gains` is NULL or points to ρ values.
        #[no_mangle]
        pub unsafe extern "C" fn $gains(storage: *mut u8, gains: *const $f) -> i32 {
            if gains.is_null() {
                return DDFL_E_NULL;
            }
            // Note(unsafe): non-null, and the caller passes ρ values.
            let k: [$f; $rho] = unsafe { core::ptr::read_unaligned(gains as *const [$f; $rho]) };
            // Note(unsafe): forwarded caller contract.
            unsafe {
                with_slot::<$f, $rho, $n, $m>(storage, |s| {
                    s.ctl
                        .set_gains(Gains(k))
                        .map_or_else(config_error_code, |_| DDFL_OK)
                })
            }
        }

        /// Installs a new reference (ρ + 1 values: y_ref, derivatives up to
        /// ρ−1, then y_ref^(ρ)) between samples.
        ///
        /// # Safety
        /// As init; `reference` is NULL or points to ρ + 1 values.
        #[no_mangle]
        pub unsafe extern "C" fn $reference(storage: *mut u8, reference: *const $f) -> i32 {
            if reference.is_null() {
                return DDFL_E_NULL;
            }
            // Note(unsafe): non-null, and the caller passes ρ + 1 values.
            let r: [$f; $n] = unsafe { core::ptr::read_unaligned(reference as *const [$f; $n]) };
            let mut xi = [<$f>::default(); $rho];
            xi.copy_from_slice(&r[..$rho]);
            let reference = Reference {
                xi,
                feedforward: r[$rho],
            };
            // Note(unsafe): forwarded caller contract.
            unsafe {
                with_slot::<$f, $rho, $n, $m>(storage, |s| {
                    s.ctl
                        .set_reference(reference)
                        .map_or_else(config_error_code, |_| DDFL_OK)
                })
            }
        }

        /// Restarts the identification window.
        ///
        /// # Safety
        /// As init.
        #[no_mangle]
        pub unsafe extern "C" fn $restart(storage: *mut u8) -> i32 {
            // Note(unsafe): forwarded caller contract.
            unsafe {
                with_slot::<$f, $rho, $n, $m>(storage, |s| {
                    s.ctl.restart_excitation();
                    DDFL_OK
                })
            }
        }
    };
}

variant!(
    f32,
    1,
    2,
    2,
    DDFL_F32_R1_SIZE = 640,
    ddfl_f32_r1_size,
    ddfl_f32_r1_init,
    ddfl_f32_r1_step,
    ddfl_f32_r1_step_missed,
    ddfl_f32_r1_status,
    ddfl_f32_r1_reset,
    ddfl_f32_r1_set_gains,
    ddfl_f32_r1_set_reference,
    ddfl_f32_r1_restart_excitation
);
variant!(
    f32,
    2,
    3,
    3,
    DDFL_F32_R2_SIZE = 808,
    ddfl_f32_r2_size,
    ddfl_f32_r2_init,
    ddfl_f32_r2_step,
    ddfl_f32_r2_step_missed,
    ddfl_f32_r2_status,
    ddfl_f32_r2_reset,
    ddfl_f32_r2_set_gains,
    ddfl_f32_r2_set_reference,
    ddfl_f32_r2_restart_excitation
);
variant!(
    f32,
    3,
    4,
    4,
    DDFL_F32_R3_SIZE = 1072,
    ddfl_f32_r3_size,
    ddfl_f32_r3_init,
    ddfl_f32_r3_step,
    ddfl_f32_r3_step_missed,
    ddfl_f32_r3_status,
    ddfl_f32_r3_reset,
    ddfl_f32_r3_set_gains,
    ddfl_f32_r3_set_reference,
    ddfl_f32_r3_restart_excitation
);
variant!(
    f64,
    1,
    2,
    2,
    DDFL_F64_R1_SIZE = 1200,
    ddfl_f64_r1_size,
    ddfl_f64_r1_init,
    ddfl_f64_r1_step,
    ddfl_f64_r1_step_missed,
    ddfl_f64_r1_status,
    ddfl_f64_r1_reset,
    ddfl_f64_r1_set_gains,
    ddfl_f64_r1_set_reference,
    ddfl_f64_r1_restart_excitation
);
variant!(
    f64,
    2,
    3,
    3,
    DDFL_F64_R2_SIZE = 1552,
    ddfl_f64_r2_size,
    ddfl_f64_r2_init,
    ddfl_f64_r2_step,
    ddfl_f64_r2_step_missed,
    ddfl_f64_r2_status,
    ddfl_f64_r2_reset,
    ddfl_f64_r2_set_gains,
    ddfl_f64_r2_set_reference,
    ddfl_f64_r2_restart_excitation
);
variant!(
    f64,
    3,
    4,
    4,
    DDFL_F64_R3_SIZE = 2080,
    ddfl_f64_r3_size,
    ddfl_f64_r3_init,
    ddfl_f64_r3_step,
    ddfl_f64_r3_step_missed,
    ddfl_f64_r3_status,
    ddfl_f64_r3_reset,
    ddfl_f64_r3_set_gains,
    ddfl_f64_r3_set_reference,
    ddfl_f64_r3_restart_excitation
);

variant!(
    f32,
    3,
    4,
    12,
    DDFL_F32_R3_M12_SIZE = 1288,
    ddfl_f32_r3_m12_size,
    ddfl_f32_r3_m12_init,
    ddfl_f32_r3_m12_step,
    ddfl_f32_r3_m12_step_missed,
    ddfl_f32_r3_m12_status,
    ddfl_f32_r3_m12_reset,
    ddfl_f32_r3_m12_set_gains,
    ddfl_f32_r3_m12_set_reference,
    ddfl_f32_r3_m12_restart_excitation
);
variant!(
    f64,
    3,
    4,
    12,
    DDFL_F64_R3_M12_SIZE = 2504,
    ddfl_f64_r3_m12_size,
    ddfl_f64_r3_m12_init,
    ddfl_f64_r3_m12_step,
    ddfl_f64_r3_m12_step_missed,
    ddfl_f64_r3_m12_status,
    ddfl_f64_r3_m12_reset,
    ddfl_f64_r3_m12_set_gains,
    ddfl_f64_r3_m12_set_reference,
    ddfl_f64_r3_m12_restart_excitation
);
/// Fills `*cfg` with the defaults for sample period `t` (gains zero).
///
/// # Safety
/// `cfg` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn ddfl_f32_config_default(cfg: *mut DdflConfig<f32>, t: f32) -> i32 {
    if cfg.is_null() {
        return DDFL_E_NULL;
    }
    // Note(unsafe): non-null and writable (contract).
    unsafe { core::ptr::write(cfg, default_config(t)) };
    DDFL_OK
}

/// Fills `*cfg` with the defaults for sample period `t` (gains zero).
///
/// # Safety
/// `cfg` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn ddfl_f64_config_default(cfg: *mut DdflConfig<f64>, t: f64) -> i32 {
    if cfg.is_null() {
        return DDFL_E_NULL;
    }
    // Note(unsafe): non-null and writable (contract).
    unsafe { core::ptr::write(cfg, default_config(t)) };
    DDFL_OK
}

/// Sizes and field offsets of the C structs, in the order of
/// `ddfl_abi_layout`'s index (see `include/ddfl.h`).
pub const LAYOUT: [usize; 24] = [
    size_of::<DdflConfig<f32>>(),
    core::mem::offset_of!(DdflConfig<f32>, seed),
    core::mem::offset_of!(DdflConfig<f32>, max_excitation_samples),
    core::mem::offset_of!(DdflConfig<f32>, l),
    core::mem::offset_of!(DdflConfig<f32>, rank_tolerance),
    core::mem::offset_of!(DdflConfig<f32>, beta_max),
    core::mem::offset_of!(DdflConfig<f32>, dither_hold),
    size_of::<DdflConfig<f64>>(),
    core::mem::offset_of!(DdflConfig<f64>, seed),
    core::mem::offset_of!(DdflConfig<f64>, max_excitation_samples),
    core::mem::offset_of!(DdflConfig<f64>, l),
    core::mem::offset_of!(DdflConfig<f64>, rank_tolerance),
    core::mem::offset_of!(DdflConfig<f64>, beta_max),
    core::mem::offset_of!(DdflConfig<f64>, dither_hold),
    size_of::<DdflStatus<f32>>(),
    core::mem::offset_of!(DdflStatus<f32>, beta_hat),
    core::mem::offset_of!(DdflStatus<f32>, anomaly_latched),
    core::mem::offset_of!(DdflStatus<f32>, beta_from_prior),
    core::mem::offset_of!(DdflStatus<f32>, noise_level),
    size_of::<DdflStatus<f64>>(),
    core::mem::offset_of!(DdflStatus<f64>, beta_hat),
    core::mem::offset_of!(DdflStatus<f64>, anomaly_latched),
    core::mem::offset_of!(DdflStatus<f64>, beta_from_prior),
    core::mem::offset_of!(DdflStatus<f64>, noise_level),
];

/// Entry `index` of [`LAYOUT`] (0 past the end): lets a C program check
/// that the header's structs have the Rust layout.
#[no_mangle]
pub extern "C" fn ddfl_abi_layout(index: u32) -> usize {
    LAYOUT.get(index as usize).copied().unwrap_or(0)
}
