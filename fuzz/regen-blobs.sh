#!/usr/bin/env bash
# Writes the fuzz targets' real blobs (fuzz/blobs/) and the step target's seeds (fuzz/seeds/step/)
# again from a fresh simulation: run after a blob format or trainer change.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cargo run --release -q -p firmware-sim -- simulate --out "$tmp/sim" --seed 1 >/dev/null
cargo run --release -q -p host-trainer -- fit --data "$tmp/sim/calib.csv" --out fuzz/blobs/quadratic.bin --train-rows 20 --seed 1 >/dev/null
cargo run --release -q -p host-trainer -- fit --data "$tmp/sim/calib.csv" --out fuzz/blobs/linear.bin --train-rows 20 --seed 1 --model linear >/dev/null
rm -rf fuzz/seeds/step
python3 fuzz/make_step_seeds.py "$tmp/sim" fuzz/seeds/step
echo "wrote fuzz/blobs/{quadratic,linear}.bin, fuzz/seeds/step/ ($(ls fuzz/seeds/step | wc -l) seeds)"
