// The deterministic probe run by the target harness (`harness/`, on the
// emulated Cortex-M4F) and by the host (`examples/target_probe.rs`): the
// paper's f32 controller (ρ = 2, m = 3, l = 8) on the exact discrete chain
// (β = 2, α = 0.5), computed in f32 on both, with a NaN burst, missed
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
    pub hash: u64,
    pub samples: u32,
}

pub const PHASE_NAMES: [&str; 4] = ["excitation", "handover", "running", "fault"];

fn fnv(hash: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *hash ^= u64::from(*b);
        *hash = hash.wrapping_mul(0x0000_0100_0000_01B3);
    }
}

/// Runs the probe; `timed(f)` runs `f` and returns its cost.
pub fn run_probe(mut timed: impl FnMut(&mut dyn FnMut()) -> u32) -> ProbeResult {
    use ddfl_core::{PaperController, Phase, SampleFault, Settings};
    let mut s = Settings::new(0.02f32, &[-20.0, -10.0]);
    s.l = Some(8);
    s.y_min = -10.0;
    s.y_max = 10.0;
    let mut ctl = match PaperController::<f32>::new(&s) {
        Ok(c) => c,
        Err(_) => return ProbeResult::default(),
    };
    let (mut x1, mut x2) = (0.3f32, 0.0f32);
    let mut r = ProbeResult {
        hash: 0xCBF2_9CE4_8422_2325,
        ..ProbeResult::default()
    };
    let mut was_exciting = true;
    let mut costs = [[0u32; PROBE_SAMPLES]; 4];
    for k in 0..PROBE_SAMPLES as u32 {
        let y = match k {
            200..=204 => f32::NAN,
            300 | 301 | 450 => 1e6, // outside the plausibility bounds
            _ => x1,
        };
        let missed = k % 97 == 96;
        let mut out = None;
        let cost = timed(&mut || {
            out = Some(if missed {
                ctl.step_missed()
            } else {
                ctl.step(core::hint::black_box(y))
            })
        });
        let Some(out) = out else { break };
        let phase = match out.phase {
            Phase::Exciting => 0,
            Phase::Running if was_exciting => 1,
            _ if out.fault.is_some() => 3,
            Phase::Running => 2,
            _ => 3,
        };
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
        };
        fnv(&mut r.hash, &out.u.to_bits().to_le_bytes());
        fnv(&mut r.hash, &[phase as u8, fault]);
        let a = 0.5 + 2.0 * out.u;
        x1 += 0.02 * x2 + 0.0002 * a;
        x2 += 0.02 * a;
        r.samples += 1;
    }
    for (p, c) in r.phases.iter_mut().zip(costs.iter_mut()) {
        let v = &mut c[..p.calls as usize];
        v.sort_unstable();
        p.median = v.get(v.len() / 2).copied().unwrap_or(0);
    }
    if let Some(b) = ctl.beta_hat() {
        fnv(&mut r.hash, &b.to_bits().to_le_bytes());
    }
    r
}
