#!/usr/bin/env bash
# The project's test command (README): sets up what it needs on a new machine, then runs
# formatting and lints of every crate (the host workspace, the MCU image and its host checker,
# the board firmware, the fuzz targets), the docs with warnings denied, the host tests, the commands that produce
# the README's figures (demo, a one-seed report, the sweep on recordings), the no_std thumbv7em build of the core, and
# the microcontroller checks (the QEMU image, scripts/mcu-check.sh; the board firmware,
# scripts/board-check.sh, which runs its own clippy).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "toolchain: thumbv7em-none-eabihf target"
rustup target list --installed | grep -q thumbv7em-none-eabihf || rustup target add thumbv7em-none-eabihf

step "cargo fmt --check (workspace, MCU image, host-check, fuzz)"
cargo fmt --all --check
cargo fmt --all --check --manifest-path firmware/Cargo.toml
cargo fmt --check --manifest-path firmware/board/Cargo.toml
cargo fmt --check --manifest-path fuzz/Cargo.toml

step "cargo clippy --workspace --all-targets -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "clippy of the MCU image, its host checker and the fuzz targets (-D warnings)"
# Their own workspaces, with their own target directories (as scripts/mcu-check.sh builds them).
# qemu-protocol twice: as the image builds it (thumbv7em, no_std) and with its parser and tests.
(cd firmware/qemu && env -u CARGO_TARGET_DIR cargo clippy --release -q --target-dir target/main -p neck-pose-qemu -p qemu-protocol -- -D warnings)
env -u CARGO_TARGET_DIR cargo clippy --release -q --manifest-path firmware/Cargo.toml -p host-check -p qemu-protocol --all-targets -- -D warnings
env -u CARGO_TARGET_DIR cargo clippy -q --manifest-path fuzz/Cargo.toml --all-targets -- -D warnings

step "cargo doc --workspace --no-deps, warnings denied"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps -q

step "estimator-core lint set (no unwrap/expect/panic/indexing) for the MCU target"
cargo clippy -p estimator-core --target thumbv7em-none-eabihf -- -D warnings
cargo clippy -p estimator-core --target thumbv7em-none-eabihf --features defmt -- -D warnings

step "cargo test --workspace (release: the simulator-driven tests are long in debug)"
cargo test --workspace --release

step "tests of host-check and qemu-protocol (the MCU check's parsers; their own workspace)"
env -u CARGO_TARGET_DIR cargo test --release -q --manifest-path firmware/Cargo.toml -p host-check -p qemu-protocol

step "the commands behind the README's figures: demo, report on one seed, the sweep on recordings"
figures="$(mktemp -d)"
trap 'rm -rf "$figures"' EXIT
cargo run --release -q -p firmware-sim -- demo --out "$figures/demo" >/dev/null
cargo run --release -q -p firmware-sim -- report --seeds 1 --dynamic-seconds 5 --out "$figures/report" >/dev/null
[ "$(./scripts/sweep-recordings.sh "$figures/recordings" | grep -c '^| [a-z-]*, [0-9]* |')" = 10 ] || { echo "sweep-recordings.sh: not 10 rows"; exit 1; }
for f in demo/models.bin demo/slack_l3.estimates.csv report/report.md report/table1.csv recordings/hysteresis/sweep20/sweep.csv; do
  [ -s "$figures/$f" ] || { echo "missing or empty: $f"; exit 1; }
done

step "estimator-core builds for thumbv7em-none-eabihf without std or alloc"
cargo build -p estimator-core --target thumbv7em-none-eabihf --release
cargo build -p estimator-core --target thumbv7em-none-eabihf --release --features defmt

for extra in scripts/mcu-check.sh scripts/board-check.sh scripts/fuzz-smoke.sh; do
  if [ -x "$extra" ]; then
    step "$extra"
    "$extra"
  fi
done

step "all checks passed"
