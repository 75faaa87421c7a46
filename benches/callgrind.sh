#!/usr/bin/env bash
# Instruction counts of the benchmark workloads under callgrind: stable on a shared machine,
# where wall-clock times are not. For each workload the bench binary runs the workload N0 and N1
# times (VB_CALLGRIND=<workload> VB_ITERS=<n>); the difference divided by N1 - N0 is the cost of
# one iteration without the set-up (packaging and loading the FMU, parsing cycles), in total and
# per function (exclusive, top 25).
#
#   benches/callgrind.sh [workload ...]     (default: advance cosim closed_loop_10ms demand;
#                                            also advance_with_energy, the physics the FMU's
#                                            step computes; cosim_raw, the step through the raw
#                                            C ABI without our loader; and verify_10ms)
#
# Needs valgrind. Builds the bench with benches/bench-bin (release profile).
set -euo pipefail
cd "$(dirname "$0")/.."
workloads=("$@")
[ ${#workloads[@]} -gt 0 ] || workloads=(advance cosim closed_loop_10ms demand)
bin=$(benches/bench-bin)
out=${CALLGRIND_OUT:-target/callgrind}
mkdir -p "$out"
for w in "${workloads[@]}"; do
    case $w in
        closed_loop_10ms | verify_10ms) n0=1 n1=3 ;;
        demand) n0=10 n1=110 ;;
        *) n0=1000 n1=21000 ;;
    esac
    for n in $n0 $n1; do
        VB_CALLGRIND=$w VB_ITERS=$n valgrind --tool=callgrind --callgrind-out-file="$out/$w-$n.out" \
            "$bin" >/dev/null 2>&1
    done
    python3 - "$out/$w-$n0.out" "$out/$w-$n1.out" $n0 $n1 "$w" <<'PY'
import re, subprocess, sys
f0, f1, n0, n1, w = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
def per_fn(path):
    txt = subprocess.run(["callgrind_annotate", "--threshold=100", path],
                         capture_output=True, text=True, check=True).stdout
    total, fns = 0, {}
    for line in txt.splitlines():
        m = re.match(r"\s*([\d,]+) \(\s*[\d.]+%\)\s+(.*)$", line)
        if not m:
            continue
        n, name = int(m.group(1).replace(",", "")), m.group(2)
        if "PROGRAM TOTALS" in name:
            total = n
            continue
        name = re.sub(r"^\?\?\?:|^\S*:(?=[^/\[]*\[)", "", name)
        name = re.sub(r" \[.*/([^/\]]+)\]$", r"  [\1]", name)
        fns[name] = fns.get(name, 0) + n
    return total, fns
t0, a = per_fn(f0)
t1, b = per_fn(f1)
k = n1 - n0
print(f"{w}: {(t1 - t0) / k:,.1f} instructions per iteration")
rows = sorted(((b.get(n, 0) - a.get(n, 0)) / k, n) for n in set(a) | set(b))
for d, n in sorted(rows, reverse=True)[:25]:
    if d >= 0.5:
        print(f"  {d:10,.1f}  {n}")
PY
done
