//! The fixed-substep RK4 of the simulator against an adaptive
//! 8th-order Dormand–Prince solver (ode_solvers' Dop853, rtol = atol =
//! 1e-13, integrated on local time [0, T] per sample), over the paper's 15 s
//! closed-loop run: the state error stays below 1e-8. RK4's global error is
//! ≈ C·h⁴; with h = 1 ms and C = O(10) that is ~1e-11.
use ddfl::sim::controllers::DdflSpec;
use ddfl::sim::integrate::Rk4;
use ddfl::sim::plant::Plant;
use ddfl::sim::plants::PaperPlant;
use ode_solvers::{DVector, Dop853, System};

struct Held<'a> {
    plant: &'a dyn Plant,
    u: f64,
}

impl System<f64, DVector<f64>> for Held<'_> {
    fn system(&self, _t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        self.plant.rhs(y.as_slice(), self.u, dy.as_mut_slice());
    }
}

#[test]
fn rk4_matches_adaptive_reference_over_closed_loop_run() {
    let t = 0.02;
    for plant in [PaperPlant::case1(), PaperPlant::case2()] {
        let mut c_rk = DdflSpec::paper(t, 1).build().unwrap();
        let mut c_ref = DdflSpec::paper(t, 1).build().unwrap();
        let mut z = plant.initial_state();
        let mut zr = DVector::from_vec(plant.initial_state());
        let mut rk = Rk4::new(4, 20);
        let mut max_err: f64 = 0.0;
        for _ in 0..750 {
            let u = c_rk.step(Some(plant.output(&z)), &plant.truth(&z)).u;
            let ur = c_ref.step(Some(zr[0]), &plant.truth(zr.as_slice())).u;
            rk.advance(&plant, &mut z, u, t);
            let mut solver = Dop853::new(
                Held {
                    plant: &plant,
                    u: ur,
                },
                0.0,
                t,
                t,
                zr.clone(),
                1e-13,
                1e-13,
            );
            solver.integrate().expect("reference integration");
            zr = solver.y_out().last().unwrap().clone();
            let err = z
                .iter()
                .zip(zr.iter())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            max_err = max_err.max(err);
        }
        eprintln!("max state error RK4 (20 substeps) vs Dop853: {max_err:e}");
        assert!(max_err <= 1e-8, "max state error {max_err:e}");
    }
}
