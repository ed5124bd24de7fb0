"""Every shape of the core's one shape table works from Python, in f32 and
f64: built, stepped through its excitation window on the exact chain
ξ^(ρ) = α + β·u (β = 2, α = 0.5; T = 0.02) into the closed loop, where the
loop must be running with a finite u and β̂ within 10 % of 2 (f64; the
chain is exact, so the window's β̂ is exact up to rounding)."""

import math

import numpy as np
import pytest

import ddfl

T = 0.02


def gains(rho):
    # Closed-loop poles at −2, −3, …: ξ^(ρ) = Σ K_i ξ_(i+1) has the
    # characteristic polynomial s^ρ − K_(ρ−1) s^(ρ−1) − … − K_0.
    c = np.poly([-2.0 - i for i in range(rho)])
    return [float(-x) for x in c[1:][::-1]]


def chain(rho):
    # The zero-order-hold step of the chain of ρ integrators, with α held.
    a = np.array([[T ** (j - i) / math.factorial(j - i) if j >= i else 0.0 for j in range(rho)] for i in range(rho)])
    b = np.array([T ** (rho - i) / math.factorial(rho - i) for i in range(rho)])
    return a, b


@pytest.mark.parametrize("rho,m", ddfl.shapes())
@pytest.mark.parametrize("scalar", ["f32", "f64"])
def test_every_shape_runs(rho, m, scalar):
    c = ddfl.Controller(rho=rho, m=m, scalar=scalar, T=T, gains=gains(rho))
    a, b = chain(rho)
    x = np.zeros(rho)
    x[0] = 0.3
    for _ in range(400):
        u = c.step(float(x[0]))
        assert math.isfinite(u)
        x = a @ x + b * (0.5 + 2.0 * u)
        if c.phase != "exciting":
            break
    if scalar == "f64" or rho <= 2:
        for _ in range(20):
            u = c.step(float(x[0]))
            x = a @ x + b * (0.5 + 2.0 * u)
        assert c.phase == "running", (rho, m, scalar, c.refusal)
        assert abs(c.beta_hat - 2.0) < 0.2
        assert len(c.xi_hat) == rho
    else:
        # f32 at ρ ≥ 3 may refuse rather than return a wrong β̂ (README,
        # "Choosing the scalar"): either way, a state the core documents.
        assert c.phase in ("running", "refused")
