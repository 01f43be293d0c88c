#!/usr/bin/python3
"""The summary of bench/research/validation_veto.sh: for each run in a results folder, the
right answers per overlap band (>= 0.6 / 0.3-0.6 / < 0.3), the claims and the wrong
claims; with several folders (B first), each run's rows side by side."""
import json
import os
import sys

BANDS = [(0.6, float("inf")), (0.3, 0.6), (0.0, 0.3)]


def row(path):
    pairs = json.load(open(path))["pairs"]
    right = [sum(p["success"] for p in pairs if low <= p["overlap"] < high) for low, high in BANDS]
    claims = [p for p in pairs if p["claimed_success"]]
    wrong = sum(not p["success"] for p in claims)
    return f"{right[0]:>3} / {right[1]:>2} / {right[2]:>2}, claims {len(claims):>3}, wrong {wrong}"


if __name__ == "__main__":
    folders = sys.argv[1:]
    runs = sorted(f[:-5] for f in os.listdir(folders[0]) if f.endswith(".json"))
    width = max(len(r) for r in runs)
    for run in runs:
        cells = [row(os.path.join(d, run + ".json")) if os.path.exists(os.path.join(d, run + ".json")) else "-"
                 for d in folders]
        print(f"{run:<{width}}  " + " | ".join(cells))
