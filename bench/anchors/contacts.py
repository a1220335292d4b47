#!/usr/bin/env python3
"""Single-contact cases of the drum anchor in millsound, LIGGGHTS and LAMMPS (bench/anchors/contacts.sh).

Usage: contacts.py write WORKDIR   -> WORKDIR/<case>.data (LAMMPS data files, one per case) and cases.json
       contacts.py report WORKDIR  -> the table of the codes' states after each case
Standard library only. Each case is one or two balls of the anchor (d = 12.7 mm steel, Table 2) started in
the drum (R = 0.3175 m, axis z) with given velocities, run for a few milliseconds under each code's anchor
physics; what comes out — rebound velocity, spin, the speed a still ball gains from the turning shell — shows
which contact law term a code computes differently (wall or pair; normal, tangential, rolling).
"""
import json
import math
import os
import sys

R = 0.3175
r = 0.00635
Z0 = 0.0254
DT = 5e-6


def at_angle(deg, gap, v_out, v_ccw, w_z=0.0):
    """A ball `gap` inside the smooth shell (centre R - r - gap from the axis) at polar angle deg, moving at
    v_out (radially outward, towards the shell) and v_ccw (tangentially, counter-clockwise)."""
    a = math.radians(deg)
    rho = R - r - gap
    c, s = math.cos(a), math.sin(a)
    return (rho * c, rho * s, Z0, v_out * c - v_ccw * s, v_out * s + v_ccw * c, 0.0, 0.0, 0.0, w_z)


# name: (balls [(x, y, z, vx, vy, vz, wx, wy, wz)], rpm, steps, what to report). LIGGGHTS' drum is a polygon of
# 360 facets with its vertices on R (facet k spans k..k+1 degrees): at 270 deg a ball meets a vertex (two
# facets 179 deg apart), at 270.5 deg the middle of a facet, which lies R (1 - cos 0.5 deg) = 12 um inside R.
CASES = {
    "wall_normal_facet_middle": ([at_angle(270.5, 2e-5, 1.0, 0.0)], 0.0, 400,
                                 "head-on at 1 m/s, where LIGGGHTS' polygon has a facet middle"),
    "wall_stick_facet_middle": ([at_angle(270.5, 2e-5, 0.5, 0.05)], 0.0, 400,
                                "v_t/v_n = 0.1, where LIGGGHTS' polygon has a facet middle"),
    "wall_normal": ([(0.0, -(R - r) + 1e-5, Z0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0)], 0.0, 400,
                    "ball hits the still shell head-on at 1 m/s (at 270 deg: a vertex of LIGGGHTS' polygon)"),
    "wall_oblique_slide": ([(0.0, -(R - r) + 1e-5, Z0, 0.6, -0.5, 0.0, 0.0, 0.0, 0.0)], 0.0, 400,
                           "v_t/v_n = 1.2 on the still shell: gross sliding, Coulomb"),
    "wall_oblique_stick": ([(0.0, -(R - r) + 1e-5, Z0, 0.05, -0.5, 0.0, 0.0, 0.0, 0.0)], 0.0, 400,
                           "v_t/v_n = 0.1: sticking, tangential stiffness and damping"),
    "wall_spin": ([(0.0, -(R - r) + 1e-5, Z0, 0.0, -0.5, 0.0, 0.0, 0.0, 50.0)], 0.0, 400,
                  "spinning ball (50 rad/s) hits the still shell"),
    "shell_drag": ([(0.0, -(R - r) + 1e-6, Z0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)], 45.0, 4000,
                   "ball at rest on the shell turning at 45 rpm, 20 ms"),
    "shell_drag_long": ([(0.0, -(R - r) + 1e-6, Z0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)], 45.0, 40000,
                        "ball at rest on the shell turning at 45 rpm, 0.2 s (rolls in place near the bottom)"),
    "pair_normal": ([(-r - 2e-5, 0.0, Z0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0), (r + 2e-5, 0.0, Z0, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0)],
                    0.0, 400, "two balls head-on at 1 m/s relative"),
    "pair_oblique": ([(-r * 1.0, -0.5 * r, Z0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0), (r * 1.0, 0.5 * r, Z0, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0)],
                     0.0, 400, "two balls at 1 m/s relative, impact parameter d/2"),
}


