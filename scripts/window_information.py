#!/usr/bin/env python3
"""How much a short open-loop window can say about β at low SNR: the
paper's regression against an integral-form one, by Monte Carlo.

Both fit β on the same window (the robust default l = 2·(2ρ + 2) rows,
l + ρ + 2 samples; the case-1 file's l = 8), open loop from the file's
initial state under the default excitation (unit Gaussian clipped at ±4),
with y = ξ₁ + white noise of σ (absolute units):

- paper: y(j) on y(j−ρ−1 … j−1) and u(j−ρ−1 … j−1) (Proposition 1, the
  core's regression; β = the coefficient of u(j−1)·ρ!/T^ρ);
- integral: y(j) on a polynomial of degree ρ in j (the initial state and a
  constant α), the trapezoidal i-fold integrals of y for i = 1 … ρ (α
  linear in ξ) and the exact ρ-fold integral of the zero-order-hold input
  (β): the same 2ρ + 2 unknowns, with the noise in the target white
  rather than differenced ρ + 1 times.

Prints the median and the interquartile range of each β̂ over the seeds.
The plants are typed in from the scenario files named below (RK4, ten
steps per sample). Usage:

    python3 scripts/window_information.py [--seeds 200]

Needs numpy. docs/decisions.md ("An integral-form window") has the table.
"""
import argparse
import math

import numpy as np


def micro_stage(x, u):  # scenarios/family/r2_micro_stage.toml
    return np.array([x[1], 400 * x[0] + 1e8 * x[0] ** 3 - 2 * x[1] + 0.5 * u])


def paper_case1(z, u):  # scenarios/noise_case1.toml (sim-host/src/plants/paper.rs)
    alpha = -math.sin(z[0]) + 2 * z[1] + z[2] ** 2
    beta = 2 + 0.3 * math.sin(z[0])
    return np.array([z[1], alpha + beta * u, z[3], -z[2] + 0.5 * (1 - z[2] ** 2) * z[3] + z[0]])


def two_masses(x, u):  # scenarios/family/r4_two_masses.toml
    return np.array(
        [x[1], x[2], x[3], -2 * x[0] - 0.5 * x[2] + 0.2 * math.sin(x[4]) - 0.5 * u, -0.5 * x[4] + x[0]]
    )


# name, rhs, initial state, ρ, T, window samples, β(0), noise levels
PLANTS = [
    ("r2_micro_stage", micro_stage, [1e-3, 0.0], 2, 0.002, 16, 0.5, (0.0, 1e-6, 1e-5)),
    ("noise_case1", paper_case1, [1.0, 0.0, 2.5, 0.0], 2, 0.02, 12, 2 + 0.3 * math.sin(1.0), (0.0, 1e-4, 1e-3, 1e-2)),
    ("r4_two_masses", two_masses, [0.3, 0, 0, 0, 0.0], 4, 0.02, 26, -0.5, (0.0, 1e-5, 1e-4, 1e-3)),
]


def step(rhs, x, u, t, n=10):
    h = t / n
    for _ in range(n):
        k1 = rhs(x, u)
        k2 = rhs(x + h / 2 * k1, u)
        k3 = rhs(x + h / 2 * k2, u)
        k4 = rhs(x + h * k3, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def window(rhs, x0, t, n, sigma, rng):
    x = np.array(x0, dtype=float)
    ys, us = [], []
    for _ in range(n):
        ys.append(x[0] + sigma * rng.standard_normal())
        u = float(np.clip(rng.standard_normal(), -4.0, 4.0))
        us.append(u)
        x = step(rhs, x, u, t)
    ys.append(x[0] + sigma * rng.standard_normal())
    return np.array(ys), np.array(us)


def paper_fit(y, u, rho, t):
    rows = [np.r_[y[j - rho - 1 : j], u[j - rho - 1 : j]] for j in range(rho + 1, len(y))]
    c = np.linalg.lstsq(np.array(rows), y[rho + 1 :], rcond=None)[0]
    return c[-1] * math.factorial(rho) / t**rho


def integral_fit(y, u, rho, t):
    n = len(y)
    j = np.arange(n, dtype=float)
    cols = [j**p for p in range(rho + 1)]
    s = y.copy()
    for _ in range(rho):
        nxt = np.zeros(n)
        nxt[1:] = np.cumsum(t * (s[1:] + s[:-1]) / 2)
        s = nxt
        cols.append(s)
    # The ρ-fold integral at j·T of u held over [k·T, (k+1)·T), k < j.
    w = np.zeros(n)
    for jj in range(n):
        k = np.arange(min(jj, len(u)))
        w[jj] = np.sum(u[k] * ((jj - k) ** rho - (jj - k - 1) ** rho)) * t**rho / math.factorial(rho)
    cols.append(w)
    c = np.linalg.lstsq(np.column_stack(cols), y, rcond=None)[0]
    return c[-1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=200)
    args = ap.parse_args()
    print("| plant | β(0) | σ | paper: median | paper: IQR | integral: median | integral: IQR | IQR ratio |")
    print("|---|---|---|---|---|---|---|---|")
    for name, rhs, x0, rho, t, n, beta, sigmas in PLANTS:
        for sigma in sigmas:
            rng = np.random.default_rng(1)
            bp, bi = [], []
            for _ in range(args.seeds):
                y, u = window(rhs, x0, t, n, sigma, rng)
                bp.append(paper_fit(y, u, rho, t))
                bi.append(integral_fit(y, u, rho, t))
            iqr = lambda v: np.subtract(*np.percentile(v, [75, 25]))
            ratio = iqr(bp) / iqr(bi) if iqr(bi) > 0 else float("nan")
            print(
                f"| {name} | {beta:.3g} | {sigma:g} | {np.median(bp):.3g} | {iqr(bp):.3g} "
                f"| {np.median(bi):.3g} | {iqr(bi):.3g} | {ratio:.3g} |"
            )


if __name__ == "__main__":
    main()
