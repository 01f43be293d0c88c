#!/usr/bin/env python3
"""Whether two cmhanet_bench runs give the same answers, pair by pair.

    bench/same_answers.py BEFORE.json AFTER.json [--tolerance 1e-9]
    bench/same_answers.py BEFORE_DIR AFTER_DIR   (every */<run>.json both hold)

A refactor that keeps the defaults must keep every pair's success, claim and pose
(each entry of T_target_source within the tolerance, RRE and RTE too); the pairs
that differ are listed, and the exit status is 1 when any does.
"""
import argparse
import json
import sys
from pathlib import Path

FLAGS = ("success", "claimed_success", "front_end")
NUMBERS = ("rre_deg", "rte_m")


def pairs_of(path):
    return {(p["i"], p["j"]): p for p in json.loads(Path(path).read_text())["pairs"]}


def differences(before, after, tolerance):
    a, b = pairs_of(before), pairs_of(after)
    if a.keys() != b.keys():
        return [f"pairs differ: {len(a.keys() - b.keys())} only before, {len(b.keys() - a.keys())} only after"]
    out = []
    for key in sorted(a):
        p, q = a[key], b[key]
        why = [f"{f} {p.get(f)} -> {q.get(f)}" for f in FLAGS if p.get(f) != q.get(f)]
        why += [f"{f} {p[f]:.6g} -> {q[f]:.6g}" for f in NUMBERS if abs(p[f] - q[f]) > tolerance]
        moved = max(abs(x - y) for x, y in zip(p["T_target_source"], q["T_target_source"]))
        if moved > tolerance:
            why.append(f"pose moved {moved:.3g}")
        if why:
            out.append(f"pair {key[0]}-{key[1]}: " + ", ".join(why))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("--tolerance", type=float, default=1e-9)
    args = parser.parse_args()
    before, after = Path(args.before), Path(args.after)
    if before.is_dir():
        runs = sorted(p.relative_to(after) for p in after.glob("*/*.json") if (before / p.relative_to(after)).exists())
    else:
        runs = [None]
    if not runs:
        sys.exit(f"no run is in both {before} and {after}")
    changed = 0
    for run in runs:
        a, b = (before, after) if run is None else (before / run, after / run)
        found = differences(a, b, args.tolerance)
        n = len(pairs_of(a))
        print(f"{run or b}: {'same answers' if not found else f'{len(found)} of {n} pairs differ'} ({n} pairs)")
        for line in found:
            print("  " + line)
        changed += bool(found)
    sys.exit(1 if changed else 0)


if __name__ == "__main__":
    main()