def write(work):
    os.makedirs(work, exist_ok=True)
    meta = {}
    for name, (balls, rpm, steps, what) in CASES.items():
        with open(os.path.join(work, name + ".data"), "w") as f:
            f.write("contact case %s: %s\n\n%d atoms\n1 atom types\n\n" % (name, what, len(balls)))
            f.write("-0.3429 0.3429 xlo xhi\n-0.3429 0.3429 ylo yhi\n0 0.0508 zlo zhi\n\nAtoms # sphere\n\n")
            for i, b in enumerate(balls, 1):
                f.write("%d 1 0.0127 7800 %.17g %.17g %.17g 0 0 0\n" % (i, b[0], b[1], b[2]))
            f.write("\nVelocities\n\n")
            for i, b in enumerate(balls, 1):
                f.write("%d %.17g %.17g %.17g %.17g %.17g %.17g\n" % ((i,) + tuple(b[3:])))
        meta[name] = {"rpm": rpm, "steps": steps, "what": what}
    json.dump(meta, open(os.path.join(work, "cases.json"), "w"), indent=1)
    for name, m in meta.items():
        print(name, m["rpm"], m["steps"])


def read_data(path):
    """id -> (x, y, z, vx, vy, vz, wx, wy, wz) from a LAMMPS data file (millsound's or LAMMPS' write_data)."""
    pos, vel, section = {}, {}, None
    for line in open(path):
        s = line.split("#")[0].strip()
        if not s:
            continue
        if s[0].isalpha():
            section = s
            continue
        t = s.split()
        if section == "Atoms":
            pos[int(t[0])] = [float(v) for v in t[4:7]]
        elif section == "Velocities":
            vel[int(t[0])] = [float(v) for v in t[1:7]]
    return {i: tuple(pos[i] + vel.get(i, [0.0] * 6)) for i in pos}


def read_dump(path):
    out, cols, reading = {}, None, False
    for line in open(path):
        if line.startswith("ITEM: ATOMS"):
            cols = line.split()[2:]
            reading = True
            out = {}
            continue
        if line.startswith("ITEM:"):
            reading = False
            continue
        if reading and line.strip():
            v = dict(zip(cols, line.split()))
            out[int(v["id"])] = tuple(float(v[k]) for k in ("x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz"))
    return out


def describe(name, state):
    """The numbers that tell the contact terms apart, per case."""
    b = state[1]
    if name.startswith(("wall", "shell")):
        # radial (normal, outward) and tangential (CCW) velocity at the ball's position; spin about z
        rr = math.hypot(b[0], b[1])
        vn = (b[3] * b[0] + b[4] * b[1]) / rr
        vt = (-b[3] * b[1] + b[4] * b[0]) / rr
        return {"v_n": vn, "v_t": vt, "v_z": b[5], "w_z": b[8], "w_xy": math.hypot(b[6], b[7])}
    c = state[2]
    dv = [b[k] - c[k] for k in range(3, 6)]
    return {"dv_x": dv[0], "dv_y": dv[1], "dv_z": dv[2], "w1_z": b[8], "w2_z": c[8]}


def report(work):
    meta = json.load(open(os.path.join(work, "cases.json")))
    results = {}
    for name in meta:
        row = {}
        for code, path, reader in (("millsound", os.path.join(work, "millsound", name, "final.data"), read_data),
                                   ("LIGGGHTS", os.path.join(work, "liggghts", name + ".dump"), read_dump),
                                   ("LAMMPS", os.path.join(work, "lammps", name + ".data"), read_data)):
            if os.path.exists(path):
                row[code] = describe(name, reader(path))
        results[name] = row
        print("\n%s — %s (%d steps, %g rpm)" % (name, meta[name]["what"], meta[name]["steps"], meta[name]["rpm"]))
        keys = list(next(iter(row.values())).keys()) if row else []
        print("| code | " + " | ".join(keys) + " |")
        print("| --- |" + " --- |" * len(keys))
        for code, d in row.items():
            print("| %s | " % code + " | ".join("%.6g" % d[k] for k in keys) + " |")
    json.dump(results, open(os.path.join(work, "contacts.json"), "w"), indent=1)


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("write", "report"):
        raise SystemExit(__doc__)
    (write if sys.argv[1] == "write" else report)(sys.argv[2])
