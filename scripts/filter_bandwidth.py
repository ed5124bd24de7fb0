#!/usr/bin/env python3
"""Robust mode's steady-state filter bandwidth for a plant, with the derived
α drift (core/src/observer.rs): q = 0.2·(|β|·a)²·ω_c, ω_c = |K₀|^{1/ρ}.

The model is the core's: the extended chain (ξ₁ … ξ_ρ, α) behind a
zero-order hold of period T, α a random walk of intensity q, y = ξ₁ + v with
v white of variance σ². Prints the steady-state Kalman filter's poles as
continuous rates −ln|λ|/T (rad/s), to set beside an ADRC's ω_o.

    python3 scripts/filter_bandwidth.py --beta 100 --k0 600 --rho 2 --T 1e-3 --sigma 1e-4

Needs numpy and scipy.
"""
import argparse

import numpy as np
import scipy.linalg as sl


def poles(q, sigma, t, rho):
    n = rho + 1
    ac = np.diag(np.ones(n - 1), 1)
    g = np.zeros((n, 1))
    g[-1] = 1.0
    # Van Loan: the exact discretization of the process noise.
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n] = -ac
    m[:n, n:] = q * (g @ g.T)
    m[n:, n:] = ac.T
    e = sl.expm(m * t)
    ad = e[n:, n:].T
    qd = ad @ e[:n, n:]
    c = np.zeros((1, n))
    c[0, 0] = 1.0
    p = sl.solve_discrete_are(ad.T, c.T, qd, np.array([[sigma**2]]))
    gain = p @ c.T / (c @ p @ c.T + sigma**2)
    lam = np.linalg.eigvals((np.eye(n) - gain @ c) @ ad)
    return np.sort(-np.log(np.abs(lam)) / t)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beta", type=float, required=True, help="|β| (or the prior's log centre)")
    ap.add_argument("--a", type=float, default=1.0, help="the excitation's level (default 1)")
    ap.add_argument("--k0", type=float, required=True, help="|K₀|, the first gain")
    ap.add_argument("--rho", type=int, required=True)
    ap.add_argument("--T", type=float, required=True, help="sample period (s)")
    ap.add_argument("--sigma", type=float, required=True, help="noise σ (units of y)")
    ap.add_argument("--q", type=float, help="α drift instead of the derived one")
    args = ap.parse_args()
    omega_c = args.k0 ** (1.0 / args.rho)
    q = args.q if args.q is not None else 0.2 * (args.beta * args.a) ** 2 * omega_c
    print(f"q = {q:.4g}, ω_c = {omega_c:.4g} rad/s")
    print("filter poles (rad/s):", ", ".join(f"{x:.4g}" for x in poles(q, args.sigma, args.T, args.rho)))


if __name__ == "__main__":
    main()
