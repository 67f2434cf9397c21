"""The curvature of the ship's mean track in ship lengths, L/R = |r| L / U, over every step of
recorded voyages, from the ship state alone (yaw rate: least-squares slope of the unwrapped yaw
over the trailing 30 s, as the daemon's live frame; U: the distance made good over the window
over its duration). What a rule that tells turning from course keeping has to separate.

    python3 scripts/verification/turn_rate.py DIR [DIR ...]

Prints, per directory, the quantiles of L/R after the first 30 s, for each voyage the first
time L/R exceeds each threshold (a turn's detection delay, when the rudder goes over at t = 0),
and the share of steps a hysteresis rule (turning above ENTER, course keeping again below
LEAVE, judged once the window is full) calls turning.
"""

import glob
import json
import math
import sys

from mcap.reader import make_reader

LPP = 142.0
WINDOW = 30.0


def track(path):
    t, x, y, yaw = [], [], [], []
    with open(path, "rb") as f:
        for _, _, m in make_reader(f).iter_messages(topics=["/ship_state"]):
            s = json.loads(m.data)
            t.append(s["t"]), x.append(s["x"]), y.append(s["y"])
            a = s["yaw"]
            if yaw:  # unwrap
                a += 2 * math.pi * round((yaw[-1] - a) / (2 * math.pi))
            yaw.append(a)
    return t, x, y, yaw


def slope(tt, yy):
    n = len(tt)
    mt, my = sum(tt) / n, sum(yy) / n
    sxx = sum((a - mt) ** 2 for a in tt)
    return sum((a - mt) * (b - my) for a, b in zip(tt, yy)) / sxx


def curvature(t, x, y, yaw):
    out = [math.nan] * len(t)
    j = 0
    for i in range(len(t)):
        while t[j] < t[i] - WINDOW - 1e-9:
            j += 1
        if i - j < 2:
            continue
        r = slope(t[j : i + 1], yaw[j : i + 1])
        span = t[i] - t[j]
        chord = math.hypot(x[i] - x[j], y[i] - y[j])
        # The arc length of a constant turn from its chord: chord = 2 R sin(dpsi/2).
        dpsi = abs(r) * span
        arc = chord * (dpsi / 2) / math.sin(dpsi / 2) if dpsi > 1e-9 else chord
        out[i] = abs(r) * LPP / max(arc / span, 0.1)
    return t, out


ENTER, LEAVE = 0.25, 0.15


def turning_steps(t, c):
    """The steps the hysteresis rule calls turning (starting in course keeping)."""
    on, calls = False, []
    for a, v in zip(t, c):
        if a >= WINDOW and math.isfinite(v):
            on = v > LEAVE if on else v > ENTER
        calls.append(on)
    return calls


def quantile(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(q * (len(v) - 1) + 0.5))]


def main(dirs):
    thresholds = [0.05, 0.1, 0.15, 0.2]
    for d in dirs:
        files = sorted(glob.glob(f"{d}/*.mcap")) + sorted(glob.glob(f"{d}/*/*.mcap"))
        pooled, first = [], {th: [] for th in thresholds}
        turning, steps, detect = 0, 0, []
        for p in files:
            t, c = curvature(*track(p))
            calls = turning_steps(t, c)
            turning += sum(calls)
            steps += len(calls)
            detect.append(next((a for a, on in zip(t, calls) if on), math.inf))
            pooled.extend(v for a, v in zip(t, c) if a >= WINDOW)
            for th in thresholds:
                first[th].append(next((a for a, v in zip(t, c) if v > th), math.inf))
        qs = [0.0, 0.01, 0.05, 0.5, 0.95, 0.99, 1.0]
        print(f"{d}: {len(files)} voyages, L/R after {WINDOW:.0f} s: "
              + " ".join(f"q{round(q * 100)}={quantile(pooled, q):.3f}" for q in qs))
        for th in thresholds:
            fin = [a for a in first[th] if math.isfinite(a)]
            never = len(first[th]) - len(fin)
            med = quantile(fin, 0.5) if fin else math.nan
            mx = max(fin) if fin else math.nan
            print(f"  L/R > {th}: never in {never} voyages; first crossing median {med:.1f} s, max {mx:.1f} s")
        fin = [a for a in detect if math.isfinite(a)]
        print(f"  rule (enter {ENTER}, leave {LEAVE}): turning in {100 * turning / steps:.1f} % of "
              f"steps; {len(fin)} of {len(detect)} voyages ever, first at median "
              f"{quantile(fin, 0.5) if fin else math.nan:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
