"""Bad input gives a clear exception or the core's documented safe output,
never a crash."""

import math

import numpy as np
import pytest

import ddfl

PAPER = dict(T=0.02, gains=[-20.0, -10.0], l=8)


@pytest.mark.parametrize("scalar", ["f32", "f64"])
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), float("-inf")])
def test_non_finite_y_is_a_faulty_sample_with_a_finite_u(scalar, bad):
    c = ddfl.Controller(rho=2, m=3, scalar=scalar, **PAPER)
    for _ in range(20):
        c.step(0.1)
    u = c.step(bad)
    assert math.isfinite(u)
    assert c.fault == "non_finite"
    assert c.diagnostics["rejected"] >= 1


def test_wrong_types_raise_type_error():
    c = ddfl.Controller(rho=2, m=3, **PAPER)
    with pytest.raises(TypeError):
        c.step("1.0")
    with pytest.raises(TypeError):
        c.step(None)
    with pytest.raises(TypeError):
        ddfl.Controller(rho="two", m=3, **PAPER)


def test_an_unknown_setting_is_a_type_error_naming_it():
    with pytest.raises(TypeError, match="gainz"):
        ddfl.Controller(rho=2, m=3, T=0.02, gainz=[-20.0, -10.0])


@pytest.mark.parametrize(
    "settings,text",
    [
        (dict(T=-0.02, gains=[-20.0, -10.0], l=8), "sample period"),
        (dict(T=0.02, gains=[-20.0], l=8), "gain"),
        (dict(T=0.02, gains=[-20.0, -10.0], l=8, u_min=1.0, u_max=-1.0), "limit"),
        (dict(T=0.02, gains=[-20.0, -10.0], mode="robust"), "m"),
    ],
)
def test_an_invalid_setting_is_a_value_error_with_the_core_text(settings, text):
    with pytest.raises(ValueError, match=text):
        ddfl.Controller(rho=2, m=3 if settings.get("mode") != "robust" else None, **settings)


def test_an_unsupported_shape_lists_the_table():
    with pytest.raises(ValueError, match="supported"):
        ddfl.Controller(rho=5, m=6, **PAPER)
    with pytest.raises(ValueError, match="scalar|f16"):
        ddfl.Controller(rho=2, m=3, scalar="f16", **PAPER)


def test_run_checks_dtype_and_shape():
    c = ddfl.Controller(rho=2, m=3, **PAPER)
    with pytest.raises(TypeError):
        c.run(np.zeros(10, dtype=np.float32))
    with pytest.raises(TypeError):
        c.run(np.zeros((10, 2)))
    with pytest.raises(TypeError):
        c.run([0.0, 1.0])
    assert c.run(np.zeros(0)).shape == (0,)
    # A non-contiguous view is refused with a clear error, not misread.
    with pytest.raises((TypeError, ValueError)):
        c.run(np.zeros(20)[::2])


def test_simulate_errors_name_the_field(repo):
    text = (repo / "scenarios/case1_expr.toml").read_text().replace("T = 0.02", "T = -1.0")
    with pytest.raises(ValueError, match="T"):
        ddfl.simulate(text)
    with pytest.raises(ValueError, match="plant"):
        ddfl.simulate({"name": "x", "duration": 1.0})
    with pytest.raises(TypeError):
        ddfl.simulate(42)
