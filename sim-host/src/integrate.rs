//! Fixed-substep classical RK4 with the input held over the interval (ZOH).

use crate::plant::Plant;

/// RK4 with `substeps` equal steps over each interval. Integrates on local
/// time [0, duration] (the plants are autonomous), so an interval always
/// ends exactly at `duration`: no round-off drift of the sample instants.
/// The work buffers are allocated once, in [`Rk4::new`].
#[derive(Clone, Debug)]
pub struct Rk4 {
    substeps: usize,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
}

impl Rk4 {
    /// An integrator for states of dimension `dim` with `substeps ≥ 1`
    /// steps per interval.
    pub fn new(dim: usize, substeps: usize) -> Self {
        Self {
            substeps: substeps.max(1),
            k: std::array::from_fn(|_| vec![0.0; dim]),
            tmp: vec![0.0; dim],
        }
    }

    /// The number of substeps per interval.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Advances `z` by `duration` seconds with the input `u` held.
    pub fn advance(&mut self, plant: &dyn Plant, z: &mut [f64], u: f64, duration: f64) {
        if duration <= 0.0 {
            return;
        }
        let h = duration / self.substeps as f64;
        let [k1, k2, k3, k4] = &mut self.k;
        let tmp = &mut self.tmp;
        for _ in 0..self.substeps {
            plant.rhs(z, u, k1);
            for i in 0..z.len() {
                tmp[i] = z[i] + 0.5 * h * k1[i];
            }
            plant.rhs(tmp, u, k2);
            for i in 0..z.len() {
                tmp[i] = z[i] + 0.5 * h * k2[i];
            }
            plant.rhs(tmp, u, k3);
            for i in 0..z.len() {
                tmp[i] = z[i] + h * k3[i];
            }
            plant.rhs(tmp, u, k4);
            for i in 0..z.len() {
                z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
}

/// The default number of substeps for sample period `t`: steps of at most
/// 1 ms, and at least 4.
pub fn default_substeps(t: f64) -> usize {
    ((t / 1e-3).ceil() as usize).max(4)
}
