#!/usr/bin/python3
"""The summary of bench/research/tuning_sets.sh: for each set in a results folder (and for
each folder given), the right answers, those below 0.3 overlap, and the claims
with how many were right (on the impostor sets, pairs that share no surface, the
claims alone: each is wrong, but for one that lands within the RR thresholds by
chance). With two folders, also the pairs that changed."""
import json
import os
import sys

GROUPS = [("training", ["train-tune", "rpy-third", "rk-far", "rpy-far"]),
          ("synthetic", ["synthetic-rk", "synthetic-rk-lens", "synthetic-rpy", "synthetic-rpy-lens"]),
          ("plane-only", ["planar-rk", "planar-rpy"]),
          ("impostors", ["impostor-rk", "impostor-rpy"])]  # pairs that share no surface: no claim is right


def load(folder):
    runs = {}
    for _, names in GROUPS:
        for name in names:
            path = os.path.join(folder, name + ".json")
            if os.path.exists(path):
                runs[name] = json.load(open(path))["pairs"]
    return runs


def summary(folder):
    runs = load(folder)
    print(f"== {folder}")
    for group, names in GROUPS:
        present = [n for n in names if n in runs]
        if not present:
            continue
        claims = [p for n in present for p in runs[n] if p["claimed_success"]]
        good = sum(p["success"] for p in claims)
        if group == "impostors":
            print(f"{group:<11} claims {' / '.join(str(sum(p['claimed_success'] for p in runs[n])) for n in present)}"
                  f" = {len(claims)} of {sum(len(runs[n]) for n in present)} pairs ({good} within the RR thresholds)")
            continue
        right = [sum(p["success"] for p in runs[n]) for n in present]
        low = sum(p["success"] for n in present for p in runs[n] if p["overlap"] < 0.3)
        print(f"{group:<11} {' / '.join(map(str, right))} = {sum(right)} of {sum(len(runs[n]) for n in present)}"
              f"  (below 0.3: {low})  claims {good}/{len(claims)} right")
    return runs


def changes(a, b):
    for name in a:
        if name not in b:
            continue
        before = {(p["i"], p["j"]): p for p in a[name]}
        for p in b[name]:
            q = before.get((p["i"], p["j"]))
            if q and q["success"] != p["success"]:
                print(f"  {name} {p['i']}->{p['j']} overlap {p['overlap']:.2f}: "
                      f"{'lost' if q['success'] else 'gained'} (rre {q['rre_deg']:.1f} -> {p['rre_deg']:.1f} deg)")


if __name__ == "__main__":
    results = [summary(folder) for folder in sys.argv[1:]]
    if len(results) == 2:
        changes(*results)
