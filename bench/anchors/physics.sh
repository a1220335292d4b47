#!/usr/bin/env bash
# Physics parity of millsound with LIGGGHTS and LAMMPS on one bed, like for like.
#
#   bench/anchors/physics.sh [BUILD_DIR] [WORKDIR]        (default: build, /tmp/millsound-physics)
#
# For FL 0.35 (3150 balls) and FL 0.5 (4500 balls) at 45 rpm: millsound fills and settles the anchor scene
# (anchor_FL0xx.toml) and writes its settled bed as a LAMMPS data file (output.beds); millsound, LIGGGHTS
# (liggghts/in.physics, 360-facet mesh drum) and LAMMPS (lammps/in.physics, analytic rotating cylinder) each read
# that file, relax it 2000 steps (0.01 s) in the still drum and turn the drum from rest at full speed for 2.0 s,
# sampling every 100 steps the same instantaneous quantities and recording every ball-shell contact onset over the
# last 0.2 s. parity.py then prints, with one definition for all three, power, translational and rotational KE
# per ball, balls touching the shell, their speed relative to the shell, onsets per second and E80 (v_n >= 0.1
# m/s): means over 1.0-2.0 s of rotation, impacts over the last 0.2 s (and --json WORKDIR/parity.json).
#
# Needs: a Release build of millsound, Debian's liggghts, lammps and openmpi-bin (apt-get install -y liggghts lammps
# openmpi-bin), python3 (standard library only: /usr/bin/python3 or any python3). Not part of CI: it takes about
# 25 minutes of 2 cores (measured: see README "Physics parity with the peers"); every code runs on NP = 2
# threads/ranks (NP=1 to halve the load), at nice 5, one after the other. Existing outputs in WORKDIR are kept
# (delete WORKDIR to run afresh; FLS="FL050" runs one filling level). NSPREAD (default 2) more millsound runs
# from the same bed, each relaxed 100 steps longer, measure how far a chaotic trajectory alone moves each number.
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
work=${2:-/tmp/millsound-physics}
here=$(cd "$(dirname "$0")" && pwd)
np=${NP:-2}
fls=${FLS:-"FL035 FL050"}
nspread=${NSPREAD:-2}
py=$(command -v /usr/bin/python3 || command -v python3)
ms="$build/bin/millsound"
mpi() { if [ "$np" = 1 ]; then "$@"; else mpirun --allow-run-as-root -np "$np" "$@"; fi; }
grid() { if [ "$np" = 1 ]; then echo "-var PX 1 -var PY 1"; else echo "-var PX $np -var PY 1"; fi; }
stamp() { date +%s; }
renice -n 5 $$ >/dev/null   # every code below runs at nice 5
mkdir -p "$work"
t_start=$(stamp)
for fl in $fls; do
  d="$work/$fl"
  mkdir -p "$d"
  # 1. millsound's bed: fill (compaction), settle 0.3 s, written as a LAMMPS data file
  if [ ! -f "$d/bed/settled.data" ]; then
    t=$(stamp)
    "$ms" run "$here/anchor_$fl.toml" --out "$d/bed" --threads "$np" --quiet \
      --set time.steady_s=0 --set time.record_s=0 --set impacts.enabled=false --set output.beds=data --set output.snapshots=false
    echo "$fl bed: millsound fill + settle in $(( $(stamp) - t )) s"
  fi
  bed="$d/bed/settled.data"
  # 2. millsound from the bed: 2000 steps of settling (the relaxation), 1.8 s of rotation, 0.2 s recorded
  if [ ! -f "$d/millsound/summary.json" ]; then
    t=$(stamp)
    "$ms" run "$here/anchor_$fl.toml" --out "$d/millsound" --threads "$np" --quiet \
      --set drum.initial_state="$bed" --set time.settle_s=0.01 --set time.steady_s=1.8 --set time.record_s=0.2 \
      --set output.monitors_every=100 --set 'output.means_window_s=[1.0, 2.0]' --set output.snapshots=false
    echo "$fl millsound: $(( $(stamp) - t )) s"
  fi
  # 2b. millsound's own spread from the same bed: the relaxation NSPREAD times 100 steps longer, so the rotation
  #     starts from states that differ by the motion of a settled bed in 100 steps (chaos does the rest)
  for k in $(seq 1 "$nspread"); do
    if [ ! -f "$d/millsound_$k/summary.json" ]; then
      t=$(stamp)
      "$ms" run "$here/anchor_$fl.toml" --out "$d/millsound_$k" --threads "$np" --quiet \
        --set drum.initial_state="$bed" --set time.settle_s="$("$py" -c "print(0.01 + $k * 100 * 5e-6)")" --set time.steady_s=1.8 \
        --set time.record_s=0.2 --set output.monitors_every=100 --set 'output.means_window_s=[1.0, 2.0]' --set output.snapshots=false
      echo "$fl millsound, relaxation +$((k * 100)) steps: $(( $(stamp) - t )) s"
    fi
  done
  # 3. LIGGGHTS (mesh drum) from the bed
  if [ ! -f "$d/liggghts/done" ]; then
    t=$(stamp)
    rm -rf "$d/liggghts" && mkdir -p "$d/liggghts/mesh" "$d/liggghts/data"
    cp "$here"/liggghts/in.* "$here/liggghts/gen_geometry.py" "$d/liggghts/"
    (cd "$d/liggghts" && "$py" gen_geometry.py >/dev/null &&
     mpi liggghts -in in.physics -var DATA "$bed" -var OUT out $(grid) -log log.liggghts -screen screen.liggghts)
    touch "$d/liggghts/done"
    echo "$fl LIGGGHTS: $(( $(stamp) - t )) s"
  fi
  # 4. LAMMPS (analytic rotating cylinder) from the bed
  if [ ! -f "$d/lammps/done" ]; then
    t=$(stamp)
    rm -rf "$d/lammps" && mkdir -p "$d/lammps"
    cp "$here"/lammps/in.* "$d/lammps/"
    (cd "$d/lammps" && OMP_NUM_THREADS=1 mpi lmp -in in.physics -var DATA "$bed" -var OUT out $(grid) -log log.lammps -screen none)
    touch "$d/lammps/done"
    echo "$fl LAMMPS: $(( $(stamp) - t )) s"
  fi
done
"$py" "$here/parity.py" "$work" --json "$work/parity.json"
echo "physics.sh: $(( $(stamp) - t_start )) s wall; load: $(uptime)"
