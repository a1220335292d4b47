#!/usr/bin/env bash
# Physics parity of millsound with LIGGGHTS and LAMMPS on one bed, like for like.
#
#   bench/anchors/physics.sh [BUILD_DIR] [WORKDIR]        (default: build, /tmp/millsound-physics)
#
# For FL 0.35 (3150 balls) and FL 0.5 (4500 balls) at 45 rpm: millsound fills and settles the anchor scene
# (anchor_FL0xx.toml) and writes its settled bed as a LAMMPS data file (output.beds); millsound, LIGGGHTS
# (liggghts/in.physics, a mesh drum of MESH_FACETS facets) and LAMMPS (lammps/in.physics, analytic rotating cylinder) each read
# that file, relax it 2000 steps (0.01 s) in the still drum and turn the drum from rest at full speed for 2.0 s,
# sampling every 100 steps the same instantaneous quantities and recording every ball-shell contact onset over the
# last 0.2 s. parity.py then prints, with one definition for all three, power, translational and rotational KE
# per ball, balls touching the shell, their speed relative to the shell, onsets per second and E80 (v_n >= 0.1
# m/s): means over 1.0-2.0 s of rotation, impacts over the last 0.2 s (and --json WORKDIR/parity.json). ROT_S=1.0
# turns the drum 1.0 s instead (means over 0.5-1.0 s, impacts over the last 0.1 s): half the cost, a younger bed.
#
# LIGGGHTS's drum is a mesh of MESH_FACETS (default 3600) flat facets with their vertices on the circle: the shared
# decks' 360 facets lie up to 12 um inside it, ten times the overlap of the bed with the cylinder it settled in,
# and kick the bed (README "Parity with the peers").
# LAMMPS runs relaxation, rotation and recording as one `run` command: every further init() of this LAMMPS
# version's fix wall/gran/region re-converts its Tsuji damping input and changes the wall's restitution
# (0.90 after one run, 0.104 after four: lammps/wall_bounce.sh, README "Parity with the peers").
#
# Needs: a Release build of millsound, Debian's liggghts, lammps and openmpi-bin (apt-get install -y liggghts lammps
# openmpi-bin), python3 (standard library only: /usr/bin/python3 or any python3). Not part of CI: about 22 minutes
# of a quiet 2-core machine (estimated from the throughputs in README "Performance"; at a load of 15-23 a 2.0 s
# LAMMPS run did not finish in an hour, README "Parity with the peers"); every code runs on NP = 2
# threads/ranks (NP=1 to halve the load), at nice 5, one after the other. Existing outputs in WORKDIR are kept
# (delete WORKDIR to run afresh; FLS="FL050" runs one filling level). SIDE=1 runs every code of both filling levels
# side by side (millsound on one thread, the peers on NP ranks; on a busy machine NP=1: MPI ranks spin while they
# wait for a descheduled partner) instead of one after the other: less wall time on a machine other jobs
# share; millsound's numbers do not depend on its thread count, the peers' change with the rank count within
# their trajectory's spread (another summation order). NSPREAD (default 2) more millsound runs
# from the same bed, each relaxed 100 steps longer, measure how far a chaotic trajectory alone moves each number.
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
work=$(realpath -m "${2:-/tmp/millsound-physics}")  # absolute: the peers read the bed from inside their own folders
here=$(cd "$(dirname "$0")" && pwd)
side=${SIDE:-0}
np=${NP:-2}
threads=$np; if [ "$side" = 1 ]; then threads=1; fi   # millsound's threads (1 side by side: it is the fast one)
fls=${FLS:-"FL035 FL050"}
nspread=${NSPREAD:-2}
facets=${MESH_FACETS:-3600}   # LIGGGHTS's drum: 3600 facets, 0.12 um inside the circle (360: 12 um, README)
rot_s=${ROT_S:-2.0}   # s of rotation; means over the second half, impacts over the last tenth
num() { "$py" -c "print($1)"; }
py=$(command -v /usr/bin/python3 || command -v python3)
ms="$build/bin/millsound"
mpi() { if [ "$np" = 1 ]; then "$@"; else mpirun --allow-run-as-root --bind-to none -np "$np" "$@"; fi; }
grid() { if [ "$np" = 1 ]; then echo "-var PX 1 -var PY 1"; else echo "-var PX $np -var PY 1"; fi; }
stamp() { date +%s; }
steps() { echo "-var NROT $(num "int(round($rot_s / 5e-6))") -var NIMP $(num "int(round(0.1 * $rot_s / 5e-6))")"; }
renice -n "${NICE:-5}" $$ >/dev/null   # every code below runs at nice 5 (NICE=0: at the priority of other jobs)
mkdir -p "$work"
t_start=$(stamp)
# the LAMMPS deck's wall must be the scene's (e = 0.9): this LAMMPS version re-converts its damping at every init()
"$here/lammps/wall_bounce.sh" || { echo "physics.sh: lammps/wall_bounce.sh failed: fix the deck before comparing" >&2; exit 1; }

