#!/usr/bin/env bash
# The microcontroller check (run by scripts/test.sh, so by CI): builds the Cortex-M4F image of
# firmware/qemu, runs it under QEMU (mps2-an386, -icount shift=0), compares its estimates
# with a host run of the same scenarios, recounts its instruction counts from QEMU's single-step
# trace and prices every traced instruction with the Cortex-M4 cycle model (host-check
# cycles.rs), checks every figure against firmware/qemu/budget.toml, and builds the
# panic-never (must link) and defmt variants. Sets up what it needs on a new machine.
# docs/mcu.md explains the figures.
#
#   scripts/mcu-check.sh            everything (about two minutes once the crates are built)
#   MCU_COMPARE_OPT=1 scripts/mcu-check.sh   also builds and measures opt-level "s"
#   MCU_COMPARE_CPU=1 scripts/mcu-check.sh   also builds with the target's default CPU
#                                            (generic; the image uses cortex-m4): its compare
#                                            with the host and its estimated cycles
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
qemu_dir="$root/firmware/qemu"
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
step "build the image (release: opt-level 3, fat LTO, 1 codegen unit, -C target-cpu=cortex-m4)"
cargo build --release -q --target-dir target/main
elf="$(elf_of main release)"

step "build the panic-never variant: this link is the proof that no panicking branch remains"
cargo build --release -q --target-dir target/panic-never --features panic-never

step "build the defmt variant (fault events logged through defmt over semihosting)"
cargo build --release -q --target-dir target/defmt --features defmt

step "build host-check (host)"
(cd "$root" && cargo build --release -q --manifest-path firmware/Cargo.toml -p host-check)
hc="$root/firmware/target/release/host-check"

step "run the image under QEMU (-icount shift=0: SysTick counts instructions)"
timeout 120 "${QEMU[@]}" -semihosting-config enable=on,target=native -icount shift=0 \
  -kernel "$elf" >"$out/run.txt"
grep -E '^(blob|scenario|stack|sizes|loop)' "$out/run.txt"

step "compare the QEMU estimates with the host run of the same inputs"
"$hc" compare --models "$qemu_dir/models.bin" --run "$out/run.txt"

# The single-step trace of an image, with the registers before every instruction (`cpu`), read
# by host-check trace through a FIFO (QEMU's -D log file is buffered; stderr is not, and is
# several times slower): the independent instruction counter and the cycle model.
trace() { # ELF RUN CYCLES_OUT [PROFILE]
  local fifo="$out/trace.fifo" tracer
  rm -f "$fifo"
  mkfifo "$fifo"
  "$hc" trace --run "$2" --elf "$1" --cycles "$3" ${4:+--profile "$4"} <"$fifo" &
  tracer=$!
  timeout 600 "${QEMU[@]}" -semihosting-config enable=on,target=native,arg=neck-pose-qemu,arg=trace \
    -singlestep -d nochain,exec,cpu -D "$fifo" -kernel "$1" >/dev/null
  wait "$tracer"
  rm -f "$fifo"
}

step "independent counter and cycle model: QEMU single-step trace (-singlestep -d nochain,exec,cpu, no icount) of every window"
trace "$elf" "$out/run.txt" "$out/cycles.txt" worst

step "sizes and budget (firmware/qemu/budget.toml)"
arm-none-eabi-size -A "$elf" >"$out/size.txt"
arm-none-eabi-nm -S -C --size-sort "$elf" >"$out/nm.txt"
"$hc" budget --budget "$qemu_dir/budget.toml" --run "$out/run.txt" --size "$out/size.txt" --nm "$out/nm.txt" \
  --cycles "$out/cycles.txt"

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

if [ "${MCU_COMPARE_CPU:-0}" = 1 ]; then
  step "the target's default CPU (generic) for comparison; the image uses -C target-cpu=cortex-m4"
  CARGO_TARGET_THUMBV7EM_NONE_EABIHF_RUSTFLAGS="-C target-cpu=generic" \
    cargo build --release -q --target-dir target/cpu-generic
  generic="$(elf_of cpu-generic release)"
  timeout 120 "${QEMU[@]}" -semihosting-config enable=on,target=native -icount shift=0 \
    -kernel "$generic" >"$out/run-generic.txt"
  "$hc" compare --models "$qemu_dir/models.bin" --run "$out/run-generic.txt"
  trace "$generic" "$out/run-generic.txt" "$out/cycles-generic.txt"
  arm-none-eabi-size -A "$generic" | grep -E '^\.(text|rodata)'
fi

step "MCU check passed"
