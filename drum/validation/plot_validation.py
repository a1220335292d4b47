#!/usr/bin/python3
"""Plots the Chung & Ooi (2011) benchmark figures from the curves.csv that `millsound validate` writes.

Interpreter: Debian's /usr/bin/python3 with the apt package python3-matplotlib
(`sudo apt-get install python3-matplotlib`).

Usage: plot_validation.py CURVES_CSV FIG_DIR
  Writes FIG_DIR/test4.png (tangential restitution, rebound angle of the contact point and final spin against
  the incident angle), test5.png, test6.png and test8.png (the normalised forms). Every number comes from the C++ side;
  this script only draws: millsound as lines with markers, the published curves (Chung & Ooi 2011, digitised)
  dashed, rigid-body sliding theory dotted, the Mindlin-Deresiewicz law (reference integrator) dash-dotted with
  open triangles, Kharaz et al.'s experiment as black dots.
"""
import csv
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:  # pragma: no cover - depends on the machine
    sys.stderr.write("plot_validation.py: %s: matplotlib is needed; install it with "
                     "`sudo apt-get install python3-matplotlib` and run with /usr/bin/python3\n" % e)
    sys.exit(3)

STYLE = {
    "millsound": dict(ls="-", marker="o", ms=4),
    "Chung & Ooi 2011": dict(ls="--", marker="s", ms=4, mfc="none"),
    "rigid-body sliding": dict(ls=":", lw=2),
    "Mindlin-Deresiewicz law (reference integrator)": dict(ls="-.", marker="^", ms=4, mfc="none"),
}
COLOURS = ["tab:blue", "tab:red"]

FIGURES = {
    4: ("test4.png", "Test 4: oblique impact on a plane at 3.9 m/s", [
        ("tangential_restitution", "incident angle (deg)", "tangential restitution $v'_t/v_t$"),
        ("rebound_angle_deg", "incident angle (deg)", "rebound angle of the contact point (deg)"),
        ("final_spin_rad_s", "incident angle (deg)", "final angular velocity (rad/s)"),
    ]),
    5: ("test5.png", "Test 5: constant normal speed 5 m/s, varying tangential speed", [
        ("rebound_contact_normalised", r"$v_t/(\mu v_n)$", r"$v'_{ct}/(\mu v'_n)$"),
        ("spin_normalised", r"$v_t/(\mu v_n)$", r"$R\omega'/(\mu v_n)$"),
    ]),
    6: ("test6.png", "Test 6: constant normal speed 0.2 m/s, varying spin", [
        ("beta", r"$3.5\mu(1+e)v_n/v_{ct}$", r"$\beta = -v'_{ct}/v_{ct}$"),
        ("rebound_contact_tangent", r"$v_{ct}/v_n$", r"$v'_{ct}/v'_n$"),
    ]),
    8: ("test8.png", "Test 8: sphere R = 0.1 m on a sphere R = 0.5 m (1000x E and density), 0.2 m/s, varying spin", [
        ("beta", r"$3.5\mu(1+e)v_n/v_{ct}$", r"$\beta = -v'_{ct}/v_{ct}$"),
        ("rebound_contact_tangent", r"$v_{ct}/v_n$", r"$v'_{ct}/v'_n$"),
    ]),
}


def main(argv):
    if len(argv) != 3:
        sys.stderr.write("usage: plot_validation.py CURVES_CSV FIG_DIR\n")
        return 2
    with open(argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    for test, (name, title, panels) in FIGURES.items():
        data = [r for r in rows if int(r["test"]) == test]
        materials = list(dict.fromkeys(r["material"] for r in data if r["material"]))  # in order of appearance
        fig, axes = plt.subplots(1, len(panels), figsize=(5.0 * len(panels), 4.2))
        for ax, (figure, xlabel, ylabel) in zip(axes, panels):
            for colour, material in zip(COLOURS, materials):
                for series, style in STYLE.items():
                    pts = sorted((float(r["x"]), float(r["y"])) for r in data
                                 if r["figure"] == figure and r["material"] == material and r["series"] == series)
                    if pts:
                        ax.plot([p[0] for p in pts], [p[1] for p in pts], color=colour, label="%s, %s" % (material, series), **style)
            exp = [r for r in data if r["figure"] == figure and r["material"] == ""]  # not tied to a material
            if exp:
                pts = sorted((float(r["x"]), float(r["y"])) for r in exp)
                ax.plot([p[0] for p in pts], [p[1] for p in pts], "ko", ms=5, label=exp[0]["series"])
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
        axes[0].legend(fontsize=7)
        fig.suptitle(title + " (Chung & Ooi 2011)")
        fig.tight_layout()
        fig.savefig(os.path.join(argv[2], name), dpi=100)
        plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
