#!/usr/bin/env bash
# Regenerates the image's blob (models.bin) and scenarios (src/scenarios.rs) from the simulator:
#   firmware-sim simulate --out DIR                     (seed 1: calibration set and fault streams)
#   host-trainer fit --data DIR/calib.csv --out models.bin --train-rows 20 --seed 1
#   host-check gen --sim DIR --models models.bin --out src/scenarios.rs
# Run it when the blob format, the trainer or the detector changes (mcu-check.sh says when).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/../.."
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
cd "$root"
cargo run --release -q -p firmware-sim -- simulate --out "$dir/sim"
cargo run --release -q -p host-trainer -- fit --data "$dir/sim/calib.csv" --out "$here/models.bin" --train-rows 20 --seed 1
cargo run --release -q --manifest-path "$here/../Cargo.toml" -p host-check -- gen --sim "$dir/sim" --models "$here/models.bin" --out "$here/src/scenarios.rs"
