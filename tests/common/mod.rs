//! Shared helpers of the integration tests: the exact discrete model the
//! estimator assumes, and a batch reference of the paper's β̂.
#![allow(dead_code)]

use ddfl::core_ctl::internals::Model;
use ddfl::core_ctl::{Controller, Gains, Phase, Real, Settings};
use nalgebra::{DMatrix, DVector, SMatrix};

/// The exact discrete chain-of-integrators plant with constant α: x(k+1) =
/// Ā x(k) + B̄ β u(k), x = (ξ₁ … ξ_ρ, α), in f64.
pub struct ExactPlant<const N: usize> {
    pub a: SMatrix<f64, N, N>,
    pub b: SMatrix<f64, N, 1>,
    pub x: SMatrix<f64, N, 1>,
    pub beta: f64,
}

impl<const N: usize> ExactPlant<N> {
    pub fn new<const RHO: usize, const M: usize>(
        model: &Model<f64, RHO, N, M>,
        x0: [f64; N],
        beta: f64,
    ) -> Self {
        Self {
            a: model.a_bar(),
            b: model.b_bar(),
            x: SMatrix::from_column_slice(&x0),
            beta,
        }
    }
    pub fn y(&self) -> f64 {
        self.x[0]
    }
    pub fn advance(&mut self, u: f64) {
        self.x = self.a * self.x + self.b * (self.beta * u);
    }
}

/// Closed-loop poles at −2, −3, …: gains for any ρ.
pub fn gains_for<const RHO: usize>() -> [f64; RHO] {
    let mut poles = [0.0; RHO];
    for (i, p) in poles.iter_mut().enumerate() {
        *p = -2.0 - i as f64;
    }
    Gains::<f64, RHO>::from_real_poles(poles).unwrap().0
}

/// The outcome of an exactness run.
#[derive(Debug, Default)]
pub struct Exactness {
    pub beta_rel: f64,
    /// max over running samples of ‖x̂ − x‖₂ / ‖x‖₂
    pub state_rel: f64,
    pub running_samples: usize,
    /// max over running samples of ‖x̂ − x‖ / (rounding propagated through
    /// the estimator: 2·|P|·ε·|Y| + |β̂ − β|·|P·M·U|); ≤ 1 means x̂ equals x
    /// up to the rounding of its inputs.
    pub rounding_ratio: f64,
    /// the certificate's error bound and condition estimate
    pub error_bound: f64,
    pub condition: f64,
    pub ys: Vec<f64>,
    pub us: Vec<f64>,
}

/// Runs the controller in scalar type `F` on the exact plant (simulated in
/// f64, measured as `F`), comparing β̂ and x̂ with the truth over the first
/// `check` running samples, with l = `L` identification columns.
pub fn exactness<F: Real, const RHO: usize, const N: usize, const M: usize, const L: usize>(
    t: f64,
    x0: [f64; N],
    beta: f64,
    check: usize,
) -> Exactness {
    exactness_measured::<F, RHO, N, M, L>(t, x0, beta, check, |y| y).unwrap()
}

/// [`exactness`] with excitation seed `seed`.
pub fn exactness_seeded<
    F: Real,
    const RHO: usize,
    const N: usize,
    const M: usize,
    const L: usize,
>(
    t: f64,
    x0: [f64; N],
    beta: f64,
    check: usize,
    seed: u64,
) -> Exactness {
    run_exact::<F, RHO, N, M, L>(t, x0, beta, check, |y| y, seed).unwrap()
}

/// [`exactness`] with a measurement map applied to y before the controller
/// sees it (e.g. rounding to f32).
pub fn exactness_measured<
    F: Real,
    const RHO: usize,
    const N: usize,
    const M: usize,
    const L: usize,
>(
    t: f64,
    x0: [f64; N],
    beta: f64,
    check: usize,
    measure: impl Fn(f64) -> f64,
) -> Result<Exactness, String> {
    run_exact::<F, RHO, N, M, L>(t, x0, beta, check, measure, 1)
}

