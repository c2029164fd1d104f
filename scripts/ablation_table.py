#!/usr/bin/env python3
"""Rows of the ablation tables of docs/validation.md (issue 19, item 5).

Reads the summary.json of each run (one `lamina run` of a paper case with
one switch of the ablation set by --set) and prints one Markdown row per
run, in the columns of docs/validation.md, "What decides the verdicts":

    scripts/ablation_table.py "600 m/s, **defaults**=runs/abl-defaults" \
        "600 m/s, delamination that opens off=runs/abl-opens-off"
"""
import argparse
import json
import pathlib
import sys

MODES = ["fiber_tension", "fiber_compression", "matrix_cracking", "matrix_crushing", "delamination"]


def patch(interface):
    p = interface.get("largest_patch") or {}
    return f"{interface['area_mm2']:.1f}, {p.get('extent_x_mm', 0.0):.2f} x {p.get('extent_y_mm', 0.0):.2f}"


def row(label, folder):
    summary = json.loads((pathlib.Path(folder) / "summary.json").read_text())
    if summary.get("status") != "completed":
        sys.exit(f"{folder}: the run did not complete ({summary.get('status')})")
    d = summary["damage"]
    upper, lower = d["interfaces"][0], d["interfaces"][1]
    front, back = d["front_face"], d["back_face"]
    counts = " / ".join(str(d["counts"][m]) for m in MODES)
    cells = [
        label,
        f"{100.0 * summary['energy_balance_error']:.2f} %",
        f"{summary['projectile']['residual_velocity']:.0f}",
        patch(upper),
        patch(lower),
        f"{front['matrix_extent_x_mm']:.2f} x {front['matrix_extent_y_mm']:.2f}",
        str(back["fiber_broken"]),
        str(back["matrix_cracks"]),
        counts,
        f"{d['sections']['p_delamination_mm']:.2f}, {d['sections']['n_delamination_mm']:.2f}",
    ]
    return "| " + " | ".join(cells) + " |"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="LABEL=FOLDER, one per run, in the table's order")
    args = parser.parse_args()
    print("| run | energy error | residual m/s | 0/90: area mm2, largest patch x by y "
          "| 90/0: area mm2, largest patch x by y | front matrix x by y | back fibre breaks "
          "| back cracks | FT / FC / MC / MCr / D | P, N section mm |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for spec in args.runs:
        label, folder = spec.rsplit("=", 1)
        print(row(label, folder))


if __name__ == "__main__":
    main()
