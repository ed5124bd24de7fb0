#!/usr/bin/env bash
# The core on an emulated Cortex-M4F (QEMU mps2-an386: the f32 controllers)
# and Cortex-M7 (mps2-an500: the f64 controllers on its double-precision
# FPU), thumbv7em-none-eabihf: instructions per step and phase for rho = 1..3
# with m = rho + 1 and 2 rho + 2, on the exact discrete chain and on the
# recorded case-1 outputs, with NaN, missed and out-of-range samples; the
# painted stack high-water; and whether every u and status is bit-identical
# to the host's (an FNV-1a hash over all samples; harness/src/probe.rs is
# the one source of all runs).
#   bash scripts/target.sh [--json FILE]
# Method: QEMU's -icount shift=7 advances virtual time by 2^7 ns per
# instruction; SysTick, clocked at the 25 MHz system clock, counts 3.2 ticks
# per instruction. Reported: round((ticks - empty-measurement ticks) / 3.2),
# resolution 1 instruction; QEMU is not cycle-accurate.
# Needs qemu-system-arm (Debian: apt-get install qemu-system-arm) and
# rustup target add thumbv7em-none-eabihf. Exit status 1 if not bit-identical.
set -euo pipefail
cd "$(dirname "$0")/.."
json=""
[ "${1:-}" = "--json" ] && json="${2:?--json needs a file}"
command -v qemu-system-arm >/dev/null || { echo "qemu-system-arm is not installed" >&2; exit 2; }
host=$(cargo run -q --release --example target_probe)
# Cortex-M4F (mps2-an386): the f32 shapes.
target=$(cd harness && timeout 120 cargo run -q --release)
# Cortex-M7 (mps2-an500): the f64 shapes, built for its double-precision FPU
# (-C target-cpu=cortex-m7) into a target directory of its own.
m7_dir=$(cd harness && cargo metadata --format-version 1 --no-deps |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')/m7
(cd harness && RUSTFLAGS="-C link-arg=-Tlink.x -C target-cpu=cortex-m7" \
    cargo build -q --release --features m7 --target-dir "$m7_dir")
target_m7=$(timeout 120 qemu-system-arm -machine mps2-an500 -cpu cortex-m7 -nographic \
    -semihosting-config enable=on,target=native -icount shift=7 \
    -kernel "$m7_dir/thumbv7em-none-eabihf/release/ddfl-target")
target="$target
$target_m7"
python3 - "$host" "$target" "$json" <<'PY'
import json, re, sys
host, target, out = sys.argv[1], sys.argv[2], sys.argv[3]
# Each machine's output block carries its own calibration.
blocks = [b for b in re.split(r"(?=calibration empty=)", target) if b.startswith("calibration")]
hosts = dict(re.findall(r"shape ([\w:]+) hash (\w+) samples", host))
doc, identical = {}, True
print("| shape | phase | calls | median instructions | max instructions |")
print("|---|---|---|---|---|")
cal = []
for block in blocks:
  empty, loop = map(int, re.search(r"calibration empty=(\d+) nop1000=(\d+)", block).groups())
  ins = lambda t, e=empty: round((t - e) / 3.2)
  cal.append(ins(loop))
  for shape, h, n, stack in re.findall(r"shape ([\w:]+) hash (\w+) samples (\d+) stack (\d+)", block):
      phases = {}
      for ph, calls, mx, med in re.findall(rf"shape {shape} phase (\w+) calls=(\d+) max=(\d+) median=(\d+)", block):
          if int(calls):
              phases[ph] = {"calls": int(calls), "max": ins(int(mx)), "median": ins(int(med))}
      for ph, p in phases.items():
          print(f"| {shape} | {ph} | {p['calls']} | {p['median']} | {p['max']} |")
      allmax = max(p["max"] for p in phases.values())
      print(f"| {shape} | all | {sum(p['calls'] for p in phases.values())} | | {allmax} |")
      same = hosts.get(shape) == h
      identical &= same
      doc[shape] = {k: {"max": v["max"], "median": v["median"]} for k, v in phases.items()}
      doc[shape]["all"] = {"max": allmax}
      doc[shape]["stack_bytes"] = int(stack)
      print(f"{shape}: {n} samples, bit-identical to the host: {'yes' if same else 'NO'}; stack high-water {stack} B")
identical &= len(hosts) == len(doc) and len(doc) > 0
print(f"calibration (M4F, M7): a 1000-iteration loop of 3 instructions = {cal} instructions")
print(f"all shapes bit-identical: {'yes' if identical else 'NO'}")
if out:
    doc["bit_identical"] = identical
    doc["stack_bytes"] = max(v["stack_bytes"] for v in doc.values() if isinstance(v, dict))
    json.dump(doc, open(out, "w"), indent=2)
sys.exit(0 if identical else 1)
PY
