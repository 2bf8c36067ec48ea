#!/usr/bin/env bash
# The fault-size sweep on recordings, as a user runs it on their own data: for every neck
# design, `simulate` writes a calibration set (200 poses) and a clean 60 s stream at 9 Hz
# (standing in for a recording with its tracked poses), `host-trainer fit` fits a blob on all
# 200 poses and one on the first 20, and `firmware-sim sweep --models --data` sweeps the
# stream through each (sizes in standard deviations of each channel). One table row per run,
# from the figures of each sweep.md.
#
#   scripts/sweep-recordings.sh [OUT_DIR]      (default: target/sweep-recordings; ~10 s)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/sweep-recordings}
cargo build --release -q -p firmware-sim -p host-trainer
bin=target/release
mkdir -p "$out"
# The measured cell of the figure whose row starts with $1 in sweep.md $2.
cell() { grep -F "| $1" "$2" | head -1 | awk -F ' [|] ' '{ sub(/ [|]$/, "", $2); print $2 }'; }
printf '| design, calibration poses | clean max (mm / deg) | steps ≥ 0.25 sd isolated ≤ 10 samples | steps ≥ 0.1 sd ≤ 0.5 s | drift 0.1 sd/s ≤ 1.5 s | 0.5–1 s after a step: worst trusted ÷ clean max | single faults | clean samples flagged |\n|---|---|---|---|---|---|---|---|\n'
for d in default variant incremental-adc weak-torsion hysteresis; do
  dir=$out/$d
  "$bin/firmware-sim" simulate --design "$d" --rate 9 --duration 60 --out "$dir" >/dev/null
  head -21 "$dir/calib.csv" > "$dir/calib20.csv"
  for rows in 200 20; do
    cal=$dir/calib.csv; [ "$rows" = 20 ] && cal=$dir/calib20.csv
    "$bin/host-trainer" fit --data "$cal" --out "$dir/m$rows.bin" >"$dir/fit$rows.log" 2>&1 || { cat "$dir/fit$rows.log"; exit 1; }
    "$bin/firmware-sim" sweep --models "$dir/m$rows.bin" --data "$dir/nominal.csv" --quiet --out "$dir/sweep$rows" >/dev/null
    md=$dir/sweep$rows/sweep.md
    clean=$(grep -o 'clean max [0-9.]* mm / [0-9.]*°' "$md" | head -1 | sed 's/clean max //; s/ mm//; s/°//')
    printf '| %s, %s | %s | %s | %s | %s | %s | %s | %s |\n' "$d" "$rows" "$clean" \
      "$(cell 'steps ≥ 0.25 sd' "$md")" "$(cell 'steps ≥ 0.1 sd' "$md")" \
      "$(cell 'drifts isolated' "$md")" "$(cell '0.5–1 s after any step' "$md")" \
      "$(cell 'single faults' "$md")" "$(cell 'clean recording' "$md")"
  done
done
