#!/usr/bin/env bash
# Writes docs/results.md: every figure table of the project under the command that made it,
# so that no figure is copied by hand, and the README's headline table (between the markers
# `<!-- results.sh: headline -->` and `<!-- /results.sh -->`). The sweeps run at a reduced
# size (one seed) so that the page is regenerated in CI.
#
# Figures that depend on the machine (run times) are on lines starting `_Stamped_` (with the
# commit and the machine) or are the lines matching $STAMPED below; `--check` compares
# everything else and fails on a difference.
#
#   scripts/results.sh            rewrite docs/results.md and README.md's headline table
#   scripts/results.sh --check    regenerate into a temporary file; fail if either differs
set -euo pipefail
cd "$(dirname "$0")/.."
# Lines left out of the comparison: stamps, times per call (µs), fit times (ms) and the report's run time (s).
STAMPED='^_Stamped_|µs|in [0-9.]+ ms|Computed in [0-9]+ s'
check=false
[ "${1:-}" = --check ] && check=true
t0=$(date +%s)
cargo build --release -q -p firmware-sim -p host-trainer
bin=$PWD/target/release
fs=$bin/firmware-sim
ht=$bin/host-trainer
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
page=$work/results.md
commit=$(git rev-parse --short HEAD)
git diff --quiet HEAD -- . ':(exclude)docs/results.md' ':(exclude)README.md' || commit="$commit with local changes"
machine="$(uname -sm), $(nproc) cores"
stamp() { printf '_Stamped_ (commit %s, %s): %s\n' "$commit" "$machine" "$*"; }
# A command as shown on the page.
show() { printf '\n```sh\n%s\n```\n\n' "$*"; }
# Every design the sweep offers (`--design`'s possible values).
designs=$("$fs" sweep -h | grep -A1 -- '--design' | grep -o 'possible values: [^]]*' | sed 's/possible values: //; s/,//g')

