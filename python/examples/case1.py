"""The paper's case 1 from Python: the plant integrated with RK4 here, the
controller the firmware's (ddfl.Controller, f64). Saves y, u and β̂ against
t and the η phase portrait as a PNG.

    python python/examples/case1.py [--out case1.png] [--seconds 15]
"""

import argparse
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ddfl  # noqa: E402

T = 0.02
SUBSTEPS = 20


def rhs(z, u):
    x1, x2, e1, e2 = z
    return [
        x2,
        -math.sin(x1) + 2 * x2 + e1**2 + (2 + 0.3 * math.sin(x1)) * u,
        e2,
        -e1 + 0.5 * (1 - e1**2) * e2 + x1,
    ]


def rk4(z, u, duration):
    h = duration / SUBSTEPS
    for _ in range(SUBSTEPS):
        k1 = rhs(z, u)
        k2 = rhs([a + 0.5 * h * b for a, b in zip(z, k1)], u)
        k3 = rhs([a + 0.5 * h * b for a, b in zip(z, k2)], u)
        k4 = rhs([a + h * b for a, b in zip(z, k3)], u)
        z = [a + h / 6.0 * (b + 2.0 * c + 2.0 * d + e) for a, b, c, d, e in zip(z, k1, k2, k3, k4)]
    return z


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="case1.png")
    p.add_argument("--seconds", type=float, default=15.0)
    a = p.parse_args()
    c = ddfl.Controller(rho=2, m=3, T=T, gains=[-20.0, -10.0], l=8)
    z = [1.0, 0.0, 2.5, 0.0]
    rows = []
    for k in range(int(round(a.seconds / T))):
        u = c.step(z[0])
        rows.append((k * T, z[0], u, c.beta_hat if c.beta_hat is not None else np.nan, z[2], z[3]))
        z = rk4(z, u, T)
    t, y, u, beta, e1, e2 = np.array(rows).T
    fig, ax = plt.subplots(2, 2, figsize=(10, 6.5))
    ax[0, 0].plot(t, y)
    ax[0, 0].set(xlabel="t (s)", ylabel="y = ξ₁", title="output")
    ax[0, 1].plot(t, u)
    ax[0, 1].set(xlabel="t (s)", ylabel="u", title="input")
    ax[1, 0].plot(t, beta, label="β̂")
    ax[1, 0].axhline(2.0, color="gray", ls=":", label="β at ξ = 0")
    ax[1, 0].set(xlabel="t (s)", ylabel="β̂", title="identified input gain")
    ax[1, 0].legend()
    ax[1, 1].plot(e1, e2)
    ax[1, 1].set(xlabel="η₁", ylabel="η₂", title="zero dynamics: the limit cycle")
    for x in ax.flat:
        x.grid(alpha=0.3)
    fig.suptitle(f"ddfl from Python: the paper's case 1 (T = {T} s, β̂ = {c.beta_hat:.4f})")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print(f"β̂ = {c.beta_hat:.6f}; max |ξ| over the last third = {np.abs(y[2 * len(y) // 3:]).max():.3e}; wrote {a.out}")


if __name__ == "__main__":
    main()
