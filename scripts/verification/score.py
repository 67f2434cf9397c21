#!/usr/bin/env python3
"""Independent scorer of shipcast's recorded forecasts (only the PyPI `mcap` package).

Reads the daemon's recordings (what `serve` published: `/forecast` with its quality flags, and
the `/ship_state`s it received) and scores every forecast against the ship states that came
true, written from docs/payloads.md and docs/verification.md, not from the Rust code:

- skill `1 - MSE/var` and the share of the truth inside the published +-2 sigma, per DoF and
  lead (0 the nowcast), over the forecasts issued from data time FROM on;
- the share of those forecasts flagged (`outside_envelope` or `live_skill_low`; each apart,
  and `sigma_adapted`);
- with --change-at T: the share flagged between FROM_BEFORE (the warm-up) and T (before the
  change, should be ~0) and the data time of the first flag at or after T.

Usage:
  score.py [--from S] [--change-at T] [--before-from S] [--json OUT] NAME=DIR [NAME=DIR ...]

DIR holds one folder per voyage with its recording under rec/ (scripts/verification/
replay_set.sh). Prints a Markdown table per set.
"""

import argparse
import glob
import json
import math
import os
import sys

from mcap.reader import make_reader

FLAGS = ("outside_envelope", "live_skill_low")
# Below this variance of the truth (units², i.e. an RMS of 30 µm, µm/s or µrad) skill is undefined.
VAR_FLOOR = 1e-9
LEADS_S = (0.0, 10.0, 30.0, 60.0)


def read_recording(paths):
    forecasts, states = [], {}
    for path in sorted(paths):
        with open(path, "rb") as f:
            for _schema, channel, message in make_reader(f).iter_messages():
                if channel.topic == "/forecast":
                    forecasts.append(json.loads(message.data))
                elif channel.topic == "/ship_state":
                    s = json.loads(message.data)
                    states[round(s["t"] * 1000)] = s
    return forecasts, states


def truth(state, name):
    return {
        "u": state["u"],
        "v": state["v"],
        "heave": state["z"],
        "roll": state["roll"],
        "pitch": state["pitch"],
        "yaw": state["yaw"],
        "yaw_rate": state["r"],
    }[name]


class Acc:
    def __init__(self):
        self.n = 0
        self.e2 = self.y = self.y2 = 0.0
        self.in2 = 0

    def add(self, mu, sigma, y):
        e = mu - y
        self.n += 1
        self.e2 += e * e
        self.y += y
        self.y2 += y * y
        self.in2 += abs(e) <= 2 * sigma

    def skill(self):
        """1 - MSE/var; undefined (NaN, shown as a dash) where the truth barely moves: a DoF
        a sea does not excite (sway, roll and yaw in exactly following seas) has a variance of
        rounding noise, and any error over it is a meaningless -1e30."""
        if self.n == 0:
            return float("nan")
        var = self.y2 / self.n - (self.y / self.n) ** 2
        return 1 - (self.e2 / self.n) / var if var > VAR_FLOOR else float("nan")

    def within2(self):
        return self.in2 / self.n if self.n else float("nan")


