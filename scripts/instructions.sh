#!/usr/bin/env bash
# Deterministic instruction counts per `step` call, per phase, for the
# paper's case 1 (rho = 2, m = 3, l = 8, f64 and f32; then robust mode, l = 12): valgrind's callgrind dumps the
# counters after every call of the probe function.
#   bash scripts/instructions.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --example instructions
# Ask cargo where it builds (CARGO_TARGET_DIR is honoured).
target=$(cargo metadata --format-version 1 --no-deps |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
(cd "$dir" && valgrind --tool=callgrind --callgrind-out-file="$dir/cg.out" \
    --collect-atstart=no --toggle-collect='instructions::ddfl_probe_step*' \
    --dump-after='instructions::ddfl_probe_step_f64' --dump-after='instructions::ddfl_probe_step_f32' \
    "$target/release/examples/instructions" 2>"$dir/valgrind.log")
python3 - "$dir" <<'PY'
import glob, os, re, statistics, sys
d = sys.argv[1]
phases = open(os.path.join(d, "instructions_phases.txt")).read().split()
def part(f):
    m = re.search(r"\.(\d+)$", f)
    return int(m.group(1)) if m else 0
counts = []
for f in sorted(glob.glob(os.path.join(d, "cg.out.*")), key=part):
    txt = open(f).read()
    m = re.search(r"^summary:\s+(\d+)", txt, re.M) or re.search(r"^totals:\s+(\d+)", txt, re.M)
    if m and part(f) > 0:
        counts.append(int(m.group(1)))
if len(counts) != len(phases):
    sys.exit(f"got {len(counts)} dumps for {len(phases)} calls")
print("| scalar | phase | calls | median instructions | max instructions |")
print("|---|---|---|---|---|")
for scalar in ["f64", "f32", "robust_f64", "robust_f32"]:
    for p in ["excitation", "handover", "running", "fault", "refused"]:
        c = [n for n, q in zip(counts, phases) if q == f"{scalar}:{p}"]
        if c:
            print(f"| {scalar} | {p} | {len(c)} | {int(statistics.median(c))} | {max(c)} |")
    c = [n for n, q in zip(counts, phases) if q.startswith(scalar + ":")]
    print(f"| {scalar} | all | {len(c)} | {int(statistics.median(c))} | {max(c)} |")
PY
