#!/usr/bin/env python3
"""Seeds of the `step` fuzz target: windows of real simulated streams (fault onsets included).

usage: make_step_seeds.py SIM_DIR OUT_DIR   (SIM_DIR written by `firmware-sim simulate --out`)
Input format of the target: one control byte, then 8 little-endian f32 per step.
"""
import csv, os, struct, sys

sim, out = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)
STEPS = 16
for name in ["nominal", "slack_l3", "frozen_l6", "two_faults", "four_faults"]:
    with open(os.path.join(sim, name + ".csv")) as f:
        rows = [[float(r[f"l{i}"]) for i in range(1, 9)] for r in csv.DictReader(f)]
    for t in [0.0, 3.0, 4.0, 5.0, 6.0, 7.0, 9.0]:
        start = max(0, int(t * 300) - STEPS // 2)
        window = rows[start:start + STEPS]
        for ctl in (0, 2):  # quadratic blob; default and short timers
            data = bytes([ctl]) + b"".join(struct.pack("<8f", *r) for r in window)
            with open(os.path.join(out, f"{name}_{t:.0f}s_{ctl}"), "wb") as f:
                f.write(data)
