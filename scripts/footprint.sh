#!/usr/bin/env bash
# Footprint of the controller on Cortex-M4F (thumbv7em-none-eabihf):
# .text/.rodata of the f32 rho = 2 controller (opt-level "s", 3, and 3 with
# ddfl-core's feature vsqrt: the build scripts/target.sh checks), its RAM,
# the worst-case stack of the step, and the slow operations it uses.
#   bash scripts/footprint.sh [--check]
# --check: exit non-zero unless the firmware targets hold: f32 rho=2 step
# code <= 13.5 KiB .text at opt-level "s" (8 KiB before robust mode, whose
# Kalman filter and closed-loop estimator add 4.8 KiB, 13 KiB before its α
# drift followed the innovations, +0.4 KiB: docs/performance.md),
# and the f32 rho = 1 and 2 step stack <= 264 bytes in every phase (256
# until robust mode's law followed a precise beta-hat: its flag grew the
# running frame by 8 B in the C ABI's f32 rho = 2 build; rho = 3
# is reported). CI runs it.
# Needs: rustup target add thumbv7em-none-eabihf (stable and nightly),
#        rustup component add llvm-tools.
set -euo pipefail
cd "$(dirname "$0")/.."
check=0
[ "${1:-}" = "--check" ] && check=1
failed=0
bin="$(rustc --print sysroot)/lib/rustlib/x86_64-unknown-linux-gnu/bin"
tgt=thumbv7em-none-eabihf
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# A linker script with one flat region: only to let the linker garbage-collect
# everything not reachable from the entry points (no board is assumed).
cat > "$work/link.x" <<'LD'
MEMORY { FLASH : ORIGIN = 0x08000000, LENGTH = 1M  RAM : ORIGIN = 0x20000000, LENGTH = 256K }
SECTIONS {
  .text : { *(.text .text.*) } > FLASH
  .rodata : { *(.rodata .rodata.*) } > FLASH
  .data : { *(.data .data.*) } > RAM
  .bss : { *(.bss .bss.*) } > RAM
}
LD
per_sample="ddfl_f32_r2_step ddfl_f32_r2_step_missed"
everything="$per_sample ddfl_f32_r2_init ddfl_f32_r2_status ddfl_f32_r2_reset ddfl_f32_r2_set_gains ddfl_f32_r2_set_reference ddfl_f32_r2_restart_excitation ddfl_f32_config_default"
link() { # staticlib, output, entry points... (the first is the ELF entry)
    local lib=$1 out=$2; shift 2
    local undef=()
    for s in "$@"; do undef+=("--undefined=$s"); done
    "$bin/rust-lld" -flavor gnu -T "$work/link.x" --gc-sections "${undef[@]}" -e "$1" "$lib" -o "$out"
}
sizes() { "$bin/llvm-size" -A "$1" | awk '$1==".text"{t=$2} $1==".rodata"{r=$2} END{printf "%d | %d", t, r}'; }
echo "| build | entry points | .text (bytes) | .rodata (bytes) |"
echo "|---|---|---|---|"
# Ask cargo where it builds (CARGO_TARGET_DIR is honoured).
ffi_target=$(cargo metadata --format-version 1 --no-deps --manifest-path ffi/Cargo.toml |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
for build in release release-o3 release-o3:vsqrt; do
    profile=${build%%:*}
    features=$([ "$build" = release-o3:vsqrt ] && echo vsqrt || echo "")
    (cd ffi && cargo build -q --profile "$profile" --target "$tgt" --features "$features" \
        --target-dir "$ffi_target/${features:-plain}")
    lib="$ffi_target/${features:-plain}/$tgt/$profile/libddfl_ffi.a"
    opt=$([ "$profile" = release ] && echo '"s"' || echo 3)
    [ -n "$features" ] && opt="$opt, vsqrt"
    link "$lib" "$work/ps.elf" $per_sample
    link "$lib" "$work/all.elf" $everything
    echo "| opt-level $opt | step, step_missed (excitation + identification + running) | $(sizes "$work/ps.elf") |"
    text=$(sizes "$work/ps.elf" | cut -d' ' -f1)
    if [ "$profile" = release ] && [ "$text" -gt 13824 ]; then failed=1; fi
    echo "| opt-level $opt | all f32 rho=2 entry points (+ init, status, setters) | $(sizes "$work/all.elf") |"
done
echo
# Stack: nightly's -Z emit-stack-sizes on our crates (core's precompiled
# functions carry no entry; the script lists any callee without one), for
# two builds: the C ABI staticlib (what C firmware links) and the firmware
# example's staticlib (Rust firmware: its TIM2 handler steps through
# `Shared`; fat LTO over that crate graph inlines differently).
(cd ffi && RUSTFLAGS="-Z emit-stack-sizes" cargo +nightly build -q --release --target "$tgt" --target-dir "$work/ss" --lib --example firmware)
steps=""
for v in f32_r1 f32_r2 f32_r3 f32_r3_m12 f64_r1 f64_r2 f64_r3 f64_r3_m12; do steps="$steps ddfl_${v}_step ddfl_${v}_step_missed"; done
analyse() { # label, staticlib, entry points...
    local label=$1 lib=$2; shift 2
    link "$lib" "$work/ss.elf" "$@"
    "$bin/llvm-readobj" --stack-sizes "$lib" > "$work/stack.txt" 2>/dev/null || true
    "$bin/llvm-objdump" -d --no-show-raw-insn "$work/ss.elf" > "$work/dis.txt"
    "$bin/llvm-nm" "$work/ss.elf" > "$work/nm.txt"
    "$bin/llvm-nm" --demangle "$work/ss.elf" > "$work/nm_demangled.txt"
    echo "$label:"
    python3 - "$work/stack.txt" "$work/dis.txt" "$work/nm.txt" "$work/nm_demangled.txt" "$@" <<'PY' || failed=1
import re, sys
fail = False
names = {}
for raw, dem in zip(open(sys.argv[3]), open(sys.argv[4])):
    names[raw.split(maxsplit=2)[-1].strip()] = dem.split(maxsplit=2)[-1].strip()
stack = {}
for m in re.finditer(r"Functions: \[([^\]]*)\]\s*Size: (0x[0-9a-fA-F]+|\d+)", open(sys.argv[1]).read()):
    for f in m.group(1).split(","):
        stack[f.strip()] = int(m.group(2), 0)
calls, tails, cur, ops, indirect = {}, {}, None, {}, set()
for line in open(sys.argv[2]):
    h = re.match(r"^[0-9a-f]+ <(.+)>:$", line)
    if h:
        cur = h.group(1); calls[cur] = set(); ops[cur] = {}
        continue
    if cur is None:
        continue
    # Calls (bl, blx) and tail calls (b, b.w, b<cc>(.w)) to the start of
    # another function (a target `<f+0x..>` is a branch inside f). A tail
    # call leaves after f's frame is popped: its callee's depth replaces f's.
    b = re.search(r"\t(bl|blx|b[a-z]{0,2})(?:\.w|\.n)?\s+(?:0x)?[0-9a-f]+ <([^>+]+)>", line)
    if b and b.group(2) != cur:
        if b.group(1) in ("bl", "blx"):
            calls[cur].add(b.group(2))
        else:
            tails.setdefault(cur, set()).add(b.group(2))
    if re.search(r"\tblx\s+r\d", line):
        indirect.add(cur)
    for op in ("vsqrt.f32", "vdiv.f32", "vsqrt.f64", "vdiv.f64"):
        if "\t" + op in line:
            ops[cur][op] = ops[cur].get(op, 0) + 1
def short(f):
    # The demangled path without generic arguments, last segment: `hand_over`.
    d = names.get(f, f)
    while re.search(r"<[^<>]*>", d):
        d = re.sub(r"<[^<>]*>", "", d)
    return d.rstrip(":").split("::")[-1] or d
def reachable(starts):
    seen, todo = set(), list(starts)
    while todo:
        f = todo.pop()
        if f not in seen:
            seen.add(f); todo.extend(calls.get(f, ())); todo.extend(tails.get(f, ()))
    return seen
def worst(f, seen=(), skip=()):
    if short(f) in skip:
        return 0, []
    if f in seen:
        return float("inf"), [short(f) + " (recursion)"]
    best, path = 0, []
    for g in sorted(calls.get(f, ())):
        s, p = worst(g, seen + (f,), skip)
        if s > best:
            best, path = s, p
    own = stack.get(f, 0) + best, [f"{short(f)} ({stack.get(f, '?')} B)"] + path
    for g in sorted(tails.get(f, ())):
        s, p = worst(g, seen + (f,), skip)
        if s > own[0]:
            own = s, [f"{short(f)} (tail call)"] + p
    return own
# The hand-over runs once per identification window; the excitation phase
# runs the regression rows and the excitation source.
HANDOVER = ("hand_over",)
IDENT = HANDOVER + ("update_identifying",)
NOT_HANDOVER = ("update_identifying", "update_running")
entries = sys.argv[5:]
print("| entry point | worst case (any phase) | excitation + running (no hand-over) | running only |")
print("|---|---|---|---|")
for e in entries:
    cells = [worst(e)[0], worst(e, skip=HANDOVER)[0], worst(e, skip=IDENT)[0]]
    fail = fail or (("f32_r1" in e or "f32_r2" in e or e == "TIM2") and cells[0] > 264)
    print(f"| `{e}` | " + " | ".join(f"{c} B" for c in cells) + " |")
print()
for entry in [e for e in entries if e in ("ddfl_f32_r2_step", "ddfl_f32_r3_step", "ddfl_f32_r3_m12_step", "TIM2")]:
    for label, skip in (("worst case", ()), ("hand-over", NOT_HANDOVER), ("excitation + running", HANDOVER), ("running only", IDENT)):
        s, p = worst(entry, skip=skip)
        print(f"{entry}, {label}: {s} B = " + " -> ".join(p))
every = reachable(entries)
missing = sorted(short(f) for f in every if f not in stack)
print("functions without a stack-size entry (precompiled core/compiler-builtins):", ", ".join(missing) or "none")
print("indirect calls (blx rN) reachable from the entry points:", ", ".join(sorted(short(f) for f in every & indirect)) or "none (the call graph is complete)")
if "ddfl_f32_r2_step" in entries:
    reach = reachable(["ddfl_f32_r2_step"])
    tot = {}
    for f in reach:
        for op, n in ops.get(f, {}).items():
            tot[op] = tot.get(op, 0) + n
    print("functions reachable from ddfl_f32_r2_step:", ", ".join(sorted(short(f) for f in reach)))
    print("FPU sqrt/div instructions in that code (static count):", tot or "none")
print()
sys.exit(1 if fail or (every & indirect) else 0)
PY
}
analyse "C ABI staticlib (ffi/, libddfl_ffi.a)" "$work/ss/$tgt/release/libddfl_ffi.a" $steps
analyse "Rust firmware example (ffi/examples/firmware.rs, libfirmware.a): TIM2 handler through Shared" "$work/ss/$tgt/release/examples/libfirmware.a" TIM2
if [ "$check" = 1 ] && [ "$failed" = 1 ]; then
    echo "footprint check FAILED: a firmware target (13.5 KiB .text, 264 B f32 rho = 1, 2 step stack, complete call graph) is missed" >&2
    exit 1
fi
