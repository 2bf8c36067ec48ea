#!/usr/bin/env bash
# The microcontroller check (run by scripts/test.sh, so by CI): builds the Cortex-M4F image of
# firmware-sim/qemu, runs it under QEMU (mps2-an386, -icount shift=0), compares its estimates
# with a host run of the same scenarios, recounts its instruction counts from QEMU's single-step
# trace, checks every figure against firmware-sim/qemu/budget.toml, and builds the panic-never
# (must link) and defmt variants. Sets up what it needs on a new machine. docs/mcu.md explains
# the figures.
#
#   scripts/mcu-check.sh            everything (about a minute once the crates are built)
#   MCU_COMPARE_OPT=1 scripts/mcu-check.sh   also builds and measures opt-level "s"
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
qemu_dir="$root/firmware-sim/qemu"
out="$qemu_dir/target/mcu"
mkdir -p "$out"

step() { printf '\n==> mcu: %s\n' "$*"; }

step "tools: thumbv7em-none-eabihf, qemu-system-arm, arm-none-eabi binutils"
rustup target list --installed | grep -q '^thumbv7em-none-eabihf$' || rustup target add thumbv7em-none-eabihf
if ! command -v qemu-system-arm >/dev/null || ! command -v arm-none-eabi-size >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm binutils-arm-none-eabi
fi
qemu-system-arm --version | head -1

elf_of() { echo "$qemu_dir/target/$1/thumbv7em-none-eabihf/$2/neck-pose-qemu"; }
QEMU=(qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic -monitor none -serial none)

cd "$qemu_dir"
step "build the image (release: opt-level 3, fat LTO, 1 codegen unit)"
cargo build --release -q --target-dir target/main
elf="$(elf_of main release)"

step "build the panic-never variant: this link is the proof that no panicking branch remains"
cargo build --release -q --target-dir target/panic-never --features panic-never

step "build the defmt variant (fault events logged through defmt over semihosting)"
cargo build --release -q --target-dir target/defmt --features defmt

step "build host-check (host)"
(cd "$root" && cargo build --release -q --manifest-path firmware-sim/qemu/Cargo.toml -p host-check)
hc="$qemu_dir/target/release/host-check"

step "run the image under QEMU (-icount shift=0: SysTick counts instructions)"
timeout 120 "${QEMU[@]}" -semihosting-config enable=on,target=native -icount shift=0 \
  -kernel "$elf" >"$out/run.txt"
grep -E '^(blob|scenario|stack|sizes|loop)' "$out/run.txt"

step "compare the QEMU estimates with the host run of the same inputs"
"$hc" compare --models "$qemu_dir/models.bin" --run "$out/run.txt"

step "independent counter: QEMU single-step trace (-singlestep -d nochain,exec, no icount) of every window"
timeout 300 "${QEMU[@]}" -semihosting-config enable=on,target=native,arg=neck-pose-qemu,arg=trace \
  -singlestep -d nochain,exec -kernel "$elf" 2>&1 >/dev/null |
  "$hc" trace --run "$out/run.txt" --elf "$elf" --profile worst

step "sizes and budget (firmware-sim/qemu/budget.toml)"
arm-none-eabi-size -A "$elf" >"$out/size.txt"
arm-none-eabi-nm -S -C --size-sort "$elf" >"$out/nm.txt"
"$hc" budget --budget "$qemu_dir/budget.toml" --run "$out/run.txt" --size "$out/size.txt" --nm "$out/nm.txt"

step "run the defmt variant (must finish and exit 0; its defmt frames are binary)"
timeout 120 "${QEMU[@]}" -semihosting-config enable=on,target=native -icount shift=0 \
  -kernel "$(elf_of defmt release)" >"$out/defmt.bin"
grep -aq '^done' "$out/defmt.bin"
echo "defmt variant ran to the end ($(wc -c <"$out/defmt.bin") bytes of output)"

if [ "${MCU_COMPARE_OPT:-0}" = 1 ]; then
  step "opt-level \"s\" for comparison (profile release-s)"
  cargo build --profile release-s -q --target-dir target/main
  timeout 120 "${QEMU[@]}" -semihosting-config enable=on,target=native -icount shift=0 \
    -kernel "$(elf_of main release-s)" >"$out/run-s.txt"
  grep -E '^scenario' "$out/run-s.txt" | awk '{print "opt-level s:", $2, $4}'
  arm-none-eabi-size -A "$(elf_of main release-s)" | grep -E '^\.(text|rodata)'
fi

step "MCU check passed"
