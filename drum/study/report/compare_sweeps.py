#!/usr/bin/python3
"""Two sweeps of the paper grid side by side, each difference called against the seed spread (issue 17 pts 3, 4).

    /usr/bin/python3 drum/study/report/compare_sweeps.py A_DIR B_DIR [--spread REP_DIR] [--label-a A] [--label-b B] [--md FILE.md]

A_DIR, B_DIR: sweep directories on which `millsound report` has run (their report.json is read). Conditions are
matched on (fill level requested, rpm); a sweep with a seed axis contributes its replicate groups' means.
REP_DIR (default: whichever of A, B has replicates): a replicated sweep whose groups' sd is the one-record scatter
given to a side that has only one seed at that condition (its own sd where it has several). A difference Δ = B − A
is **supported** when |Δ| > 2 sqrt(sd_A²/n_A + sd_B²/n_B), the rule of report.md "Spread over replicates".

Prints (and writes with --md) per condition E80, power, impact rate and regime of both, then the paper's claims
(section 3.2, Fig. 3b, Fig. 5) for each sweep: E80 rise at FL 0.35 and at FL 0.5 over 30 -> 75 rpm, E80 at FL 0.5
from 60 to 75 rpm (the paper: flat, cataracting), where FL 0.5 turns cataracting, and Eq. 6's R² and LOO RMSE.
Standard library only (any python3).
"""
import argparse
import json
import math
import os
import sys

QUANTITIES = [("e80_J", "E80 (J)"), ("power_W", "power (W)"), ("impacts_per_s", "impacts/s")]


def fail(msg):
    print("compare_sweeps.py: " + msg, file=sys.stderr)
    sys.exit(2)


def load(sweep_dir):
    path = os.path.join(sweep_dir, "report.json")
    if not os.path.isfile(path):
        fail(f"{path}: no such file (run `millsound report {sweep_dir}` first)")
    with open(path) as fh:
        try:
            return json.load(fh)
        except json.JSONDecodeError as e:
            fail(f"{path}: not JSON ({e}); rerun `millsound report {sweep_dir}`")


def key(fl, rpm):
    return (round(fl, 6), round(rpm, 6))


def table(report):
    """(fl, rpm) -> {quantity: (mean, sd or None, n), 'regime': str}, from the report's replicate groups (a sweep
    without a seed axis has groups of one: sd None)."""
    out = {}
    groups = (report.get("replicates") or {}).get("groups") or []
    if not groups:
        fail("report.json has no replicate groups (written by an older millsound: rerun `millsound report`)")
    for g in groups:
        row = {q: (g[q]["mean"], g[q]["sd"] if g[q]["n"] > 1 else None, g[q]["n"]) for q, _ in QUANTITIES}
        row["regime"] = g.get("regime", "")
        out[key(g["fill_level_requested"], g["rpm"])] = row
    return out


def spread_of(rep_table):
    return {k: {q: v[q][1] for q, _ in QUANTITIES} for k, v in rep_table.items()}


def eq6(report):
    fit = ((report.get("fits") or {}).get("ols") or {}).get("fit") or {}
    return fit.get("r2"), fit.get("loo_rmse_j")


def claims(t, label):
    """The paper's claims, read off one sweep's table."""
    lines = []
    for fl in (0.35, 0.5):
        a, b = t.get(key(fl, 30.0)), t.get(key(fl, 75.0))
        if a and b:
            lines.append(f"| {label} | E80 at FL {fl}, 30 -> 75 rpm | {fmt(a['e80_J'][0])} -> {fmt(b['e80_J'][0])} J ({pct(a['e80_J'][0], b['e80_J'][0])}) |")
    a, b = t.get(key(0.5, 60.0)), t.get(key(0.5, 75.0))
    if a and b:
        lines.append(f"| {label} | E80 at FL 0.5, 60 -> 75 rpm (paper: flat) | {fmt(a['e80_J'][0])} -> {fmt(b['e80_J'][0])} J ({pct(a['e80_J'][0], b['e80_J'][0])}) |")
    regimes = [(k[1], v["regime"]) for k, v in sorted(t.items()) if abs(k[0] - 0.5) < 1e-9]
    first = next((rpm for rpm, r in regimes if r == "cataracting"), None)
    lines.append(f"| {label} | FL 0.5 first cataracting speed (paper: after 60 rpm) | {fmt_rpm(first)} |")
    regimes35 = sorted({v["regime"] for k, v in t.items() if abs(k[0] - 0.35) < 1e-9})
    lines.append(f"| {label} | FL 0.35 regimes | {', '.join(regimes35)} |")
    return lines