fn run_exact<F: Real, const RHO: usize, const N: usize, const M: usize, const L: usize>(
    t: f64,
    x0: [f64; N],
    beta: f64,
    check: usize,
    measure: impl Fn(f64) -> f64,
    seed: u64,
) -> Result<Exactness, String> {
    let model64 = Model::<f64, RHO, N, M>::new(t).unwrap();
    let mut plant = ExactPlant::<N>::new(&model64, x0, beta);
    let k = gains_for::<RHO>().map(F::from_f64);
    let mut settings = Settings::new(F::from_f64(t), &k);
    settings.seed = seed;
    settings.l = Some(L as u16);
    let mut ctl = Controller::<F, RHO, N, M>::new(&settings).unwrap();
    let mut r = Exactness::default();
    let mut samples = 0usize;
    let p = model64.estimator();
    let pm = model64.estimator_times_m();
    let eps = F::epsilon().to_f64();
    let mut yw = vec![0.0f64; M];
    let mut uw = vec![0.0f64; M];
    while r.running_samples < check {
        samples += 1;
        if samples >= 10_000 {
            return Err(format!("{:?}", ctl.phase()));
        }
        let y = F::from_f64(measure(plant.y()));
        let out = ctl.step(y);
        if out.phase == Phase::Exciting || r.ys.len() < L + RHO + 1 {
            r.ys.push(y.to_f64());
            r.us.push(out.u.to_f64());
        }
        if let Some(est) = out.estimate {
            let mut xh = [0.0; N];
            for i in 0..RHO {
                xh[i] = est.xi[i].to_f64();
            }
            xh[N - 1] = est.alpha.to_f64();
            let xh = SMatrix::<f64, N, 1>::from_column_slice(&xh);
            r.state_rel = r.state_rel.max((xh - plant.x).norm() / plant.x.norm());
            r.running_samples += 1;
            // Window of this sample: Y = (y(k) … y(k−M+1)), U' = (0, u(k−1) …).
            let db = (ctl.beta_hat().unwrap().to_f64() - beta).abs();
            let mut bound = 0.0f64;
            for i in 0..N {
                let ry: f64 = (0..M)
                    .map(|j| p[(i, j)].abs() * yw_at(&yw, j, y.to_f64()).abs())
                    .sum();
                let ru: f64 = (1..M).map(|j| pm[(i, j)] * uw[j - 1]).sum::<f64>().abs();
                bound += (2.0 * eps * ry + db * ru).powi(2);
            }
            let err = (xh - plant.x).norm();
            r.rounding_ratio = r
                .rounding_ratio
                .max(err / bound.sqrt().max(f64::MIN_POSITIVE));
        }
        yw.rotate_right(1);
        yw[0] = y.to_f64();
        uw.rotate_right(1);
        uw[0] = out.u.to_f64();
        plant.advance(out.u.to_f64());
    }
    r.beta_rel = (ctl.beta_hat().unwrap().to_f64() - beta).abs() / beta.abs();
    let cert = ctl.certificate().unwrap();
    r.error_bound = cert.error_bound.to_f64();
    r.condition = cert.condition.to_f64();
    Ok(r)
}

/// y(k−j) for the window `yw` (newest first, before y(k) is pushed).
fn yw_at(yw: &[f64], j: usize, y_now: f64) -> f64 {
    if j == 0 {
        y_now
    } else {
        yw[j - 1]
    }
}

/// The paper's 𝒵₀ (2ρ+2 × l) and target row from the first l+ρ+1 outputs
/// and l+ρ inputs: column c is φ(j) = [y(j−ρ−1) … y(j−1), u(j−ρ−1) … u(j−1)],
/// j = ρ+1+c.
pub fn hankel(ys: &[f64], us: &[f64], n: usize, l: usize) -> (DMatrix<f64>, DVector<f64>) {
    let z0 = DMatrix::from_fn(2 * n, l, |r, c| {
        let j = n + c;
        if r < n {
            ys[j - n + r]
        } else {
            us[j - n + (r - n)]
        }
    });
    let target = DVector::from_fn(l, |c, _| ys[n + c]);
    (z0, target)
}

