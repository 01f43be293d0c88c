#!/usr/bin/python3
"""Chooses the registrar's success test (one for every front end) on training
scenes only, from cmhanet_bench JSON runs of each front end (the network alone:
--classical-fallback false) on training pairs; every record carries the features the test reads.
Runs made with --perturb-deg/--perturb-m (ground truth moved, then ICP: hard
negatives where ICP ends in a wrong minimum, and positives where it comes back)
count in the precision constraint and the right claims, not in the RR with the fallback.

    bench/research/fit_success.py RUN.json [RUN.json ...]

For every candidate test (minimum inliers, overlap, ICP fitness, inlier ratio,
structure overlap and colour agreement, maximum ICP residual and free-space violation) it counts, per run, the claims and how many of them are
right (RR: < 15 deg, < 0.3 m). Runs on the same pairs with the two front ends
also give the network-with-fallback answer the registrar would return (the
network's if claimed, else the classical one's if claimed, else the one whose
transform explains the larger share of its own matches). Among the tests whose claims are right at least --precision of
the time in every run, it keeps the one with the most right claims, summed over
the runs, then the highest RR with the fallback (then the stricter test): a test
that claims little loses no RR with the fallback (the classical retry and the
better-supported answer still come back), so ranking by RR first picks tests that
claim only a quarter of the right answers (doc/decisions/success-test.md). It
prints every run's figures under it and under the test in use."""
import argparse
import itertools
import json

import numpy as np

FEATURES = ("inliers", "estimated_overlap", "fitness", "inlier_ratio", "structure_overlap", "colour_agreement", "rmse",
            "free_space")
# Each threshold's candidates; a test is one value of each (the cross product).
# "at least" thresholds first, then "at most" ones.
GRID = {
    "min_inliers": [5, 12, 20, 30, 50],
    "min_overlap": [0.05, 0.1, 0.125, 0.15, 0.2, 0.25, 0.3, 0.4],
    "min_fitness": [0, 0.05, 0.1, 0.15, 0.2, 0.3],
    "min_inlier_ratio": [0, 0.02, 0.05, 0.08, 0.12],
    "min_structure_overlap": [0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5],
    "min_colour_agreement": [-1, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6],  # -1: off
    "max_rmse": [0.007, 0.0085, 0.01, 1.0],
    "max_free_space": [0.005, 0.01, 0.02, 0.03, 0.05, 1.0],
}
AT_MOST = ("max_rmse", "max_free_space")  # GRID's thresholds are on FEATURES, in the same order


def claimed(run, test):
    ok = np.ones(len(run["right"]), bool)
    for name, x, value in zip(GRID, run["x"], test):
        ok &= (x <= value) if name in AT_MOST else (x >= value)
    return ok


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
        if not run["perturbed"]:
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


def with_colour_margin(runs, test, budget):
    """The test with the highest min_colour_agreement of the grid that keeps at
    least (1 - budget) of its right claims, summed over the runs."""
    at = list(GRID).index("min_colour_agreement")
    right = lambda t: sum(r for _, r, _, _ in figures(runs, t).values())
    floor = (1.0 - budget) * right(test)
    out = test
    for value in GRID["min_colour_agreement"]:
        candidate = test[:at] + (value,) + test[at + 1:]
        if value >= test[at] and right(candidate) >= floor:
            out = candidate
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--precision", type=float, default=1.0)
    parser.add_argument("--current", default="5,0.2,0.1,0.02,0.05,0.45,0.0085,0.02",
                        help="the test in use, in the order of the grid")
    parser.add_argument("--colour-budget", type=float, default=0.005,
                        help="then raise min_colour_agreement as far as this share of the chosen test's right "
                             "claims allows: the training scenes have no wrong claim it would have to remove, and "
                             "other rooms' near misses (a scene slid along its planes) fit the geometry as well "
                             "as the truth does but not the colours")
    parser.add_argument("--tighten-only", action="store_true",
                        help="only tests at least as strict as --current in every term: new runs can add a "
                             "constraint, never drop one that hard negatives elsewhere asked for")
    args = parser.parse_args()
    current = tuple(float(x) for x in args.current.split(","))
    runs = {}
    for path in args.runs:
        run = json.load(open(path))
        pairs = run["pairs"]
        # A colour agreement that could not be judged (null, or a run made before
        # the feature) passes, as it does in the registrar.
        runs[path] = {"x": [np.nan_to_num(np.array([p.get(f) for p in pairs], float), nan=np.inf) for f in FEATURES],
                      "right": np.array([p["success"] for p in pairs], bool),
                      "pairs": tuple((p["i"], p["j"]) for p in pairs),
                      "front_end": pairs[0]["front_end"].split()[0],
                      "perturbed": "perturbed" in run["method"]}
    best, best_key = None, None
    grid = {name: [v for v in values if not args.tighten_only
                   or (v <= now if name in AT_MOST else v >= now)]
            for (name, values), now in zip(GRID.items(), current)}
    for test in itertools.product(*grid.values()):
        f = figures(runs, test)
        if any(c and right / c < args.precision for c, right, _, _ in f.values()):
            continue
        strictness = tuple(-v if name in AT_MOST else v for name, v in zip(GRID, test))
        key = (sum(right for _, right, _, _ in f.values()), round(sum(fallback_rr(runs, test)), 6), strictness)
        if best_key is None or key > best_key:
            best, best_key = test, key
    best = with_colour_margin(runs, best, args.colour_budget)
    print("test:", ", ".join(GRID))
    for label, test in (("current", current), ("chosen", best)):
        print(f"{label}: {test}; RR with the fallback per scene: "
              + ", ".join(f"{100 * rr:.1f} %" for rr in fallback_rr(runs, test)))
        for name, (c, right, hits, n) in figures(runs, test).items():
            print(f"  {name}: {c} claimed, {right} right ({100 * right / max(c, 1):.1f} %), {hits} of {n} registered")


if __name__ == "__main__":
    main()
