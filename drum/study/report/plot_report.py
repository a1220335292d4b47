#!/usr/bin/python3
"""Plots the figures of a millsound sweep report from the CSV files `millsound report` writes.

Interpreter: Debian's /usr/bin/python3 with the apt packages python3-matplotlib and python3-numpy
(`sudo apt-get install python3-matplotlib python3-numpy`).

Usage: plot_report.py DATA_DIR FIG_DIR
  DATA_DIR holds meta.json (figure list, pixel size, featured condition) and the CSV files; every figure in
  meta.json is written to FIG_DIR/<id>.png (and <id>.svg when meta says so). The C++ side computes every
  number; this script only draws.
"""
import csv
import json
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as e:  # pragma: no cover - depends on the machine
    sys.stderr.write("plot_report.py: %s: matplotlib and numpy are needed; install them with "
                     "`sudo apt-get install python3-matplotlib python3-numpy` and run with /usr/bin/python3\n" % e)
    sys.exit(3)

DPI = 100


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def column(data, key):
    return np.array([float(r[key]) for r in data])


def by_fill(data):
    groups = {}
    for r in data:
        groups.setdefault(float(r["fill_level"] if "fill_level_requested" not in r else r["fill_level_requested"]), []).append(r)
    return sorted(groups.items())


def fig2(data_dir, ax, meta, fig):
    d = rows(os.path.join(data_dir, "fig2.csv"))
    x, y, r, v = (column(d, k) for k in ("x_m", "y_m", "radius_m", "speed_mps"))
    # balls drawn at their true size: ellipse widths in data units (units="xy")
    from matplotlib.collections import EllipseCollection
    sc = EllipseCollection(2 * r, 2 * r, np.zeros_like(r), units="xy", offsets=np.column_stack([x, y]),
                           offset_transform=ax.transData, cmap="jet")
    sc.set_array(v)
    ax.add_collection(sc)
    R = meta.get("drum_radius_m", 0.0) or float(np.max(np.hypot(x, y) + r))
    ax.add_patch(plt.Circle((0, 0), R, fill=False, color="k", lw=1.5))
    ax.set_xlim(-1.05 * R, 1.05 * R)
    ax.set_ylim(-1.05 * R, 1.05 * R)
    ax.set_aspect("equal")
    ax.figure.colorbar(sc, ax=ax, label="speed (m/s)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def fig3a(data_dir, ax, meta, fig):
    d = rows(os.path.join(data_dir, "fig3a.csv"))
    names = []
    for r in d:
        if r["name"] not in names:
            names.append(r["name"])
    # one colour per speed (ordered along a colour map), one line style per filling level: 20 curves stay apart
    speeds = sorted({float(r["rpm"]) for r in d})
    fills = sorted({float(r["fill_level"]) for r in d})
    cmap = plt.get_cmap("viridis")
    styles = ["-", "--", ":", "-."]
    for n in names:
        sub = [r for r in d if r["name"] == n]
        rpm, fl = float(sub[0]["rpm"]), float(sub[0]["fill_level"])
        colour = cmap(speeds.index(rpm) / max(1, len(speeds) - 1) * 0.9)
        ax.plot(column(sub, "energy_J"), 100 * column(sub, "fraction"), color=colour,
                ls=styles[fills.index(fl) % len(styles)], lw=1.2, label="FL %g, %g rpm" % (fl, rpm))
    ax.set_xscale("log")
    ax.set_xlabel("impact energy E (J)")
    ax.set_ylabel("cumulative fraction of impacts (%)")
    ax.axhline(80, color="grey", lw=0.8, ls="--")
    ax.legend(fontsize=7, ncol=2)


def replicate_groups(data_dir):
    """groups.csv (mean and sd over the filling seeds of each condition) when some group has 2+ replicates."""
    path = os.path.join(data_dir, "groups.csv")
    if not os.path.exists(path):
        return None
    g = rows(path)
    return g if any(int(r["n"]) >= 2 for r in g) else None


def versus_speed(data_dir, ax, key, marker, scale=1.0):
    """Conditions against speed per fill (values times `scale`); with replicates the group means with +-1 sd error bars over the
    seeds, each replicate as a faint point."""
    groups = replicate_groups(data_dir)
    if groups is None:
        for fl, sub in by_fill(rows(os.path.join(data_dir, "conditions.csv"))):
            sub.sort(key=lambda r: float(r["rpm"]))
            ax.plot(column(sub, "rpm"), scale * column(sub, key), marker + "-", label="FL = %g" % fl)
        return
    conds = by_fill(rows(os.path.join(data_dir, "conditions.csv")))
    for fl, sub in by_fill(groups):
        sub.sort(key=lambda r: float(r["rpm"]))
        sd = scale * np.array([float(r[key + "_sd"]) if r[key + "_sd"] else 0.0 for r in sub])
        line = ax.errorbar(column(sub, "rpm"), scale * column(sub, key + "_mean"), yerr=sd, fmt=marker + "-", capsize=3,
                           label="FL = %g (mean ± sd over %s seeds)" % (fl, "/".join(sorted({r["n"] for r in sub}))))
        for cfl, csub in conds:
            if cfl == fl:
                ax.plot(column(csub, "rpm"), scale * column(csub, key), marker, color=line[0].get_color(), alpha=0.3, ms=3)


def fig3b(data_dir, ax, meta, fig):
    versus_speed(data_dir, ax, "e80_J", "o", scale=1e3)  # mJ
    ax.set_xlabel("rotation speed N (rpm)")
    ax.set_ylabel("E80 (mJ)")
    ax.legend()


def power(data_dir, ax, meta, fig):
    versus_speed(data_dir, ax, "power_W", "s")
    ax.set_xlabel("rotation speed N (rpm)")
    ax.set_ylabel("power draw (W)")
    ax.legend()


def fig4a(data_dir, ax, meta, fig):
    d = np.loadtxt(os.path.join(data_dir, "fig4a.csv"), delimiter=",", skiprows=1, ndmin=2)
    ax.plot(d[:, 0], d[:, 1], lw=0.4)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("acoustic pressure P (Pa)")


def fig4b(data_dir, ax, meta, fig):
    d = np.loadtxt(os.path.join(data_dir, "fig4b.csv"), delimiter=",", skiprows=1, ndmin=2)
    ax.plot(d[:, 0] / 1e3, d[:, 1], lw=0.6)
    for p in rows(os.path.join(data_dir, "fig4b_peaks.csv")):
        f, a = float(p["f_hz"]) / 1e3, float(p["amplitude_pa"])
        ax.plot([f], [a], "rv")
        ax.annotate(p["label"], (f, a), textcoords="offset points", xytext=(0, 6), ha="center", color="r")
    ax.set_xlim(0, min(30.0, d[-1, 0] / 1e3))
    ax.set_xlabel("frequency f (kHz)")
    ax.set_ylabel("amplitude (Pa)")


def fig5(data_dir, ax, meta, fig):
    d = rows(os.path.join(data_dir, "fig5.csv"))
    e80, fit, loo = 1e3 * column(d, "e80_J"), 1e3 * column(d, "fitted_J"), 1e3 * column(d, "loo_J")  # mJ
    ax.plot(e80, fit, "o", label="Eq. 6, fitted to all conditions")
    if np.isfinite(loo).any():
        ax.plot(e80, loo, "x", label="Eq. 6, leave-one-out")
    values = np.concatenate([e80, fit, loo[np.isfinite(loo)]])
    lo, hi = np.nanmin(values), np.nanmax(values)
    pad = 0.05 * (hi - lo) if hi > lo else 0.1 * abs(hi) + 1e-12
    lo, hi = lo - pad, hi + pad
    ax.plot([lo, hi], [lo, hi], "k--", lw=0.8, label="y = x")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_aspect("equal", adjustable="box")  # equal axes: distance from y = x reads the same both ways
    r2, loo_rmse = fig.get("r2"), fig.get("loo_rmse_J")  # computed by the C++ side (report.md uses the same)
    text = "R² = %s\nleave-one-out RMSE = %s" % ("%.3g" % r2 if r2 is not None else "n/a",
                                                  "%.3g mJ" % (1e3 * loo_rmse) if loo_rmse is not None else "n/a")
    ax.text(0.03, 0.97, text, transform=ax.transAxes, va="top", fontsize=8,
            bbox=dict(boxstyle="round", fc="white", ec="0.7"))
    ax.set_xlabel("simulated E80 (mJ)")
    ax.set_ylabel("predicted E80 (mJ)")
    ax.legend(fontsize=8, loc="lower right")


def estimators(data_dir, ax, meta, fig):
    """Held-out error of every estimator and target: the mean over the held-out splits (bars) and the
    leave-one-condition-out error (marks), both as RMSE / sd of the answer (1 = no better than the answers' spread)."""
    d = [r for r in rows(os.path.join(data_dir, "estimators.csv"))]
    names = []
    for r in d:
        if r["estimator"] not in names:
            names.append(r["estimator"])
    targets = [("e80_J", "E80"), ("impacts_per_s", "impact rate"), ("power_W", "power draw")]
    width = 0.8 / len(targets)
    x = np.arange(len(names))
    top = 1.0
    for k, (key, label) in enumerate(targets):
        held = [next((float(r["nrmse"]) for r in d if r["estimator"] == n and r["target"] == key
                      and r["split"] == "mean of the held-out splits" and r["nrmse"]), np.nan) for n in names]
        loo = [next((float(r["nrmse"]) for r in d if r["estimator"] == n and r["target"] == key
                     and r["split"] == "leave one condition out" and r["nrmse"]), np.nan) for n in names]
        pos = x - 0.4 + width * (k + 0.5)
        bars = ax.bar(pos, held, width, label=label + ": held-out splits (mean)")
        ax.plot(pos, loo, "k_", ms=12, mew=2, label="leave one condition out" if k == 0 else None)
        ax.plot(pos, loo, "o", color=bars.patches[0].get_facecolor(), mec="k", ms=4)
        top = max([top] + [v for v in held + loo if np.isfinite(v)])
    ax.axhline(1.0, color="grey", lw=0.8, ls="--", label="1: the answers' own spread")
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=20)
    ax.set_ylim(0.0, 1.15 * top)
    ax.set_ylabel("RMSE / sd of the answer")
    ax.legend(fontsize=8)


PLOTS = {"estimators": estimators, "fig2": fig2, "fig3a": fig3a, "fig3b": fig3b, "power": power, "fig4a": fig4a, "fig4b": fig4b, "fig5": fig5}


def main(argv):
    if len(argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    data_dir, fig_dir = argv[1], argv[2]
    with open(os.path.join(data_dir, "meta.json")) as f:
        meta = json.load(f)
    w, h = meta["width_px"] / DPI, meta["height_px"] / DPI
    for fig in meta["figures"]:
        figure, ax = plt.subplots(figsize=(w, h), dpi=DPI)
        PLOTS[fig["id"]](data_dir, ax, meta, fig)  # fig: its entry in meta.json (id, title, the fit's R² for Fig. 5)
        ax.set_title(fig["title"], fontsize=10)
        figure.tight_layout()
        # no bbox_inches="tight": the PNG keeps exactly width_px x height_px, which the C++ side checks
        figure.savefig(os.path.join(fig_dir, fig["id"] + ".png"), dpi=DPI)
        if fig.get("svg"):
            figure.savefig(os.path.join(fig_dir, fig["id"] + ".svg"))
        plt.close(figure)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
