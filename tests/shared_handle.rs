//! The critical-section handle (host: critical-section's `std`
//! implementation). A gain change installed through the handle takes effect
//! exactly at the next step, as if set directly between the two samples;
//! an "interrupt" thread stepping while a "main loop" thread reads status
//! and swaps gains never sees a torn state.
mod common;
use common::ExactPlant;
use ddfl::core_ctl::internals::Model;
use ddfl::core_ctl::{ControllerR2M3, Gains, Phase, Settings, Shared};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Barrier;

type Paper = ControllerR2M3<f64>;

fn paper() -> Settings<f64> {
    let mut s = Settings::new(0.02, &[-20.0, -10.0]);
    s.l = Some(8);
    s
}

#[test]
fn gains_swap_between_samples_without_a_bump() {
    let cfg = paper();
    let shared: Shared<f64, 2, 3, 3> = Shared::new();
    shared.install(Paper::new(&cfg).unwrap());
    let mut direct = Paper::new(&cfg).unwrap();
    let model = Model::<f64, 2, 3, 3>::new(0.02).unwrap();
    let (mut pa, mut pb) = (
        ExactPlant::<3>::new(&model, [0.5, -0.3, 1.3], 2.0),
        ExactPlant::<3>::new(&model, [0.5, -0.3, 1.3], 2.0),
    );
    let fast = Gains([-80.0, -18.0]);
    for k in 0..200 {
        if k == 100 {
            assert_eq!(shared.set_gains(fast), Some(Ok(())));
            direct.set_gains(fast).unwrap();
        }
        let a = shared.step(pa.y()).unwrap();
        let b = direct.step(pb.y());
        assert_eq!(a, b, "sample {k}");
        assert_eq!(shared.latest(), Some(a));
        pa.advance(a.u);
        pb.advance(b.u);
    }
    assert_eq!(shared.status().unwrap().0, Phase::Running);
    // No bump: the swap did not re-identify or reset the window.
    assert!(shared.with(|c| c.beta_hat()).flatten().is_some());
}

/// The "interrupt" thread steps at least `STEPS` samples and keeps stepping
/// until the "main loop" thread has swapped the gains `SWAPS` times, so the
/// two threads overlap by construction whatever the scheduler does (a test
/// that only counted the swaps made before the stepping ended failed on a
/// loaded CI machine, where the 20,000 steps could finish before the main
/// loop's first swap). Both gains keep the loop stable, so the extra steps
/// change nothing the assertions look at.
#[test]
fn interrupt_and_main_loop_threads() {
    const STEPS: u32 = 20_000;
    const SWAPS: u32 = 1_000;
    static SHARED: Shared<f64, 2, 3, 3> = Shared::new();
    static DONE: AtomicBool = AtomicBool::new(false);
    static SWAPPED: AtomicU32 = AtomicU32::new(0);
    SHARED.install(Paper::new(&paper()).unwrap());
    let start = std::sync::Arc::new(Barrier::new(2));
    let isr_start = start.clone();
    let isr = std::thread::spawn(move || {
        let model = Model::<f64, 2, 3, 3>::new(0.02).unwrap();
        let mut p = ExactPlant::<3>::new(&model, [0.5, -0.3, 1.3], 2.0);
        isr_start.wait();
        let mut steps = 0u32;
        while steps < STEPS || SWAPPED.load(Ordering::SeqCst) < SWAPS {
            let out = SHARED.step(p.y()).unwrap();
            assert!(out.u.is_finite());
            p.advance(out.u);
            steps += 1;
        }
        DONE.store(true, Ordering::SeqCst);
        (p.y(), steps)
    });
    start.wait();
    let mut swaps = 0u32;
    while !DONE.load(Ordering::SeqCst) {
        let (_phase, _diag) = SHARED.status().unwrap();
        let k = if swaps.is_multiple_of(2) {
            [-30.0, -11.0]
        } else {
            [-20.0, -10.0]
        };
        assert_eq!(SHARED.set_gains(Gains(k)), Some(Ok(())));
        swaps += 1;
        SWAPPED.store(swaps, Ordering::SeqCst);
    }
    let (y, steps) = isr.join().unwrap();
    assert!(
        steps >= STEPS && swaps >= SWAPS,
        "{steps} steps, {swaps} swaps"
    );
    assert!(y.abs() < 1e-6, "closed loop settled: y = {y}");
}
