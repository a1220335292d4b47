#!/usr/bin/env bash
# The contact-law evaluator (1318c1b: the law a template parameter of the sweeps, V::Law) against the sweeps
# before it (1318c1b^), timed side by side: kernels_bench of each commit (built from `git archive` into WORK),
# BM_FullStep on the 3150-ball anchor bed at 1 thread, alternating ROUNDS rounds of 3 repetitions each, so both
# see the same machine load. Prints every repetition (real and CPU time per 20 steps) and the medians.
# Usage: bench/kernels/evaluator_side_by_side.sh [WORK] [ROUNDS]   e.g. evaluator_side_by_side.sh /tmp/eval 6
set -euo pipefail
work=$(realpath -m "${1:-/tmp/evaluator_side_by_side}"); rounds=${2:-6}
repo=$(cd "$(dirname "$0")/../.." && pwd)
for v in before after; do
  rev=1318c1b; [ "$v" = before ] && rev=1318c1b^
  if [ ! -x "$work/$v/build/bench/kernels/kernels_bench" ]; then
    mkdir -p "$work/$v/src"
    git -C "$repo" archive "$rev" | tar -x -C "$work/$v/src"
    cmake -S "$work/$v/src" -B "$work/$v/build" -DCMAKE_BUILD_TYPE=Release -DMILLSOUND_BUILD_TESTS=OFF > "$work/$v/cfg.log"
    cmake --build "$work/$v/build" -j2 --target kernels_bench > "$work/$v/build.log"
  fi
done
log="$work/rows.txt"; : > "$log"
for k in $(seq 1 "$rounds"); do
  for v in before after; do
    echo "round $k $v $(date -u +%H:%M:%S) load $(cut -d' ' -f1 /proc/loadavg)"
    "$work/$v/build/bench/kernels/kernels_bench" --benchmark_filter='BM_FullStep/particles:3150/threads:1/' \
      --benchmark_repetitions=3 --benchmark_min_time=1 2>/dev/null | grep -E "^BM_FullStep\S*/real_time " | sed "s/^/$v /" | tee -a "$log"
  done
done
python3 - "$log" <<'PY'
import re, statistics, sys
rows = {}
for line in open(sys.argv[1]):
    m = re.match(r"(\w+) BM_FullStep\S*\s+([\d.]+) ms\s+([\d.]+) ms", line)
    if m:
        rows.setdefault(m.group(1), []).append((float(m.group(2)), float(m.group(3))))
for v, r in rows.items():
    print(f"{v}: {len(r)} repetitions, median real {statistics.median(x[0] for x in r):.2f} ms, "
          f"median CPU {statistics.median(x[1] for x in r):.3f} ms per 20 steps")
PY
