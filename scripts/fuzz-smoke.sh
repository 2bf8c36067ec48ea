#!/usr/bin/env bash
# Fuzz smoke (run by scripts/test.sh): each cargo-fuzz target for FUZZ_SECONDS (default 60) on
# nightly. Fails on a crash, a hang or an out-of-memory found (and on fuzz code that does not
# compile); skips, saying so plainly, when the environment cannot fuzz (no nightly toolchain,
# cargo-fuzz not installable, the nightly build of libFuzzer failing).
# Long runs and their figures: docs/reliability.md.
set -uo pipefail
cd "$(dirname "$0")/.."

seconds="${FUZZ_SECONDS:-60}"
skip() {
  echo "fuzz smoke SKIPPED: $*"
  echo "(the property, integrity and fuzz-regression tests ran on stable; see docs/reliability.md)"
  exit 0
}

if ! rustup toolchain list 2>/dev/null | grep -q '^nightly'; then
  skip "no nightly toolchain on this machine (cargo-fuzz needs nightly for its instrumentation)"
fi
if ! cargo +nightly --version >/dev/null 2>&1; then
  skip "the nightly toolchain does not run"
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "cargo-fuzz missing: cargo install cargo-fuzz --locked"
  if ! cargo install -q cargo-fuzz --locked; then
    skip "cargo-fuzz is not installed and could not be installed"
  fi
fi

# -s none: the core is #![forbid(unsafe_code)]; AddressSanitizer would only watch the
# dependencies' unsafe code, at a third of the speed. -a: overflow checks and debug assertions on.
flags=(-O -a -s none)
echo "building the fuzz targets: cargo +nightly fuzz build ${flags[*]}"
build_log=$(mktemp)
if ! cargo +nightly fuzz build "${flags[@]}" >"$build_log" 2>&1; then
  tail -n 30 "$build_log"
  # Our own code not compiling is a failure; anything else (C++ toolchain for libFuzzer, a
  # nightly that cannot build the instrumentation) is the environment.
  if grep -q 'could not compile `\(neck-pose-fuzz\|estimator-core\)`' "$build_log"; then
    echo "fuzz smoke FAILED: the fuzz targets do not compile" >&2
    exit 1
  fi
  skip "the nightly build of libFuzzer/instrumentation failed on this machine (log above)"
fi
rm -f "$build_log"

status=0
run() {
  local target="$1" seeds="$2"; shift 2
  mkdir -p "fuzz/corpus/$target"
  echo "fuzzing $target for ${seconds}s"
  local log
  log=$(mktemp)
  if cargo +nightly fuzz run "${flags[@]}" "$target" "fuzz/corpus/$target" "$seeds" -- \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 "$@" \
      >"$log" 2>&1; then
    grep -E '^(Done|stat::(number_of_executed_units|average_exec_per_sec))' "$log" | sed "s/^/  $target: /"
  else
    tail -n 40 "$log"
    echo "fuzz smoke FAILED: $target found a failing input (fuzz/artifacts/$target/);" \
      "fix it, then copy the input to fuzz/regressions/$target/" >&2
    status=1
  fi
  rm -f "$log"
}
run from_bytes fuzz/blobs -max_len=32768
run step fuzz/seeds/step -max_len=1025
run from_region fuzz/blobs -max_len=32768
exit "$status"
