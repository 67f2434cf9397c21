#!/usr/bin/env bash
# The fault campaign of issue 14, long version (out of CI; CI runs the short one through
# `cargo test`). Each item runs real processes or the real reader through the tests in
# tests/faults.rs, tests/reliability.rs, tests/serve.rs and tests/demo.rs, repeated or with a
# larger budget, and prints one line per item: name, runs, failures, seconds. Figures go in
# docs/reliability.md.
#
#   scripts/faults/campaign.sh                 # every item, default budget (about 30 min)
#   scripts/faults/campaign.sh R3 R4           # some items
#   REPEAT=20 scripts/faults/campaign.sh R2    # more repetitions of the process items
#
# Needs: root for R8 (it mounts a 1 MB tmpfs), python3 with scripts/mcap_reader's packages.
set -u
cd "$(dirname "$0")/../.."
REPEAT=${REPEAT:-10}
items=("$@")
[ ${#items[@]} -eq 0 ] && items=(R2 R3 R4 R8 R11 R12 R13)

cargo test --no-run --test faults --test reliability --test serve --test demo >/dev/null 2>&1 ||
  { echo "build failed: cargo test --no-run"; exit 1; }

# run NAME TIMES ENV... -- CARGO-TEST-ARGS...
run() {
  local name=$1 times=$2
  shift 2
  local envs=()
  while [ "$1" != "--" ]; do envs+=("$1"); shift; done
  shift
  local fail=0 t0
  t0=$(date +%s.%N)
  for _ in $(seq "$times"); do
    if ! env "${envs[@]}" cargo test -q "$@" -- --test-threads=1 >"/tmp/campaign-$name.log" 2>&1; then
      fail=$((fail + 1))
      cp "/tmp/campaign-$name.log" "/tmp/campaign-$name.failed.log"
    fi
  done
  printf '%-4s %6d runs %4d failed %8.1f s  (%s)\n' "$name" "$times" "$fail" \
    "$(awk -v a="$(date +%s.%N)" -v b="$t0" 'BEGIN { print a - b }')" "$*"
}

for item in "${items[@]}"; do
  case $item in
    # R2: the daemon killed (-9) mid-recording, the file recovered and read by both readers.
    R2) run R2 "$REPEAT" X=1 -- --test reliability a_killed_daemon_s_recording_is_recovered ;;
    # R3: truncation at every byte of the last 64 KiB.
    R3) run R3 1 SHIPCAST_FAULT_DENSITY=1024 -- --test faults truncated ;;
    # R4: 100 000 random bit flips.
    R4) run R4 1 SHIPCAST_FAULT_FLIPS=100000 -- --test faults bit_flips ;;
    # R8: the disk filled during recording, then freed.
    R8) run R8 "$REPEAT" X=1 -- --test reliability full_disk ;;
    # R11: property cases of bad ship states and wave fields through the gate.
    R11) run R11 1 PROPTEST_CASES=100000 -- --lib daemon::gate::tests::out_of_range ;;
    # R12: SIGTERM during a replay (clean file, exit <= 2 s), and SIGHUP.
    R12) run R12 "$REPEAT" X=1 -- --test serve a_killed_publisher
         run R12h "$REPEAT" X=1 -- --test reliability sighup ;;
    # R13: a failed tick, withheld forecasts, a demo closed by SIGHUP.
    R13) run R13 "$REPEAT" X=1 -- --test reliability failed_tick
         run R13w "$REPEAT" X=1 -- --test reliability withheld
         run R13d "$REPEAT" X=1 -- --test demo sighup ;;
    *) echo "unknown item $item (R2 R3 R4 R8 R11 R12 R13)"; exit 2 ;;
  esac
done
