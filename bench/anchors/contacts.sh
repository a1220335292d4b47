#!/usr/bin/env bash
# Single-contact cases of the drum anchor in millsound, LIGGGHTS and LAMMPS, side by side:
#
#   bench/anchors/contacts.sh [BUILD_DIR] [WORKDIR]      (default: build, /tmp/millsound-contacts)
#
# contacts.py writes one LAMMPS data file per case (a ball hitting the still shell head-on, obliquely sliding,
# obliquely sticking, spinning; a ball at rest dragged by the turning shell; two balls head-on and oblique);
# each code reads it, runs the few milliseconds of the case under its anchor physics (millsound:
# anchor_FL050.toml with the bed as drum.initial_state; LIGGGHTS and LAMMPS: in.contact with their in.common)
# and writes the final state; contacts.py prints the normal and tangential velocities and spins after the
# contact, one table per case. Which term differs where the drum numbers differ (physics.sh) shows up here.
# Needs what physics.sh needs; one rank each; under a minute.
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
work=$(realpath -m "${2:-/tmp/millsound-contacts}")  # absolute: the peers read the cases from inside their own folders
here=$(cd "$(dirname "$0")" && pwd)
py=$(command -v /usr/bin/python3 || command -v python3)
renice -n 5 $$ >/dev/null
rm -rf "$work" && mkdir -p "$work/millsound" "$work/liggghts/mesh" "$work/liggghts/data" "$work/lammps"
"$py" "$here/contacts.py" write "$work" > "$work/cases.txt"
cp "$here"/liggghts/in.* "$here/liggghts/gen_geometry.py" "$work/liggghts/"
cp "$here"/lammps/in.* "$work/lammps/"
(cd "$work/liggghts" && "$py" gen_geometry.py >/dev/null)
while read -r name rpm steps; do
  data="$work/$name.data"
  "$build/bin/millsound" run "$here/anchor_FL050.toml" --out "$work/millsound/$name" --threads 1 --quiet \
    --set drum.particle_count=0 --set drum.initial_state="$data" --set drum.rpm="$rpm" --set drum.ramp_s=0 \
    --set time.settle_s=0 --set time.steady_s="$("$py" -c "print($steps * 5e-6)")" --set time.record_s=0 \
    --set impacts.enabled=false --set output.beds=data --set output.snapshots=false
  (cd "$work/liggghts" && liggghts -in in.contact -var DATA "$data" -var RPM "$rpm" -var NSTEPS "$steps" \
     -var OUT "$name.dump" -log "log.$name" -screen "screen.$name")
  (cd "$work/lammps" && lmp -in in.contact -var DATA "$data" -var RPM "$rpm" -var NSTEPS "$steps" \
     -var OUT "$name.data" -log "log.$name" -screen none)
done < "$work/cases.txt"
"$py" "$here/contacts.py" report "$work"
