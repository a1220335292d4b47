#!/usr/bin/env bash
# Two threads against one on the anchor bed (3150 balls), issue "two threads pay every time": ROUNDS rounds
# (default 5) back to back, each timing BM_FullStep on 1 thread, then on 2 (medians of 3 repetitions of
# 0.5 s each), and, beside them, the core-to-core cache-line round trip (BM_CoreToCoreRoundTrip) of the two
# cores the OS gives the threads: the team's cost on two threads is mostly line transfers between them, and
# on a VM the host may place the two vCPUs near each other or far apart (the same binary gave 1.5x and 1.9x).
# Each round also runs BM_TwoThreadItems (the same 3000 steps on 1 and 2 threads from one state, item by
# item) and prints where the 2-thread items' extra thread time sits: at the runs' common boundary, at the
# two ends of the slab range (thread 0's first items, thread 1's last, where thread 0 takes leftovers),
# inside, and the team's own time (BM_FullStep's us_team_per_step: claims, marks, leftover scans, reports),
# beside BM_SlabHandoff: what handing a boundary slab's state (100 balls, 15 arrays) to the other core and back
# costs at least, against one thread making the same two passes, and BM_PrefetchOverrun: what one core's
# streams ending at a boundary cost the other core's pass over the lines right after it.
# Prints one line per round and the smallest ratio.
#
#   bench/kernels/two_threads.sh BUILD_DIR [ROUNDS]          e.g. bench/kernels/two_threads.sh build 5
#
# Run it on a quiet machine (nothing else on the cores): a second job on a core turns the second thread's
# share into that job's. Interpreter: python3 (standard library only), for the ratios.
set -euo pipefail
build=${1:?usage: two_threads.sh BUILD_DIR [ROUNDS]}; rounds=${2:-5}
bench="$build/bench/kernels/kernels_bench"
[ -x "$bench" ] || { echo "two_threads.sh: no $bench: build the target kernels_bench first" >&2; exit 1; }
py=$(command -v /usr/bin/python3 || command -v python3)
. "$(dirname "$0")/full_step_lib.sh"  # median_ms, round_trip_ns, slab_handoff_us, prefetch_overrun_us
items_excess() {  # BM_TwoThreadItems: the 2-thread excess of the items (us of thread time per step), by where
  "$bench" --benchmark_filter='BM_TwoThreadItems' 2>/dev/null | tr ' ' '\n' | awk -F= '
    /^us_excess_boundary=/ {b=$2} /^us_excess_run_ends=/ {e=$2} /^us_excess_interior=/ {i=$2} /^us_items_1t=/ {t=$2}
    END {printf "items %.1f us/step on 1 thread, on 2 %+.1f at the boundary, %+.1f at the run ends, %+.1f inside", t, b, e, i}'
}
ratios=()
for r in $(seq 1 "$rounds"); do
  rt=$(round_trip_ns "$bench"); read -r hand2 hand1 <<< "$(slab_handoff_us "$bench")"
  read -r pull_at pull_away <<< "$(prefetch_overrun_us "$bench")"
  read -r t1 team1 <<< "$(median_ms "$bench" 1)"; read -r t2 team2 <<< "$(median_ms "$bench" 2)"
  items=$(items_excess)
  ratio=$("$py" -c "print(f'{$t1 / $t2:.3f}')")
  ratios+=("$ratio")
  echo "round $r: core-to-core round trip $rt ns, a 100-ball slab handed over and back $hand2 us (one thread's two passes $hand1 us), the lines past a boundary the other core streamed to $pull_at us ($pull_away us 64 lines away), 1 thread $t1 ms, 2 threads $t2 ms per 20 steps: 2 threads = ${ratio}x; $items; team's own time $team1 / $team2 us/step on 1 / 2 threads"
done
echo "smallest ratio over $rounds rounds: $(printf '%s\n' "${ratios[@]}" | sort -n | head -1)x (target >= 1.8x in every round)"
