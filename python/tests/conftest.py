"""Shared paths and the Rust side's reference values, computed at test time
(never copied into the tests)."""

import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def probe_hashes():
    """`cargo run --release --example target_probe`: {shape:stream: hash}."""
    out = subprocess.run(
        ["cargo", "run", "-q", "--release", "--example", "target_probe"],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    hashes = {}
    for line in out.splitlines():
        # shape f32_r2_m3:case1 hash 0123456789abcdef samples 600
        parts = line.split()
        hashes[parts[1]] = int(parts[3], 16)
    return hashes
