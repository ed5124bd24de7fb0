"""`simulate` on every shipped scenario: each role's trace has a column per
trace-file column, one value per sample, and the metrics dict."""

import numpy as np
import pytest

import ddfl

import pathlib

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = sorted((REPO / "scenarios").glob("*.toml")) + sorted(
    (REPO / "scenarios/family").glob("*.toml")
)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_simulate_runs_every_shipped_scenario(path):
    out = ddfl.simulate(str(path))
    assert "ddfl" in out
    for role, r in out.items():
        tr = r["trace"]
        n = len(tr["t"])
        assert n > 0
        for name in ("y", "u", "xi1"):
            assert isinstance(tr[name], np.ndarray) and tr[name].shape == (n,)
        assert len(tr["phase"]) == n
        assert "xi_norm_max_last_third" in r["metrics"]


def test_a_dict_is_a_scenario(repo):
    tomllib = pytest.importorskip("tomllib")

    d = tomllib.loads((repo / "scenarios/case1_expr.toml").read_text())
    a = ddfl.simulate(d)["ddfl"]["trace"]["u"]
    b = ddfl.simulate(str(repo / "scenarios/case1_expr.toml"))["ddfl"]["trace"]["u"]
    assert np.array_equal(a, b)


def test_study_returns_the_rows(repo):
    rows = ddfl.study([str(repo / "scenarios/noise_case2.toml")], sigmas=[1e-3], seeds=2, duration=5.0)
    assert {r["contender"] for r in rows} >= {"robust", "adrc_b0_w10", "exact_fl"}
    assert all(r["seed"] in (1, 2) for r in rows)
    assert all("beta_tracking_error" in r for r in rows)
