#!/usr/bin/env bash
# Replays every voyage of a directory through a real `shipcast serve` (lockstep, over iceoryx2)
# and keeps each recording: what the independent scorer (score.py) reads.
#
#   scripts/verification/replay_set.sh MODEL VOYAGES OUT [serve args...]
#
# MODEL: a model directory; VOYAGES: a directory of voyages (.mcap); OUT: one folder per voyage
# with the daemon's recording (rec/) and its log. Extra arguments go to `serve` (e.g.
# --config FILE for [verification] settings or the radar). The binary is target/release/shipcast
# (cargo build --release first), or $SHIPCAST_BIN.
set -euo pipefail
cd "$(dirname "$0")/../.."
model=$1 voyages=$2 out=$3
shift 3
bin=${SHIPCAST_BIN:-target/release/shipcast}
py=python3
[ -x .venv/bin/python3 ] && py=.venv/bin/python3  # the tests' environment has the mcap reader
mkdir -p "$out"
for v in "$voyages"/*.mcap; do
    name=$(basename "$v" .mcap)
    dir="$out/$name"
    rm -rf "$dir" && mkdir -p "$dir"
    prefix="verif-$$-$name/"
    # One tick per ship state (lockstep): serve stops by itself after the last one.
    states=$("$py" -c 'import sys; from mcap.reader import make_reader
s = make_reader(open(sys.argv[1], "rb")).get_summary()
ids = [i for i, c in s.channels.items() if c.topic == "/ship_state"]
print(sum(s.statistics.channel_message_counts.get(i, 0) for i in ids))' "$v")
    IOX2_LOG_LEVEL=Error "$bin" serve --model "$model" --clock lockstep --prefix "$prefix" \
        --record-dir "$dir/rec" --ticks "$states" "$@" >"$dir/serve.log" 2>&1 &
    serve=$!
    for _ in $(seq 100); do grep -q "listening on" "$dir/serve.log" && break; sleep 0.1; done
    IOX2_LOG_LEVEL=Error "$bin" replay "$v" --prefix "$prefix" --speed max >"$dir/replay.log" 2>&1
    for _ in $(seq 600); do kill -0 $serve 2>/dev/null || break; sleep 0.1; done
    kill -TERM $serve 2>/dev/null || true
    wait $serve || true
    echo "$name: $(ls "$dir"/rec/*.mcap | wc -l) recording(s)"
done
