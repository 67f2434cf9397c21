#!/usr/bin/env bash
# Peer benchmark, back to back: ONNX Runtime and PyTorch (peers.py, kept outside the repo in
# ../shared/bench, called, not copied) then `shipcast bench tick` and `shipcast bench model`,
# with the load before and after; prints ours / best peer per workload (compare.py).
#
#   bash ../shared/bench/setup_venv.sh        # once (the peers' venv)
#   scripts/peers/run.sh                       # 2 threads; THREADS=1 for the 1-thread run
#
# Environment: THREADS (2), PEERS (path to peers.py), PEERS_PYTHON (the venv's python),
# SHIPCAST (a built binary; default: cargo build --release, target/release/shipcast),
# OUT (target/peers), PEERS_ARGS (extra peers.py arguments, e.g. --quick).
# Out of CI: needs the venv and an otherwise idle machine for figures worth quoting.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
threads=${THREADS:-2}
peers=${PEERS:-$repo/../shared/bench/peers.py}
py=${PEERS_PYTHON:-$HOME/.cache/shipcast-peers/venv/bin/python}
out=${OUT:-$repo/target/peers}
members=${MEMBERS:-16,32,64}
horizons=${HORIZONS:-120}
[ -f "$peers" ] || { echo "peers.py not found at $peers (set PEERS)" >&2; exit 2; }
[ -x "$py" ] || { echo "no peers venv at $py: run bash $(dirname "$peers")/setup_venv.sh" >&2; exit 2; }
if [ -z "${SHIPCAST:-}" ]; then
    (cd "$repo" && cargo build --release --locked --bin shipcast)
    SHIPCAST=$repo/target/release/shipcast
fi
mkdir -p "$out"
: > "$out/peers.jsonl"
{ date -u; echo "before: $(uptime)"; } > "$out/load.txt"
"$py" "$peers" --threads "$threads" --members "$members" --horizons "$horizons" \
    --out "$out/peers.jsonl" ${PEERS_ARGS:-} > /dev/null 2> "$out/peers.stderr"
echo "after peers: $(uptime)" >> "$out/load.txt"
RAYON_NUM_THREADS=$threads "$SHIPCAST" bench tick --members "$members" --horizons "$horizons" \
    > "$out/tick.txt"
echo "after bench tick: $(uptime)" >> "$out/load.txt"
RAYON_NUM_THREADS=$threads "$SHIPCAST" bench model > "$out/model.txt"
echo "after bench model: $(uptime)" >> "$out/load.txt"
cat "$out/tick.txt" | grep -v '^{' || true
cat "$out/model.txt" | grep -v '^{' || true
"$py" "$here/compare.py" --peers "$out/peers.jsonl" --tick "$out/tick.txt" \
    --model "$out/model.txt" --load "$out/load.txt" | tee "$out/compare.md"
