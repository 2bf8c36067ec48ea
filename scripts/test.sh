#!/usr/bin/env bash
# The project's test command (README): sets up what it needs on a new machine, then runs
# formatting and lints of every crate (the host workspace, the MCU image and its host checker,
# the board firmware, the fuzz targets), the docs with warnings denied, the host tests,
# docs/results.md regenerated and compared (scripts/results.sh --check, which runs the README's
# quickstart verbatim), the no_std thumbv7em build of the core, and
# the microcontroller checks (the QEMU image, scripts/mcu-check.sh; the board firmware,
# scripts/board-check.sh, which runs its own clippy).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }
started=$SECONDS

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

step "docs/results.md and the README's quickstart: regenerated, compared (scripts/results.sh --check)"
# Runs every command behind the figures (demo, a one-seed report, the single-fault sweeps of
# every design, the sweep on recordings, the replays of data/) and the README's quickstart
# blocks verbatim (scripts/readme-quickstart.sh); fails where a figure differs from the page.
./scripts/results.sh --check

step "estimator-core builds for thumbv7em-none-eabihf without std or alloc"
cargo build -p estimator-core --target thumbv7em-none-eabihf --release
cargo build -p estimator-core --target thumbv7em-none-eabihf --release --features defmt

for extra in scripts/mcu-check.sh scripts/board-check.sh scripts/fuzz-smoke.sh; do
  if [ -x "$extra" ]; then
    step "$extra"
    "$extra"
  fi
done

mkdir -p target && echo $(( SECONDS - started )) >target/test-time.txt
step "all checks passed"
