//! Criterion benches of the per-sample work, group `step`.
//!
//! `cargo bench --bench lib` (all library targets set `bench = false`, so
//! criterion flags after `--` reach only this harness). Inputs vary from call
//! to call and pass through `black_box`; setup stays out of the timing.
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use ddfl::core_ctl::internals::{chain_a_bar, chain_b_bar, Model};
use ddfl::core_ctl::{Controller, Gains, Phase, Real, Settings};
use nalgebra::{DMatrix, DVector, SMatrix};
use std::hint::black_box;

const T: f64 = 0.02;
const NY: usize = 4096;

/// Varying, realistic measurements (|y| ≲ 0.01, as near the set-point).
fn inputs<F: Real>() -> Vec<F> {
    (0..NY)
        .map(|k| F::from_f64(0.01 * (0.37 * k as f64).sin() + 1e-3 * (1.91 * k as f64).cos()))
        .collect()
}

fn gains<const RHO: usize>() -> [f64; RHO] {
    let mut p = [0.0; RHO];
    for (i, x) in p.iter_mut().enumerate() {
        *x = -2.0 - i as f64;
    }
    Gains::<f64, RHO>::from_real_poles(p).unwrap().0
}

/// A controller after `samples` steps on the exact discrete plant (β = 2,
/// α = 0.5), from ξ = (0.3, 0, …).
fn after<F: Real, const RHO: usize, const N: usize, const M: usize>(
    l: usize,
    samples: usize,
) -> Controller<F, RHO, N, M> {
    let mut s = Settings::new(F::from_f64(T), &gains::<RHO>().map(F::from_f64));
    s.l = Some(l as u16);
    let mut c = Controller::<F, RHO, N, M>::new(&s).unwrap();
    let model = Model::<f64, RHO, N, M>::new(T).unwrap();
    let (a, b) = (model.a_bar(), model.b_bar());
    let mut x = SMatrix::<f64, N, 1>::zeros();
    x[0] = 0.3;
    x[N - 1] = 0.5;
    for _ in 0..samples {
        let u = c.step(F::from_f64(x[0])).u.to_f64();
        x = a * x + b * (2.0 * u);
    }
    c
}

fn running<F: Real, const RHO: usize, const N: usize, const M: usize>(
    l: usize,
) -> Controller<F, RHO, N, M> {
    let c = after::<F, RHO, N, M>(l, l + RHO + 1 + M + 20);
    assert_eq!(c.phase(), Phase::Running);
    c
}

fn bench_running<F: Real, const RHO: usize, const N: usize, const M: usize>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: &str,
    l: usize,
) {
    let ys = inputs::<F>();
    let mut c = running::<F, RHO, N, M>(l);
    let mut i = 0usize;
    g.bench_function(id, |b| {
        b.iter(|| {
            i = (i + 1) % NY;
            black_box(c.step(black_box(ys[i])))
        })
    });
}

/// The bare dot products a running step cannot avoid, for ρ = 2, m = 3:
/// N + 1 = 4 outputs (ξ̂₁, ξ̂₂, α̂, u) over the window of m outputs and m − 1
/// inputs.
fn kernel(w: &[[f64; 5]; 4], z: &[f64; 5]) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (o, row) in out.iter_mut().zip(w.iter()) {
        *o = row.iter().zip(z.iter()).map(|(a, b)| a * b).sum();
    }
    out
}

/// A direct translation of the paper: O, M and the pseudo-inverse rebuilt
/// with heap matrices every sample, from the extended chain model's Ā and
/// B̄ (built once, from the core's formulas).
struct Naive {
    y: [f64; 3],
    u: [f64; 3],
    beta: f64,
    k: [f64; 2],
    a: DMatrix<f64>,
    b: DVector<f64>,
}

impl Naive {
    fn step(&mut self, y: f64) -> f64 {
        self.y = [y, self.y[0], self.y[1]];
        let (n, m) = (3usize, 3usize);
        let b = &self.b;
        let a_inv = self.a.clone().try_inverse().unwrap();
        let mut c = DMatrix::zeros(1, n);
        c[(0, 0)] = 1.0;
        let mut o = DMatrix::zeros(m, n);
        let mut mm = DMatrix::zeros(m, m);
        let mut ap = DMatrix::identity(n, n);
        for j in 0..m {
            o.set_row(j, &(&c * &ap).row(0));
            ap = &ap * &a_inv;
        }
        for r in 1..m {
            for col in 1..=r {
                let p = a_inv.pow((r - col + 1) as u32);
                mm[(r, col)] = (&c * p * b)[(0, 0)];
            }
        }
        let pinv = o.pseudo_inverse(1e-12).unwrap();
        let yv = DVector::from_column_slice(&self.y);
        let uv = DVector::from_vec(vec![0.0, self.u[0], self.u[1]]);
        let x = pinv * (yv + mm * uv * self.beta);
        let u = (-x[2] + self.k[0] * x[0] + self.k[1] * x[1]) / self.beta;
        self.u = [u, self.u[0], self.u[1]];
        u
    }
}

/// One update of a discrete linear ESO of order 3 (ρ = 2) and the ADRC law,
/// on plain arrays (current-estimator form).
struct Leso {
    a: [[f64; 3]; 3],
    b: [f64; 3],
    l: [f64; 3],
    z: [f64; 3],
    b0: f64,
    k: [f64; 2],
}

