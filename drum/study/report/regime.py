#!/usr/bin/python3
"""Flow regime of drum snapshots (.vtp written by `millsound run --set output.vtk_every=N`).

Interpreter: Debian's /usr/bin/python3 with python3-numpy (the README's set-up command installs it).

usage: regime.py OMEGA_rad_s DRUM_RADIUS_m BALL_DIAMETER_m AXIAL_LENGTH_m SNAPSHOT.vtp...

Per snapshot, and the median (range) over all: the dynamic angle of repose (straight line fitted to the free
surface, the highest ball top in bins of 2 d over the bins more than 3 d inside the shell: the definition of
summary.json `surface_angle_deg`); the S-shape of the surface (r.m.s. residual of that line and of a cubic,
and where the cubic's inflection lies on the chord, -0.5..0.5); the fraction of balls rising with the shell
((x v_y - y v_x)/r^2 > 0) and co-rotating at more than Omega/2 (summary.json `corotating_fraction`); balls
more than 4 d above the fitted cubic surface (cataracting flights); balls without a neighbour within 1.02 d.
"""
import re
import sys

import numpy as np


def read_vtp(path):
    text = open(path).read()
    pts = re.search(r'<Points>\s*<DataArray[^>]*>(.*?)</DataArray>', text, re.S).group(1)
    vel = re.search(r'<DataArray type="Float64" Name="velocity"[^>]*>(.*?)</DataArray>', text, re.S).group(1)
    return np.array(pts.split(), dtype=float).reshape(-1, 3), np.array(vel.split(), dtype=float).reshape(-1, 3)


def regime(path, omega, radius, d, length):
    x, v = read_vtp(path)
    px, py = x[:, 0], x[:, 1]
    r2 = px * px + py * py
    w = (px * v[:, 1] - py * v[:, 0]) / r2
    edges = np.arange(-radius, radius + 2 * d, 2 * d)
    k = np.clip(((px + radius) / (2 * d)).astype(int), 0, len(edges) - 2)
    xs, ys = [], []
    for b in range(len(edges) - 1):
        sel = k == b
        if not sel.any():
            continue
        xc, top = -radius + (b + 0.5) * 2 * d, py[sel].max() + 0.5 * d
        if np.hypot(xc, top) <= radius - 3 * d:
            xs.append(xc), ys.append(top)
    xs, ys = np.array(xs), np.array(ys)
    angle = np.degrees(np.arctan(np.polyfit(xs, ys, 1)[0]))
    u = (xs - xs.mean()) / (xs.max() - xs.min())
    c3 = np.polyfit(u, ys, 3)
    linear_rms = np.std(ys - np.polyval(np.polyfit(u, ys, 1), u))
    cubic_rms = np.std(ys - np.polyval(c3, u))
    inflection = -c3[1] / (3 * c3[0]) if c3[0] != 0 else np.inf
    surface = np.polyval(c3, np.clip((px - xs.mean()) / (xs.max() - xs.min()), u.min(), u.max()))
    flights = int(np.sum(py > surface + 4 * d))
    pts = np.c_[px, py, x[:, 2]]
    neighbours = np.zeros(len(px), dtype=int)
    for a in range(0, len(px), 400):
        dd = pts[a:a + 400, None, :] - pts[None, :, :]
        dd[..., 2] -= length * np.round(dd[..., 2] / length)
        neighbours[a:a + 400] = np.sum(np.einsum('ijk,ijk->ij', dd, dd) < (1.02 * d) ** 2, axis=1) - 1
    isolated = int(np.sum((neighbours == 0) & (np.sqrt(r2) < radius - 0.51 * d)))
    return {"angle_deg": angle, "linear_rms_mm": 1e3 * linear_rms, "cubic_rms_mm": 1e3 * cubic_rms,
            "inflection": inflection, "rising": float(np.mean(w > 0)), "corotating": float(np.mean(w > 0.5 * omega)),
            "flights": flights, "isolated": isolated, "balls": len(px)}


def main():
    omega, radius, d, length = map(float, sys.argv[1:5])
    rows = []
    for f in sys.argv[5:]:
        r = regime(f, omega, radius, d, length)
        rows.append(r)
        print(f.split('/')[-1], " ".join(f"{k}={val:.3g}" for k, val in r.items()))
    if rows:
        print("median (min..max) over", len(rows), "snapshots:")
        for key in rows[0]:
            vals = np.array([r[key] for r in rows], dtype=float)
            print(f"  {key}: {np.median(vals):.3g} ({vals.min():.3g}..{vals.max():.3g})")


if __name__ == "__main__":
    main()
