#!/usr/bin/env python3
"""Like-for-like window means of millsound, LIGGGHTS and LAMMPS on one bed (bench/anchors/physics.sh).

Usage: parity.py WORKDIR [--rotation-s S] [--json OUT.json]   or   parity.py WORKDIR --transient S
Standard library only (any python3 >= 3.8).
--rotation-s S (default 2.0, physics.sh ROT_S): the runs turned the drum S seconds; the means are over (S/2, S], the
impacts over the last S/10.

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
  onsets/s   new ball-shell contacts per second over the recording window (the last NIMP steps); also counted
             impacts/s (v_n >= 0.1 m/s) and a table of onsets/s by normal speed at onset (where the codes part)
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
T0, T1 = 1.0, 2.0     # s of rotation: the window of the means (--rotation-s S: S/2, S)
REC_S = 0.2           # s: the recording window (the last 0.2 s of the 2.0 s of rotation; S/10)


def quantile(values, q):
    """Linear interpolation between order statistics (numpy's default; millsound's drum::quantile)."""
    v = sorted(values)
    if not v:
        return float("nan")
    pos = q * (len(v) - 1)
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (pos - lo) * (v[hi] - v[lo])


def samples_in(samples, lo, hi):
    """The samples (t_rot, torque, ke_t, ke_r, contacts, slip[, contacts_geometric]) with lo < t_rot <= hi."""
    return [s for s in samples if lo + 1e-9 < s[0] <= hi + 1e-9]


def means(rows):
    """One definition for every code: power -T_z Omega, KE per ball, shell contacts, slip; means over the rows."""
    n = float(len(rows))
    return {"samples": len(rows),
            "power_W": sum(-r[1] * OMEGA for r in rows) / n,
            "ke_t": sum(r[2] for r in rows) / n,
            "ke_r": sum(r[3] for r in rows) / n,
            "contacts": sum(r[4] for r in rows) / n,
            "slip": sum(r[5] for r in rows) / n,
            **({"contacts_geometric": sum(r[6] for r in rows) / n} if all(len(r) > 6 for r in rows) else {})}


def window(samples):
    """Means over the window (T0, T1] of rotation time."""
    rows = samples_in(samples, T0, T1)
    if not rows:
        raise SystemExit("no samples in the window (%.2f, %.2f] s of rotation: did the run finish?" % (T0, T1))
    return means(rows)


def peer_series(path, balls):
    """fix ave/time file: step torque ke_t ke_r contacts slip_sum (instantaneous, every NEVERY steps)."""
    out = []
    for line in open(path):
        if line.startswith("#") or not line.strip():
            continue
        cols = [float(x) for x in line.split()]
        step, tq, ket, ker, nw, slip = cols[:6]
        out.append(((step - NRELAX) * DT, tq, ket / balls, ker / balls, nw, slip / nw if nw > 0 else 0.0) + tuple(cols[6:7]))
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


VN_BINS = [0.0, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0, float("inf")]   # m/s: onsets per second by normal speed at onset


def impact_numbers(vn, seconds):
    counted = [0.5 * MASS * v * v for v in vn if v >= VN_MIN]
    by_vn = [sum(1 for v in vn if lo <= v < hi) / seconds for lo, hi in zip(VN_BINS, VN_BINS[1:])]
    return {"onsets_per_s": len(vn) / seconds, "impacts_per_s": len(counted) / seconds, "e80_J": quantile(counted, 0.8),
            "onsets_per_s_by_vn": by_vn}


def millsound_series(d):
    """monitors.csv of a millsound run from the bed: (t_rot, torque, ke_t, ke_r, contacts, slip), and the ball count."""
    s = json.load(open(os.path.join(d, "summary.json")))
    balls = s["particles"]
    rot0 = s["record_start_s"] - s["steady"]["reached_after_s"]   # engine clock when the drum started turning
    samples = []
    with open(os.path.join(d, "monitors.csv")) as f:
        for r in csv.DictReader(f):
            samples.append((float(r["t_s"]) - rot0, float(r["torque_N_m"]), float(r["ke_translational_J"]) / balls,
                            float(r["ke_rotational_J"]) / balls, float(r["shell_contacts"]), float(r["shell_slip_speed_mps"])))
    return samples, balls


def millsound(d):
    s = json.load(open(os.path.join(d, "summary.json")))
    samples, balls = millsound_series(d)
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
              ("impacts_per_s", "impacts/s (v_n >= 0.1 m/s)", "%.4g"), ("e80_J", "E80 J", "%.3e")]


def transient(work, until_s, bin_s=0.01):
    """--transient S: the first S seconds of rotation, in bins of bin_s, for every run that got that far (cut-short
    peer runs included): the spin-up from the same bed, before chaos has parted the trajectories."""
    for fl in ("FL035", "FL050"):
        d = os.path.join(work, fl)
        if not os.path.isdir(d):
            continue
        runs = []
        for x in sorted(os.listdir(d)):
            p = os.path.join(d, x)
            if os.path.exists(os.path.join(p, "summary.json")) and os.path.exists(os.path.join(p, "monitors.csv")) and x != "bed":
                runs.append(("millsound " + x, millsound_series(p)[0]))
        balls = int(open(os.path.join(d, "bed", "settled.data")).read().split(" atoms")[0].split()[-1])
        for x, name in (("liggghts", "LIGGGHTS"), ("lammps", "LAMMPS"), ("lammps_noreinit", "LAMMPS, no re-init")):
            if os.path.exists(os.path.join(d, x, "out_series.txt")):
                runs.append((name, peer_series(os.path.join(d, x, "out_series.txt"), balls)))
        runs = [(n, s) for n, s in runs if s and max(r[0] for r in s) >= until_s - 1e-9]
        if not runs:
            continue
        print("\n%s, %d balls: the first %.3f s of rotation from the bed, means over bins of %.3f s" % (fl, balls, until_s, bin_s))
        print("| t_rot s | run | power W | KE_t/ball J | KE_r/ball J | shell contacts | slip m/s |")
        print("| --- | --- | --- | --- | --- | --- | --- |")
        nbins = int(round(until_s / bin_s))
        for b in range(nbins):
            lo, hi = b * bin_s, (b + 1) * bin_s
            for name, s in runs:
                rows = samples_in(s, lo, hi)
                if rows:
                    m = means(rows)
                    print("| %.4g-%.4g | %s | %.1f | %.3e | %.3e | %.1f | %.4f |" % (
                        lo, hi, name, m["power_W"], m["ke_t"], m["ke_r"], m["contacts"], m["slip"]))


def main():
    global T0, T1, REC_S
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    work = sys.argv[1]
    if "--transient" in sys.argv:
        transient(work, float(sys.argv[sys.argv.index("--transient") + 1]))
        return
    if "--rotation-s" in sys.argv:
        s = float(sys.argv[sys.argv.index("--rotation-s") + 1])
        T0, T1, REC_S = 0.5 * s, s, 0.1 * s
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
        ms["onsets_per_s_by_vn_min"] = [min(r["onsets_per_s_by_vn"][b] for r in runs) for b in range(len(VN_BINS) - 1)]
        ms["onsets_per_s_by_vn_max"] = [max(r["onsets_per_s_by_vn"][b] for r in runs) for b in range(len(VN_BINS) - 1)]
        results[fl] = {"millsound": ms,
                       "LIGGGHTS": peer(os.path.join(d, "liggghts"), ms["balls"]),
                       "LAMMPS": peer(os.path.join(d, "lammps"), ms["balls"])}
        if os.path.exists(os.path.join(d, "lammps_noreinit", "out_series.txt")):  # in.physics without its write_data
            results[fl]["LAMMPS, no re-init"] = peer(os.path.join(d, "lammps_noreinit"), ms["balls"])
    for fl, r in results.items():
        ms = r["millsound"]
        print("\n%s, %d balls, 45 rpm, one bed; means over %.3g-%.3g s of rotation, impacts over the last %.3g s; "
              "millsound: mean of %d runs from the bed (relaxed 2000, 2100, ... steps), their range the spread of a "
              "chaotic trajectory:" % (fl, ms["balls"], T0, T1, REC_S, ms["runs"]))
        extra = "LAMMPS, no re-init" in r
        print("| quantity | millsound | its spread | LIGGGHTS | LAMMPS | millsound / peers' mean | LIGGGHTS / LAMMPS |" +
              (" LAMMPS without the re-init |" if extra else ""))
        print("| --- | --- | --- | --- | --- | --- | --- |" + (" --- |" if extra else ""))
        for key, name, f in QUANTITIES:
            m, g, l = ms[key], r["LIGGGHTS"][key], r["LAMMPS"][key]
            if any(math.isnan(x) for x in (m, g, l)):   # E80 of a window without a counted impact
                print("| %s | %s | — | %s | %s | — | — |" % (name, f % m, f % g, f % l))
                continue
            spread = 100.0 * (ms[key + "_max"] - ms[key + "_min"]) / m if m else 0.0
            print("| %s | %s | %.1f %% | %s | %s | %+.1f %% | %+.1f %% |" % (name, f % m, spread, f % g, f % l,
                                                                        100.0 * (m / (0.5 * (g + l)) - 1.0), 100.0 * (g / l - 1.0)) +
                  (" %s |" % (f % r["LAMMPS, no re-init"][key]) if extra else ""))
    for fl, r in results.items():   # where the onset counts part: by normal speed at onset, every code
        print("\n%s: onsets per second by normal speed at onset v_n (m/s), over the recording window:" % fl)
        bins = ["%g-%g" % (lo, hi) for lo, hi in zip(VN_BINS, VN_BINS[1:])]
        print("| code | " + " | ".join(bins) + " |")
        print("| --- |" + " --- |" * len(bins))
        for name, v in r.items():
            if name == "millsound":   # each run from the bed: the spread of a chaotic trajectory
                print("| millsound (%d runs: min-max) | " % v["runs"] + " | ".join(
                    "%.0f-%.0f" % (lo, hi) for lo, hi in zip(v["onsets_per_s_by_vn_min"], v["onsets_per_s_by_vn_max"])) + " |")
            else:
                print("| %s | " % name + " | ".join("%.0f" % x for x in v["onsets_per_s_by_vn"]) + " |")
    for fl, r in results.items():
        for name, v in r.items():
            if "contacts_geometric" in v:
                print("%s %s: balls whose sphere crosses r = R (geometry) %.1f, flagged in contact by the wall fix %.1f"
                      % (fl, name, v["contacts_geometric"], v["contacts"]))
    if "--json" in sys.argv:
        json.dump(results, open(sys.argv[sys.argv.index("--json") + 1], "w"), indent=1)


if __name__ == "__main__":
    main()
