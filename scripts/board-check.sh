#!/usr/bin/env bash
# The board firmware's check without a board (run by scripts/test.sh, so by CI): builds the
# STM32F405 firmware of firmware/board (both binaries: the firmware and the bench), runs clippy
# on it (-D warnings, with and without the ADC/encoder source), checks its size budget
# (firmware/board/budget.toml: flash without MODELS, RAM, stack), and runs the same ELFs under
# QEMU's netduinoplus2 machine (STM32F405) with the blob loaded into its flash sector on its own
# (-device loader,…,addr=0x080E0000), reading their USART2 log:
#   - the bench, with firmware/qemu/models.bin: the QEMU image's scenarios from flash and from the
#     SRAM copy, compared with the host (host-check compare: bit for bit) and the golden stream,
#     every estimate bit for bit;
#   - the firmware, with tests/golden/models.bin: the 300 Hz timer loop replaying the golden
#     stream, its digests against the host's and its once-a-second reports;
#   - the firmware with a blob with one flipped bit, without a blob, and with a blob of another
#     format version: refused at boot with the reason, no estimate;
#   - the bench's traced windows in QEMU's single-step trace, priced by the cycle model
#     (host-check trace --board): the estimate a board's measured cycles are put beside.
# -icount shift=0,sleep=off: virtual time follows the instructions and skips idle time, so the
# 300 Hz loop's seconds pass in a fraction of a second. QEMU 7.2 emulates neither the clock
# controller nor the DWT: the log says "HSI" and "no cycle counter" (docs/board.md).
set -euo pipefail
# The paths below are the workspaces' own target directories.
unset CARGO_TARGET_DIR
root="$(cd "$(dirname "$0")/.." && pwd)"
board="$root/firmware/board"
out="$board/target/check"
mkdir -p "$out"

step() { printf '\n==> board: %s\n' "$*"; }

step "tools: thumbv7em-none-eabihf, qemu-system-arm, arm-none-eabi binutils, flip-link"
rustup target list --installed | grep -q '^thumbv7em-none-eabihf$' || rustup target add thumbv7em-none-eabihf
if ! command -v qemu-system-arm >/dev/null || ! command -v arm-none-eabi-size >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm binutils-arm-none-eabi
fi
command -v flip-link >/dev/null || cargo install -q flip-link --locked

step "build host-check (host)"
(cd "$root" && cargo build --release -q --manifest-path firmware/Cargo.toml -p host-check)
hc="$root/firmware/target/release/host-check"

step "firmware/board/golden.bin is tests/golden/stream.csv as host-check stream writes it"
"$hc" stream --csv "$root/tests/golden/stream.csv" --out "$out/golden.bin" >/dev/null
cmp "$out/golden.bin" "$board/golden.bin" || {
  echo "golden.bin is stale: host-check stream --csv tests/golden/stream.csv --out firmware/board/golden.bin"
  exit 1
}

cd "$board"
step "build (release: opt-level 3, fat LTO, -C target-cpu=cortex-m4, flip-link)"
cargo build --release -q
elf=target/thumbv7em-none-eabihf/release/neck-pose-board
bench=target/thumbv7em-none-eabihf/release/bench

step "clippy -D warnings (golden-stream source, and feature neck: the ADC/encoder source)"
cargo clippy --release -q -- -D warnings
cargo clippy --release -q --features neck -- -D warnings

# Runs ELF under QEMU with BLOB at the MODELS sector until the USART log matches PATTERN COUNT
# times (or SECONDS pass), then stops it. The log is OUT.
qemu_run() { # ELF BLOB OUT PATTERN COUNT SECONDS
  local elf="$1" blob="$2" log="$3" pattern="$4" count="$5" seconds="$6" pid i=0
  : >"$log"
  qemu-system-arm -machine netduinoplus2 -nographic -monitor none -icount shift=0,sleep=off \
    -serial null -serial "file:$log" -device "loader,file=$blob,addr=0x080E0000" -kernel "$elf" \
    >"$log.qemu" 2>&1 &
  pid=$!
  while [ "$i" -lt $((seconds * 10)) ]; do
    [ "$(grep -c -E "$pattern" "$log" || true)" -ge "$count" ] && break
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
    i=$((i + 1))
  done
  kill "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  echo "$(basename "$elf") with $(basename "$blob"): $((i / 10)).$((i % 10)) s, $(wc -l <"$log") lines"
}

step "QEMU netduinoplus2: the bench (scenarios from flash and SRAM, the golden stream)"
qemu_run "$bench" "$root/firmware/qemu/models.bin" "$out/bench.txt" '^done' 1 120
grep -E '^(info|blob|refused|cycles|sizes)' "$out/bench.txt"
"$hc" compare --models "$root/firmware/qemu/models.bin" --run "$out/bench.txt"
"$hc" board --models "$root/firmware/qemu/models.bin" --stream "$root/tests/golden/stream.csv" \
  --run "$out/bench.txt" --digests 2

