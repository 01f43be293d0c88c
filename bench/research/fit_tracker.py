#!/usr/bin/python3
"""The dense tracker's quality test (DenseTrackerOptions: min_inlier_fraction,
max_rmse, min_conditioning) against the truth, on the training scenes only:
redkitchen frames 0-699 and TUM fr1/rpy. cmhanet_tracker_quality tracks frame n+gap
onto frame n with the test off, from no motion and from the constant-velocity
prediction; gaps up to 128 frames give the tracker motions it cannot follow. An
answer is wrong when it is more than WRONG_M or WRONG_DEG from the truth. Prints,
per scene and for a grid of thresholds, the share of right answers the test keeps
and the share of wrong ones among those it keeps, the current defaults marked, and
the thresholds that keep the most right answers with at most MAX_WRONG wrong in
every scene, if any. Never run on validation frames.

    bench/research/fit_tracker.py [--out DIR] [--current 0.35 0.012 1e-4]"""
import argparse
import csv
import itertools
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.path.join(ROOT, "..", "shared", "data")
TOOL = os.path.join(ROOT, "build", "ws", "devel", "lib", "cmhanet_ros", "cmhanet_tracker_quality")
# Training scenes only: (name, frames, last frame, anchor every, gaps in frame numbers).
# fr1/rpy keeps every second frame of its 30 Hz stream, so its gaps are twice as long in time.
SCENES = [("redkitchen 0-699", "7scenes-redkitchen", 699, 7, "1,2,4,8,16,32,64,128"),
          ("tum-fr1-rpy", "tum-fr1-rpy", 1 << 30, 3, "1,2,4,8,16,32,64")]
WRONG_M, WRONG_DEG = 0.05, 3.0
MAX_WRONG = 0.005


def attempts(out_dir):
    rows = {}
    for name, folder, last, every, gaps in SCENES:
        path = os.path.join(out_dir, folder + ".csv")
        subprocess.run([TOOL, "--frames", os.path.join(DATA, folder), "--last", str(last), "--anchor-every", str(every),
                        "--gaps", gaps, "--csv", path], check=True, stdout=subprocess.DEVNULL)
        with open(path) as f:
            rows[name] = [{k: (v if k == "start" else float(v)) for k, v in r.items()} for r in csv.DictReader(f)]
    return rows


def wrong(row):
    return row["error_m"] > WRONG_M or row["error_deg"] > WRONG_DEG


def score(rows, test):
    """(right accepted, right, wrong accepted, accepted) of one scene under a test."""
    accepted = [r for r in rows if test(r)]
    bad = sum(wrong(r) for r in accepted)
    return len(accepted) - bad, sum(not wrong(r) for r in rows), bad, len(accepted)


def make_test(inliers, rmse, conditioning):
    return lambda r: r["inlier_fraction"] >= inliers and r["rmse"] <= rmse and r["conditioning"] >= conditioning


def report(label, rows, thresholds):
    print(f"{label}: min_inlier_fraction {thresholds[0]:g}, max_rmse {thresholds[1]:g} m, "
          f"min_conditioning {thresholds[2]:g}")
    for name, scene in rows.items():
        ok, right, bad, accepted = score(scene, make_test(*thresholds))
        print(f"  {name:18s} right answers accepted {ok}/{right} ({100.0 * ok / max(right, 1):.1f} %), "
              f"wrong among the accepted {bad}/{accepted} ({100.0 * bad / max(accepted, 1):.2f} %)")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="/tmp/fit_tracker")
    parser.add_argument("--current", nargs=3, type=float, default=[0.35, 0.012, 1e-4])
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rows = attempts(args.out)
    total = sum(len(s) for s in rows.values())
    print(f"{total} attempts; wrong = more than {WRONG_M * 100:g} cm or {WRONG_DEG:g} deg from the truth: "
          + ", ".join(f"{n} {sum(wrong(r) for r in s)}/{len(s)}" for n, s in rows.items()))
    print("min_inlier_fraction max_rmse  " + "  ".join(f"{n}: right kept / wrong among kept" for n in rows))
    for inliers, rmse in itertools.product([0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6], [0.008, 0.01, 0.012, 0.015]):
        cells = []
        for scene in rows.values():
            ok, right, bad, accepted = score(scene, make_test(inliers, rmse, args.current[2]))
            cells.append(f"{100.0 * ok / max(right, 1):5.1f} % / {100.0 * bad / max(accepted, 1):5.2f} %")
        mark = "  <- current" if (inliers, rmse) == tuple(args.current[:2]) else ""
        print(f"{inliers:19g} {rmse:8g}  " + "   ".join(cells) + mark)
    grid = itertools.product([0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6],
                             [0.006, 0.008, 0.01, 0.012, 0.015, 0.02, 0.03],
                             [1e-5, 1e-4, 1e-3, 1e-2, 3e-2])
    best, best_key = None, None
    for thresholds in grid:
        scores = [score(scene, make_test(*thresholds)) for scene in rows.values()]
        if any(bad > MAX_WRONG * max(accepted, 1) for _, _, bad, accepted in scores):
            continue
        # The most right answers in the scene that keeps fewest, then in both; ties: the laxest residual.
        key = (min(ok / max(right, 1) for ok, right, _, _ in scores), sum(ok for ok, _, _, _ in scores),
               thresholds[1], -thresholds[0], -thresholds[2])
        if best_key is None or key > best_key:
            best, best_key = thresholds, key
    report("current", rows, args.current)
    if best is None:
        print(f"no thresholds on the grid keep the wrong answers under {100 * MAX_WRONG:g} % in every scene")
        return 1
    report("fitted", rows, best)
    return 0


if __name__ == "__main__":
    sys.exit(main())
