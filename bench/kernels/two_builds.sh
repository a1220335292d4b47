#!/usr/bin/env bash
# Two builds of millsound side by side on the anchor bed (3150 balls, BM_FullStep): is a change to the kernels
# or the thread team faster? ROUNDS rounds (default 5); each round measures the core-to-core round trip
# (BM_CoreToCoreRoundTrip: the host may place the two vCPUs near each other or far apart, and that changes
# the 2-thread times by 15 %), then BM_FullStep on 1 thread and on 2 threads with the OLD build's binary and
# the NEW one's, alternated (medians of 3 repetitions of 0.5 s each). Compare the two builds within a round:
# machine load and placement move all four figures together between rounds.
#
#   bench/kernels/two_builds.sh OLD_BUILD_DIR NEW_BUILD_DIR [ROUNDS]     e.g. bench/kernels/two_builds.sh old build 5
#
# A build directory here is any directory holding bench/kernels/kernels_bench (the target kernels_bench of a
# Release build), e.g. `git worktree add ../old COMMIT && cmake -S ../old -B old -DCMAKE_BUILD_TYPE=Release &&
# cmake --build old --target kernels_bench`. Run it on a quiet machine. Interpreter: python3 (standard library
# only), for the ratios.
set -euo pipefail
usage="usage: two_builds.sh OLD_BUILD_DIR NEW_BUILD_DIR [ROUNDS]"
old="${1:?$usage}/bench/kernels/kernels_bench"; new="${2:?$usage}/bench/kernels/kernels_bench"; rounds=${3:-5}
for b in "$old" "$new"; do
  [ -x "$b" ] || { echo "two_builds.sh: no $b: build the target kernels_bench there first" >&2; exit 1; }
done
py=$(command -v /usr/bin/python3 || command -v python3)
. "$(dirname "$0")/full_step_lib.sh"  # median_ms, round_trip_ns
for r in $(seq 1 "$rounds"); do
  rt=$(round_trip_ns "$new")
  read -r o1 _ <<< "$(median_ms "$old" 1)"; read -r n1 _ <<< "$(median_ms "$new" 1)"
  read -r o2 _ <<< "$(median_ms "$old" 2)"; read -r n2 _ <<< "$(median_ms "$new" 2)"
  "$py" -c "print(f'round $r: round trip $rt ns; 1 thread old $o1 new $n1 ms; 2 threads old $o2 new $n2 ms per 20 steps' \
    f' (new/old {$n2 / $o2:.3f}); 2 threads = old {$o1 / $o2:.3f}x, new {$n1 / $n2:.3f}x')"
done
