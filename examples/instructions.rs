//! Runs the paper's case 1 through the core, in f64 and then in f32 (paper
//! mode, then robust mode as a user configures it), one
//! `step` call per sample via `ddfl_probe_step_f64` / `ddfl_probe_step_f32`,
//! and writes the scalar and phase of every call to
//! `instructions_phases.txt`. Under callgrind with
//! `--collect-atstart=no --toggle-collect='instructions::ddfl_probe_step*'
//! --dump-after='instructions::ddfl_probe_step*'` each dump holds exactly one
//! call's instruction count; `scripts/instructions.sh` does that and prints
//! the per-phase median and maximum.
//!
//! A sample reported missed every 97 samples after 5 s, and NaN bursts at
//! 6 s exercise the fault path. Paper mode runs 15 s; robust mode 45 s, so
//! that two thirds of its running samples lie after its exploration time
//! (15.7 s here: 70/ω_c), in the steady state a firmware spends its hours in.
use ddfl::core_ctl::{ControllerR2M3, Mode, Output, Phase, Real, Settings, Sign};
use ddfl::sim::integrate::Rk4;
use ddfl::sim::plant::Plant;
use ddfl::sim::plants::PaperPlant;
use std::io::Write;

#[inline(never)]
fn ddfl_probe_step_f64(c: &mut ControllerR2M3<f64>, y: Option<f64>) -> Output<f64, 2> {
    match y {
        Some(y) => c.step(y),
        None => c.step_missed(),
    }
}

#[inline(never)]
fn ddfl_probe_step_f32(c: &mut ControllerR2M3<f32>, y: Option<f32>) -> Output<f32, 2> {
    match y {
        Some(y) => c.step(y),
        None => c.step_missed(),
    }
}

/// The closed loop of case 1 with `probe` as the controller for `samples`
/// samples; returns the phase tag of every call.
fn run<F: Real>(
    mut probe: impl FnMut(Option<F>) -> Output<F, 2>,
    samples: usize,
    scalar: &str,
    phases: &mut Vec<String>,
) {
    let t = 0.02;
    let plant = PaperPlant::case1();
    let mut z = plant.initial_state();
    let mut rk = Rk4::new(4, 20);
    let mut was_exciting = true;
    for k in 0..samples {
        let time = k as f64 * t;
        let y = plant.output(&z);
        let meas = if time > 5.0 && k % 97 == 0 {
            None
        } else if (6.0..6.1).contains(&time) {
            Some(F::nan())
        } else {
            Some(F::from_f64(y))
        };
        let out = std::hint::black_box(probe(std::hint::black_box(meas)));
        let tag = match out.phase {
            Phase::Exciting => "excitation",
            Phase::Running if was_exciting => "handover",
            _ if out.fault.is_some() => "fault",
            Phase::Running => "running",
            Phase::Recovering => "fault",
            _ => "refused",
        };
        was_exciting = out.phase == Phase::Exciting;
        phases.push(format!("{scalar}:{tag}"));
        rk.advance(&plant, &mut z, out.u.to_f64(), t);
    }
}

/// The paper's settings: T, K = [−20, −10], l = 8.
fn paper<F: Real>(t: f64) -> Settings<F> {
    let mut s = Settings::new(F::from_f64(t), &[F::from_f64(-20.0), F::from_f64(-10.0)]);
    s.l = Some(8);
    s
}

/// Robust mode as a user configures it (sign, prior; m = 3, l left out).
fn robust<F: Real>(t: f64) -> Settings<F> {
    let mut s = paper::<F>(t);
    s.l = None;
    s.mode = Mode::Robust;
    s.beta_sign = Some(Sign::Positive);
    s.beta_min = F::from_f64(0.2);
    s.beta_max = Some(F::from_f64(20.0));
    s
}

fn main() {
    let mut phases = Vec::new();
    let mut c64 = ControllerR2M3::<f64>::new(&paper(0.02)).unwrap();
    run(
        |y| ddfl_probe_step_f64(&mut c64, y),
        750,
        "f64",
        &mut phases,
    );
    let mut c32 = ControllerR2M3::<f32>::new(&paper(0.02)).unwrap();
    run(
        |y| ddfl_probe_step_f32(&mut c32, y),
        750,
        "f32",
        &mut phases,
    );
    let mut r64 = ControllerR2M3::<f64>::new(&robust(0.02)).unwrap();
    run(
        |y| ddfl_probe_step_f64(&mut r64, y),
        2250,
        "robust_f64",
        &mut phases,
    );
    let mut r32 = ControllerR2M3::<f32>::new(&robust(0.02)).unwrap();
    run(
        |y| ddfl_probe_step_f32(&mut r32, y),
        2250,
        "robust_f32",
        &mut phases,
    );
    let mut f = std::fs::File::create("instructions_phases.txt").unwrap();
    for p in phases {
        writeln!(f, "{p}").unwrap();
    }
}