impl Leso {
    fn new() -> Self {
        let a = [[1.0, T, T * T / 2.0], [0.0, 1.0, T], [0.0, 0.0, 1.0]];
        Self {
            a,
            b: [T * T / 2.0, T, 0.0],
            l: [0.9, 20.0, 150.0],
            z: [0.0; 3],
            b0: 2.0,
            k: [-20.0, -10.0],
        }
    }
    fn step(&mut self, y: f64) -> f64 {
        let e = y - self.z[0];
        let x = [
            self.z[0] + self.l[0] * e,
            self.z[1] + self.l[1] * e,
            self.z[2] + self.l[2] * e,
        ];
        let u = (-x[2] + self.k[0] * x[0] + self.k[1] * x[1]) / self.b0;
        for i in 0..3 {
            self.z[i] = self.a[i][0] * x[0]
                + self.a[i][1] * x[1]
                + self.a[i][2] * x[2]
                + self.b[i] * self.b0 * u;
        }
        u
    }
}

fn step_group(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("step");
    bench_running::<f64, 2, 3, 3>(&mut g, "ddfl_f64_r2_m3", 8);
    bench_running::<f32, 2, 3, 3>(&mut g, "ddfl_f32_r2_m3", 8);
    bench_running::<f64, 1, 2, 2>(&mut g, "ddfl_f64_r1_m2", 4);
    bench_running::<f64, 3, 4, 4>(&mut g, "ddfl_f64_r3_m4", 8);
    bench_running::<f64, 4, 5, 5>(&mut g, "ddfl_f64_r4_m5", 10);
    bench_running::<f64, 2, 3, 8>(&mut g, "ddfl_f64_r2_m8", 8);
    bench_running::<f64, 2, 3, 16>(&mut g, "ddfl_f64_r2_m16", 8);
    bench_running::<f64, 4, 5, 16>(&mut g, "ddfl_f64_r4_m16", 10);

    let ys = inputs::<f64>();
    {
        let c = running::<f64, 2, 3, 3>(8);
        let mut i = 0usize;
        g.bench_function("latency_f64_r2_m3", |b| {
            b.iter(|| {
                i = (i + 1) % NY;
                black_box(c.command(black_box(ys[i])))
            })
        });
    }
    {
        let mut w = [[0.0; 5]; 4];
        for (r, row) in w.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                *x = 1.0 / (1.0 + (r * 5 + c) as f64);
            }
        }
        let mut z = [0.0; 5];
        let mut i = 0usize;
        g.bench_function("kernel_f64_m3", |b| {
            b.iter(|| {
                i = (i + 1) % NY;
                z[0] = ys[i];
                black_box(kernel(black_box(&w), black_box(&z)))
            })
        });
    }
    {
        let mut pid = pid::Pid::new(0.0, 100.0);
        pid.p(2.0, 100.0).i(0.5, 100.0).d(0.1, 100.0);
        let mut i = 0usize;
        g.bench_function("pid_crate_f64", |b| {
            b.iter(|| {
                i = (i + 1) % NY;
                black_box(pid.next_control_output(black_box(ys[i])))
            })
        });
    }
    {
        let mut n = Naive {
            y: [0.0; 3],
            u: [0.0; 3],
            beta: 2.0,
            k: [-20.0, -10.0],
            a: DMatrix::from_fn(3, 3, |i, j| chain_a_bar(T, i, j)),
            b: DVector::from_fn(3, |i, _| chain_b_bar(T, 2, i)),
        };
        let mut i = 0usize;
        g.bench_function("naive_pinv_f64_r2_m3", |b| {
            b.iter(|| {
                i = (i + 1) % NY;
                black_box(n.step(black_box(ys[i])))
            })
        });
    }
    {
        let mut e = Leso::new();
        let mut i = 0usize;
        g.bench_function("leso_f64_r2", |b| {
            b.iter(|| {
                i = (i + 1) % NY;
                black_box(e.step(black_box(ys[i])))
            })
        });
    }
    {
        // Mid-excitation (sample 5 of 12) and the sample that certifies β̂ and
        // hands over (sample l + ρ + 1 = 11).
        let mid = after::<f64, 2, 3, 3>(8, 5);
        assert_eq!(mid.phase(), Phase::Exciting);
        let mut i = 0usize;
        g.bench_function("excite_f64_r2_m3_l8", |b| {
            b.iter_batched(
                || mid,
                |mut c| {
                    i = (i + 1) % NY;
                    black_box(c.step(black_box(ys[i])))
                },
                BatchSize::SmallInput,
            )
        });
        let before = after::<f64, 2, 3, 3>(8, 11);
        assert_eq!(before.phase(), Phase::Exciting);
        let mut probe = before;
        probe.step(0.3);
        assert_eq!(probe.phase(), Phase::Running, "sample 11 hands over");
        g.bench_function("handover_f64_r2_m3_l8", |b| {
            b.iter_batched(
                || before,
                |mut c| {
                    i = (i + 1) % NY;
                    black_box(c.step(black_box(0.3 + ys[i] * 1e-3)))
                },
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

/// The paper's case 1 (15 s, ddfl only) on the built-in Rust plant and on
/// the same plant typed in as equations (`scenarios/case1_expr.toml`): the
/// wall time of a whole simulation, RK4 substeps included.
fn plant_group(cr: &mut Criterion) {
    use ddfl::sim::scenario::Scenario;
    let mut g = cr.benchmark_group("plant");
    g.sample_size(20);
    let builtin = Scenario::paper_case(1, 0.02, 1);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/case1_expr.toml");
    let typed = Scenario::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap();
    g.bench_function("case1_builtin_15s", |b| {
        b.iter(|| black_box(builtin.run_ddfl().unwrap()))
    });
    g.bench_function("case1_expr_15s", |b| {
        b.iter(|| black_box(typed.run_ddfl().unwrap()))
    });
    g.finish();
}

criterion_group!(benches, step_group, plant_group);
criterion_main!(benches);