def score_set(dirs, start, change_at, before_from):
    acc = {}
    counted = flagged = 0
    by_flag = {f: 0 for f in FLAGS + ("sigma_adapted",)}
    before = before_flagged = 0
    first_after = []
    dt = horizon = None
    names = None
    for d in dirs:
        forecasts, states = read_recording(glob.glob(os.path.join(d, "rec", "*.mcap")))
        first = None
        for f in forecasts:
            q = set(f["quality"])
            t = f["t"]
            bad = any(x in q for x in FLAGS)
            if change_at is not None and before_from <= t < change_at:
                before += 1
                before_flagged += bad
            if change_at is not None and t >= change_at and bad and first is None:
                first = t
            if t < start:
                continue
            counted += 1
            flagged += bad
            for x in by_flag:
                by_flag[x] += x in q
            dt, horizon = f["dt"], f["horizon"]
            names = [x["name"] for x in f["dofs"]]
            for dof in f["dofs"]:
                series = [(dof["nowcast_mean"], dof["nowcast_std"])] + list(
                    zip(dof["mean"], dof["std"])
                )
                for h, (mu, sd) in enumerate(series):
                    s = states.get(round((t + h * dt) * 1000))
                    if s is None:
                        continue
                    acc.setdefault((dof["name"], h), Acc()).add(mu, sd, truth(s, dof["name"]))
        if change_at is not None:
            first_after.append(None if first is None else first - change_at)
    out = {
        "voyages": len(dirs),
        "forecasts": counted,
        "flagged": flagged / counted if counted else float("nan"),
        "by_flag": {k: v / counted if counted else float("nan") for k, v in by_flag.items()},
        "dofs": {},
    }
    if change_at is not None:
        out["before_change"] = {
            "forecasts": before,
            "flagged": before_flagged / before if before else float("nan"),
        }
        out["first_flag_after_change_s"] = first_after
    for name in names or []:
        leads = [h for (n, h) in acc if n == name]
        cov = [acc[(name, h)].within2() for h in sorted(leads)]
        out["dofs"][name] = {
            "skill": {f"{s:g}": acc[(name, round(s / dt))].skill() for s in LEADS_S
                      if (name, round(s / dt)) in acc},
            "within_2sigma": {f"{s:g}": acc[(name, round(s / dt))].within2() for s in LEADS_S
                              if (name, round(s / dt)) in acc},
            "within_2sigma_min": min(cov) if cov else float("nan"),
            "within_2sigma_max": max(cov) if cov else float("nan"),
            "within_2sigma_by_lead": cov,
        }
    return out


def fmt(v, pct=False):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    return f"{100 * v:.0f}" if pct else f"{v:.2f}"


def markdown(name, r):
    lines = [
        f"**{name}**: {r['voyages']} voyages, {r['forecasts']} forecasts scored, flagged "
        f"{fmt(r['flagged'], True)} % (outside_envelope {fmt(r['by_flag']['outside_envelope'], True)} %, "
        f"live_skill_low {fmt(r['by_flag']['live_skill_low'], True)} %, sigma_adapted "
        f"{fmt(r['by_flag']['sigma_adapted'], True)} %)"
    ]
    if "before_change" in r:
        b = r["before_change"]
        lines[0] += (
            f"; before the change {fmt(b['flagged'], True)} % of {b['forecasts']} flagged; first flag "
            f"after it: {', '.join('—' if x is None else f'+{x:.1f} s' for x in r['first_flag_after_change_s'])}"
        )
    lines += ["", "| DoF | skill +0 / +10 / +30 / +60 s | inside ±2σ +0 / +10 / +30 / +60 s | ±2σ least … most over 0–60 s |",
              "| --- | --- | --- | --- |"]
    for dof, d in r["dofs"].items():
        sk = " / ".join(fmt(v) for v in d["skill"].values())
        cv = " / ".join(fmt(v, True) for v in d["within_2sigma"].values())
        lines.append(f"| {dof} | {sk} | {cv} % | {fmt(d['within_2sigma_min'], True)} … {fmt(d['within_2sigma_max'], True)} % |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--from", dest="start", type=float, default=90.0,
                    help="score forecasts issued from this data time (s; default 90, the warm-up)")
    ap.add_argument("--change-at", type=float, default=None, help="data time of a mid-voyage change (s)")
    ap.add_argument("--before-from", type=float, default=90.0,
                    help="with --change-at: the flags before the change count from here (s)")
    ap.add_argument("--json", default=None, help="also write the scores here")
    ap.add_argument("sets", nargs="+", help="NAME=DIR")
    a = ap.parse_args()
    report = {}
    for spec in a.sets:
        name, _, top = spec.partition("=")
        dirs = sorted(p for p in glob.glob(os.path.join(top, "*")) if os.path.isdir(os.path.join(p, "rec")))
        if not dirs:
            print(f"score.py: {top}: no voyage folder with a rec/ recording", file=sys.stderr)
            return 2
        report[name] = score_set(dirs, a.start, a.change_at, a.before_from)
        print(markdown(name, report[name]))
        print()
    if a.json:
        with open(a.json, "w") as f:
            json.dump(report, f, indent=1, allow_nan=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
