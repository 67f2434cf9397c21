#!/usr/bin/env python3
"""Per DoF, how many cells of `shipcast evaluate --horizon --envelope` meet the envelope
issue's skill target now, at +30 s and at +60 s, the median skill over the cells at those
leads, and ±2σ pooled over the cells (forecast-weighted) at the same leads.

    python3 scripts/verification/envelope_dofs.py REPORT_DIR [REPORT_DIR ...]

Targets: nowcast >= 0.95 heave and pitch, >= 0.9 the others; +30 s >= 0.9 / 0.8; +60 s >=
0.85 / 0.7. A cell whose truth does not move in a DoF (skill null: roll, sway and yaw in head
and following long-crested seas) counts as meeting it, as envelope_summary.py leaves it out.
"""
import glob
import json
import os
import statistics
import sys

LINEAR = {"heave", "pitch"}
TARGETS = {0.0: (0.95, 0.9), 30.0: (0.9, 0.8), 60.0: (0.85, 0.7)}


def main(dirs):
    for d in dirs:
        reports = [json.load(open(p)) for p in sorted(glob.glob(os.path.join(d, "*", "horizon.json")))]
        if not reports:
            sys.exit(f"{d}: no <cell>/horizon.json")
        dofs = list(reports[0]["dofs"])
        print(f"{d}: {len(reports)} cells\n")
        print("| DoF | cells meeting now / +30 / +60 s | median skill now / +30 / +60 s | ±2σ pooled now / +30 / +60 s |")
        print("| --- | --- | --- | --- |")
        for dof in dofs:
            met, med, cov = [], [], []
            for lead, (lin, other) in TARGETS.items():
                want = lin if dof in LINEAR else other
                i = reports[0]["leads_s"].index(lead)
                skills = [r["dofs"][dof]["skill"][i] for r in reports]
                met.append(sum(1 for s in skills if s is None or s >= want))
                defined = [s for s in skills if s is not None]
                med.append(statistics.median(defined) if defined else float("nan"))
                n = sum(r["forecasts"] for r in reports)
                cov.append(sum(r["dofs"][dof]["within_2sigma"][i] * r["forecasts"] for r in reports) / n)
            print(f"| {dof} | {' / '.join(map(str, met))} | {' / '.join(f'{m:.2f}' for m in med)} | "
                  f"{' / '.join(f'{100 * c:.0f} %' for c in cov)} |")
        print()


if __name__ == "__main__":
    main(sys.argv[1:])
