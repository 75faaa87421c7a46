#!/usr/bin/env bash
# The three performance figures of issue #16 side by side, in one run (BENCHMARKS.md, "Against
# the goals"):
#   1. one co-simulation step (set 3, fmi2DoStep, get 3 through the C ABI) against the bare
#      physics step `physics/advance/steady_10ms`;
#   2. the closed loop as `verify` runs it, per step, against one FMU step: the criterion
#      benchmark `closed_loop/udds/verify/10ms` (thread CPU time) and `verify`'s own figure,
#      `closed_loop.runtime_s / closed_loop.steps` of summary.json (wall clock, VERIFY_RUNS runs);
#   3. sweep throughput on 1 and N threads (scripts/bench-sweep, SWEEP_ROUNDS rounds).
# Then PAIRED_ROUNDS paired rounds for goals 1 and 2: in each, back to back, the bare step, the
# raw C ABI step and the loader step (the bench's workloads, wall clock, a million or more
# iterations each) and one `verify --step 0.01 --cycle udds` (summary.json), and each round's
# ratios. On a virtual machine whose speed drifts by tens of percent within a minute, the
# median of ratios taken seconds apart is the figure to trust; the criterion run above spans
# a minute.
#
#   benches/goals.sh          (VERIFY_RUNS=5 PAIRED_ROUNDS=7 SWEEP_ROUNDS=3 by default; 0 skips)
#
# Needs `target/release/vehicle-body` and `fmus/VehicleBody.fmu` of the same source
# (`cargo build --release && target/release/vehicle-body package`).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${VERIFY_RUNS:-5}
rounds=${SWEEP_ROUNDS:-3}
paired=${PAIRED_ROUNDS:-7}
bin=target/release/vehicle-body
fmu=fmus/VehicleBody.fmu
[ -x "$bin" ] && [ -f "$fmu" ] || { echo "run: cargo build --release && $bin package" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "$(date -u '+%F %T UTC'), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
cargo bench -p vehicle-body --bench vehicle -- \
    'physics/advance(_with_energy|\+forces)?/steady_10ms|cosim/|closed_loop/udds/(fmu|verify)/10ms' \
    2>/dev/null | tee "$out/bench.txt" | grep -E 'time:' >/dev/null || true
echo "after the benchmarks: load average $(cut -d' ' -f1-3 /proc/loadavg)"
# One fresh `verify --step 0.01 --cycle udds`: prints its summary.json's closed-loop runtime_s and
# steps, and the load average.
verify_once() {
    "$bin" verify --step 0.01 --cycle udds --out "$out/verify" --fmu "$fmu" >/dev/null 2>&1 ||
        [ $? -eq 1 ] # a failing verdict is a result, not an error
    python3 - "$out/verify/summary.json" <<'PY'
import json, os, sys
c = json.load(open(sys.argv[1]))["cycles"]["udds"]["closed_loop"]
print(c["runtime_s"], c["steps"], os.getloadavg()[0])
PY
}
for i in $(seq "$runs"); do
    verify_once >>"$out/verify.txt"
done
python3 - "$out/bench.txt" "$out/verify.txt" <<'PY'
import re, statistics, sys
text = open(sys.argv[1]).read()
unit = {"ps": 1e-3, "ns": 1.0, "µs": 1e3, "us": 1e3, "ms": 1e6, "s": 1e9}
t = {}
for m in re.finditer(r"^(\S+)\s+time:\s+\[\S+ \S+ (\S+) (\S+) \S+ \S+\]", text, re.M):
    t[m.group(1)] = float(m.group(2)) * unit[m.group(3)]
steps = 136900
def ns(name, per=1):
    return t[name] / per
floor = ns("physics/advance/steady_10ms")
rows = [
    ("physics/advance/steady_10ms (the floor)", floor),
    ("physics/advance+forces/steady_10ms", ns("physics/advance+forces/steady_10ms")),
    ("physics/advance_with_energy/steady_10ms", ns("physics/advance_with_energy/steady_10ms")),
    ("cosim/set3_dostep_get3/raw_c_abi", ns("cosim/set3_dostep_get3/raw_c_abi")),
    ("cosim/set3_dostep_get3/loader", ns("cosim/set3_dostep_get3/loader")),
    ("closed_loop/udds/fmu/10ms, per step", ns("closed_loop/udds/fmu/10ms", steps)),
    ("closed_loop/udds/verify/10ms, per step", ns("closed_loop/udds/verify/10ms", steps)),
]
print("| benchmark (thread CPU time, criterion's estimate) | ns | / floor |")
print("|---|---:|---:|")
for name, v in rows:
    print(f"| {name} | {v:.1f} | {v / floor:.2f} |")
raw, loader = ns("cosim/set3_dostep_get3/raw_c_abi"), ns("cosim/set3_dostep_get3/loader")
verify = ns("closed_loop/udds/verify/10ms", steps)
print(f"goal 1: raw C ABI step / bare step = {raw / floor:.2f} (goal <= 1.3)")
print(f"goal 2 (CPU time): verify's closed loop per step / FMU step = {verify / loader:.2f} "
      f"through the loader, {verify / raw:.2f} against the raw C ABI step (goal <= 1.5)")
v = [tuple(map(float, l.split())) for l in open(sys.argv[2])]
per = sorted(r / s * 1e9 for r, s, _ in v)
print(f"goal 2 (summary.json, wall clock, {len(v)} runs of verify --step 0.01 --cycle udds): "
      f"runtime_s / steps = {', '.join(f'{x:.0f}' for x in per)} ns "
      f"(UDDS {min(r for r, _, _ in v) * 1e3:.1f} to {max(r for r, _, _ in v) * 1e3:.1f} ms; "
      f"median {statistics.median(per) / loader:.2f}x the loader step, best {per[0] / loader:.2f}x; "
      f"load average {min(l for _, _, l in v):.1f} to {max(l for _, _, l in v):.1f})")
PY
if [ "$paired" -gt 0 ]; then
    bench=$(benches/bench-bin)
    for r in $(seq "$paired"); do
        for w in advance:3000000 cosim_raw:1000000 cosim:1000000; do
            VB_CALLGRIND=${w%:*} VB_ITERS=${w#*:} "$bench" | sed -n 's/.*; \(.*\) ns per iteration/\1/p'
        done | tr '\n' ' ' >>"$out/paired.txt"
        verify_once | awk '{ print $1 / $2 * 1e9 }' >>"$out/paired.txt"
    done
    python3 - "$out/paired.txt" <<'PY'
import statistics, sys
rows = [tuple(map(float, l.split())) for l in open(sys.argv[1])]
print(f"paired rounds ({len(rows)}, each seconds long), ns: bare step | raw C ABI step | loader step | verify's runtime_s / steps")
for floor, raw, loader, verify in rows:
    print(f"  {floor:6.1f} | {raw:6.1f} | {loader:6.1f} | {verify:6.1f}   goal 1: {raw / floor:.2f}   goal 2: {verify / loader:.2f}")
g1 = statistics.median(raw / floor for floor, raw, _, _ in rows)
g2 = statistics.median(verify / loader for _, _, loader, verify in rows)
print(f"median of the rounds' ratios: goal 1 {g1:.2f} (goal <= 1.3), goal 2 {g2:.2f} (goal <= 1.5)")
PY
fi
if [ "$rounds" -gt 0 ]; then
    scripts/bench-sweep examples/sweep-200.json "$(nproc)" "$rounds"
fi
