#!/usr/bin/env bash
# The core on an emulated Cortex-M4F (QEMU mps2-an386: the f32 controllers)
# and Cortex-M7 (mps2-an500: the f64 controllers on its double-precision
# FPU), thumbv7em-none-eabihf: instructions per step and phase for rho = 1..3
# with m = rho + 1 and 2 rho + 2 and for robust mode at rho = 2, 3, 4
# (m = 3, 12, 15), on the exact discrete chain and on the recorded case-1
# outputs, with NaN, missed and out-of-range samples; the
# painted stack high-water; and whether every u and status is bit-identical
# to the host's (an FNV-1a hash over all samples; harness/src/probe.rs is
# the one source of all runs).
#   bash scripts/target.sh [--check] [--json FILE] [--markdown]
# Builds: "speed" (the recommended firmware build, checked: opt-level 3,
# ddfl-core's feature vsqrt; harness/Cargo.toml) on the M4F and the M7, and
# "size" (opt-level "s", no vsqrt: the crate without unsafe) on the M4F.
# --check: also exit 1 unless the speed build's f32 rho = 2, m = 3 (the
# paper's shape) meets the targets, in thumb instructions per call (max over
# the calls): running <= 250, excitation <= 1000, every phase <= 1500; and
# the same shape in robust mode (issue 21's targets, on both streams):
# running median <= 450 and max <= 650, every phase <= 1500. The limits can
# be overridden (to see the check fail) with
# DDFL_TARGET_LIMITS="running=250,excitation=1000,all=1500,robust_median=450,robust_max=650".
# --json FILE: {"<shape>": {"<phase>": {"max": N, "median": N}, ...},
# "bit_identical": bool, "stack_bytes": N} with shapes named like the
# benches (f32_r2_m3) and phases excitation, handover, running, fault, all
# (each the larger over the two streams); "streams" has the per-stream
# figures and stacks, "size_build" the opt-level "s" build's.
# --markdown: print only the per-shape tables of docs/performance.md (speed
# build f32 on the M4F, f64 on the M7; size build f32 on the M4F).
# Method: QEMU's -icount shift=7 advances virtual time by 2^7 ns per
# instruction; SysTick, clocked at the 25 MHz system clock, counts 3.2 ticks
# per instruction. Reported: round((ticks - empty-measurement ticks) / 3.2),
# resolution 1 instruction; QEMU is not cycle-accurate.
# Needs qemu-system-arm (Debian: apt-get install qemu-system-arm) and
# rustup target add thumbv7em-none-eabihf. Exit status 1 if any build is not
# bit-identical (or, with --check, a target is exceeded).
set -euo pipefail
cd "$(dirname "$0")/.."
json="" check=0 markdown=0
while [ $# -gt 0 ]; do
    case "$1" in
    --json) json="${2:?--json needs a file}"; shift 2 ;;
    --check) check=1; shift ;;
    --markdown) markdown=1; shift ;;
    *) echo "usage: $0 [--check] [--json FILE] [--markdown]" >&2; exit 2 ;;
    esac
