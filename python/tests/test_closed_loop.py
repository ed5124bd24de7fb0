"""A closed loop written in Python: the paper's case 1 integrated by RK4 in
Python (the simulator's scheme: 20 substeps of 1 ms per T = 0.02, the input
held) driving `Controller.step`, against the Rust simulator on the same
scenario (scenarios/case1_expr.toml). Both evaluate the same expressions
in f64 with the same operations, up to the association of sums, so the
trajectories differ by rounding only: the closed loop is stable (the paper's
Theorem), and a rounding difference of 1e-16 stays far below the 1e-9 the
test allows on β̂, the band (max ‖ξ‖ over the last third), the ‖η‖ range
over the last half, and every sample of y and u."""

import numpy as np

import ddfl
from case1_plant import T, rk4


def python_loop(seconds):
    c = ddfl.Controller(rho=2, m=3, T=T, gains=[-20.0, -10.0], l=8)
    z = [1.0, 0.0, 2.5, 0.0]
    ys, us, zs = [], [], []
    n = int(round(seconds / T))
    for k in range(n):
        y = z[0]
        u = c.step(y)
        ys.append(y)
        us.append(u)
        zs.append(z)
        if k + 1 < n:
            z = rk4(z, u, T)
    return np.array(ys), np.array(us), np.array(zs), c.beta_hat


def band_and_eta(zs):
    n = len(zs)
    xi = np.linalg.norm(zs[:, :2], axis=1)
    eta = np.linalg.norm(zs[:, 2:], axis=1)
    return xi[(2 * n) // 3 :].max(), eta[n // 2 :].min(), eta[n // 2 :].max()


def test_a_python_closed_loop_matches_the_simulator(repo):
    sim = ddfl.simulate(str(repo / "scenarios/case1_expr.toml"))["ddfl"]
    tr = sim["trace"]
    seconds = len(tr["t"]) * T
    ys, us, zs, beta = python_loop(seconds)
    assert len(ys) == len(tr["y"])
    scale_y, scale_u = np.abs(tr["y"]).max(), np.abs(tr["u"]).max()
    assert np.abs(ys - tr["y"]).max() <= 1e-9 * scale_y
    assert np.abs(us - tr["u"]).max() <= 1e-9 * scale_u
    assert abs(beta - sim["metrics"]["beta_hat"]) <= 1e-9 * abs(beta)
    sim_z = np.column_stack([tr["xi1"], tr["xi2"], tr["eta1"], tr["eta2"]])
    for a, b in zip(band_and_eta(zs), band_and_eta(sim_z)):
        assert abs(a - b) <= 1e-9 * abs(b)
    # The Rust metrics are these definitions.
    band, eta_min, eta_max = band_and_eta(sim_z)
    m = sim["metrics"]
    assert abs(band - m["xi_norm_max_last_third"]) <= 1e-12 * band
    assert abs(eta_min - m["eta_norm_min_last_half"]) <= 1e-12 * eta_min
    assert abs(eta_max - m["eta_norm_max_last_half"]) <= 1e-12 * eta_max
