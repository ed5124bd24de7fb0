//! Per-sample reconstruction of ξ̂(k) and α̂(k) (Proposition 1, ERRATA
//! item 4) and the folded feedback law, from fixed-size windows of the last
//! `m` outputs and inputs.
//!
//! x̄̂(k) = P·Y(k) + β̂·(P·M)·U(k−1), P = (OᵀO)⁻¹Oᵀ. Because the rows of P
//! reproduce constants exactly (P·O = I and O's first column is all ones),
//! every output row is evaluated on differences to y(k−1):
//!
//! value(k) = pre(k) + w₀·(y(k) − y(k−1)),
//!
//! where `pre(k)` — all terms in y(k−1), …, y(k−m+1), u(k−1), …, u(k−m+1)
//! and the reference — is prepared right after sample k−1. The y(k)→u(k)
//! path is one subtraction and one multiply-add; the differences also avoid
//! the cancellation of the large (∝ T^{−ρ}) entries of P against y ≈ const.

use crate::{Model, Real};

/// The last `M` outputs and applied inputs, newest first.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Window<F, const M: usize> {
    /// y(k), y(k−1), …, y(k−M+1); a rejected sample repeats the previous
    /// value and resets `valid_run`.
    pub(crate) y: [F; M],
    /// u(k), u(k−1), …: the inputs actually applied (after limits).
    pub(crate) u: [F; M],
    /// Consecutive valid outputs at the head of `y` (saturating).
    pub(crate) valid_run: u16,
    /// Inputs recorded since construction (saturating).
    pub(crate) inputs: u16,
}

impl<F: Real, const M: usize> Window<F, M> {
    pub(crate) fn new(u_initial: F) -> Self {
        Self {
            y: [F::zero(); M],
            u: [u_initial; M],
            valid_run: 0,
            inputs: 0,
        }
    }

    /// Shifts in a sample: y (`None` = rejected) and the applied u.
    /// `M` moves each; no data-dependent loop.
    #[inline(always)]
    pub(crate) fn push(&mut self, y: Option<F>, u: F) {
        let keep = self.y[0];
        // Shift by one; explicit loops (not copy_within) so that no bounds
        // check survives at any optimization level.
        for i in (1..M).rev() {
            self.y[i] = self.y[i - 1];
            self.u[i] = self.u[i - 1];
        }
        self.u[0] = u;
        self.inputs = self.inputs.saturating_add(1);
        match y {
            Some(y) => {
                self.y[0] = y;
                self.valid_run = self.valid_run.saturating_add(1);
            }
            None => {
                self.y[0] = keep;
                self.valid_run = 0;
            }
        }
    }

    /// The last `K` applied inputs, oldest first: [u(k−K+1), …, u(k)].
    #[inline(always)]
    pub(crate) fn inputs_oldest_first<const K: usize>(&self) -> [F; K] {
        let mut out = [F::zero(); K];
        for (o, u) in out.iter_mut().rev().zip(self.u.iter()) {
            *o = *u;
        }
        out
    }
}

/// One folded output row: value = Σ wy[t]·(y_t − y₀) + s·y₀ + Σ wu[t]·u_t + c
/// over the window after the previous sample, plus `dy`·(y(k) − y₀).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Row<F, const M: usize> {
    pub(crate) dy: F,
    pub(crate) wy: [F; M],
    pub(crate) s: F,
    pub(crate) wu: [F; M],
    pub(crate) c: F,
}

/// The running estimator: β̂ and everything folded from it, plus the
/// terms prepared for the next sample.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Reconstruction<F, const N: usize, const M: usize> {
    pub(crate) beta_hat: F,
    /// β̂·(P·M), shifted like [`Model`]'s `pm`.
    pub(crate) g: [[F; M]; N],
    /// The feedback law folded onto the window.
    pub(crate) law: Row<F, M>,
    /// Prepared x̄̂ terms and law term for the next sample.
    pub(crate) pre_x: [F; N],
    pub(crate) pre_u: F,
    /// Whether `pre_*` cover a complete window of valid outputs.
    pub(crate) ready: bool,
}

impl<F: Real, const N: usize, const M: usize> Reconstruction<F, N, M> {
    /// An unfolded estimator (all zeros, not ready); see [`Self::init`].
    pub(crate) fn empty() -> Self {
        let z = F::zero();
        Self {
            beta_hat: z,
            g: [[z; M]; N],
            law: Row {
                dy: z,
                wy: [z; M],
                s: z,
                wu: [z; M],
                c: z,
            },
            pre_x: [z; N],
            pre_u: z,
            ready: false,
        }
    }

