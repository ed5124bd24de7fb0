"""The paper's case 1 in Python, integrated as the simulator does (RK4, 20
substeps of 1 ms per T = 0.02, the input held over the period): the plant
of scenarios/case1_expr.toml, for the tests that drive it from Python."""

import math

T = 0.02
SUBSTEPS = 20
Z0 = [1.0, 0.0, 2.5, 0.0]


def rhs(z, u):
    x1, x2, e1, e2 = z
    return [
        x2,
        -math.sin(x1) + 2 * x2 + e1**2 + (2 + 0.3 * math.sin(x1)) * u,
        e2,
        -e1 + 0.5 * (1 - e1**2) * e2 + x1,
    ]


def rk4(z, u, duration=T):
    h = duration / SUBSTEPS
    for _ in range(SUBSTEPS):
        k1 = rhs(z, u)
        k2 = rhs([a + 0.5 * h * b for a, b in zip(z, k1)], u)
        k3 = rhs([a + 0.5 * h * b for a, b in zip(z, k2)], u)
        k4 = rhs([a + h * b for a, b in zip(z, k3)], u)
        z = [a + h / 6.0 * (b + 2.0 * c + 2.0 * d + e) for a, b, c, d, e in zip(z, k1, k2, k3, k4)]
    return z
