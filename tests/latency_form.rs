//! The minimum-latency form (output → actuator → update) gives the
//! same results as the one-call step, bit for bit, also across faults and a
//! reference change; `command` previews exactly what `output` applies; and
//! the folded law equals the paper's u = β̂⁻¹(−α̂ + K(ξ̂ − ξ_ref) + y_ref^(ρ)).
mod common;
use common::ExactPlant;
use ddfl::core_ctl::internals::Model;
use ddfl::core_ctl::{ControllerR2M3, Reference, Settings};

type Paper = ControllerR2M3<f64>;

fn paper(k: [f64; 2]) -> Settings<f64> {
    let mut s = Settings::new(0.02, &k);
    s.l = Some(8);
    s
}

fn measurement(k: usize, y: f64) -> Option<f64> {
    match k {
        60..=62 => Some(f64::NAN),
        90 | 91 => None,
        _ => Some(y),
    }
}

#[test]
fn split_form_is_bit_identical_to_one_call() {
    let cfg = paper([-20.0, -10.0]);
    let (mut a, mut b) = (Paper::new(&cfg).unwrap(), Paper::new(&cfg).unwrap());
    let model = Model::<f64, 2, 3, 3>::new(0.02).unwrap();
    let (mut pa, mut pb) = (
        ExactPlant::<3>::new(&model, [0.5, -0.3, 1.3], 2.0),
        ExactPlant::<3>::new(&model, [0.5, -0.3, 1.3], 2.0),
    );
    for k in 0..300 {
        if k == 150 {
            let r = Reference::setpoint(0.2);
            a.set_reference(r).unwrap();
            b.set_reference(r).unwrap();
        }
        let oa = match measurement(k, pa.y()) {
            Some(y) => a.step(y),
            None => a.step_missed(),
        };
        let ub = match measurement(k, pb.y()) {
            Some(y) => {
                let preview = b.command(y);
                let u = b.output(y);
                assert_eq!(
                    preview.to_bits(),
                    u.to_bits(),
                    "command previews output at k = {k}"
                );
                u
            }
            None => b.output_missed(),
        };
        let _ = b.phase(); // status read between the halves
        let ob = b.update();
        assert_eq!(oa.u.to_bits(), ub.to_bits(), "u at k = {k}");
        assert_eq!(oa, ob, "output at k = {k}");
        pa.advance(oa.u);
        pb.advance(ub);
    }
    assert_eq!(a.diagnostics(), b.diagnostics());
}

#[test]
fn folded_law_equals_the_papers_formula() {
    let k = [-20.0, -10.0];
    let mut cfg = paper(k);
    cfg.reference = [0.1, 0.05, 0.3].into_iter().collect();
    let mut c = Paper::new(&cfg).unwrap();
    let reference = Reference {
        xi: [0.1, 0.05],
        feedforward: 0.3,
    };
    assert_eq!(c.config().reference(), reference);
    let model = Model::<f64, 2, 3, 3>::new(0.02).unwrap();
    let mut p = ExactPlant::<3>::new(&model, [0.5, -0.3, 1.3], 2.0);
    let mut checked = 0;
    for _ in 0..200 {
        let out = c.step(p.y());
        if let (Some(e), Some(beta)) = (out.estimate, c.beta_hat()) {
            let v = k[0] * (e.xi[0] - 0.1) + k[1] * (e.xi[1] - 0.05) + 0.3;
            let formula = (-e.alpha + v) / beta;
            // Both evaluate the same linear form of the window; they differ
            // by rounding of terms up to ‖P‖·|y| ≈ 1e4 (P ∝ T^−ρ): ~1e-12.
            assert!(
                (out.u - formula).abs() <= 1e-9 * (1.0 + formula.abs()),
                "{} vs {formula}",
                out.u
            );
            checked += 1;
        }
        p.advance(out.u);
    }
    assert!(checked > 150);
}
