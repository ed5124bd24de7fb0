//! Runs the paper's case 1 through the core, one `step` call per sample via
//! `ddfl_probe_step`, and writes the phase of every call to
//! `instructions_phases.txt`. Under callgrind with
//! `--collect-atstart=no --toggle-collect='instructions::ddfl_probe_step'
//! --dump-after='instructions::ddfl_probe_step'` each dump holds exactly one call's
//! instruction count; `scripts/instructions.sh` does that and prints the
//! per-phase median and maximum.
//!
//! A sample reported missed every 97 samples after 5 s, and NaN bursts at
//! 6 s exercise the fault path.
use ddfl::core_ctl::{Config, Controller, Output, Phase};
use ddfl::sim::integrate::Rk4;
use ddfl::sim::plant::Plant;
use ddfl::sim::plants::PaperPlant;
use std::io::Write;

type Paper = Controller<f64, 2, 3, 3, 8>;

#[inline(never)]
fn ddfl_probe_step(c: &mut Paper, y: Option<f64>) -> Output<f64, 2> {
    match y {
        Some(y) => c.step(y),
        None => c.step_missed(),
    }
}

fn main() {
    let t = 0.02;
    let plant = PaperPlant::case1();
    let mut c = Paper::new(Config::new(t, [-20.0, -10.0])).unwrap();
    let mut z = plant.initial_state();
    let mut rk = Rk4::new(4, 20);
    let mut phases = Vec::new();
    let mut was_exciting = true;
    for k in 0..750usize {
        let time = k as f64 * t;
        let y = plant.output(&z);
        let meas = if time > 5.0 && k % 97 == 0 {
            None
        } else if (6.0..6.1).contains(&time) {
            Some(f64::NAN)
        } else {
            Some(y)
        };
        let out = std::hint::black_box(ddfl_probe_step(&mut c, std::hint::black_box(meas)));
        let tag = match out.phase {
            Phase::Exciting => "excitation",
            Phase::Running if was_exciting => "handover",
            _ if out.fault.is_some() => "fault",
            Phase::Running => "running",
            Phase::Recovering => "fault",
            Phase::Refused(_) => "refused",
        };
        was_exciting = out.phase == Phase::Exciting;
        phases.push(tag);
        rk.advance(&plant, &mut z, out.u, t);
    }
    let mut f = std::fs::File::create("instructions_phases.txt").unwrap();
    for p in phases {
        writeln!(f, "{p}").unwrap();
    }
}
