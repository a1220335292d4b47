#!/usr/bin/env bash
# The restitution of the LAMMPS deck's drum wall (in.common's fix wall/gran/region), measured by one bounce.
#
#   bench/anchors/lammps/wall_bounce.sh [WEIN ...]      (default: in.common's EIN = 0.8621)
#
# A 12.7 mm steel ball is dropped from rest H = 0.02 m above the bottom of the still drum (in.bounce) and hits the
# shell at sqrt(2 g H) = 0.626 m/s; e = sqrt(apex / H) of its first rebound. The scene asks for e = 0.9 at the wall
# (millsound's wall gives it: `millsound validate`, Chung & Ooi test 3). Measured 2026-12-18 with LAMMPS 29 Sep 2021
# (Debian 12): WEIN = 0.8621, the deck's input, gives e = 0.104 (rebound 0.063 m/s), not the 0.900 the same
# input gives ball-ball contacts; e(WEIN) is not monotonic and exceeds 1 for WEIN 0.09-0.13 (README "Parity with
# the peers"). Needs Debian's lammps (`lmp`) and python3 (standard library only).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
py=$(command -v /usr/bin/python3 || command -v python3)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$here/in.common" "$here/in.bounce" "$work/"
cat > "$work/one.data" <<'DATA'
one 12.7 mm ball 0.02 m above the bottom of the R = 0.3175 m drum

1 atoms
1 atom types

-0.3429 0.3429 xlo xhi
-0.3429 0.3429 ylo yhi
0 0.0508 zlo zhi

Atoms # sphere

1 1 0.0127 7800 0 -0.29115 0.0254 0 0 0
DATA
[ $# -gt 0 ] || set -- 0.8621
for wein in "$@"; do
  (cd "$work" && lmp -in in.bounce -var DATA one.data -var OUT b -var WEIN "$wein" -log none -screen none)
  "$py" - "$work/b_traj.txt" "$wein" <<'PY'
import math, sys
frames = open(sys.argv[1]).read().split("ITEM: TIMESTEP")[1:]
rows = []
for f in frames:
    lines = f.strip().split("\n")
    _, y, vy, flag = lines[8].split()
    rows.append((int(lines[0]), float(y), float(vy), float(flag)))
floor = -0.3175 + 0.00635          # centre height of a ball resting on the bottom of the shell
first = next(i for i, r in enumerate(rows) if r[3] == 1.0)
after = [r for r in rows[first:] if r[3] == 0.0]
if not after:
    raise SystemExit("WEIN %s: the ball never left the wall" % sys.argv[2])
apex = max(r[1] for r in rows[first:]) - floor
print("WEIN %s: impact at %.4f m/s, rebound apex %.4g m, wall restitution e = %.4f"
      % (sys.argv[2], math.sqrt(2 * 9.81 * 0.02), apex, math.sqrt(max(apex, 0.0) / 0.02)))
PY
done
[ "$#" = 1 ] && [ "$1" = 0.8621 ] || exit 0
# The parity deck itself: the same drop inside in.physics (RPM 0: its relaxation, rotation and recording as
# physics.sh runs them), e from the one ball's KE series (every 10 steps); exit 1 unless e = 0.90 +- 0.02.
# The old in.physics (four `run`s: the drop fell in the third) gives e = 1.003 here.
cp "$here/in.physics" "$work/"
(cd "$work" && lmp -in in.physics -var DATA one.data -var OUT p -var RPM 0 -var NRELAX 10 -var NROT 30000 -var NIMP 100 \
   -var NEVERY 10 -log none -screen none)
"$py" - "$work/p_series.txt" <<'PY'
import math, sys
rows = [[float(x) for x in l.split()] for l in open(sys.argv[1]) if l.strip() and not l.startswith("#")]
ke = [(int(r[0]), r[2], r[4]) for r in rows]          # step, KE_t of the ball (J), shell contacts
first = next(i for i, r in enumerate(ke) if r[2] >= 1)
v_in2 = max(r[1] for r in ke[:first])                  # KE just before the impact
left = next(i for i in range(first, len(ke)) if ke[i][2] < 1)
v_out2 = max(r[1] for r in ke[left:left + 50])         # KE just after it leaves the wall
e_deck = math.sqrt(v_out2 / v_in2)
print("in.physics (the parity deck as physics.sh runs it): wall restitution e = %.4f" % e_deck)
if abs(e_deck - 0.90) > 0.02:
    sys.exit("the LAMMPS parity deck's wall is not at the scene's e = 0.90: its numbers would not be the scene's")
PY
