#!/usr/bin/python3
"""Chooses the registrar's success test (one for every front end) on training
scenes only, from cmhanet_bench JSON runs of each front end (the network alone:
--no-fallback) on training pairs; every record carries the features the test reads.

    bench/fit_success.py RUN.json [RUN.json ...]

For every candidate test (minimum inliers, overlap, ICP fitness and inlier ratio,
maximum ICP residual) it counts, per run, the claims and how many of them are
right (RR: < 15 deg, < 0.3 m). Runs on the same pairs with the two front ends
also give the network-with-fallback answer the registrar would return (the
network's if claimed, else the classical one's if claimed, else the one whose
transform explains the larger share of its own matches). Among the tests whose claims are right at least --precision of
the time in every run, it keeps those with the highest RR with the fallback,
summed over the scenes, then the most right claims (then the stricter test),
and prints every run's figures under it and under the test in use."""
import argparse
import itertools
import json

import numpy as np

FEATURES = ("inliers", "estimated_overlap", "fitness", "inlier_ratio", "rmse")
GRID = {
    "min_inliers": [3, 5, 8, 12, 20, 30, 50],
    "min_overlap": [x / 40 for x in range(2, 21)],
    "min_fitness": [x / 20 for x in range(0, 13)],
    "min_inlier_ratio": [0, 0.02, 0.05, 0.08, 0.1, 0.12, 0.15, 0.2, 0.25],
    "max_rmse": [0.006, 0.0065, 0.007, 0.0075, 0.008, 0.0085, 0.009, 0.01, 1.0],
}


def claimed(run, test):
    inliers, overlap, fitness, ratio, rmse = run["x"]
    return ((inliers >= test[0]) & (overlap >= test[1]) & (fitness >= test[2]) & (ratio >= test[3])
            & (rmse <= test[4]))


def figures(runs, test):
    out = {}
    for name, run in runs.items():
        c = claimed(run, test)
        out[name] = (int(c.sum()), int((c & run["right"]).sum()), int(run["right"].sum()), len(run["right"]))
    return out


def fallback_rr(runs, test):
    """Per scene (runs sharing their pairs), the RR of network + classical fallback."""
    by_pairs = {}
    for run in runs.values():
        by_pairs.setdefault(run["pairs"], {})[run["front_end"]] = run
    out = []
    for scene in by_pairs.values():
        if {"cmhanet", "classical"} <= set(scene):
            net, cla = scene["cmhanet"], scene["classical"]
            n_claim, c_claim = claimed(net, test), claimed(cla, test)
            better = np.where(cla["x"][3] > net["x"][3], cla["right"], net["right"])
            answer = np.where(n_claim, net["right"], np.where(c_claim, cla["right"], better))
            out.append(float(answer.mean()))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--precision", type=float, default=0.99)
    parser.add_argument("--current", default="20,0.125,0.05,0.05,0.0085", help="the test in use, in the order of the grid")
    args = parser.parse_args()
    runs = {}
    for path in args.runs:
        pairs = json.load(open(path))["pairs"]
        runs[path] = {"x": [np.array([p[f] for p in pairs], float) for f in FEATURES],
                      "right": np.array([p["success"] for p in pairs], bool),
                      "pairs": tuple((p["i"], p["j"]) for p in pairs),
                      "front_end": pairs[0]["front_end"].split()[0]}
    best, best_key = None, None
    for test in itertools.product(*GRID.values()):
        f = figures(runs, test)
        if any(c and right / c < args.precision for c, right, _, _ in f.values()):
            continue
        strictness = (test[0], test[1], test[2], test[3], -test[4])
        key = (round(sum(fallback_rr(runs, test)), 6), sum(right for _, right, _, _ in f.values()), strictness)
        if best_key is None or key > best_key:
            best, best_key = test, key
    print("test:", ", ".join(GRID))
    for label, test in (("current", tuple(float(x) for x in args.current.split(","))), ("chosen", best)):
        print(f"{label}: {test}; RR with the fallback per scene: "
              + ", ".join(f"{100 * rr:.1f} %" for rr in fallback_rr(runs, test)))
        for name, (c, right, hits, n) in figures(runs, test).items():
            print(f"  {name}: {c} claimed, {right} right ({100 * right / max(c, 1):.1f} %), {hits} of {n} registered")


if __name__ == "__main__":
    main()
