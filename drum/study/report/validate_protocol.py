#!/usr/bin/python3
"""A fast sweep protocol against the paper's fixed one, condition by condition (issue 16, point 4).

    /usr/bin/python3 drum/study/report/validate_protocol.py FIXED_DIR FAST_DIR [--window-dir DIR] [--md FILE.md] [--json FILE.json]

FIXED_DIR: a sweep run with the fixed protocol (e.g. `millsound sweep paper --protocol independent`);
FAST_DIR: the same grid with the fast one (e.g. `millsound sweep paper_replicates`), with one or more seeds.
Conditions are matched on (fill level requested, rpm). For each of E80, power, impact rate and the fit sensor's
six peaks P1-P6 the difference of the fast mean (n seeds) from the fixed value (its seed-1 condition, or the
mean of its seeds) must lie within

    |Δ| <= 2 sqrt(sd_fixed² + sd_fast²/n)

where sd is the scatter of one 0.2 s record: the coefficient of variation over the seeds of each condition,
pooled (root mean square) over the speeds of a fill level, times the condition's value. The fast protocol's
seeds measure it; the fixed protocol's own seeds do when it has several, `--window-csv FL:FILE` (per-window
answers of a long fixed-protocol run, e.g. `millsound windows --out`) or `--fixed-cv` give it measured,
otherwise it is taken equal to the fast one's; a fast sweep of one seed takes the fixed one's. Also reports, per chained condition, how fast the power relaxes after the speed step
(monitors.csv: means over 0.1 s bins of the spin-up against the record window).
Needs numpy (Debian's /usr/bin/python3 has it).
"""
import argparse
import csv
import json
import math
import os
import sys

import numpy as np

QUANTITIES = ["e80_J", "power_W", "impacts_per_s"] + [f"P{i}" for i in range(1, 7)]
LABELS = {"e80_J": "E80", "power_W": "power", "impacts_per_s": "impacts/s"}


def conditions(sweep_dir, sensor):
    """(fl, rpm) -> list of (seed, values dict, summary, directory)."""
    out = {}
    for name in sorted(os.listdir(sweep_dir)):
        d = os.path.join(sweep_dir, name)
        f = os.path.join(d, "summary.json")
        if not os.path.isfile(f):
            continue
        with open(f) as fh:
            s = json.load(fh)
        if "e80_J" not in s:
            continue
        v = {"e80_J": s["e80_J"], "power_W": s["power_W"], "impacts_per_s": s["impacts_per_s"]}
        peaks = s.get("acoustics", {}).get("peaks", [])
        if len(peaks) > sensor:
            for i, m in enumerate(peaks[sensor]["modes"][:6]):
                v[f"P{i + 1}"] = m["amplitude_pa"]
        seed = s.get("scene", {}).get("scene", {}).get("seed", -1)
        key = (round(s["fill_level_requested"], 6), round(s["rpm"], 6))
        out.setdefault(key, []).append((seed, v, s, d))
    return out


def pooled_cv(groups, q):
    """Root mean square over conditions of sd/mean over their seeds (conditions with >= 2 seeds)."""
    cvs = []
    for members in groups:
        x = np.array([m[1][q] for m in members if q in m[1]], dtype=float)
        if len(x) >= 2 and x.mean() != 0:
            cvs.append(np.std(x, ddof=1) / abs(x.mean()))
    return (math.sqrt(float(np.mean(np.square(cvs)))), len(cvs)) if cvs else (float("nan"), 0)


