"""The speed through a turn, from recorded voyages whose rudder goes over at t = 0 (the
envelope sweep's turning cells): per voyage the speed u / u0 at 30 s, and its least and most
over the scored part of a forecast evaluation (from FROM s on), grouped by the sea's Hs (the
`-hsX-` in the file name).

    python3 scripts/verification/turn_speed.py DIR [FROM]
"""

import glob
import json
import re
import sys
from collections import defaultdict

from mcap.reader import make_reader


def main(d, start=60.0):
    groups = defaultdict(list)
    for p in sorted(glob.glob(f"{d}/*.mcap")):
        u = {}
        with open(p, "rb") as f:
            for _, _, m in make_reader(f).iter_messages(topics=["/ship_state"]):
                s = json.loads(m.data)
                u[s["t"]] = s["u"]
        u0 = u[min(u)]
        at30 = u[min(u, key=lambda t: abs(t - 30.0))] / u0
        later = [v / u0 for t, v in u.items() if t >= start]
        hs = re.search(r"-hs([0-9.]+)-", p)
        groups[hs.group(1) if hs else "?"].append((at30, min(later), max(later)))
    for hs, rows in sorted(groups.items(), key=lambda kv: float(kv[0]) if kv[0] != "?" else 0):
        a = sorted(r[0] for r in rows)
        swing = sorted(r[2] - r[1] for r in rows)
        print(f"Hs {hs} m, {len(rows)} voyages: u/u0 at 30 s {a[0]:.2f}..{a[-1]:.2f} (median "
              f"{a[len(a) // 2]:.2f}); from {start:.0f} s on, least {min(r[1] for r in rows):.2f}, "
              f"most {max(r[2] for r in rows):.2f}, swing within a voyage median "
              f"{swing[len(swing) // 2]:.3f}, max {swing[-1]:.3f}")


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else 60.0)
