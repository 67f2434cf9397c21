#!/usr/bin/env bash
# R10: coverage-guided fuzzing (cargo-fuzz, libFuzzer) of shipcast's five input edges, one
# target after the other, one job, at the lowest CPU priority (the machine is shared):
# mcap_reader (Voyage::from_reader, strict and recovering), gate (the iceoryx2 payloads through
# the Gate), config (ServeConfig::parse), model_loader (model::dir::load) and ingest (the
# ship's sensors through shipcast_ingest::Ingest, as datagrams and as a stream). The harness is
# fuzz/harness.rs (its proptest twin runs in CI: tests/faults.rs). Seeds are fuzz/corpus/TARGET
# (kept small in the repo); what the fuzzer finds goes to a scratch corpus under
# target/fuzz-corpus/. Prints one line per target and a total line `R10: …`; exits non-zero
# on a crash (the input is in fuzz/artifacts/TARGET/).
#
#   FUZZ_SECONDS=240 scripts/faults/fuzz.sh          # seconds per target (default 240)
#   FUZZ_TARGETS="model_loader gate" scripts/faults/fuzz.sh   # some targets only, in this order
#   FUZZ_TIMEOUT=600 scripts/faults/fuzz.sh          # libFuzzer's per-input -timeout (default 20 s);
#                                                    # it is wall clock: raise it when the run may
#                                                    # be paused (SIGSTOP) for a benchmark
#
# Needs: rustup's nightly toolchain and `cargo install cargo-fuzz`.
set -u
cd "$(dirname "$0")/../../fuzz"
SECS=${FUZZ_SECONDS:-240}
TIMEOUT=${FUZZ_TIMEOUT:-20}
TARGET_DIR=../target/fuzz
export CARGO_BUILD_JOBS=1
nice -n 19 cargo +nightly fuzz build -O -s none --target-dir "$TARGET_DIR" >/tmp/fuzz-build.log 2>&1 ||
  { echo "cargo fuzz build failed: /tmp/fuzz-build.log"; tail -20 /tmp/fuzz-build.log; exit 1; }
total_runs=0 total_s=0 crashes=0
TARGETS=${FUZZ_TARGETS:-mcap_reader gate config model_loader ingest}
ntargets=0
for t in $TARGETS; do
  ntargets=$((ntargets + 1))
  work=../target/fuzz-corpus/$t
  mkdir -p "$work"
  max_len=65536
  [ "$t" = model_loader ] && max_len=262144
  log=${FUZZ_LOG_DIR:-/tmp}/fuzz-$t.log
  t0=$(date +%s)
  if nice -n 19 cargo +nightly fuzz run -O -s none --target-dir "$TARGET_DIR" "$t" "$work" "corpus/$t" -- \
      -max_total_time="$SECS" -max_len=$max_len -rss_limit_mb=2048 -timeout="$TIMEOUT" -print_final_stats=1 \
      >"$log" 2>&1; then
    status=ok
  else
    status=CRASH
    crashes=$((crashes + 1))
  fi
  s=$(($(date +%s) - t0))
  runs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' | tail -1)
  cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1)
  corpus=$(ls "$work" | wc -l)
  echo "$t: $status, ${runs:-?} executions in $s s, $cov, $corpus inputs in the scratch corpus (log $log)"
  [ "$status" = CRASH ] && grep -E "panicked|SUMMARY|Test unit written" "$log" | head -5
  total_runs=$((total_runs + ${runs:-0}))
  total_s=$((total_s + s))
done
echo "R10: $ntargets targets ($TARGETS) fuzzed for $total_s s in all (${SECS} s each), $total_runs executions, $crashes crashes"
[ "$crashes" -eq 0 ]
