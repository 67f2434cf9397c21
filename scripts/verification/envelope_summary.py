#!/usr/bin/env python3
"""Summarises `shipcast evaluate --horizon --envelope` against the envelope issue's targets.

    python3 scripts/verification/envelope_summary.py REPORT_DIR

Reads REPORT_DIR/<cell>/horizon.json and prints, per cell, whether the skill targets hold
(nowcast >= 0.95 heave and pitch, >= 0.9 the others; +30 s >= 0.9 / 0.8; +60 s >= 0.85 / 0.7)
and the calibrated +-2 sigma 88-98 % at every lead, with the worst DoF; then the share of cells
that meet them, by heading, speed, sea and crest. A DoF whose truth does not move (its skill
undefined, null in the report) is left out.
"""
import glob
import json
import os
import sys
from collections import defaultdict

LINEAR = {"heave", "pitch"}
TARGETS = {0.0: (0.95, 0.9), 30.0: (0.9, 0.8), 60.0: (0.85, 0.7)}


def defined(v):
    return v is not None


def cell(path):
    r = json.load(open(path))
    leads = r["leads_s"]
    worst_gap, worst = 0.0, ""
    ok_skill = True
    for dof, d in r["dofs"].items():
        for lead, (lin, other) in TARGETS.items():
            v = d["skill"][leads.index(lead)]
            if not defined(v):
                continue
            want = lin if dof in LINEAR else other
            if v < want:
                ok_skill = False
                if want - v > worst_gap:
                    worst_gap, worst = want - v, f"{dof} {v:.2f} at +{lead:.0f} s"
    cov = [c for d in r["dofs"].values() for c in d["within_2sigma"][: leads.index(60.0) + 1]]
    ok_cov = all(0.88 <= c <= 0.98 for c in cov)
    return ok_skill, ok_cov, worst, min(cov), max(cov)


def main(report):
    rows = []
    for path in sorted(glob.glob(os.path.join(report, "*", "horizon.json"))):
        name = os.path.basename(os.path.dirname(path))
        rows.append((name, *cell(path)))
    print("| cell | skill targets | ±2σ 88–98 % | worst shortfall | ±2σ least … most |")
    print("| --- | --- | --- | --- | --- |")
    for name, ok_s, ok_c, worst, lo, hi in rows:
        print(f"| {name} | {'yes' if ok_s else 'no'} | {'yes' if ok_c else 'no'} | {worst or '–'} | {100*lo:.0f} … {100*hi:.0f} % |")
    groups = defaultdict(lambda: [0, 0])
    for name, ok_s, ok_c, *_ in rows:
        parts = name.split("-")  # ck h135 v20 hs7.5 tp15 lc
        for key in (parts[1], parts[2], "-".join(parts[3:5]), parts[5]):
            groups[key][0] += ok_s and ok_c
            groups[key][1] += 1
    total = sum(1 for r in rows if r[1] and r[2])
    print(f"\n{total} of {len(rows)} cells meet both targets.")
    print("\n| axis value | cells meeting both |\n| --- | --- |")
    for k in sorted(groups):
        a, n = groups[k]
        print(f"| {k} | {a} of {n} |")


if __name__ == "__main__":
    main(sys.argv[1])
