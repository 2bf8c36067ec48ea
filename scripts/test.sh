#!/usr/bin/env bash
# The project's test command (README): sets up what it needs on a new machine, then runs
# formatting, lints, the host tests, the no_std thumbv7em build of the core, and the
# microcontroller checks.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "toolchain: thumbv7em-none-eabihf target"
rustup target list --installed | grep -q thumbv7em-none-eabihf || rustup target add thumbv7em-none-eabihf

step "cargo fmt --check"
cargo fmt --all --check

step "cargo clippy --workspace --all-targets -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "estimator-core lint set (no unwrap/expect/panic/indexing) for the MCU target"
cargo clippy -p estimator-core --target thumbv7em-none-eabihf -- -D warnings
cargo clippy -p estimator-core --target thumbv7em-none-eabihf --features defmt -- -D warnings

step "cargo test --workspace (release: the simulator-driven tests are long in debug)"
cargo test --workspace --release

step "estimator-core builds for thumbv7em-none-eabihf without std or alloc"
cargo build -p estimator-core --target thumbv7em-none-eabihf --release
cargo build -p estimator-core --target thumbv7em-none-eabihf --release --features defmt

for extra in scripts/mcu-check.sh scripts/fuzz-smoke.sh; do
  if [ -x "$extra" ]; then
    step "$extra"
    "$extra"
  fi
done

step "all checks passed"
