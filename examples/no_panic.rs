//! Link-time proof that the per-sample entry points cannot panic: each
//! wrapper carries dtolnay's `#[no_panic]`, which makes the release build
//! fail to link if the optimized code of the function (with everything it
//! inlines from ddfl-core) contains a reachable panic. Checked in CI:
//!
//! `cargo build --profile nopanic --features no-panic-proof --example no_panic`
//!
//! The `nopanic` profile is `release` with fat LTO and one codegen unit:
//! LLVM can only prove a call cannot unwind when it sees the callee, and the
//! core's generic code and libm live in other crates. In debug builds the
//! attribute is off (overflow checks keep panic paths that release removes).
use ddfl::core_ctl::{Controller, Mode, Output, Settings, Sign};
#[cfg(not(debug_assertions))]
use no_panic::no_panic;

macro_rules! wrappers {
    ($($step:ident, $missed:ident, $output:ident, $update:ident, $command:ident: $f:ty, $rho:literal, $n:literal, $m:literal;)*) => {$(
        #[cfg_attr(not(debug_assertions), no_panic)]
        #[inline(never)]
        fn $step(c: &mut Controller<$f, $rho, $n, $m>, y: $f) -> Output<$f, $rho> {
            c.step(y)
        }
        #[cfg_attr(not(debug_assertions), no_panic)]
        #[inline(never)]
        fn $missed(c: &mut Controller<$f, $rho, $n, $m>) -> Output<$f, $rho> {
            c.step_missed()
        }
        #[cfg_attr(not(debug_assertions), no_panic)]
        #[inline(never)]
        fn $output(c: &mut Controller<$f, $rho, $n, $m>, y: $f) -> $f {
            c.output(y)
        }
        #[cfg_attr(not(debug_assertions), no_panic)]
        #[inline(never)]
        fn $update(c: &mut Controller<$f, $rho, $n, $m>) -> Output<$f, $rho> {
            c.update()
        }
        #[cfg_attr(not(debug_assertions), no_panic)]
        #[inline(never)]
        fn $command(c: &Controller<$f, $rho, $n, $m>, y: $f) -> $f {
            c.command(y)
        }
    )*};
}

/// Robust mode's per-sample accessors (the steps are the same entry points
/// as paper mode's: the mode is a run-time setting, so the proofs above
/// cover its code).
#[cfg_attr(not(debug_assertions), no_panic)]
#[inline(never)]
fn robust_f32_r2(c: &Controller<f32, 2, 3, 3>) -> f32 {
    c.beta_law().unwrap_or(0.0)
        + c.noise_level().unwrap_or(0.0)
        + c.filter_gain().map_or(0.0, |(g, _)| g[0])
        + c.beta_hat().unwrap_or(0.0)
}

wrappers! {
    step_f64_r2, missed_f64_r2, output_f64_r2, update_f64_r2, command_f64_r2: f64, 2, 3, 3;
    step_f32_r2, missed_f32_r2, output_f32_r2, update_f32_r2, command_f32_r2: f32, 2, 3, 3;
    step_f64_r1, missed_f64_r1, output_f64_r1, update_f64_r1, command_f64_r1: f64, 1, 2, 2;
    step_f32_r3, missed_f32_r3, output_f32_r3, update_f32_r3, command_f32_r3: f32, 3, 4, 4;
}

fn main() {
    let mut a = Controller::<f64, 2, 3, 3>::new(&Settings::new(0.02, &[-20.0, -10.0])).unwrap();
    let mut b = Controller::<f32, 2, 3, 3>::new(&Settings::new(0.02, &[-20.0, -10.0])).unwrap();
    let mut c = Controller::<f64, 1, 2, 2>::new(&Settings::new(0.02, &[-5.0])).unwrap();
    let mut d =
        Controller::<f32, 3, 4, 4>::new(&Settings::new(0.01, &[-24.0, -26.0, -9.0])).unwrap();
    let mut rs = Settings::new(0.02f32, &[-20.0, -10.0]);
    rs.mode = Mode::Robust;
    rs.beta_sign = Some(Sign::Positive);
    rs.beta_min = 0.2;
    rs.beta_max = Some(20.0);
    let mut r = Controller::<f32, 2, 3, 3>::new(&rs).unwrap();
    let mut s = 0.0f64;
    for k in 0..100 {
        let yr = (k as f32 * 0.1).sin();
        s += f64::from(step_f32_r2(&mut r, yr).u + missed_f32_r2(&mut r).u + robust_f32_r2(&r));
        let y = (k as f64 * 0.1).sin();
        s += step_f64_r2(&mut a, y).u
            + missed_f64_r2(&mut a).u
            + output_f64_r2(&mut a, y)
            + update_f64_r2(&mut a).u;
        s += command_f64_r2(&a, y);
        s += f64::from(
            step_f32_r2(&mut b, y as f32).u
                + missed_f32_r2(&mut b).u
                + output_f32_r2(&mut b, y as f32),
        );
        s += f64::from(update_f32_r2(&mut b).u + command_f32_r2(&b, y as f32));
        s += step_f64_r1(&mut c, y).u
            + missed_f64_r1(&mut c).u
            + output_f64_r1(&mut c, y)
            + update_f64_r1(&mut c).u;
        s += command_f64_r1(&c, y);
        s += f64::from(
            step_f32_r3(&mut d, y as f32).u
                + missed_f32_r3(&mut d).u
                + output_f32_r3(&mut d, y as f32),
        );
        s += f64::from(update_f32_r3(&mut d).u + command_f32_r3(&d, y as f32));
    }
    println!("no-panic entry points linked and ran; checksum {s:.6}");
}
