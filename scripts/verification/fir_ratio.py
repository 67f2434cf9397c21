#!/usr/bin/env python3
"""The LSTM's L2 against the FIR baseline's, voyage by voyage, from `shipcast evaluate`'s report.

    python3 scripts/verification/fir_ratio.py REPORT_DIR [--after-warmup]

Reads REPORT_DIR/report.json (an evaluation with the FIR baseline: `shipcast evaluate --model M
--voyages V --train-voyages T`) and prints per DoF the median L2 of the model and of the
baseline, the median of their ratio over voyages, and how many voyages meet the envelope
issue's target (model L2 <= 0.7 x the FIR's). With voyages named after sweep cells
(`ck-h135-v20-hs7.5-tp15-lc`, one voyage a cell) it also counts the cells meeting the target in
every DoF by heading, speed, sea and crest. `--after-warmup` uses the L2 after the warm-up
(`--warmup-s` of the evaluation) instead of the paper's whole-voyage L2.
"""
import json
import statistics
import sys
from collections import defaultdict

TARGET = 0.7


def main(report_dir, after_warmup):
    r = json.load(open(f"{report_dir}/report.json"))
    if r.get("baseline") is None:
        sys.exit(f"{report_dir}/report.json has no baseline (evaluate with --train-voyages)")
    key = "l2_after_warmup" if after_warmup else "l2"
    names = r["dofs"]["names"]
    model = {v["voyage"]: v[key] for v in r["model"]["voyages"]}
    fir = {v["voyage"]: v[key] for v in r["baseline"]["voyages"]}
    voyages = [v for v in model if v in fir]
    print(f"{len(voyages)} voyages, {key}")
    print("| DoF | LSTM median | FIR median | median ratio | voyages with ratio <= 0.7 |")
    print("| --- | ---: | ---: | ---: | ---: |")
    ratios = {v: [m / f if f > 0 else float("inf") for m, f in zip(model[v], fir[v])] for v in voyages}
    for d, n in enumerate(names):
        lm = statistics.median(model[v][d] for v in voyages)
        lf = statistics.median(fir[v][d] for v in voyages)
        rd = [ratios[v][d] for v in voyages]
        ok = sum(x <= TARGET for x in rd)
        print(f"| {n} | {lm:.4g} | {lf:.4g} | {statistics.median(rd):.2f} | {ok} of {len(rd)} |")
    every = [v for v in voyages if all(x <= TARGET for x in ratios[v])]
    print(f"\n{len(every)} of {len(voyages)} voyages meet the target in every DoF.")
    groups = defaultdict(lambda: [0, 0])
    for v in voyages:
        parts = v.split("-")
        if len(parts) != 6:
            continue
        for k in (parts[1], parts[2], "-".join(parts[3:5]), parts[5]):
            groups[k][0] += v in every
            groups[k][1] += 1
    if groups:
        print("\n| axis value | cells meeting it in every DoF |\n| --- | --- |")
        for k in sorted(groups):
            a, n = groups[k]
            print(f"| {k} | {a} of {n} |")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    if len(args) != 1:
        sys.exit(__doc__)
    main(args[0], "--after-warmup" in sys.argv)
