#!/usr/bin/env bash
# The drum anchor (FL 0.35, 3150 balls, periodic 4d, dt 5e-6 s, 45 rpm rotating state) timed side by side:
# LAMMPS and/or LIGGGHTS on 2 MPI ranks (if their anchor work dirs are prepared, see
# /work/shared/anchors/*/README.md) and millsound's BM_FullStep on 2 threads, alternating REPEATS times, so
# the ratio is measured under the same machine load.
# Usage: anchor_side_by_side.sh BUILD_DIR [REPEATS]   e.g. anchor_side_by_side.sh build 3
set -euo pipefail
build=${1:?usage: anchor_side_by_side.sh BUILD_DIR [REPEATS]}; repeats=${2:-3}; NB=${NB:-5000}
bench="$build/bench/kernels/kernels_bench"
[ -x "$bench" ] || { echo "no $bench: build target kernels_bench first" >&2; exit 1; }
log=$(mktemp -d)
for k in $(seq 1 "$repeats"); do
  if [ -f /tmp/lammps-drum/restart/rot_FL035_45rpm_mid.restart ]; then
    (cd /tmp/lammps-drum && OMP_NUM_THREADS=1 mpirun --allow-run-as-root -np 2 lmp -in in.bench -var FL FL035 -var NB "$NB" \
       -var PX 2 -var PY 1 -var BAL yes -log "$log/lammps.$k" -screen none >/dev/null 2>&1) &&
      grep "Loop time" "$log/lammps.$k" | tail -1 | awk '{printf "lammps   2 ranks  particle_steps_per_s=%.4g\n", $9*$12/$4}'
  fi
  if [ -f /tmp/liggghts-drum/restart/rot_FL035_45rpm_mid.restart ]; then
    (cd /tmp/liggghts-drum && mpirun --allow-run-as-root -np 2 liggghts -in in.bench -var FL FL035 -var NB "$NB" \
       -var PX 2 -var PY 1 -log "$log/liggghts.$k" -screen "$log/screen.$k" >/dev/null 2>&1) &&
      grep "Loop time" "$log/liggghts.$k" | tail -1 | awk '{printf "liggghts 2 ranks  particle_steps_per_s=%.4g\n", $9*$12/$4}'
  fi
  "$bench" --benchmark_filter='BM_FullStep/particles:3150/threads:2' --benchmark_min_time=2 2>/dev/null |
    grep -o 'particle_steps_per_s=[0-9.]*[kMG]*' | sed 's/^/millsound 2 threads /'
done
rm -rf "$log"
