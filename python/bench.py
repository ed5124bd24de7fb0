"""Speed of the Python binding against the Rust criterion bench of the same
shape (f64, rho = 2, m = 3, running phase), timed in one run:

    python python/bench.py [--wheel PATH]

Targets (issue 22): Controller.step from Python at most 1 µs per call;
run() on 10⁶ samples at most 2× the Rust step's time per sample; the wheel
under 2 MB (given --wheel, else the installed extension's size)."""

import argparse
import pathlib
import re
import subprocess
import time

import numpy as np

import ddfl

REPO = pathlib.Path(__file__).resolve().parents[1]


def rust_step_ns():
    out = subprocess.run(
        ["cargo", "bench", "-q", "--bench", "lib", "--", "^step/ddfl_f64_r2_m3$",
         "--warm-up-time", "1", "--measurement-time", "3"],
        cwd=REPO, check=True, capture_output=True, text=True,
    ).stdout
    m = re.search(r"time:\s+\[\S+ \S+ (\S+) (\S+)", out)
    value, unit = float(m.group(1)), m.group(2)
    return value * {"ps": 1e-3, "ns": 1.0, "µs": 1e3, "us": 1e3}[unit]


def running_controller():
    c = ddfl.Controller(rho=2, m=3, T=0.02, gains=[-20.0, -10.0], l=8)
    ys = np.fromfile(REPO / "harness/data/case1_y.f32", dtype="<f4").astype(np.float64)
    for y in ys[:200]:
        c.step(y)
    assert c.phase == "running", c.phase
    return c, ys


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--wheel", type=pathlib.Path)
    a = p.parse_args()
    rust = rust_step_ns()
    c, ys = running_controller()
    n = 200_000
    seq = [float(ys[200 + i % 400]) for i in range(n)]
    step = c.step
    t0 = time.perf_counter()
    for y in seq:
        step(y)
    py_step = (time.perf_counter() - t0) / n * 1e9
    c, ys = running_controller()
    big = np.resize(ys[200:600], 1_000_000)
    t0 = time.perf_counter()
    c.run(big)
    run_ns = (time.perf_counter() - t0) / len(big) * 1e9
    if a.wheel:
        size = a.wheel.stat().st_size
        what = a.wheel.name
    else:
        ext = next(pathlib.Path(ddfl.__file__).parent.glob("_ddfl*"))
        size, what = ext.stat().st_size, ext.name
    print("| measure | value | target | met |")
    print("|---|---|---|---|")
    print(f"| Rust criterion step/ddfl_f64_r2_m3 | {rust:.1f} ns | – | – |")
    print(f"| Controller.step from Python | {py_step:.0f} ns | ≤ 1000 ns | {'yes' if py_step <= 1000 else 'no'} |")
    print(f"| run() on 10⁶ samples, per sample | {run_ns:.1f} ns ({run_ns / rust:.2f} × Rust) | ≤ 2 × | {'yes' if run_ns <= 2 * rust else 'no'} |")
    print(f"| size of {what} | {size / 1e6:.2f} MB | < 2 MB | {'yes' if size < 2e6 else 'no'} |")


if __name__ == "__main__":
    main()