def fmt(x):
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.4g}"


def fmt_rpm(x):
    return "none" if x is None else f"{x:g} rpm"


def pct(a, b):
    return f"{(b - a) / a * 100:+.1f} %" if a else "—"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--spread", help="replicated sweep whose seed sd is the one-record scatter")
    ap.add_argument("--label-a", default=None)
    ap.add_argument("--label-b", default=None)
    ap.add_argument("--md", help="also write the tables to this Markdown file")
    args = ap.parse_args()
    ra, rb = load(args.a), load(args.b)
    la = args.label_a or os.path.basename(os.path.normpath(args.a))
    lb = args.label_b or os.path.basename(os.path.normpath(args.b))
    ta, tb = table(ra), table(rb)
    spread = {}
    if args.spread:
        spread = spread_of(table(load(args.spread)))
    else:
        for t in (ta, tb):
            if any(v["e80_J"][2] > 1 for v in t.values()):
                spread = spread_of(t)
                break
    if not spread:
        fail("no side has replicates: give --spread REP_DIR (a sweep with a scene.seed axis) for the seed scatter")
    common = sorted(set(ta) & set(tb))
    if not common:
        fail(f"{la} and {lb} share no (fill level, rpm) condition")
    out = [f"# {lb} against {la}", "",
           f"Δ = {lb} − {la}; **supported** when |Δ| > 2·√(sd_A²/n_A + sd_B²/n_B), sd a side's own seed sd where it has "
           f"several seeds, else the replicated sweep's at that condition.", "",
           "| condition | " + " | ".join(f"{name}: {la} / {lb} / Δ" for _, name in QUANTITIES) + f" | regime {la} / {lb} |",
           "| --- | " + " | ".join("---" for _ in QUANTITIES) + " | --- |"]
    counts = {q: [0, 0] for q, _ in QUANTITIES}
    for k in common:
        cells = []
        for q, _ in QUANTITIES:
            (ma, sa, na), (mb, sb, nb) = ta[k][q], tb[k][q]
            sd_rep = spread.get(k, {}).get(q)
            sa = sa if sa is not None else sd_rep
            sb = sb if sb is not None else sd_rep
            if sa is None or sb is None:
                verdict = "spread unmeasured"
            else:
                se2 = 2.0 * math.sqrt(sa * sa / na + sb * sb / nb)
                supported = abs(mb - ma) > se2
                counts[q][0 if supported else 1] += 1
                verdict = ("**supported**" if supported else "within") + f" (2 SE {fmt(se2)})"
            cells.append(f"{fmt(ma)} / {fmt(mb)} / {pct(ma, mb)} {verdict}")
        out.append(f"| FL {k[0]:g}, {k[1]:g} rpm | " + " | ".join(cells) + f" | {ta[k]['regime']} / {tb[k]['regime']} |")
    out += ["", "| quantity | supported | within the spread |", "| --- | --- | --- |"]
    out += [f"| {name} | {counts[q][0]} | {counts[q][1]} |" for q, name in QUANTITIES]
    out += ["", "The paper's claims (section 3.2, Fig. 3b) read off each sweep:", "", "| sweep | claim | value |", "| --- | --- | --- |"]
    out += claims(ta, la) + claims(tb, lb)
    for label, r in ((la, ra), (lb, rb)):
        r2, loo = eq6(r)
        out.append(f"| {label} | Eq. 6 (OLS through the origin): R², LOO RMSE (paper Fig. 5: close agreement) | {fmt(r2)}, {fmt(loo)} J |")
    text = "\n".join(out) + "\n"
    print(text, end="")
    if args.md:
        with open(args.md, "w") as fh:
            fh.write(text)


if __name__ == "__main__":
    main()
