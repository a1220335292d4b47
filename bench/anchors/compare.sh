#!/usr/bin/env bash
# Speed of millsound against LIGGGHTS and LAMMPS on the same drum scene, side by side in one command.
#
#   bench/anchors/compare.sh BUILD_DIR [REPEATS]      (default build, 3 repeats)
#
# Needs the peers prepared once (apt-get install -y liggghts lammps, then
#   /work/shared/anchors/liggghts/prepare.sh /tmp/liggghts-drum
#   /work/shared/anchors/lammps/prepare.sh   /tmp/lammps-drum ).
# Each repeat runs, back to back: millsound on 2 threads (each anchor scene, FL 0.35 and FL 0.5: fill, settle 0.3 s, rotate 1.0 s,
# then 20,000 timed steps; once with impact recording off, once on), then the peers' bench.sh (20,000 rotating
# steps from their restart after 1.0 s of rotation, 1 and 2 ranks). Prints every
# line and, at the end, the medians and the millsound/peer ratios for FL 0.35 and FL 0.5 on 2 threads/ranks.
# Interpreter: /usr/bin/python3 or python3 (standard library only) for the JSON and the medians.
set -euo pipefail
build=${1:-build}; repeats=${2:-3}
here=$(cd "$(dirname "$0")" && pwd)
anchors=${ANCHORS:-$here/../../../shared/anchors}
lig=${LIGGGHTS_WORK:-/tmp/liggghts-drum}; lmp=${LAMMPS_WORK:-/tmp/lammps-drum}
py=$(command -v /usr/bin/python3 || command -v python3)
log=$(mktemp -d)/compare.log
for r in $(seq 1 "$repeats"); do
  # twice, impacts off and on: the same seed gives the same trajectory (bitwise), so the two record phases
  # time the very same 20,000 steps and their ratio is the cost of impact recording
  for fl in FL035 FL050; do
  for imp in false true; do
    out=$(mktemp -d)/run
    "$build/bin/millsound" run "$here/anchor_$fl.toml" --out "$out" --threads 2 --quiet --set impacts.enabled=$imp
    "$py" - "$out/summary.json" "$imp" "$fl" <<'PY' | tee -a "$log"
import json, sys
s = json.load(open(sys.argv[1]))
ph = {p["name"]: p for p in s["phases"]}
print("millsound %s threads=2 impacts=%s particles=%d rotate_particle_steps_per_s=%.4g record_particle_steps_per_s=%.4g bytes_per_particle=%s"
      % (sys.argv[3], sys.argv[2], s["particles"], ph["rotate"]["particle_steps_per_s"], ph["record"]["particle_steps_per_s"], s.get("bytes_per_particle", "n/a")))
PY
  done
  done
  if [ -d "$lig/restart" ]; then (cd "$anchors/liggghts" && ./bench.sh "$lig") | sed 's/^/liggghts /' | tee -a "$log"; fi
  if [ -d "$lmp/restart" ]; then (cd "$anchors/lammps" && ./bench.sh "$lmp") | sed 's/^/lammps /' | tee -a "$log"; fi
done
"$py" - "$log" <<'PY'
import re, statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
def med(pred, key):
    v = [float(re.search(key + r"=([0-9.e+-]+)", " ".join(r)).group(1)) for r in rows if pred(r)]
    return statistics.median(v) if v else float("nan"), len(v)
for fl, n_balls in (("FL035", 3150), ("FL050", 4500)):
    ms_off, n = med(lambda r: r[:2] == ["millsound", fl] and "impacts=false" in r, "record_particle_steps_per_s")
    ms_rec, _ = med(lambda r: r[:2] == ["millsound", fl] and "impacts=true" in r, "record_particle_steps_per_s")
    lg, _ = med(lambda r: r[:2] == ["liggghts", fl] and "ranks=2" in r, "particle_steps_per_s")
    lm, _ = med(lambda r: r[:3] == ["lammps", fl, "np2bal"], "particle_steps_per_s")
    print("\nmedians over %d repeats, %s, %d balls, 2 threads / 2 ranks, particle-steps/s:" % (n, fl, n_balls))
    print("  millsound rotating, no recording  %.3g   (the 20,000 steps after 1.0 s of rotation, as the peers)" % ms_off)
    print("  millsound rotating, recording     %.3g   (recording cost %.1f %%)" % (ms_rec, 100 * (1 - ms_rec / ms_off)))
    print("  LIGGGHTS 2 ranks                  %.3g   millsound/LIGGGHTS = %.2f" % (lg, ms_off / lg))
    print("  LAMMPS 2 ranks balanced           %.3g   millsound/LAMMPS   = %.2f" % (lm, ms_off / lm))
PY
