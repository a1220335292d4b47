#!/usr/bin/python3
"""E80 estimated from a recording, window by window: what an operator's monitor would show.

Usage: /usr/bin/python3 plot_predict.py ESTIMATES.csv OUT.png [LOO_RMSE_J]
Interpreter: Debian's /usr/bin/python3 with python3-numpy and python3-matplotlib
(apt-get install python3-numpy python3-matplotlib). Run by `millsound predict FIT RECORDING --out DIR`.
ESTIMATES.csv: start_s,end_s,e80_J,P<i>_pa...,<other targets>...,in_range,e80_J_estimator,<target>_estimator...
(one row per window, written by millsound predict).
Draws each window's E80 (open marks where a peak lies outside the fit's training range), the running mean over
1 s of recording, and the mean with the fit's leave-one-out RMSE (the uncertainty of one window's estimate) as a band.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    rows = list(csv.DictReader(open(sys.argv[1])))
    if not rows:
        sys.exit(sys.argv[1] + ": no window")
    loo = float(sys.argv[3]) * 1e3 if len(sys.argv) > 3 and sys.argv[3] not in ("", "nan") else float("nan")  # mJ
    t0 = np.array([float(r["start_s"]) for r in rows])
    t1 = np.array([float(r["end_s"]) for r in rows])
    e80 = np.array([float(r["e80_J"]) for r in rows]) * 1e3  # mJ
    ok = np.array([r["in_range"] == "1" for r in rows])
    mid = 0.5 * (t0 + t1)
    win = float(np.median(t1 - t0))
    k = max(1, int(round(1.0 / win)))  # windows per second of recording
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=100)
    ax.plot(mid[ok], e80[ok], "o", ms=4, color="C0", label="one window (%.3g s)" % win)
    if (~ok).any():
        ax.plot(mid[~ok], e80[~ok], "o", ms=4, mfc="none", color="C3", label="a peak outside the training range")
    if len(e80) >= k and k > 1:
        run = np.convolve(e80, np.ones(k) / k, mode="valid")
        ax.plot(mid[k - 1:], run, "-", color="k", lw=1.5, label="running mean over 1 s")
    ax.axhline(e80.mean(), color="0.5", ls="--", lw=1, label="mean %.4g mJ" % e80.mean())
    if np.isfinite(loo):
        ax.axhspan(e80.mean() - loo, e80.mean() + loo, color="0.5", alpha=0.15,
                   label="± the fit's leave-one-out RMSE (%.3g mJ)" % loo)
    ax.set_xlabel("recording time (s)")
    ax.set_ylabel("E80 estimated from the AE peaks (mJ)")
    name = rows[0].get("e80_J_estimator") or "the fit file's estimator"
    ax.set_title("E80 from the recording, window by window (estimator %s)" % name)
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(sys.argv[2])


if __name__ == "__main__":
    main()
