#!/usr/bin/env python3
"""Mesh convergence table: heave and pitch (and roll) RAO amplitudes of several runs of
capytaine_5415.py at the same frequencies and headings, with the relative differences against
the finest run.  Prints Markdown (pasted into docs/simulator/bem/README.md).

  python scripts/bem/convergence.py docs/simulator/bem/convergence/h8.json \
      docs/simulator/bem/convergence/h4.json docs/simulator/bem/convergence/h2.json
"""
import json
import sys

import numpy as np


def main(paths):
    runs = [json.load(open(p)) for p in paths]
    ref = runs[-1]
    W = ref["omega_rad_s"]
    H = ref["headings_deg"]
    names = [f"{r['mesh']['panels_hull_full']} panels (max edge {r['mesh']['max_edge_m']:g} m)" for r in runs]
    labels = ["coarse", "default", "fine"] if len(runs) == 3 else [str(i) for i in range(len(runs))]
    print("Meshes: " + "; ".join(f"{labels[i]}: {names[i]}, {r['mesh']['panels_lid_full']} lid panels, "
                                  f"sweep {r['runtime_s']['frequency_sweep']:.0f} s" for i, r in enumerate(runs)))
    print()
    for dof, label, scale, unit in ((2, "heave", 1.0, "m/m"), (4, "pitch", 180 / np.pi, "deg/m"), (3, "roll (with linear B44)", 180 / np.pi, "deg/m")):
        print(f"**{label}** ({unit}); relative difference from the finest mesh in brackets")
        print()
        print("| heading | omega | " + " | ".join(names) + " |")
        print("| --- | --- | " + " | ".join("---" for _ in names) + " |")
        for ih, h in enumerate(H):
            if dof == 3 and h in (0.0, 180.0):
                continue  # roll in head and following seas: zero by symmetry
            for iw, w in enumerate(W):
                vals = []
                for r in runs:
                    key = "with_linear_roll_damping"
                    a = np.array(r["rao"][key]["amplitude"])
                    iwr = r["omega_rad_s"].index(w)
                    ihr = r["headings_deg"].index(h)
                    vals.append(a[iwr, ihr, dof] * scale)
                cells = []
                for v in vals:
                    rel = (v - vals[-1]) / vals[-1] if vals[-1] != 0 else float("nan")
                    cells.append(f"{v:.4f}" + ("" if v is vals[-1] else f" ({100 * rel:+.1f} %)"))
                print(f"| {h:g} | {w:g} | " + " | ".join(cells) + " |")
        print()


if __name__ == "__main__":
    main(sys.argv[1:])
