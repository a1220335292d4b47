#!/usr/bin/env python3
"""bed_overlaps.py BED.data [NSEG]: how far the balls of a LAMMPS data file overlap the analytic cylinder R = 0.3175 m
(millsound, LAMMPS) and the 360-facet mesh of gen_geometry.py (LIGGGHTS; vertices on R, the facets chords of it; NSEG facets, default 360):
what each code's wall sees when it reads the bed. Standard library only."""
import math, sys
R, r = 0.3175, 0.00635
NSEG = int(sys.argv[2]) if len(sys.argv) > 2 else 360
lines = open(sys.argv[1]).read().split("Atoms # sphere")[1].split("Velocities")[0].strip().splitlines()
cyl, mesh = [], []
for ln in lines:
    f = ln.split()
    x, y = float(f[4]), float(f[5])
    rho, a = math.hypot(x, y), math.atan2(y, x) % (2 * math.pi)
    am = (math.floor(a / (2 * math.pi / NSEG)) + 0.5) * 2 * math.pi / NSEG     # the facet's mid angle
    d_facet = R * math.cos(math.pi / NSEG) - rho * math.cos(a - am)            # distance centre -> facet plane
    if rho + r > R: cyl.append(rho + r - R)
    if d_facet < r: mesh.append(r - d_facet)
for name, v in (("analytic cylinder", cyl), ("%d-facet mesh" % NSEG, mesh)):
    v.sort()
    print("%-18s %d balls overlap the wall; overlap median %.2f um, max %.2f um" % (name, len(v), 1e6 * v[len(v) // 2], 1e6 * v[-1]))
