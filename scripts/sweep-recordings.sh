#!/usr/bin/env bash
# The fault-size sweep on recordings, as a user runs it on their own data: for every neck
# design, `simulate` writes a calibration set (200 poses) and a clean 60 s stream at 9 Hz
# (standing in for a recording with its tracked poses), `host-trainer fit` fits a blob on all
# 200 poses and one on the first 20, and `firmware-sim sweep --models --data` sweeps the
# stream through each (sizes in standard deviations of each channel). One line per run.
#
#   scripts/sweep-recordings.sh [OUT_DIR]      (default: target/sweep-recordings; ~1 min)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/sweep-recordings}
cargo build --release -q -p firmware-sim -p host-trainer
bin=target/release
mkdir -p "$out"
printf '| design, calibration poses | clean max (mm / deg) | steps >= 0.25 sd isolated <= 10 samples | steps >= 0.1 sd <= 0.5 s | drift 0.1 sd/s <= 1.5 s | worst 0.5-1 s trusted / clean max (pos / ori) | worst unreliable | cases flagging another | clean samples flagged |\n|---|---|---|---|---|---|---|---|---|\n'
for d in default variant incremental-adc weak-torsion hysteresis; do
  dir=$out/$d
  "$bin/firmware-sim" simulate --design "$d" --rate 9 --duration 60 --out "$dir" >/dev/null
  head -21 "$dir/calib.csv" > "$dir/calib20.csv"
  for rows in 200 20; do
    cal=$dir/calib.csv; [ "$rows" = 20 ] && cal=$dir/calib20.csv
    "$bin/host-trainer" fit --data "$cal" --out "$dir/m$rows.bin" >"$dir/fit$rows.log" 2>&1 || { cat "$dir/fit$rows.log"; exit 1; }
    "$bin/firmware-sim" sweep --models "$dir/m$rows.bin" --data "$dir/nominal.csv" --quiet --out "$dir/sweep$rows" >/dev/null
    python3 - "$d" "$rows" "$dir/sweep$rows/sweep.csv" "$dir/sweep$rows/sweep.md" <<'PY'
import csv, re, sys
d, rows, path, md = sys.argv[1:]
cases = list(csv.DictReader(open(path)))
head = open(md).read()
cm = [float(x) for x in re.search(r"clean max ([\d.]+) mm / ([\d.]+)°", head).groups()]
rate = float(re.search(r"at ([\d.]+) Hz", head).group(1))
flag = re.search(r"(\d+) samples, (\d+) flagged", head).groups()
def share(sel, within):
    due = [c for c in cases if sel(c) and c["due_samples"] != ""]
    ok = [c for c in due if c["latency_samples"] != "" and int(c["latency_samples"]) <= within]
    return f"{len(ok)} / {len(due)} ({100 * len(ok) / max(1, len(due)):.1f} %)"
step = lambda m: (lambda c: c["case"] == "step" and abs(float(c["size"])) >= m)
late = [(float(c["trusted_late_mm"]) / cm[0], float(c["trusted_late_deg"]) / cm[1]) for c in cases if c["case"] == "step"]
unrel = max(int(c["unreliable_samples"]) / int(c["samples"]) for c in cases)
other = sum(1 for c in cases if int(c["other_flagged_samples"]) > 0)
print(f"| {d}, {rows} | {cm[0]:.3f} / {cm[1]:.3f} | {share(step(0.25), 10)} | {share(step(0.1), 0.5 * rate)} | "
      f"{share(lambda c: c['case'] == 'drift', 1.5 * rate)} | {max(l[0] for l in late):.2f} / {max(l[1] for l in late):.2f} | "
      f"{100 * unrel:.1f} % | {other} of {len(cases)} | {flag[1]} of {flag[0]} |")
PY
  done
done
