#!/usr/bin/env bash
# Regenerates docs/simulator/bem/ from the hull mesh (path as the first argument; default the
# shared data's). Run from the repository root, with the virtual environment of
# scripts/bem/requirements.txt active.  About 25 minutes on the project's 2-core machine.
set -euo pipefail
STL=${1:-../shared/data/hulls/dtmb5415.stl}
OUT=docs/simulator/bem
PY=${PYTHON:-python}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2}
mkdir -p "$OUT/convergence"
# the two loading conditions, full sweep (default mesh: max edge 4 m)
/usr/bin/time -f "%e s" nice -n 19 "$PY" scripts/bem/capytaine_5415.py "$STL" --out "$OUT/capytaine-5415.json"
/usr/bin/time -f "%e s" nice -n 19 "$PY" scripts/bem/capytaine_5415.py "$STL" --equilibrium --out "$OUT/capytaine-5415-equilibrium.json"
# mesh convergence at five frequencies and five headings (design draft)
for h in 8 4 2; do
  /usr/bin/time -f "%e s" nice -n 19 "$PY" scripts/bem/capytaine_5415.py "$STL" --max-edge $h --no-infinite \
    --omegas 0.4,0.55,0.7,1.0,1.3 --headings 0,45,90,135,180 --out "$OUT/convergence/max-edge-$h.json"
done
"$PY" scripts/bem/convergence.py "$OUT/convergence/max-edge-8.json" "$OUT/convergence/max-edge-4.json" \
  "$OUT/convergence/max-edge-2.json" > "$OUT/convergence/table.md"
