#!/usr/bin/env bash
# False flags on long clean streams, as the detection level is judged: every neck design,
# 10^6 samples at 300 Hz (3,334 s) and 10^5 at 10 Hz (10,000 s), blobs fitted on 200 and on 20
# calibration poses (seed 1), each stream the fitted neck's own trajectory without a fault. A
# sample is flagged where a sensor is reported faulty or the estimate is `unreliable`
# (`cargo run --example clean_flags`, which also prints where each episode starts and ends).
# Writes OUT/table.md (one row per design) and OUT/<design>-<rate>hz-<poses>.txt.
#
#   scripts/clean-long.sh [OUT_DIR]   (default: target/clean-long)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/clean-long}
mkdir -p "$out"
cargo build --release -q -p firmware-sim --example clean_flags
bin=target/release/examples/clean_flags
designs="default variant incremental-adc weak-torsion hysteresis sensor-board"
jobs=()
for d in $designs; do
  for run in "300 3334" "10 10000"; do
    set -- $run
    for rows in 200 20; do
      jobs+=("$d $1 $2 $rows")
    done
  done
done
printf '%s\n' "${jobs[@]}" | xargs -P "$(nproc)" -L 1 sh -c \
  "$bin \"\$0\" \"\$1\" 1 \"\$2\" \"\$3\" > \"$out/\$0-\$1hz-\$3.txt\""
flags() { tail -1 "$out/$1.txt" | sed -E 's/^flagged ([0-9]+) of ([0-9]+) samples$/\1 of \2/'; }
{
  printf '| design | 300 Hz, 200 poses | 300 Hz, 20 poses | 10 Hz, 200 poses | 10 Hz, 20 poses |\n'
  printf '|---|---|---|---|---|\n'
  for d in $designs; do
    printf '| %s | %s | %s | %s | %s |\n' "$d" "$(flags "$d-300hz-200")" "$(flags "$d-300hz-20")" \
      "$(flags "$d-10hz-200")" "$(flags "$d-10hz-20")"
  done
} >"$out/table.md"
cat "$out/table.md"
