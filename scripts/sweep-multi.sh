#!/usr/bin/env bash
# The multi-fault sweep at reduced size, as the lead judges the detector by it:
# `firmware-sim sweep --faults pairs`, `triples` and `groups` on every neck design at 300 Hz
# and 10 Hz, with blobs fitted on 200 and on 20 calibration poses, each on the seeds of
# $SEEDS (default 1; the full size is 4 seeds, `--seeds 1,2,3,4`). Each run writes
# OUT/<design>-<rate>hz-<poses>/<faults>/sweep.md and sweep.csv; one markdown table row per
# design x rate x poses, from the goals table of each sweep.md:
#   pairs/triples: steps >= 2 mm isolated exactly within 0.5 s (share of the cases due);
#   groups: offsets >= 1 mm and gains >= 2 % isolated or `unreliable` within 0.5 s;
#   beyond the bound: cases trusted beyond 2 x max(clean max, clean max with the set left
#     out) from 0.5 s after the onset, of all cases, and the worst ratio (position / orientation);
#   a healthy sensor flagged: share of the cases;
#   clean samples flagged (the pairs run's clean streams; the other runs have the same).
#
#   scripts/sweep-multi.sh [OUT_DIR]   (default: target/sweep-multi; 273 s with one seed on the
#                                      shared 2 cores; SEEDS=1,2 for two seeds)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/sweep-multi}
seeds=${SEEDS:-1}
start=$(date +%s)
cargo build --release -q -p firmware-sim
bin=target/release/firmware-sim
mkdir -p "$out"
# The measured cell of the goals row of family $1 whose figure starts with $2, in sweep.md $3.
cell() {
  grep -F "| $1 | $2" "$3" | head -1 | awk -F ' [|] ' '{ print $3 }'
}
# "k / n, worst a / b" from the bound's cell of family $1 in $2.
bound() {
  cell "$1" "trusted beyond" "$2" \
    | sed -E 's/^([0-9]+) of ([0-9]+) cases; worst ratio ([0-9.]+) × \(position\), ([0-9.]+) × \(orientation\).*/\1 \/ \2, worst \3 \/ \4/'
}
printf '| design | rate (Hz) | poses | pairs ≥ 2 mm isolated ≤ 0.5 s | triples ≥ 2 mm isolated ≤ 0.5 s | groups: offsets ≥ 1 mm; gains ≥ 2 %% isolated or unreliable ≤ 0.5 s | pairs beyond the bound | triples beyond the bound | groups beyond the bound | healthy sensor flagged: pairs; triples; groups | clean samples flagged |\n'
printf '|---|---|---|---|---|---|---|---|---|---|---|\n'
for d in default variant incremental-adc weak-torsion hysteresis sensor-board; do
  for rate in 300 10; do
    for rows in 200 20; do
      dir=$out/$d-${rate}hz-$rows
      for f in pairs triples groups; do
        "$bin" sweep --faults "$f" --design "$d" --rate "$rate" --seeds "$seeds" \
          --train-rows "$rows" --quiet --out "$dir/$f" >/dev/null
      done
      p=$dir/pairs/sweep.md t=$dir/triples/sweep.md g=$dir/groups/sweep.md
      printf '| %s | %s | %s | %s | %s | %s; %s | %s | %s | %s | %s; %s; %s | %s |\n' "$d" "$rate" "$rows" \
        "$(cell 'step pair' 'steps ≥ 2 mm' "$p")" "$(cell 'step triple' 'steps ≥ 2 mm' "$t")" \
        "$(cell 'group offset' '≥ 1 mm' "$g")" "$(cell 'group gain' '≥ 2 %' "$g")" \
        "$(bound all "$p")" "$(bound all "$t")" "$(bound all "$g")" \
        "$(cell all 'a healthy sensor' "$p")" "$(cell all 'a healthy sensor' "$t")" \
        "$(cell all 'a healthy sensor' "$g")" "$(cell clean 'clean samples' "$p")"
    done
  done
done
echo "sweep-multi: seeds $seeds, $(( $(date +%s) - start )) s; sweeps in $out" >&2