/// β̂ of the paper by batch SVD pseudo-inverse: row ρ+1 of 𝒵₁𝒵₀^†,
/// element 2ρ+2, times ρ!/T^ρ. Also returns κ₂(𝒵₀).
pub fn batch_beta(ys: &[f64], us: &[f64], rho: usize, l: usize, t: f64) -> (f64, f64) {
    let n = rho + 1;
    let (z0, target) = hankel(ys, us, n, l);
    let svd = z0.clone().svd(true, true);
    let sv = &svd.singular_values;
    let kappa = sv.max() / sv.min();
    let pinv = svd.pseudo_inverse(0.0).unwrap();
    let theta = target.transpose() * pinv;
    let fact: f64 = (1..=rho).map(|i| i as f64).product();
    (theta[2 * n - 1] * fact / t.powi(rho as i32), kappa)
}

/// κ₂ of the backward observability matrix O.
pub fn kappa_o<const RHO: usize, const N: usize, const M: usize>(t: f64) -> f64 {
    let o = Model::<f64, RHO, N, M>::new(t).unwrap().observability();
    let o = DMatrix::from_fn(M, N, |i, j| o[(i, j)]);
    let sv = o.svd(false, false).singular_values;
    sv.max() / sv.min()
}

/// A fresh, empty temporary folder for one test (`tag` keeps the tests of
/// one process apart).
pub fn tmp_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("ddfl-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The target directory cargo uses for the `ffi/` workspace.
pub fn ffi_target_dir(ffi: &std::path::Path) -> std::path::PathBuf {
    let out = std::process::Command::new(env!("CARGO"))
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--manifest-path",
        ])
        .arg(ffi.join("Cargo.toml"))
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "cargo metadata failed");
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata is JSON");
    std::path::PathBuf::from(
        meta["target_directory"]
            .as_str()
            .expect("metadata names the target directory"),
    )
}

/// Builds `ffi/` (its own workspace) as a host staticlib and returns the
/// path of `libddfl_ffi.a`, where cargo says the target directory is
/// (`CARGO_TARGET_DIR` is honoured).
pub fn ffi_staticlib() -> std::path::PathBuf {
    let ffi = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("ffi");
    let status = std::process::Command::new(env!("CARGO"))
        .args(["build", "--release", "--manifest-path"])
        .arg(ffi.join("Cargo.toml"))
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building ddfl-ffi failed");
    ffi_target_dir(&ffi).join("release/libddfl_ffi.a")
}

/// Compiles the C program `src` against the C ABI (header and staticlib
/// `lib`) with the host gcc, `-Wall -Wextra -Werror` and the README's link
/// line plus `extra`, runs it, and asserts that it exits 0 with "ok" as its
/// last line. Returns its output.
pub fn run_c_program(src: &std::path::Path, lib: &std::path::Path, extra: &[&str]) -> String {
    let include = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("ffi/include");
    let exe = src.with_extension(format!("{}exe", extra.len()));
    let gcc = std::process::Command::new("gcc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-O2", "-I"])
        .arg(include)
        .arg(src)
        .arg(lib)
        .arg("-lm")
        .args(extra)
        .arg("-o")
        .arg(&exe)
        .output()
        .expect("gcc runs");
    assert!(
        gcc.status.success(),
        "gcc {extra:?} failed:\n{}",
        String::from_utf8_lossy(&gcc.stderr)
    );
    let run = std::process::Command::new(&exe)
        .output()
        .expect("the C program runs");
    let stdout = String::from_utf8_lossy(&run.stdout).into_owned();
    assert!(
        run.status.success() && stdout.lines().last() == Some("ok"),
        "the C program failed ({extra:?}):\n{stdout}"
    );
    stdout
}
