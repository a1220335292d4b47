#!/usr/bin/python3
"""How much the Eq. 6 fit E80 = sum_i w_i P_i of a finished sweep depends on the AE model's choices.

Interpreter: Debian's /usr/bin/python3 with python3-numpy (the README's set-up command installs it).

usage: eq6_sensitivity.py SWEEP_DIR [--millsound PATH] [--variants NAME,...] [--sensor K] [--out FILE.md]
                          [--json FILE.json]

For every finished condition of SWEEP_DIR (a `millsound sweep` --out directory) it re-synthesises the
condition's own impacts.csv with `millsound synth` over the condition's recording window (summary.json
record_start_s, + record_s), with the scene the sweep ran (sweep.json: scene_file, base_overrides and the
condition's overrides) plus one variant's keys, then fits Eq. 6 (on the sweep's [report] peaks, all by default) over the conditions (ordinary least squares
through the origin, as the paper, and with an intercept) and reports R^2, the leave-one-out RMSE, and how the
peaks correlate with E80 and with the impact rate. The variant `paper` reproduces the sweep's own peaks (the
script checks it to 1e-6 relative when the summaries carry them).

Variants: paper (the scene as run), energy / sqrt_energy (acoustics.amplitude_law), welch8 (Welch average of
8 half-overlapping segments), hann (Hann window), band2000 (peak searched within +-2 kHz).
Exit status 2 on bad input (named), 1 when a synth run fails (its error printed).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

VARIANTS = {
    "paper": [],
    "energy": ["acoustics.amplitude_law='energy'"],
    "sqrt_energy": ["acoustics.amplitude_law='sqrt_energy'"],
    "welch8": ["acoustics.welch_segments=8"],
    "hann": ["acoustics.spectrum_window='hann'"],
    "band2000": ["acoustics.peak_band_hz=2000"],
}


def fail(msg, code=2):
    print("eq6_sensitivity.py: " + msg, file=sys.stderr)
    sys.exit(code)


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        fail("%s: cannot read (%s)" % (path, e))


def fit(p, y, intercept):
    """R^2 and leave-one-out RMSE of least squares y ~ p w (+ c)."""
    x = np.c_[p, np.ones(len(y))] if intercept else p
    w = np.linalg.lstsq(x, y, rcond=None)[0]
    r2 = 1.0 - np.sum((y - x @ w) ** 2) / np.sum((y - y.mean()) ** 2)
    loo = []
    for i in range(len(y)):
        keep = np.arange(len(y)) != i
        loo.append(x[i] @ np.linalg.lstsq(x[keep], y[keep], rcond=None)[0])
    return r2, float(np.sqrt(np.mean((y - np.array(loo)) ** 2)))


def corr(a, b):
    return float(np.corrcoef(a, b)[0, 1]) if np.std(a) > 0 and np.std(b) > 0 else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sweep_dir")
    ap.add_argument("--millsound", default="millsound", help="the millsound binary (default: on the PATH)")
    ap.add_argument("--variants", default=",".join(VARIANTS), help="comma-separated, of: " + ", ".join(VARIANTS))
    ap.add_argument("--sensor", type=int, default=None, help="sensor index (default: the sweep's [report] sensor)")
    ap.add_argument("--out", default=None, help="also write the table to this Markdown file")
    ap.add_argument("--json", default=None, help="also write the numbers to this JSON file")
    a = ap.parse_args()

    sweep = load_json(os.path.join(a.sweep_dir, "sweep.json"))
    variants = [v for v in a.variants.split(",") if v]
    for v in variants:
        if v not in VARIANTS:
            fail("--variants: unknown variant '%s' (known: %s)" % (v, ", ".join(VARIANTS)))
    sensor = a.sensor if a.sensor is not None else sweep.get("report", {}).get("sensor", 0)
    used = sweep.get("report", {}).get("peaks", [])  # 1-based P_i as the report fits them; [] = all
    base = ["%s=%s" % (o["key"], o["value"]) for o in sweep.get("base_overrides", [])]
    conds = []
    for c in sweep["conditions"]:
        d = os.path.join(a.sweep_dir, c["name"])
        if os.path.exists(os.path.join(d, "summary.json")) and os.path.exists(os.path.join(d, "impacts.csv")):
            conds.append((c, d, load_json(os.path.join(d, "summary.json"))))
    if len(conds) < 3:
        fail("%s: %d finished condition(s) with impacts.csv; the fits need at least 3" % (a.sweep_dir, len(conds)))

    y = np.array([s["e80_J"] for _, _, s in conds])
    rate = np.array([s.get("impacts_per_s", s["impacts"] / s["record_s"]) for _, _, s in conds])
    rows, table = [], {}
    with tempfile.TemporaryDirectory(prefix="eq6_sensitivity_") as tmp:
        for v in variants:
            peaks = []
            for c, d, s in conds:
                out = os.path.join(tmp, v, c["name"])
                cmd = [a.millsound, "synth", os.path.join(d, "impacts.csv"), "--quiet", "--out", out,
                       "--scene", sweep["scene_file"], "--start", repr(s["record_start_s"]),
                       "--end", repr(s["record_start_s"] + s["record_s"])]
                for kv in base + ["%s=%s" % (o["key"], o["value"]) for o in c["overrides"]] + VARIANTS[v]:
                    cmd += ["--set", kv]
                r = subprocess.run(cmd, capture_output=True, text=True)
                if r.returncode != 0:
                    fail("%s: %s failed (exit %d): %s" % (c["name"], " ".join(cmd[:2]), r.returncode, r.stderr.strip()), 1)
                ch = load_json(os.path.join(out, "summary.json"))["peaks"]
                if sensor >= len(ch):
                    fail("--sensor %d: the scene has %d sensor(s)" % (sensor, len(ch)))
                pick = used or range(1, len(ch[sensor]["modes"]) + 1)
                peaks.append([ch[sensor]["modes"][i - 1]["amplitude_pa"] for i in pick])
                if v == "paper" and "acoustics" in s:
                    own = [s["acoustics"]["peaks"][sensor]["modes"][i - 1]["amplitude_pa"] for i in pick]
                    if not np.allclose(peaks[-1], own, rtol=1e-6, atol=0):
                        fail("%s: re-synthesised peaks %s differ from the run's %s" % (c["name"], peaks[-1], own), 1)
            p = np.array(peaks)
            r2, loo = fit(p, y, False)
            r2c, looc = fit(p, y, True)
            ce = [corr(p[:, k], y) for k in range(p.shape[1])]
            cr = [corr(p[:, k], rate) for k in range(p.shape[1])]
            rows.append((v, r2, loo, r2c, looc, min(ce), max(ce), min(cr), max(cr)))
            table[v] = {"r2": r2, "loo_rmse_j": loo, "r2_intercept": r2c, "loo_rmse_intercept_j": looc,
                        "r_peaks_e80": ce, "r_peaks_impact_rate": cr}

    name = conds[0][2]["acoustics"]["peaks"][sensor].get("sensor", str(sensor)) if "acoustics" in conds[0][2] else str(sensor)
    lines = ["Eq. 6 sensitivity: %d conditions of %s, sensor `%s`; E80 %.3g +- %.3g J (mean +- sd), r(E80, impacts/s) = %.2f"
             % (len(conds), sweep.get("name", a.sweep_dir), name, y.mean(), y.std(), corr(y, rate)), "",
             "| variant | R² (OLS) | LOO RMSE (J) | R² (+ intercept) | LOO RMSE (J) | r(P_i, E80) | r(P_i, impacts/s) |",
             "|---|---|---|---|---|---|---|"]
    for v, r2, loo, r2c, looc, e0, e1, c0, c1 in rows:
        lines.append("| %s | %.2f | %.3g | %.2f | %.3g | %.2f … %.2f | %.2f … %.2f |" % (v, r2, loo, r2c, looc, e0, e1, c0, c1))
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    for path, body in ((a.out, text), (a.json, json.dumps({"conditions": len(conds), "sensor": sensor, "peaks": list(used),
                                                            "r_e80_impact_rate": corr(y, rate), "variants": table}, indent=2) + "\n")):
        if path:
            with open(path + ".tmp", "w") as f:
                f.write(body)
            os.replace(path + ".tmp", path)


if __name__ == "__main__":
    main()
