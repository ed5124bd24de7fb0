"""The Python controller is the firmware's: the recorded case-1 stream of
the target harness (harness/data/case1_y.f32, with its NaN burst, missed and
out-of-range samples) gives the same FNV-1a hash of every u, phase and
fault as `examples/target_probe.rs` (harness/src/probe.rs), which
scripts/target.sh compares with the emulated Cortex-M4F and M7."""

import numpy as np
import pytest

import ddfl

FNV_OFFSET = 0xCBF29CE484222325
FNV_PRIME = 0x00000100000001B3
FAULTS = {None: 0, "non_finite": 1, "implausible": 2, "missed": 3, "anomaly": 4}


def fnv(h, data):
    for b in data:
        h ^= b
        h = (h * FNV_PRIME) & 0xFFFFFFFFFFFFFFFF
    return h


def probe(repo, scalar, robust):
    """harness/src/probe.rs's run_probe for ρ = 2, m = 3 on the recorded
    stream: K from the poles −2, −3, y bounds ±10, l = 8 (paper) or robust
    mode with the prior [0.2, 20] and an exploration and a forgetting time
    of 4 s."""
    settings = dict(T=0.02, gains=[-6.0, -5.0], y_min=-10.0, y_max=10.0)
    if robust:
        settings.update(
            mode="robust",
            beta_sign=1,
            beta_min=0.2,
            beta_max=20.0,
            exploration_time=4.0,
            forgetting_time=4.0,
        )
    else:
        settings.update(l=8)
    c = ddfl.Controller(rho=2, m=3, scalar=scalar, **settings)
    ys = np.fromfile(repo / "harness/data/case1_y.f32", dtype="<f4").astype(np.float64)
    h = FNV_OFFSET
    was_exciting, prev_handover = True, False
    for k in range(600):
        y = ys[k % len(ys)]
        if 200 <= k <= 204:
            y = float("nan")
        elif k in (300, 301, 450):
            y = 1e6
        u = c.step_missed() if k % 97 == 96 else c.step(y)
        phase = c.phase
        if phase == "exciting":
            code = 0
        elif was_exciting or (robust and prev_handover):
            code = 1
        elif phase == "running" and c.fault is None:
            code = 2
        else:
            code = 3
        prev_handover = was_exciting and code == 1
        was_exciting = phase == "exciting"
        h = fnv(h, np.float64(u).tobytes())
        h = fnv(h, bytes([code, FAULTS[c.fault]]))
    if c.beta_hat is not None:
        h = fnv(h, np.float64(c.beta_hat).tobytes())
    return h


@pytest.mark.parametrize(
    "scalar,robust,shape",
    [
        ("f32", False, "f32_r2_m3"),
        ("f64", False, "f64_r2_m3"),
        ("f32", True, "f32_r2_m3_robust"),
        ("f64", True, "f64_r2_m3_robust"),
    ],
)
def test_the_recorded_stream_gives_the_firmware_bits(repo, probe_hashes, scalar, robust, shape):
    assert probe(repo, scalar, robust) == probe_hashes[f"{shape}:case1"]


def test_a_changed_bit_changes_the_hash(repo, probe_hashes):
    # The check can fail: the f32 controller's hash is not the f64's.
    assert probe(repo, "f32", False) != probe_hashes["f64_r2_m3:case1"]


def test_run_is_step_by_step(repo):
    ys = np.fromfile(repo / "harness/data/case1_y.f32", dtype="<f4").astype(np.float64)
    ys[100:105] = np.nan
    for scalar in ("f32", "f64"):
        a = ddfl.Controller(rho=2, m=3, scalar=scalar, T=0.02, gains=[-20.0, -10.0], l=8)
        b = ddfl.Controller(rho=2, m=3, scalar=scalar, T=0.02, gains=[-20.0, -10.0], l=8)
        u, phase, beta = a.run(ys, full=True)
        ref = [b.step_missed() if np.isnan(y) else b.step(y) for y in ys]
        assert np.array_equal(u.view(np.uint64), np.array(ref).view(np.uint64))
        assert phase.dtype == np.uint8 and beta.dtype == np.float64
        assert a.beta_hat == b.beta_hat


def test_beta_filter_is_robust_modes_and_in_the_prior(repo):
    ys = np.fromfile(repo / "harness/data/case1_y.f32", dtype="<f4").astype(np.float64)
    settings = dict(T=0.02, gains=[-6.0, -5.0], y_min=-10.0, y_max=10.0)
    paper = ddfl.Controller(rho=2, m=3, l=8, **settings)
    robust = ddfl.Controller(
        rho=2, m=3, mode="robust", beta_sign=1, beta_min=0.2, beta_max=20.0, **settings
    )
    for y in ys[:600]:
        paper.step(float(y))
        robust.step(float(y))
    assert paper.beta_filter is None
    assert robust.phase == "running"
    # The filter's β starts in the prior's lower half and moves towards the
    # accepted β̂ inside the prior, with the declared sign.
    assert 0.2 <= robust.beta_filter <= 20.0
    # Within the exploration time the dither has its full amplitude (the
    # excitation's level, 1) or less, as β̂'s standard error allows.
    assert paper.dither_amplitude is None
    assert 0.0 < robust.dither_amplitude <= 1.0