{
echo "# Results"
echo
echo "Every figure table of neck-pose, each under the command that made it. This page is written"
echo "by \`scripts/results.sh\` (do not edit it by hand); \`./scripts/test.sh\` regenerates it and"
echo "fails where it differs. The sweeps run here at a reduced size (one seed, short streams):"
echo "run the commands without \`--seeds 1\` for the full figures. Lines marked _Stamped_ and run"
echo "times depend on the machine and are left out of that comparison."
echo
echo "How each figure is judged: [detection.md](detection.md); the accuracy report: [report.md](report.md)."

echo
echo "## Quickstart: the README's commands and what they print"
echo
echo "The README's quickstart blocks, run verbatim in an empty directory by \`scripts/readme-quickstart.sh\`:"
echo
echo '```text'
./scripts/readme-quickstart.sh
echo '```'

echo
echo "## Accuracy: the paper's Tables 1 and 2 on the simulator"
show "firmware-sim report --seeds 1 --dynamic-seconds 5"
"$fs" report --seeds 1 --dynamic-seconds 5 --quiet --out "$work/report" >/dev/null
sed '1d; s/^## /### /' "$work/report/report.md"
echo
stamp "the runtime rows above (µs) were measured on this machine."

echo
echo "### Static accuracy of a blob on held-out poses"
show "firmware-sim simulate --out sim
host-trainer fit --data sim/calib.csv --holdout 0.2 --test-out sim/heldout.csv --out models.bin
host-trainer eval --models models.bin --data sim/heldout.csv"
"$fs" simulate --out "$work/sim" --duration 1 >/dev/null
"$ht" fit --data "$work/sim/calib.csv" --holdout 0.2 --test-out "$work/sim/heldout.csv" --out "$work/models.bin" >/dev/null 2>&1
"$ht" eval --models "$work/models.bin" --data "$work/sim/heldout.csv" | sed "s#$work/##g"
echo

echo
echo "## Detection: the single-fault sweep per design"
echo
echo "Each table: the sweep's goals (rows) and what each design measured (columns), one seed."
echo "The whole table of a design is printed by the command itself."
for rate in 300 10; do
  for rows in 200 20; do
    echo
    echo "### $rate Hz, blobs fitted on $rows poses"
    show "firmware-sim sweep --design DESIGN --rate $rate --train-rows $rows --seeds 1"
    for d in $designs; do
      "$fs" sweep --design "$d" --rate "$rate" --train-rows "$rows" --seeds 1 --quiet --out "$work/sweep-$d-$rate-$rows" >/dev/null
    done
    first=$(set -- $designs; echo "$1")
    {
      printf '| goal |'; for d in $designs; do printf ' %s |' "$d"; done; echo
      printf '|---|'; for d in $designs; do printf -- '---|'; done; echo
      printf '| clean max (mm / deg) |'
      for d in $designs; do
        printf ' %s |' "$(grep -o 'clean max (worst seed) [0-9.]* mm / [0-9.]*°' "$work/sweep-$d-$rate-$rows/sweep.md" | sed 's/clean max (worst seed) //; s/ mm//; s/°//')"
      done; echo
      sed -n '/^| goal |/,/^$/p' "$work/sweep-$first-$rate-$rows/sweep.md" | tail -n +3 | grep '^|' |
        awk -F ' [|] ' '{ sub(/^[|] /, "", $1); print $1 }' | while IFS= read -r goal; do
        printf '| %s |' "$goal"
        for d in $designs; do
          row=$(grep -F "| $goal |" "$work/sweep-$d-$rate-$rows/sweep.md" | head -1 || true)
          measured=$(awk -F ' [|] ' '{ print $2 }' <<<"$row")
          met=$(awk -F ' [|] ' '{ sub(/ [|]$/, "", $3); print $3 }' <<<"$row")
          [ "$met" = yes ] && printf ' %s |' "$measured" || printf ' %s (not met) |' "${measured:-–}"
        done; echo
      done
    } >"$work/headline-$rate-$rows.md"
    cat "$work/headline-$rate-$rows.md"
  done
done

echo
echo "## Several faults at once: the multi-fault sweep"
if "$fs" sweep --help | grep -q -- '--faults'; then
  for fam in pairs triples groups; do
    d=default; [ "$fam" = groups ] && d=sensor-board
    echo
    echo "### $fam ($d)"
    show "firmware-sim sweep --faults $fam --design $d --seeds 1"
    "$fs" sweep --faults "$fam" --design "$d" --seeds 1 --quiet --out "$work/multi-$fam" >/dev/null
    cat "$work/multi-$fam/sweep.md"
  done
else
  echo
  echo "The sweep of this checkout has no \`--faults\` option (\`firmware-sim sweep --help\`): several"
  echo "faults at once are covered by the fault matrix (\`firmware-sim matrix\`) and the tests until it has."
fi

echo
echo "## False flags on long clean streams"
echo
echo "Samples flagged (a sensor reported faulty, or the estimate \`unreliable\`) on fault-free streams"
echo "of each design: 10⁶ samples at 300 Hz and 10⁵ at 10 Hz, blobs fitted on 200 and on 20"
echo "calibration poses (seed 1). A detection level is kept only with none of them flagged."
show "scripts/clean-long.sh"
./scripts/clean-long.sh "$work/clean-long" >/dev/null
cat "$work/clean-long/table.md"

echo
echo "## Recordings"
echo
echo "### The sweep on a recording, per design"
echo
echo "A clean 60 s stream at 9 Hz standing in for a recording, swept through blobs fitted on 200"
echo "and on 20 calibration poses (sizes in standard deviations of each channel)."
show "scripts/sweep-recordings.sh"
./scripts/sweep-recordings.sh "$work/recordings"

echo
echo "### Replays of the recordings in data/"
show "host-trainer fit --data data/RECORDING/calib.csv --out models.bin
firmware-sim replay --models models.bin --input data/RECORDING/stream.csv --output estimates.csv"
echo "| recording | samples | nominal | degraded | unreliable | samples flagged per sensor (l1..l8) |"
echo "|---|---|---|---|---|---|"
for r in joint-capsule/choice-a joint-capsule/choice-b joint-capsule/choice-c sim-recording; do
  m=$work/rec-${r//\//-}.bin
  est=$work/rec-${r//\//-}.csv
  "$ht" fit --data "data/$r/calib.csv" --out "$m" >/dev/null 2>&1
  "$fs" replay --models "$m" --input "data/$r/stream.csv" --output "$est" --quiet >/dev/null 2>&1
  awk -F, -v r="$r" 'NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "status") s = i; if ($i == "faulty_mask") f = i }; next }
    { n++; c[$s]++; for (k = 0; k < 8; k++) if (int($f / 2^k) % 2) fl[k]++ }
    END { printf "| %s | %d | %d | %d | %d |", r, n, c["nominal"], c["degraded"], c["unreliable"];
          for (k = 0; k < 8; k++) printf " %d", fl[k]; print " |" }' "$est"
done

echo
echo "### The verdict of the sweep on the recordings in data/"
echo
echo "The table \`sweep --data\` ends with, per sensor, through the blobs fitted above (sizes in"
echo "standard deviations of each channel; how to read it: [detection.md](detection.md#how-detection-is-judged-firmware-sim-sweep))."
show "firmware-sim sweep --models models.bin --data data/RECORDING/stream.csv --out sweep"
for r in joint-capsule/choice-a joint-capsule/choice-b joint-capsule/choice-c sim-recording; do
  echo "#### $r"
  echo
  "$fs" sweep --models "$work/rec-${r//\//-}.bin" --data "data/$r/stream.csv" --quiet | sed -n '/^| sensor/,$p'
  echo
done

echo
echo "## The demo's fault scenarios"
show "firmware-sim demo"
echo '```text'
"$fs" demo --out "$work/demo" | sed "s#$work/##g"
echo '```'

echo
echo "## On the microcontroller"
echo
echo "This section depends on whether \`scripts/mcu-check.sh\` has run on the machine: it is left out of the comparison."
echo
mcu=firmware/qemu/target/mcu
if [ -s "$mcu/run.txt" ]; then
  show "scripts/mcu-check.sh"
  echo "From \`$mcu/\` as \`scripts/mcu-check.sh\` last wrote it (see [mcu.md](mcu.md)):"
  echo
  echo '```text'
  grep -E '^(blob|scenario|stack|sizes|loop)' "$mcu/run.txt" | sed 's/^/    /; s/^    //'
  echo '```'
  stamp "read from $mcu/run.txt of $(date -u -r "$mcu/run.txt" +%F)."
else
  echo "Not measured on this machine: run \`scripts/mcu-check.sh\` (it needs qemu-system-arm and the"
  echo "thumbv7em-none-eabihf target; it writes \`$mcu/\`), then this script again. What the figures mean: [mcu.md](mcu.md)."
fi

echo
echo "## On the board (STM32F405)"
echo
echo "This section depends on whether \`scripts/board-check.sh\` has run on the machine: it is left out of the comparison."
echo
brd=firmware/board/target/check
if [ -s "$brd/cycles.txt" ] && [ -s "$brd/budget.txt" ]; then
  show "scripts/board-check.sh"
  echo "From \`$brd/\` as \`scripts/board-check.sh\` last wrote it, the board's ELFs under QEMU's"
  echo "\`netduinoplus2\` (see [board.md](board.md)): the bench's \`blob\`, stack and \`sizes\` lines; the cycle model's"
  echo "estimate per step (\`cycles.txt\`: scenario, instructions, cycles at 0 wait states, cycles from"
  echo "flash at 5 wait states with the ART); the firmware's 300 Hz loop on the golden stream (its digest"
  echo "and its last \`second\` report: misses are counted from boot); the first \`refused\` line of a blob"
  echo "with one flipped bit, of no blob and of another format version; the size budget (\`budget.txt\`)."
  echo
  echo '```text'
  grep -E '^(blob|sizes)|^info loop' "$brd/bench.txt" || true
  cat "$brd/cycles.txt"
  grep '^info stack' "$brd/firmware.txt" || true
  grep -m1 '^golden' "$brd/firmware.txt" || true
  grep '^second' "$brd/firmware.txt" | tail -1 || true
  for f in refused no-blob version; do grep -m1 '^refused' "$brd/$f.txt" || true; done
  cat "$brd/budget.txt"
  echo '```'
  stamp "read from $brd/ of $(date -u -r "$brd/budget.txt" +%F)."
else
  echo "Not measured on this machine: run \`scripts/board-check.sh\` (it needs qemu-system-arm, the"
  echo "thumbv7em-none-eabihf target and flip-link; it writes \`$brd/\`), then this script again. What the figures mean: [board.md](board.md)."
fi

echo
echo "## Run times"
echo
if [ -s target/test-time.txt ]; then
  stamp "the last \`./scripts/test.sh\` on this machine took $(cat target/test-time.txt) s (what CI runs; its cold build included if it was one)."
else
  stamp "\`./scripts/test.sh\` has not run in this checkout yet (it writes target/test-time.txt)."
fi
stamp "scripts/results.sh ran in $(( $(date +%s) - t0 )) s."
} >"$page"

# The README's headline table: the detection sweep at 300 Hz on 200 poses, its main rows.
readme=$work/README.md
grep -E '^\| goal |^\|---|^\| (clean max|steps ≥ [12] mm|clean streams)' "$work/headline-300-200.md" >"$work/headline.md"
awk -v table="$work/headline.md" '
  /^<!-- results.sh: headline -->$/ { print; while ((getline l < table) > 0) print l; skip = 1; next }
  /^<!-- \/results.sh -->$/ { skip = 0 }
  !skip { print }' README.md >"$readme"

# What --check compares: all but the stamped lines and the microcontroller and board sections
# (whether scripts/mcu-check.sh and scripts/board-check.sh have run depends on the machine).
compared() {
  awk '/^## On the (microcontroller|board \(STM32F405\))$/ { skip = 1; next } /^## / { skip = 0 } !skip' | grep -Ev "$STAMPED"
}
# The README's picture: the demo's replay of two faults.
img=docs/img/two_faults.png
if $check; then
  status=0
  cmp -s "$work/demo/two_faults.png" "$img" || { echo "results.sh --check: $img differs from the demo's plot (run scripts/results.sh and commit)"; status=1; }
  for f in docs/results.md README.md; do
    new=$page; [ "$f" = README.md ] && new=$readme
    if ! diff <(compared <"$f") <(compared <"$new") >"$work/diff"; then
      echo "results.sh --check: $f differs from what scripts/results.sh writes (run it and commit):"
      head -40 "$work/diff"
      status=1
    fi
  done
  exit $status
fi
mkdir -p docs/img
cp "$work/demo/two_faults.png" "$img"
cp "$page" docs/results.md
cp "$readme" README.md
echo "wrote docs/results.md ($(wc -l <docs/results.md) lines) in $(( $(date +%s) - t0 )) s"
