// The deterministic probe run by the target harness (`harness/`, on the
// emulated Cortex-M4F) and by the host (`examples/target_probe.rs`): the
// f32 controllers of [`SHAPES`] on two streams of y ([`STREAMS`]): the exact
// discrete chain of their ρ (β = 2, α = 0.5, computed in f32 on both) and
// the recorded outputs of the paper's case 1, with a NaN burst, missed
// samples and out-of-range samples injected. Every sample's u bits, phase
// and fault go into an FNV-1a hash: equal hashes on host and target mean
// bit-identical behaviour. `timed` wraps each step (the target measures it;
// the host passes it through). This file is `include!`d by both; it uses
// only `core`.

/// Per-phase cost of the steps, in the unit `timed` returns.
#[derive(Clone, Copy, Default)]
pub struct PhaseCost {
    pub calls: u32,
    pub max: u32,
    pub median: u32,
}

/// The probe's length in samples.
pub const PROBE_SAMPLES: usize = 600;

/// What the probe produced.
#[derive(Clone, Copy, Default)]
pub struct ProbeResult {
    /// excitation, handover, running, fault.
    pub phases: [PhaseCost; 4],
    /// Every call, whatever its phase.
    pub all: PhaseCost,
    pub hash: u64,
    pub samples: u32,
}

/// excitation; the sample that certifies (hand-over); closed loop; and
/// every other sample (faults, recovering, refused).
pub const PHASE_NAMES: [&str; 4] = ["excitation", "handover", "running", "fault"];

fn fnv(hash: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *hash ^= u64::from(*b);
        *hash = hash.wrapping_mul(0x0000_0100_0000_01B3);
    }
}

/// The shapes probed, by name (`f32_r2_m3` = f32, ρ = 2, m = 3; the
/// instantiation is [`run_shape`]'s), each in f32 (the M4F's scalar) and f64
/// (the M7's double-precision FPU); l = 8 for the paper's shape, else the
/// default 2·(2ρ + 2). Indices 0–5 are f32, 6–11 the same in f64; 12 and 13
/// are the paper's shape in robust mode (sign declared, prior [0.2, 20],
/// l left to robust mode), f32 and f64; 14 and 15 robust mode at ρ = 3
/// with its default hand-over window m = 12 (the C ABI's `*_r3_m12`
/// variants), f32 and f64; 16 and 17 robust mode at ρ = 4 with its default
/// m = 15 (Rust only: the C ABI stops at ρ = 3), f32 and f64.
pub const SHAPES: [&str; 18] = [
    "f32_r1_m2",
    "f32_r1_m4",
    "f32_r2_m3",
    "f32_r2_m6",
    "f32_r3_m4",
    "f32_r3_m8",
    "f64_r1_m2",
    "f64_r1_m4",
    "f64_r2_m3",
    "f64_r2_m6",
    "f64_r3_m4",
    "f64_r3_m8",
    "f32_r2_m3_robust",
    "f64_r2_m3_robust",
    "f32_r3_m12_robust",
    "f64_r3_m12_robust",
    "f32_r4_m15_robust",
    "f64_r4_m15_robust",
];

/// The paper's case 1 closed loop recorded on the host (the f64 paper
/// controller; `examples/record_case1.rs`): y(k) as little-endian f32.
pub const CASE1_Y: &[u8] = include_bytes!("../data/case1_y.f32");

/// Where the probe's outputs y(k) come from.
#[derive(Clone, Copy)]
pub enum Stream {
    /// The exact discrete chain of the shape's ρ, in closed loop with the
    /// controller under test.
    Chain,
    /// The recorded case-1 outputs [`CASE1_Y`] (open loop: the controller's
    /// u does not act on them).
    Recorded,
}

/// The streams, with their names.
pub const STREAMS: [(&str, Stream); 2] = [("chain", Stream::Chain), ("case1", Stream::Recorded)];