step "QEMU netduinoplus2: the firmware's 300 Hz loop on the golden stream, tests/golden/models.bin"
qemu_run "$elf" "$root/tests/golden/models.bin" "$out/firmware.txt" '^second ' 20 120
grep -E '^(info|blob|refused)' "$out/firmware.txt"
grep -E '^(second|golden)' "$out/firmware.txt" | head -4
"$hc" board --models "$root/tests/golden/models.bin" --stream "$root/tests/golden/stream.csv" \
  --run "$out/firmware.txt" --seconds 20 --digests 2

step "QEMU netduinoplus2: a blob with one flipped bit is refused at boot, no estimate"
flipped="$out/flipped.bin"
cp "$root/tests/golden/models.bin" "$flipped"
at=40000 # a coefficient
byte=$(od -An -tu1 -j"$at" -N1 "$flipped" | tr -d ' ')
printf "\\$(printf '%03o' $((byte ^ 0x10)))" | dd of="$flipped" bs=1 seek="$at" conv=notrunc status=none
[ "$( (cmp -l "$root/tests/golden/models.bin" "$flipped" || true) | wc -l)" = 1 ]
qemu_run "$elf" "$flipped" "$out/refused.txt" '^refused' 3 60
grep -E '^(info|blob|refused)' "$out/refused.txt" | head -8
"$hc" board --refused --models "$flipped" --stream "$root/tests/golden/stream.csv" --run "$out/refused.txt"

step "QEMU netduinoplus2: no blob (the sector as QEMU leaves it: zeros) and a blob of another format version"
head -c 64 /dev/zero >"$out/empty.bin" # loaded over zeros: the sector stays all zeros
qemu_run "$elf" "$out/empty.bin" "$out/no-blob.txt" '^refused' 2 60
grep -m1 '^refused' "$out/no-blob.txt"
grep -q '^refused bad magic' "$out/no-blob.txt"
"$hc" board --refused --models "$out/empty.bin" --stream "$root/tests/golden/stream.csv" --run "$out/no-blob.txt"
version="$out/version.bin"
cp "$root/tests/golden/models.bin" "$version"
printf '\377\177' | dd of="$version" bs=1 seek=4 conv=notrunc status=none # version 0x7fff
qemu_run "$elf" "$version" "$out/version.txt" '^refused' 2 60
grep -m1 '^refused' "$out/version.txt"
grep -q '^refused unsupported version' "$out/version.txt"
"$hc" board --refused --models "$version" --stream "$root/tests/golden/stream.csv" --run "$out/version.txt"

step "cycle model of this ELF: QEMU's single-step trace of the bench's windows (host-check trace --board)"
# The clock setup's polls (hundreds of thousands of instructions) are left out of the trace by
# their address range (-dfilter); host-check stops reading after the bench's windows.
read -r setup_at setup_len <<<"$(arm-none-eabi-nm -S "$bench" | awk '/clock5setup/ {print $1, $2}')"
setup_lo=$((16#$setup_at))
setup_hi=$((setup_lo + 16#$setup_len))
filter=$(printf '0x8000000..0x%x,0x%x..0x80fffff' $((setup_lo - 1)) "$setup_hi")
fifo="$out/trace.fifo"
rm -f "$fifo"
mkfifo "$fifo"
"$hc" trace --board --run "$out/bench.txt" --elf "$bench" --cycles "$out/cycles.txt" <"$fifo" &
tracer=$!
qemu-system-arm -machine netduinoplus2 -nographic -monitor none -serial null -serial null \
  -device "loader,file=$root/firmware/qemu/models.bin,addr=0x080E0000" \
  -singlestep -d nochain,exec,cpu -dfilter "$filter" -D "$fifo" -kernel "$bench" >/dev/null 2>&1 &
qemu=$!
wait "$tracer"
kill "$qemu" 2>/dev/null || true
wait "$qemu" 2>/dev/null || true
rm -f "$fifo"
echo "the cycle model's estimate of this ELF: $out/cycles.txt (host-check beside puts a board's bench log beside it)"

step "sizes and budget (firmware/board/budget.toml)"
arm-none-eabi-size -A -x "$elf" >"$out/size.txt"
# The table is kept in budget.txt for scripts/results.sh (docs/results.md), with cycles.txt and the logs.
"$hc" board-budget --budget budget.toml --size "$out/size.txt" --run "$out/firmware.txt" --bench "$out/bench.txt" |
  tee "$out/budget.txt"

step "board check passed"