    /// Folds β̂ into the estimator and the law `q·x̄̂ + c` (`q` over the
    /// extended state, `c` constant), in place. Cost O(N·M), at hand-over.
    #[inline(always)]
    pub(crate) fn init<const RHO: usize>(
        &mut self,
        model: &Model<F, RHO, N, M>,
        beta_hat: F,
        q: &[F; N],
        c: F,
    ) {
        self.beta_hat = beta_hat;
        for (gr, pr) in self.g.iter_mut().zip(model.pm.iter()) {
            for (x, p) in gr.iter_mut().zip(pr.iter()) {
                *x = *p * beta_hat;
            }
        }
        self.fold_law(model, q, c);
        self.ready = false;
    }

    /// Re-folds the law `value = q·x̄̂ + c` (O(N·M)).
    #[inline(always)]
    pub(crate) fn fold_law<const RHO: usize>(
        &mut self,
        model: &Model<F, RHO, N, M>,
        q: &[F; N],
        c: F,
    ) {
        let law = &mut self.law;
        law.dy = F::zero();
        law.wy = [F::zero(); M];
        law.s = q[0];
        law.wu = [F::zero(); M];
        law.c = c;
        for (i, &qi) in q.iter().enumerate() {
            law.dy = law.dy + qi * model.p0[i];
            for ((wy, wu), (p, g)) in law
                .wy
                .iter_mut()
                .zip(law.wu.iter_mut())
                .zip(model.p_next[i].iter().zip(self.g[i].iter()))
            {
                *wy = *wy + qi * *p;
                *wu = *wu + qi * *g;
            }
        }
    }

    /// Prepares the next sample's terms from the window after this sample.
    /// Fixed cost: M − 1 subtractions and (N+1)·(2M − 1) multiply-adds.
    #[inline(always)]
    pub(crate) fn prepare<const RHO: usize>(
        &mut self,
        model: &Model<F, RHO, N, M>,
        w: &Window<F, M>,
    ) {
        let y0 = w.y[0];
        // Column by column, so that the N + 1 independent accumulators
        // advance together (vectorizable across rows).
        // Column 0 has no y term: its difference y(k) − y(k) is zero.
        let mut acc = [F::zero(); N];
        acc[0] = y0;
        let u0 = w.u[0];
        for i in 0..N {
            acc[i] = acc[i] + self.g[i][0] * u0;
        }
        let mut acc_u = self.law.s * y0 + self.law.c + self.law.wu[0] * u0;
        for t in 1..M {
            let (dt, ut) = (w.y[t] - y0, w.u[t]);
            for i in 0..N {
                acc[i] = acc[i] + model.p_next[i][t] * dt + self.g[i][t] * ut;
            }
            acc_u = acc_u + self.law.wy[t] * dt + self.law.wu[t] * ut;
        }
        self.pre_x = acc;
        self.pre_u = acc_u;
        self.ready = usize::from(w.valid_run) + 1 >= M;
    }

    /// The law's value for output y with the previous window head `y_prev`:
    /// one subtraction, one multiply-add.
    #[inline(always)]
    pub(crate) fn law_value(&self, y: F, y_prev: F) -> F {
        self.pre_u + self.law.dy * (y - y_prev)
    }

    /// x̄̂(k) = (ξ̂₁ … ξ̂_ρ, α̂) for output y with previous head `y_prev`.
    #[inline(always)]
    pub(crate) fn estimate<const RHO: usize>(
        &self,
        model: &Model<F, RHO, N, M>,
        y: F,
        y_prev: F,
    ) -> [F; N] {
        let d = y - y_prev;
        let mut x = self.pre_x;
        for (xi, p) in x.iter_mut().zip(model.p0.iter()) {
            *xi = *xi + *p * d;
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_shifts_newest_first_and_counts_valid_outputs() {
        let mut w = Window::<f64, 3>::new(0.5);
        assert_eq!((w.u, w.valid_run, w.inputs), ([0.5; 3], 0, 0));
        w.push(Some(1.0), 10.0);
        w.push(Some(2.0), 20.0);
        assert_eq!(
            (w.y, w.u, w.valid_run),
            ([2.0, 1.0, 0.0], [20.0, 10.0, 0.5], 2)
        );
        // A rejected sample repeats the head and restarts the valid run.
        w.push(None, 30.0);
        assert_eq!(
            (w.y, w.u, w.valid_run, w.inputs),
            ([2.0, 2.0, 1.0], [30.0, 20.0, 10.0], 0, 3)
        );
        assert_eq!(w.inputs_oldest_first::<2>(), [20.0, 30.0]);
        assert_eq!(w.inputs_oldest_first::<3>(), [10.0, 20.0, 30.0]);
    }
}
