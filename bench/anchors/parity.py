#!/usr/bin/env python3
"""Like-for-like window means of millsound, LIGGGHTS and LAMMPS on one bed (bench/anchors/physics.sh).

Usage: parity.py WORKDIR [--json OUT.json]. Standard library only (any python3 >= 3.8).

WORKDIR/<FL>/ holds, per filling level (FL035, FL050), what physics.sh ran:
  millsound/{summary.json,monitors.csv,impacts.csv}      millsound from the bed
  liggghts/out_series.txt, liggghts/out_onsets.txt       LIGGGHTS in.physics
  lammps/out_series.txt,   lammps/out_onsets.txt         LAMMPS in.physics
Every code samples the same instantaneous quantities at the same steps (every NEVERY steps of rotation) and
dumps every ball-shell contact onset over the same last NIMP steps; this script applies one definition to all:
  power      -T_z * Omega, T_z the torque of the balls on the drum; mean over rotation time (T0, T1]
  KE_t, KE_r translational, rotational kinetic energy per ball; same window
  contacts   balls touching the shell (overlap > 0 / wall force != 0); same window
  slip       mean over those balls of |v - Omega z x R r_hat| (per sample, then the window mean)
  onsets/s   new ball-shell contacts per second over the recording window (the last NIMP steps)
  E80        80th percentile (linear interpolation) of 1/2 m v_n^2 over the onsets with v_n >= 0.1 m/s
"""
import csv
import json
import math
import os
import sys

DT = 5e-6             # s, all three decks
NRELAX = 2000         # steps of relaxation in the still drum before the rotation (all three)
RPM = 45.0
OMEGA = 2.0 * math.pi * RPM / 60.0
MASS = 7800.0 * math.pi / 6.0 * 0.0127 ** 3   # kg, 8.3657e-3
VN_MIN = 0.1          # m/s, counted impacts
T0, T1 = 1.0, 2.0     # s of rotation: the window of the means
REC_S = 0.2           # s: the recording window (the last 0.2 s of the 2.0 s of rotation)


def quantile(values, q):
    """Linear interpolation between order statistics (numpy's default; millsound's drum::quantile)."""
    v = sorted(values)
    if not v:
        return float("nan")
    pos = q * (len(v) - 1)
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (pos - lo) * (v[hi] - v[lo])


def window(samples):
    """samples: (t_rot, torque, ke_t, ke_r, contacts, slip_sum_or_mean, is_sum); means over (T0, T1]."""
    rows = [s for s in samples if T0 + 1e-9 < s[0] <= T1 + 1e-9]
    if not rows:
        raise SystemExit("no samples in the window (%.2f, %.2f] s of rotation: did the run finish?" % (T0, T1))
    n = float(len(rows))
    return {"samples": len(rows),
            "power_W": sum(-r[1] * OMEGA for r in rows) / n,
            "ke_t": sum(r[2] for r in rows) / n,
            "ke_r": sum(r[3] for r in rows) / n,
            "contacts": sum(r[4] for r in rows) / n,
            "slip": sum(r[5] for r in rows) / n}


def peer_series(path, balls):
    """fix ave/time file: step torque ke_t ke_r contacts slip_sum (instantaneous, every NEVERY steps)."""
    out = []
    for line in open(path):
        if line.startswith("#") or not line.strip():
            continue
        step, tq, ket, ker, nw, slip = (float(x) for x in line.split()[:6])
        out.append(((step - NRELAX) * DT, tq, ket / balls, ker / balls, nw, slip / nw if nw > 0 else 0.0))
    return out


def peer_onsets(path, first_step, steps):
    """Thresholded per-step dump of onsets: v_n (last column) of those in steps (first_step, first_step + steps]."""
    vn, step, n_atoms, reading, frames = [], None, 0, False, set()
    lines = iter(open(path))
    for line in lines:
        if line.startswith("ITEM: TIMESTEP"):
            step = int(next(lines))
            reading = False
        elif line.startswith("ITEM: NUMBER OF ATOMS"):
            n_atoms = int(next(lines))
        elif line.startswith("ITEM: ATOMS"):
            reading = first_step < step <= first_step + steps   # the setup frame (first_step) flags every contact
            if reading:
                frames.add(step)
        elif reading and line.strip():
            vn.append(float(line.split()[-1]))
    if len(frames) < steps:
        raise SystemExit("%s: only %d of the %d recording steps were dumped (run cut short?)" % (path, len(frames), steps))
    return vn


