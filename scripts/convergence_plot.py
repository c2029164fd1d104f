#!/usr/bin/env python3
"""Table and plot of the convergence study of docs/validation.md (issue 19, item 5).

Reads the summary.json of one `lamina run cases/paper-600.toml --set
model.spacing=...` per spacing and prints the Markdown table of
docs/validation.md, "Convergence at 600 m/s"; with --plot FILE also draws
the plot (needs Debian's python3-matplotlib, which lamina itself does not).

    scripts/convergence_plot.py 0.16=runs/dp160 0.12=runs/dp120 \
        0.089=runs/dp089 0.07=runs/dp070 --plot docs/validation/convergence.png
"""
import argparse
import json
import pathlib
import sys

MODES = ["fiber_tension", "fiber_compression", "matrix_cracking", "matrix_crushing", "delamination"]
SHORT = ["FT", "FC", "MC", "MCr", "D"]


def load(spec):
    spacing, folder = spec.split("=", 1)
    summary = json.loads((pathlib.Path(folder) / "summary.json").read_text())
    if summary.get("status") != "completed":
        sys.exit(f"{folder}: the run did not complete ({summary.get('status')})")
    return float(spacing), summary


def row(dp_mm, s):
    d = s["damage"]
    dp3 = (dp_mm ** 3)  # mm3 per particle
    volumes = [d["counts"][m] * dp3 for m in MODES]
    itf = d["interfaces"]
    largest = [i.get("largest_patch") or {} for i in itf]
    return {
        "dp": dp_mm,
        "residual": s["projectile"]["residual_velocity"],
        "areas": [i["area_mm2"] for i in itf],
        "patch": [(p.get("extent_x_mm", 0.0), p.get("extent_y_mm", 0.0)) for p in largest],
        "volumes": volumes,
        "front": (d["front_face"]["matrix_extent_x_mm"], d["front_face"]["matrix_extent_y_mm"]),
        "back": (d["back_face"]["matrix_extent_x_mm"], d["back_face"]["matrix_extent_y_mm"]),
        "energy": s["energy_balance_error"],
        "particles": s.get("particles", None),
        "wall": s.get("wall_seconds", None),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="SPACING_MM=FOLDER, one per spacing")
    parser.add_argument("--plot", type=pathlib.Path, help="write the plot here (PNG)")
    args = parser.parse_args()
    rows = sorted((row(*load(r)) for r in args.runs), key=lambda r: -r["dp"])

    print("| dp mm | residual m/s | 0/90 area mm2 (largest patch x by y) | 90/0 area mm2 (largest patch x by y) "
          "| damaged volume mm3: " + " / ".join(SHORT) + " | front matrix x by y mm | back matrix x by y mm "
          "| energy error |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        itf = " | ".join(f"{a:.1f} ({x:.2f} x {y:.2f})" for a, (x, y) in zip(r["areas"], r["patch"]))
        vol = " / ".join(f"{v:.3f}" for v in r["volumes"])
        print(f"| {r['dp']:g} | {r['residual']:.0f} | {itf} | {vol} | {r['front'][0]:.2f} x {r['front'][1]:.2f} "
              f"| {r['back'][0]:.2f} x {r['back'][1]:.2f} | {100 * r['energy']:.2f} % |")

    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        dp = [r["dp"] for r in rows]
        fig, axes = plt.subplots(1, 3, figsize=(13, 4))
        ax = axes[0]
        ax.plot(dp, [r["residual"] for r in rows], "o-", color="k")
        ax.set_ylabel("residual velocity at 4 us (m/s)")
        ax = axes[1]
        for k, name in enumerate(["0/90 (upper)", "90/0 (lower)"]):
            ax.plot(dp, [r["areas"][k] for r in rows], "o-", label=name)
        ax.set_ylabel("delaminated area, whole plate (mm2)")
        ax.legend()
        ax = axes[2]
        for k, name in enumerate(SHORT):
            ax.plot(dp, [r["volumes"][k] for r in rows], "o-", label=name)
        ax.set_ylabel("damaged volume, whole plate (mm3)")
        ax.legend()
        for ax in axes:
            ax.set_xlabel("particle spacing dp (mm)")
            ax.invert_xaxis()
            ax.grid(alpha=0.3)
        fig.suptitle("paper case, 600 m/s, 4 us after contact: convergence with the particle spacing")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)


if __name__ == "__main__":
    main()
