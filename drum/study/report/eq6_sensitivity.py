#!/usr/bin/python3
"""How much the Eq. 6 fit E80 = sum_i w_i P_i of a finished sweep depends on the AE model's choices.

Interpreter: Debian's /usr/bin/python3 (standard library only).

usage: eq6_sensitivity.py SWEEP_DIR [--millsound PATH] [--variants NAME,...] [--sensor K] [--out FILE.md]
                          [--json FILE.json]

For every finished condition of SWEEP_DIR (a `millsound sweep` --out directory) it re-synthesises the
condition's own impacts.csv with `millsound synth` over the condition's recording window (summary.json
record_start_s, + record_s), with the scene the sweep ran (sweep.json: scene_file, base_overrides and the
condition's overrides) plus one variant's keys. The re-synthesised peaks replace the summaries' in a scratch
copy of the sweep, and `millsound report --no-plots --intercept` fits Eq. 6 there exactly as it does for the
sweep (ordinary least squares through the origin, as the paper, and with an intercept; the sweep's [report]
peaks) and gives R^2, the leave-one-out RMSE and the peaks' correlation with E80 and with the impact rate.
The variant `paper` reproduces the sweep's own peaks (checked to 1e-6 relative).

Variants: paper (the scene as run), energy / sqrt_energy (acoustics.amplitude_law), welch8 (Welch average of
8 half-overlapping segments), hann (Hann window), band2000 (peak searched within +-2 kHz).
Exit status 2 on bad input (named), 1 when a millsound run fails (its error printed).
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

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


def write_json(path, value):
    with open(path, "w") as f:
        json.dump(value, f, indent=2)


def run(cmd, what):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        fail("%s: %s failed (exit %d): %s" % (what, " ".join(cmd[:2]), r.returncode, r.stderr.strip()), 1)


def close(a, b, rtol=1e-6):
    return len(a) == len(b) and all(abs(x - y) <= rtol * abs(y) for x, y in zip(a, b))


def rng(values):
    finite = [v for v in values if v is not None]
    return "%.2f … %.2f" % (min(finite), max(finite)) if finite else "n/a"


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
    base = ["%s=%s" % (o["key"], o["value"]) for o in sweep.get("base_overrides", [])]
    conds = []
    for c in sweep["conditions"]:
        d = os.path.join(a.sweep_dir, c["name"])
        if os.path.exists(os.path.join(d, "summary.json")) and os.path.exists(os.path.join(d, "impacts.csv")):
            conds.append((c, d, load_json(os.path.join(d, "summary.json"))))
    if len(conds) < 3:
        fail("%s: %d finished condition(s) with impacts.csv; the fits need at least 3" % (a.sweep_dir, len(conds)))

    table, reports = {}, {}
    with tempfile.TemporaryDirectory(prefix="eq6_sensitivity_") as tmp:
        for v in variants:
            scratch = os.path.join(tmp, v)  # a sweep directory whose summaries carry this variant's peaks
            os.makedirs(scratch)
            shutil.copy(os.path.join(a.sweep_dir, "sweep.json"), scratch)
            for c, d, s in conds:
                synth_dir = os.path.join(tmp, "synth", v, c["name"])
                cmd = [a.millsound, "synth", os.path.join(d, "impacts.csv"), "--quiet", "--out", synth_dir,
                       "--scene", sweep["scene_file"], "--start", repr(s["record_start_s"]),
                       "--end", repr(s["record_start_s"] + s["record_s"])]
                for kv in base + ["%s=%s" % (o["key"], o["value"]) for o in c["overrides"]] + VARIANTS[v]:
                    cmd += ["--set", kv]
                run(cmd, c["name"])
                acoustics = load_json(os.path.join(synth_dir, "summary.json"))
                if sensor >= len(acoustics["peaks"]):
                    fail("--sensor %d: the scene has %d sensor(s)" % (sensor, len(acoustics["peaks"])))
                if v == "paper" and "acoustics" in s:
                    amp = lambda ch: [m["amplitude_pa"] for m in ch[sensor]["modes"]]
                    if not close(amp(acoustics["peaks"]), amp(s["acoustics"]["peaks"])):
                        fail("%s: re-synthesised peaks %s differ from the run's %s"
                             % (c["name"], amp(acoustics["peaks"]), amp(s["acoustics"]["peaks"])), 1)
                os.makedirs(os.path.join(scratch, c["name"]))
                write_json(os.path.join(scratch, c["name"], "summary.json"), dict(s, acoustics=acoustics))
            run([a.millsound, "report", scratch, "--no-plots", "--intercept", "--sensor", str(sensor)], v)
            rep = load_json(os.path.join(scratch, "report.json"))
            ols, ic, pc = rep["fits"]["ols"], rep["fits"]["ols_intercept"], rep["peak_correlations"]
            table[v] = {"r2": ols["fit"]["r2"], "loo_rmse_j": ols["fit"]["loo_rmse_j"],
                        "r2_intercept": ic["fit"]["r2"], "loo_rmse_intercept_j": ic["fit"]["loo_rmse_j"],
                        "r_peaks_e80": pc["with_e80"], "r_peaks_impact_rate": pc["with_impact_rate"]}
            reports[v] = rep

    first = reports[variants[0]]
    e80 = [c["e80_J"] for c in first["conditions"]]
    mean = sum(e80) / len(e80)
    sd = (sum((x - mean) ** 2 for x in e80) / len(e80)) ** 0.5
    name = first["fits"]["ols"]["sensor_name"]
    r_rate = first["peak_correlations"]["e80_with_impact_rate"]
    lines = ["Eq. 6 sensitivity: %d conditions of %s, sensor `%s`; E80 %.3g +- %.3g J (mean +- sd), r(E80, impacts/s) = %.2f"
             % (len(conds), sweep.get("name", a.sweep_dir), name, mean, sd, r_rate), "",
             "| variant | R² (OLS) | LOO RMSE (J) | R² (+ intercept) | LOO RMSE (J) | r(P_i, E80) | r(P_i, impacts/s) |",
             "|---|---|---|---|---|---|---|"]
    for v in variants:
        t = table[v]
        lines.append("| %s | %.2f | %.3g | %.2f | %.3g | %s | %s |" % (v, t["r2"], t["loo_rmse_j"], t["r2_intercept"],
                                                                     t["loo_rmse_intercept_j"], rng(t["r_peaks_e80"]),
                                                                     rng(t["r_peaks_impact_rate"])))
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    out_json = {"conditions": len(conds), "sensor": sensor, "peaks": first["fits"]["ols"]["peaks"],
                "r_e80_impact_rate": r_rate, "variants": table}
    for path, body in ((a.out, text), (a.json, json.dumps(out_json, indent=2) + "\n")):
        if path:
            with open(path + ".tmp", "w") as f:
                f.write(body)
            os.replace(path + ".tmp", path)


if __name__ == "__main__":
    main()