def relaxation(summary, directory):
    """Power means in 0.1 s bins of the spin-up (rotation time) and in the record window, from monitors.csv."""
    f = os.path.join(directory, "monitors.csv")
    if not os.path.isfile(f) or summary.get("bed", {}).get("method") != "import":
        return None
    t, p = [], []
    with open(f) as fh:
        for row in csv.DictReader(fh):
            t.append(float(row["t_s"]))
            p.append(float(row["power_W"]))
    t, p = np.array(t), np.array(p)
    rec0 = summary["record_start_s"]
    spin = summary["steady"]["reached_after_s"]
    start = rec0 - spin
    bins = []
    b = start
    while b < rec0 - 1e-9:
        m = (t > b) & (t <= min(b + 0.1, rec0))
        bins.append(float(p[m].mean()) if m.any() else float("nan"))
        b += 0.1
    m = (t > rec0) & (t <= rec0 + summary["record_s"])
    return {"spin_up_bins_W": bins, "record_W": float(p[m].mean()) if m.any() else float("nan"),
            "record_sd_W": float(p[m].std(ddof=1)) if m.sum() > 1 else float("nan")}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("fixed")
    ap.add_argument("fast")
    ap.add_argument("--sensor", type=int, default=0, help="sensor index of the peaks (0 = bottom)")
    ap.add_argument("--md", help="write the table as Markdown here")
    ap.add_argument("--json", help="write every number as JSON here")
    ap.add_argument("--fixed-cv", default="", help="measured one-record CVs of the fixed protocol: 0.5=e80_J:0.063,...")
    ap.add_argument("--window-csv", action="append", default=[], metavar="FL:FILE",
                    help="per-window answers of a long fixed-protocol run at fill level FL (one row per 0.2 s window: "
                         "e80_J, power_W, impacts_per_s, bottom_P1..6 or bottom_P1_pa..); the CV over its windows, "
                         "pooled (root mean square) over the files of a fill level, is the fixed protocol's one-record scatter")
    ap.add_argument("--window-dir", help="every FL<fl>_*.csv in this directory, as --window-csv <fl>:FILE")
    ap.add_argument("--window-from", type=float, default=2.0, help="use windows starting at this rotation time or later (s)")
    a = ap.parse_args()

    fixed, fast = conditions(a.fixed, a.sensor), conditions(a.fast, a.sensor)
    keys = sorted(set(fixed) & set(fast))
    if not keys:
        sys.exit(f"no condition (fill level, rpm) in both {a.fixed} and {a.fast}")
    fills = sorted({k[0] for k in keys})
    given = {}
    for item in filter(None, a.fixed_cv.split(",")):
        fl, rest = item.split("=")
        q, cv = rest.split(":")
        given[(round(float(fl), 6), q)] = float(cv)
    by_fill = {}
    if a.window_dir:
        for f in sorted(os.listdir(a.window_dir)):
            if f.startswith("FL") and f.endswith(".csv"):
                a.window_csv.append(f[2:].split("_")[0] + ":" + os.path.join(a.window_dir, f))
    for item in a.window_csv:
        fl, f = item.split(":", 1)
        by_fill.setdefault(round(float(fl), 6), []).append(f)
    for fl, files in by_fill.items():
        for q in QUANTITIES:
            cvs = []
            for f in files:
                with open(f) as fh:
                    rows = list(csv.DictReader(fh))
                col = q if not q.startswith("P") else next((c for c in (f"bottom_{q}", f"bottom_{q}_pa") if rows and c in rows[0]), None)
                tcol = next((c for c in ("t_rot_start", "rotation_from_s", "from_s") if rows and c in rows[0]), None)
                x = []
                for r in rows:
                    try:
                        if tcol and float(r[tcol]) < a.window_from - 1e-9:
                            continue
                        x.append(float(r[col]))
                    except (ValueError, TypeError, KeyError):
                        continue  # the summary rows (mean, sd, cv, n) of `millsound windows`
                if len(x) >= 2:
                    x = np.array(x)
                    cvs.append(np.std(x, ddof=1) / abs(x.mean()))
            if cvs:
                given[(fl, q)] = math.sqrt(float(np.mean(np.square(cvs))))
    cv_fast, cv_fixed = {}, {}
    for fl in fills:
        fk = [k for k in keys if k[0] == fl]
        for q in QUANTITIES:
            cv_fast[(fl, q)] = pooled_cv([fast[k] for k in fk], q)
            own = pooled_cv([fixed[k] for k in fk], q)
            if (fl, q) in given:
                cv_fixed[(fl, q)] = (given[(fl, q)], "given")
            elif own[1] > 0:
                cv_fixed[(fl, q)] = (own[0], "fixed seeds")
            else:
                cv_fixed[(fl, q)] = (cv_fast[(fl, q)][0], "= fast")
            if math.isnan(cv_fast[(fl, q)][0]):  # one seed: its record is one draw of the same 0.2 s scatter
                cv_fast[(fl, q)] = (cv_fixed[(fl, q)][0], 0)

    rows, passed, total = [], {q: 0 for q in QUANTITIES}, {q: 0 for q in QUANTITIES}
    for k in keys:
        fl, rpm = k
        ref = [m for m in fixed[k] if m[0] == 1] or fixed[k]
        row = {"fill_level": fl, "rpm": rpm, "n_fast": len(fast[k]), "n_fixed": len(ref), "q": {}}
        for q in QUANTITIES:
            xf = np.array([m[1][q] for m in ref if q in m[1]], dtype=float)
            xs = np.array([m[1][q] for m in fast[k] if q in m[1]], dtype=float)
            if len(xf) == 0 or len(xs) == 0:
                continue
            fixed_v, fast_v = float(xf.mean()), float(xs.mean())
            sd_fixed = cv_fixed[(fl, q)][0] * abs(fixed_v) / math.sqrt(len(xf))
            sd_fast = cv_fast[(fl, q)][0] * abs(fast_v)
            tol = 2.0 * math.sqrt(sd_fixed ** 2 + sd_fast ** 2 / len(xs))
            d = fast_v - fixed_v
            ok = bool(abs(d) <= tol)
            total[q] += 1
            passed[q] += ok
            row["q"][q] = {"fixed": fixed_v, "fast_mean": fast_v, "fast": xs.tolist(), "delta": d,
                           "delta_rel": d / fixed_v if fixed_v else float("nan"), "tolerance": tol,
                           "tolerance_rel": tol / abs(fixed_v) if fixed_v else float("nan"), "pass": ok}
        relax = [relaxation(m[2], m[3]) for m in fast[k]]
        row["relaxation"] = [r for r in relax if r]
        rows.append(row)

    lines = []
    lines.append("| condition | n fast | " + " | ".join(LABELS.get(q, q) for q in QUANTITIES) + " |")
    lines.append("| --- | --- |" + " --- |" * len(QUANTITIES))
    for r in rows:
        cells = []
        for q in QUANTITIES:
            c = r["q"].get(q)
            if not c:
                cells.append("—")
                continue
            cells.append(f"{100 * c['delta_rel']:+.1f} % (±{100 * c['tolerance_rel']:.0f}) {'✓' if c['pass'] else '✗'}")
        lines.append(f"| FL {r['fill_level']:g}, {r['rpm']:g} rpm | {r['n_fast']} | " + " | ".join(cells) + " |")
    lines.append("| **pass** | | " + " | ".join(f"**{passed[q]}/{total[q]}**" for q in QUANTITIES) + " |")
    lines.append("")
    lines.append("One-record scatter used (CV, pooled over the speeds of a fill level; fast: over its seeds):")
    lines.append("")
    lines.append("| fill level | source | " + " | ".join(LABELS.get(q, q) for q in QUANTITIES) + " |")
    lines.append("| --- | --- |" + " --- |" * len(QUANTITIES))
    for fl in fills:
        nf = cv_fast[(fl, QUANTITIES[0])][1]
        lines.append(f"| FL {fl:g} | fast ({f'seeds of {nf} conditions' if nf else '= fixed: one seed'}) | " +
                     " | ".join(f"{100 * cv_fast[(fl, q)][0]:.1f} %" for q in QUANTITIES) + " |")
        lines.append(f"| FL {fl:g} | fixed ({cv_fixed[(fl, QUANTITIES[0])][1]}) | " +
                     " | ".join(f"{100 * cv_fixed[(fl, q)][0]:.1f} %" for q in QUANTITIES) + " |")
    all_pass = sum(passed.values())
    all_total = sum(total.values())
    lines.append("")
    lines.append(f"Verdict: {all_pass} of {all_total} condition-quantities within |Δ| ≤ 2·√(sd_fixed² + sd_fast²/n); "
                 + ", ".join(f"{LABELS.get(q, q)} {passed[q]}/{total[q]}" for q in QUANTITIES) + ".")
    relax_rows = [(r, x) for r in rows for x in r["relaxation"]]
    if relax_rows:
        worst = []
        for r, x in relax_rows:
            b = [v for v in x["spin_up_bins_W"] if not math.isnan(v)]
            if b and x["record_W"] == x["record_W"]:
                worst.append(abs(b[-1] - x["record_W"]) / x["record_W"])
        lines.append("")
        lines.append(f"Power after the speed step (chained conditions, {len(relax_rows)}): the last 0.1 s of the spin-up "
                     f"differs from the record window's mean by {100 * np.median(worst):.1f} % (median), "
                     f"{100 * max(worst):.1f} % at most; the first 0.1 s by "
                     f"{100 * np.median([abs(x['spin_up_bins_W'][0] - x['record_W']) / x['record_W'] for _, x in relax_rows]):.1f} % (median).")
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if a.md:
        with open(a.md, "w") as fh:
            fh.write(text)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"rows": rows, "passed": passed, "total": total,
                       "cv_fast": {f"{k[0]:g}:{k[1]}": v[0] for k, v in cv_fast.items()},
                       "cv_fixed": {f"{k[0]:g}:{k[1]}": [v[0], v[1]] for k, v in cv_fixed.items()}}, fh, indent=1)
    return 0 if all_pass == all_total else 1


if __name__ == "__main__":
    sys.exit(main())