def impact_numbers(vn, seconds):
    counted = [0.5 * MASS * v * v for v in vn if v >= VN_MIN]
    return {"onsets_per_s": len(vn) / seconds, "impacts_per_s": len(counted) / seconds, "e80_J": quantile(counted, 0.8)}


def millsound(d):
    s = json.load(open(os.path.join(d, "summary.json")))
    balls = s["particles"]
    rot0 = s["record_start_s"] - s["steady"]["reached_after_s"]   # engine clock when the drum started turning
    samples = []
    with open(os.path.join(d, "monitors.csv")) as f:
        for r in csv.DictReader(f):
            samples.append((float(r["t_s"]) - rot0, float(r["torque_N_m"]), float(r["ke_translational_J"]) / balls,
                            float(r["ke_rotational_J"]) / balls, float(r["shell_contacts"]), float(r["shell_slip_speed_mps"])))
    with open(os.path.join(d, "impacts.csv")) as f:
        vn = [float(r["vn_mps"]) for r in csv.DictReader(f)]
    out = window(samples)
    out.update(impact_numbers(vn, s["record_s"]))
    out["balls"] = balls
    out["summary_window"] = s.get("window", {})
    return out


def peer(d, balls):
    nrot = int(round((T1) / DT))
    nimp = int(round(REC_S / DT))
    out = window(peer_series(os.path.join(d, "out_series.txt"), balls))
    out.update(impact_numbers(peer_onsets(os.path.join(d, "out_onsets.txt"), NRELAX + nrot - nimp, nimp), REC_S))
    out["balls"] = balls
    return out


QUANTITIES = [("power_W", "power W", "%.1f"), ("ke_t", "KE_t/ball J", "%.3e"), ("ke_r", "KE_r/ball J", "%.3e"),
              ("contacts", "shell contacts", "%.1f"), ("slip", "slip m/s", "%.4f"), ("onsets_per_s", "onsets/s", "%.4g"),
              ("e80_J", "E80 J", "%.3e")]


def main():
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    work = sys.argv[1]
    results = {}
    for fl in ("FL035", "FL050"):
        d = os.path.join(work, fl)
        if not os.path.isdir(d):
            continue
        ms = millsound(os.path.join(d, "millsound"))
        runs = [ms] + [millsound(os.path.join(d, x)) for x in sorted(os.listdir(d))
                       if x.startswith("millsound_") and os.path.exists(os.path.join(d, x, "summary.json"))]
        ms = dict(ms)
        for key, _, _ in QUANTITIES:
            v = [r[key] for r in runs]
            ms[key] = sum(v) / len(v)
            ms[key + "_min"], ms[key + "_max"] = min(v), max(v)
        ms["runs"] = len(runs)
        results[fl] = {"millsound": ms,
                       "LIGGGHTS": peer(os.path.join(d, "liggghts"), ms["balls"]),
                       "LAMMPS": peer(os.path.join(d, "lammps"), ms["balls"])}
    for fl, r in results.items():
        ms = r["millsound"]
        print("\n%s, %d balls, 45 rpm, one bed; means over %.1f-%.1f s of rotation, impacts over the last %.1f s; "
              "millsound: mean of %d runs from the bed (relaxed 2000, 2100, ... steps), their range the spread of a "
              "chaotic trajectory:" % (fl, ms["balls"], T0, T1, REC_S, ms["runs"]))
        print("| quantity | millsound | its spread | LIGGGHTS | LAMMPS | millsound / peers' mean | LIGGGHTS / LAMMPS |")
        print("| --- | --- | --- | --- | --- | --- | --- |")
        for key, name, f in QUANTITIES:
            m, g, l = ms[key], r["LIGGGHTS"][key], r["LAMMPS"][key]
            spread = 100.0 * (ms[key + "_max"] - ms[key + "_min"]) / m if m else 0.0
            print("| %s | %s | %.1f %% | %s | %s | %+.1f %% | %+.1f %% |" % (name, f % m, spread, f % g, f % l,
                                                                        100.0 * (m / (0.5 * (g + l)) - 1.0), 100.0 * (g / l - 1.0)))
    if "--json" in sys.argv:
        json.dump(results, open(sys.argv[sys.argv.index("--json") + 1], "w"), indent=1)


if __name__ == "__main__":
    main()