/// Runs the probe of shape `index` in [`SHAPES`] on `stream`; `timed(f)`
/// runs `f` and returns its cost.
pub fn run_shape(
    index: usize,
    stream: Stream,
    timed: impl FnMut(&mut dyn FnMut()) -> u32,
) -> ProbeResult {
    match index {
        0 => run_probe::<f32, 1, 2, 2>(None, false, stream, timed),
        1 => run_probe::<f32, 1, 2, 4>(None, false, stream, timed),
        2 => run_probe::<f32, 2, 3, 3>(Some(8), false, stream, timed),
        3 => run_probe::<f32, 2, 3, 6>(None, false, stream, timed),
        4 => run_probe::<f32, 3, 4, 4>(None, false, stream, timed),
        5 => run_probe::<f32, 3, 4, 8>(None, false, stream, timed),
        6 => run_probe::<f64, 1, 2, 2>(None, false, stream, timed),
        7 => run_probe::<f64, 1, 2, 4>(None, false, stream, timed),
        8 => run_probe::<f64, 2, 3, 3>(Some(8), false, stream, timed),
        9 => run_probe::<f64, 2, 3, 6>(None, false, stream, timed),
        10 => run_probe::<f64, 3, 4, 4>(None, false, stream, timed),
        11 => run_probe::<f64, 3, 4, 8>(None, false, stream, timed),
        12 => run_probe::<f32, 2, 3, 3>(None, true, stream, timed),
        13 => run_probe::<f64, 2, 3, 3>(None, true, stream, timed),
        14 => run_probe::<f32, 3, 4, 12>(None, true, stream, timed),
        15 => run_probe::<f64, 3, 4, 12>(None, true, stream, timed),
        16 => run_probe::<f32, 4, 5, 15>(None, true, stream, timed),
        _ => run_probe::<f64, 4, 5, 15>(None, true, stream, timed),
    }
}

/// One measured call: `step` (or `step_missed`) out of line, as a C
/// caller or an interrupt handler calls it. The measured code is then this
/// function's, whatever the probe loop around it compiles to (inlined into
/// the loop, the step's code and the count depended on the loop's register
/// allocation, by up to ten instructions from one build to the next).
#[inline(never)]
fn step_once<F: ddfl_core::Real, const RHO: usize, const N: usize, const M: usize>(
    ctl: &mut ddfl_core::Controller<F, RHO, N, M>,
    y: F,
    missed: bool,
) -> ddfl_core::Output<F, RHO> {
    if missed {
        ctl.step_missed()
    } else {
        ctl.step(y)
    }
}