# 1. millsound's bed: fill (compaction), settle 0.3 s, written as a LAMMPS data file
bed_of() {
  local fl=$1 d="$work/$1" t
  if [ ! -f "$d/bed/settled.data" ]; then
    t=$(stamp)
    "$ms" run "$here/anchor_$fl.toml" --out "$d/bed" --threads "$threads" --quiet \
      --set time.steady_s=0 --set time.record_s=0 --set impacts.enabled=false --set output.beds=data --set output.snapshots=false
    echo "$fl bed: millsound fill + settle in $(( $(stamp) - t )) s"
  fi
}
# 2. millsound from the bed: 2000 steps of settling (the relaxation) + k 100 more, 1.8 s of rotation, 0.2 s
#    recorded. k = 1..NSPREAD measure millsound's own spread from the same bed: the rotation starts from states
#    that differ by the motion of a settled bed in 100 steps (chaos does the rest)
millsound_from_bed() {
  local fl=$1 k=$2 d="$work/$1" out t
  out="$d/millsound"; [ "$k" = 0 ] || out="$d/millsound_$k"
  if [ ! -f "$out/summary.json" ]; then
    t=$(stamp)
    "$ms" run "$here/anchor_$fl.toml" --out "$out" --threads "$threads" --quiet \
      --set drum.initial_state="$d/bed/settled.data" --set time.settle_s="$(num "0.01 + $k * 100 * 5e-6")" \
      --set time.steady_s="$(num "0.9 * $rot_s")" --set time.record_s="$(num "0.1 * $rot_s")" --set output.monitors_every=100 \
      --set "output.means_window_s=[$(num "0.5 * $rot_s"), $rot_s]" \
      --set output.snapshots=false
    echo "$fl millsound, relaxation 2000 + $((k * 100)) steps: $(( $(stamp) - t )) s"
  fi
}
# 3. LIGGGHTS (mesh drum) from the bed
liggghts_from_bed() {
  local fl=$1 d="$work/$1" t
  if [ ! -f "$d/liggghts/done" ]; then
    t=$(stamp)
    rm -rf "$d/liggghts" && mkdir -p "$d/liggghts/mesh" "$d/liggghts/data"
    cp "$here"/liggghts/in.* "$here/liggghts/gen_geometry.py" "$d/liggghts/"
    (cd "$d/liggghts" && "$py" -c "import gen_geometry as g; g.NSEG = $facets; g.write_stl('mesh/drum.stl')" &&   # the mesh only
     mpi liggghts -in in.physics -var DATA "$d/bed/settled.data" -var OUT out $(steps) $(grid) -log log.liggghts -screen screen.liggghts)
    touch "$d/liggghts/done"
    echo "$fl LIGGGHTS: $(( $(stamp) - t )) s"
  fi
}
# 4. LAMMPS (analytic rotating cylinder) from the bed, one `run` command (lammps/in.physics: why)
lammps_from_bed() {
  local fl=$1 dir=$2 d="$work/$1" t
  if [ ! -f "$d/$dir/done" ]; then
    t=$(stamp)
    rm -rf "$d/$dir" && mkdir -p "$d/$dir"
    cp "$here"/lammps/in.* "$d/$dir/"
    (cd "$d/$dir" && OMP_NUM_THREADS=1 mpi lmp -in in.physics -var DATA "$d/bed/settled.data" -var OUT out \
       $(steps) $(grid) -log log.lammps -screen none)
    touch "$d/$dir/done"
    echo "$fl LAMMPS ($dir): $(( $(stamp) - t )) s"
  fi
}
codes_of() {
  local fl=$1 k
  for k in $(seq 0 "$nspread"); do echo "millsound_from_bed $fl $k"; done
  echo "liggghts_from_bed $fl"
  echo "lammps_from_bed $fl lammps"
}

if [ "$side" = 1 ]; then
  pids=()
  for fl in $fls; do bed_of "$fl" & pids+=($!); done
  for p in "${pids[@]}"; do wait "$p"; done
  pids=()
  for fl in $fls; do while read -r job; do $job < /dev/null & pids+=($!); done < <(codes_of "$fl"); done   # mpirun reads stdin
  fail=0
  for p in "${pids[@]}"; do wait "$p" || fail=1; done
  [ "$fail" = 0 ] || { echo "physics.sh: a run failed (its output above)" >&2; exit 1; }
else
  for fl in $fls; do
    bed_of "$fl"
    while read -r job; do $job < /dev/null; done < <(codes_of "$fl")   # mpirun would eat the job list
  done
fi
"$py" "$here/parity.py" "$work" --rotation-s "$rot_s" --json "$work/parity.json"
echo "physics.sh: $(( $(stamp) - t_start )) s wall; load: $(uptime)"