done
command -v qemu-system-arm >/dev/null || { echo "qemu-system-arm is not installed" >&2; exit 2; }
host=$(cargo run -q --release --example target_probe)
target_dir=$(cd harness && cargo metadata --format-version 1 --no-deps |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
qemu() { # machine, cpu, elf
    timeout 120 qemu-system-arm -machine "$1" -cpu "$2" -nographic \
        -semihosting-config enable=on,target=native -icount shift=7 -kernel "$3"
}
elf() { echo "$target_dir/$1/thumbv7em-none-eabihf/release/ddfl-target"; }
# speed, M4F (the f32 shapes) and M7 (the f64 shapes, built for its
# double-precision FPU with -C target-cpu=cortex-m7).
(cd harness && cargo build -q --release --features vsqrt --target-dir "$target_dir/speed")
(cd harness && RUSTFLAGS="-C link-arg=-Tlink.x -C target-cpu=cortex-m7" \
    cargo build -q --release --features m7 --target-dir "$target_dir/m7")
# size, M4F: no unsafe, opt-level "s".
(cd harness && cargo build -q --release --target-dir "$target_dir/size" \
    --config 'profile.release.opt-level="s"')
speed="$(qemu mps2-an386 cortex-m4 "$(elf speed)")
$(qemu mps2-an500 cortex-m7 "$(elf m7)")"
size=$(qemu mps2-an386 cortex-m4 "$(elf size)")
python3 - "$host" "$speed" "$size" "$json" "$check" "${DDFL_TARGET_LIMITS:-}" "$markdown" <<'PY'
import contextlib, io, json, re, sys
host, speed, size, out, check, limits, markdown = sys.argv[1:8]
hosts = dict(re.findall(r"shape ([\w:]+) hash (\w+) samples", host))
# The targets (the defaults the header lists), with DDFL_TARGET_LIMITS's
# over them (a partial override keeps the rest).
limits = {"running": 250, "excitation": 1000, "all": 1500, "robust_median": 450, "robust_max": 650} | {
    k: int(v) for k, v in (kv.split("=") for kv in limits.split(",") if kv)}

def parse(target, label):
    """Prints the table of one build; returns (doc, identical)."""
    # Each machine's output block carries its own calibration.
    blocks = [b for b in re.split(r"(?=calibration empty=)", target) if b.startswith("calibration")]
    doc, identical, cal = {}, True, []
    print(f"\n{label}\n")
    print("| shape | phase | calls | median instructions | max instructions |")
    print("|---|---|---|---|---|")
    notes = []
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
            same = hosts.get(shape) == h
            identical &= same
            doc[shape] = {k: {"max": v["max"], "median": v["median"]} for k, v in phases.items()}
            doc[shape]["stack_bytes"] = int(stack)
            notes.append(f"{shape}: {n} samples, bit-identical to the host: {'yes' if same else 'NO'}; stack high-water {stack} B")
    print()
    print("\n".join(notes))
    print(f"calibration: a 1000-iteration loop of 3 instructions = {cal} instructions")
    return doc, identical

# With --markdown the per-phase tables are not printed (only the docs' tables).
quiet = contextlib.redirect_stdout(io.StringIO()) if markdown == "1" else contextlib.nullcontext()
with quiet:
    doc, identical = parse(speed, "speed build (opt-level 3, vsqrt; M4F f32, M7 f64)")
    size_doc, size_identical = parse(size, 'size build (opt-level "s", no vsqrt; M4F f32)')
identical &= set(doc) == set(hosts)
identical &= size_identical and set(size_doc) == {s for s in hosts if s.startswith("f32")}
def shape_table(title, streams, prefix):
    """One docs table: a row per shape and stream."""
    print(f"\n{title}\n")
    print("| shape (stream) | excitation max | hand-over max | running median / max | fault max | all max | stack |")
    print("|---|---|---|---|---|---|---|")
    get = lambda p, ph, k: str(p[ph][k]) if ph in p else "–"
    for key, p in streams.items():
        if not key.startswith(prefix):
            continue
        shape, stream = key.split(":")
        running = f"{p['running']['median']} / {p['running']['max']}" if "running" in p else "– (refused)"
        print(f"| {shape} ({stream}) | {get(p, 'excitation', 'max')} | {get(p, 'handover', 'max')} | {running} "
              f"| {get(p, 'fault', 'max')} | {get(p, 'all', 'max')} | {p['stack_bytes']} B |")

if markdown == "1":
    shape_table("Speed build (opt-level 3, `vsqrt`), f32 on the Cortex-M4F:", doc, "f32")
    shape_table("Speed build, f64 on the Cortex-M7:", doc, "f64")
    shape_table('Size build (opt-level "s", no `vsqrt`), f32 on the Cortex-M4F:', size_doc, "f32")
print(f"\nall shapes of all builds bit-identical: {'yes' if identical else 'NO'}")
failed = []
if check == "1":
    # (shapes, phase, statistic, limit key): the paper's shape, then robust mode.
    checks = [(("f32_r2_m3:chain", "f32_r2_m3:case1"), ph, "max", ph)
              for ph in ("running", "excitation", "all")]
    checks += [(("f32_r2_m3_robust:chain", "f32_r2_m3_robust:case1"), ph, stat, key)
               for ph, stat, key in (("running", "median", "robust_median"),
                                     ("running", "max", "robust_max"), ("all", "max", "all"))]
    for shapes, phase, stat, key in checks:
        limit = limits[key]
        for shape in shapes:
            got = doc.get(shape, {}).get(phase, {}).get(stat)
            if got is None or got > limit:
                failed.append(f"{shape} {phase} {stat}: {got} > {limit}")
    print("targets (" + ", ".join(f"{k} <= {v}" for k, v in limits.items()) + "): "
          + ("met" if not failed else "MISSED: " + "; ".join(failed)))
def by_shape(streams):
    """The issue's layout: one entry per shape (named like the benches),
    each phase's max and median the larger over the two streams."""
    shapes = {}
    for key, phases in streams.items():
        entry = shapes.setdefault(key.split(":")[0], {})
        for ph, v in phases.items():
            if ph != "stack_bytes":
                e = entry.setdefault(ph, {"max": 0, "median": 0})
                e["max"], e["median"] = max(e["max"], v["max"]), max(e["median"], v["median"])
    return shapes

if out:
    result = by_shape(doc)
    result["bit_identical"] = identical
    result["stack_bytes"] = max(v["stack_bytes"] for v in doc.values())
    # Per stream, with each one's painted stack; and the size build.
    result["streams"] = doc
    result["size_build"] = {"shapes": by_shape(size_doc), "streams": size_doc}
    json.dump(result, open(out, "w"), indent=2)
sys.exit(0 if identical and not failed else 1)
PY