/// Runs the probe for one shape (`robust`: robust mode with the declared
/// sign, the prior [0.2, 20], and an exploration and a forgetting time of
/// 4 s); `timed(f)` runs `f` and returns its cost.
pub fn run_probe<F: ddfl_core::Real, const RHO: usize, const N: usize, const M: usize>(
    l: Option<u16>,
    robust: bool,
    stream: Stream,
    mut timed: impl FnMut(&mut dyn FnMut()) -> u32,
) -> ProbeResult {
    use ddfl_core::internals::{chain_a_bar, chain_b_bar};
    use ddfl_core::{Controller, Gains, Mode, Phase, SampleFault, Settings, Sign};
    let t = 0.02f64;
    // Closed-loop poles at −2, −3, …
    let mut poles = [0.0f64; RHO];
    for (i, p) in poles.iter_mut().enumerate() {
        *p = -2.0 - i as f64;
    }
    let Ok(k) = Gains::<f64, RHO>::from_real_poles(poles) else {
        return ProbeResult::default();
    };
    let c = F::from_f64;
    let mut s = Settings::new(c(t), &k.0.map(c));
    s.l = l;
    s.y_min = c(-10.0);
    s.y_max = c(10.0);
    if robust {
        s.mode = Mode::Robust;
        s.beta_sign = Some(Sign::Positive);
        s.beta_min = c(0.2);
        s.beta_max = Some(c(20.0));
        // The exploration time (by default 70/ω_c: 29 s here) ends at 4 s,
        // so that two thirds of the running samples lie after it, in the
        // steady state a firmware spends its hours in; so does the IV's
        // memory (by default 270/ω_c: 110 s), whose warm-up (σₑ²'s mean
        // over the samples seen, a division per sample) ends with it.
        s.exploration_time = Some(c(4.0));
        s.forgetting_time = Some(c(4.0));
    }
    let Ok(mut ctl) = Controller::<F, RHO, N, M>::new(&s) else {
        return ProbeResult::default();
    };
    // The exact discrete chain x(k+1) = Ā x(k) + B̄ β u(k) in f32, β = 2,
    // α = 0.5, ξ(0) = (0.3, 0, …).
    let mut a = [[F::zero(); N]; N];
    let mut b = [F::zero(); N];
    for i in 0..N {
        for j in 0..N {
            a[i][j] = c(chain_a_bar(t, i, j));
        }
        b[i] = c(chain_b_bar(t, RHO, i));
    }
    let mut x = [F::zero(); N];
    x[0] = c(0.3);
    x[N - 1] = c(0.5);
    let mut r = ProbeResult {
        hash: 0xCBF2_9CE4_8422_2325,
        ..ProbeResult::default()
    };
    let mut was_exciting = true;
    let mut prev_handover = false;
    let mut costs = [[0u32; PROBE_SAMPLES]; 4];
    for k in 0..PROBE_SAMPLES as u32 {
        let clean = match stream {
            Stream::Chain => x[0],
            Stream::Recorded => {
                let i = 4 * (k as usize % (CASE1_Y.len() / 4));
                let v = f32::from_le_bytes([CASE1_Y[i], CASE1_Y[i + 1], CASE1_Y[i + 2], CASE1_Y[i + 3]]);
                F::from_f64(f64::from(v))
            }
        };
        let y = match k {
            200..=204 => F::nan(),
            300 | 301 | 450 => c(1e6), // outside the plausibility bounds
            _ => clean,
        };
        let missed = k % 97 == 96;
        let mut out = None;
        let cost = timed(&mut || out = Some(step_once(&mut ctl, core::hint::black_box(y), missed)));
        let Some(out) = out else { break };
        // The sample that ends the excitation certifies (accepted or not);
        // in robust mode the next one starts the filter (the hand-over's
        // second half).
        let phase = match out.phase {
            Phase::Exciting => 0,
            _ if was_exciting || (robust && prev_handover) => 1,
            Phase::Running if out.fault.is_none() => 2,
            _ => 3,
        };
        prev_handover = was_exciting && phase == 1;
        was_exciting = out.phase == Phase::Exciting;
        let p = &mut r.phases[phase];
        costs[phase][p.calls as usize] = cost;
        p.calls += 1;
        p.max = p.max.max(cost);
        let fault = match out.fault {
            None => 0u8,
            Some(SampleFault::NonFinite) => 1,
            Some(SampleFault::Implausible) => 2,
            Some(SampleFault::Missed) => 3,
            Some(SampleFault::Anomaly) => 4,
            Some(_) => 5,
        };
        fnv(&mut r.hash, &out.u.to_f64().to_bits().to_le_bytes());
        fnv(&mut r.hash, &[phase as u8, fault]);
        let mut next = [F::zero(); N];
        for i in 0..N {
            let mut v = b[i] * c(2.0) * out.u;
            for j in 0..N {
                v = v + a[i][j] * x[j];
            }
            next[i] = v;
        }
        x = next;
        r.samples += 1;
    }
    let mut every = [0u32; PROBE_SAMPLES];
    let mut n = 0;
    for (p, c) in r.phases.iter_mut().zip(costs.iter_mut()) {
        let v = &mut c[..p.calls as usize];
        for (e, x) in every[n..].iter_mut().zip(v.iter()) {
            *e = *x;
        }
        n += v.len();
        v.sort_unstable();
        p.median = v.get(v.len() / 2).copied().unwrap_or(0);
    }
    let v = &mut every[..n];
    v.sort_unstable();
    r.all = PhaseCost {
        calls: n as u32,
        max: v.last().copied().unwrap_or(0),
        median: v.get(n / 2).copied().unwrap_or(0),
    };
    if let Some(b) = ctl.beta_hat() {
        fnv(&mut r.hash, &b.to_f64().to_bits().to_le_bytes());
    }
    r
}
