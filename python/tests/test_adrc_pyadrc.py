"""The simulator's ADRC (the baseline every comparison of the noise study
rests on) against a third-party implementation, pyadrc's StateSpace
(G. Herbst's discrete linear ADRC), on the paper's case 1.

Both are the current-estimator form of the linear ESO on the zero-order-hold
chain x̂(k) = x̂⁻(k) + L·(y(k) − x̂⁻₀(k)), x̂⁻(k+1) = A·x̂(k) + B·b0·u(k), with
all observer poles at z = exp(−ω_o·T), and the law u = (K·x̂_ξ − x̂_α)/b0 on
x̂(k). pyadrc's second-order tuning is K = (−ω_c², −2ω_c) and ω_o =
k_eso·ω_c; the scenario's gains are set to match (ω_c = 5, k_eso = 4:
K = (−25, −10), ω_o = 20 rad/s), b0 = 2 (`[baselines] adrc_b0`), and
pyadrc's observer starts at (y(0), 0, 0), as the simulator's does (A⁻¹
leaves that vector unchanged). The two differ only in the order of the
floating-point operations (pyadrc: matrix products (I − LC)A and
B − LCB formed once), so over this stable loop u agrees to rounding: the
test allows 1e-9 of max |u|."""

import numpy as np
import pytest

import ddfl
from case1_plant import T, rk4

pyadrc = pytest.importorskip("pyadrc")

W_CL, K_ESO, B0 = 5.0, 4.0, 2.0


def scenario(repo):
    text = (repo / "scenarios/case1_expr.toml").read_text()
    text = text.replace("gains = [-20.0, -10.0]", f"gains = [{-W_CL**2}, {-2 * W_CL}]")
    return text + f"\n[baselines]\noracle = false\nadrc_b0 = {B0}\nadrc_omega_o = {K_ESO * W_CL}\n"


def test_the_simulators_adrc_is_pyadrcs(repo):
    sim = ddfl.simulate(scenario(repo))["adrc_b0"]["trace"]
    n = len(sim["u"])
    z = [1.0, 0.0, 2.5, 0.0]
    ctl = pyadrc.StateSpace(2, T, B0, W_CL, K_ESO, eso_init=(z[0], 0.0, 0.0))
    u_prev, us = 0.0, []
    for k in range(n):
        u = ctl(z[0], u_prev, 0.0)
        us.append(u)
        z = rk4(z, u, T)
        u_prev = u
    us = np.array(us)
    gap = np.abs(us - sim["u"]).max()
    print(f"max |u_pyadrc - u_sim| = {gap:.3e} (max |u| = {np.abs(sim['u']).max():.3e})")
    assert gap <= 1e-9 * np.abs(sim["u"]).max(), gap


def test_a_different_observer_bandwidth_is_seen(repo):
    # The comparison can fail: pyadrc at another k_eso does not match.
    sim = ddfl.simulate(scenario(repo))["adrc_b0"]["trace"]
    z = [1.0, 0.0, 2.5, 0.0]
    ctl = pyadrc.StateSpace(2, T, B0, W_CL, 1.1 * K_ESO, eso_init=(z[0], 0.0, 0.0))
    u_prev, us = 0.0, []
    for _ in range(len(sim["u"])):
        u = ctl(z[0], u_prev, 0.0)
        us.append(u)
        z = rk4(z, u, T)
        u_prev = u
    assert np.abs(np.array(us) - sim["u"]).max() > 1e-3
