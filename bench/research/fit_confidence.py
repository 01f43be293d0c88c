#!/usr/bin/python3
"""Fits the registrar's confidence, p(right | evidence), on training scenes only:
one logistic regression per front end over the evidence of every answer in the
runs of bench/research/training_runs.sh (the network alone in *-cmhanet.json,
the classical front end in *-classical.json), with the features the C++ reads
(cmhanet_py.confidence_features: one definition). Then min_confidence: the lowest
threshold at which the claims of each front end, pooled over the runs, are right
at least --precision of the time and no impostor pair is claimed. Writes the JSON
the registrar loads (models/cmhanet.confidence.json) with the model's hash.

    bench/research/fit_confidence.py RUNS_DIR [--out models/cmhanet.confidence.json]

"Right" is the benchmark's (< 15 deg, < 0.3 m). Never fed a validation set."""
import argparse
import glob
import json
import os

import cmhanet_py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def load(paths):
    x, y, impostor, run = [], [], [], []
    for path in paths:
        records = json.load(open(path))["pairs"]
        if not records:
            continue
        x.append(np.asarray(cmhanet_py.confidence_features(json.dumps(records))))
        y.append(np.array([r["success"] for r in records], bool))
        name = os.path.basename(path)
        impostor.append(np.full(len(records), name.startswith("impostor")))
        run += [name] * len(records)
    return np.vstack(x), np.concatenate(y), np.concatenate(impostor), np.array(run)


def fit_logistic(x, y, l2=1e-2, steps=50):
    """Newton's method (IRLS) on standardised features with a small L2 penalty."""
    mean, scale = x.mean(0), x.std(0)
    scale[scale < 1e-9] = 1.0
    z = np.hstack([np.ones((len(x), 1)), (x - mean) / scale])
    w = np.zeros(z.shape[1])
    penalty = l2 * np.eye(z.shape[1])
    penalty[0, 0] = 0.0
    for _ in range(steps):
        p = 1.0 / (1.0 + np.exp(-z @ w))
        gradient = z.T @ (p - y) + penalty @ w
        hessian = (z * (p * (1 - p))[:, None]).T @ z + penalty
        step = np.linalg.solve(hessian, gradient)
        w -= step
        if np.abs(step).max() < 1e-10:
            break
    return {"mean": mean.tolist(), "scale": scale.tolist(), "weights": w[1:].tolist(), "bias": float(w[0])}


def predict(model, x):
    z = model["bias"] + ((x - np.array(model["mean"])) / np.array(model["scale"])) @ np.array(model["weights"])
    return 1.0 / (1.0 + np.exp(-z))


def ece(p, y, bins=10):
    """Expected calibration error over equal-width bins of the confidence."""
    edges = np.minimum((p * bins).astype(int), bins - 1)
    return float(sum(abs(p[edges == b].mean() - y[edges == b].mean()) * (edges == b).sum()
                     for b in range(bins) if (edges == b).any()) / len(p))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs")
    parser.add_argument("--out", default=os.path.join(ROOT, "models", "cmhanet.confidence.json"))
    parser.add_argument("--model", default=os.path.join(ROOT, "models", "cmhanet.pt"))
    parser.add_argument("--precision", type=float, default=0.99)
    args = parser.parse_args()
    fronts, scored = {}, {}
    for front, suffix in (("network", "cmhanet"), ("classical", "classical")):
        paths = sorted(glob.glob(os.path.join(args.runs, f"*-{suffix}.json")))
        x, y, impostor, run = load(paths)
        fronts[front] = fit_logistic(x, y)
        scored[front] = (predict(fronts[front], x), y, impostor, run)
    thresholds = np.round(np.arange(0.50, 1.0, 0.01), 2)

    def acceptable(t):
        for p, y, impostor, _ in scored.values():
            claimed = p >= t
            if (claimed & impostor).any() or (claimed.any() and (claimed & y).sum() < args.precision * claimed.sum()):
                return False
        return True
    min_confidence = float(next((t for t in thresholds if acceptable(t)), 0.99))
    for front, (p, y, impostor, run) in scored.items():
        claimed = p >= min_confidence
        print(f"{front}: {len(y)} answers, {y.sum()} right; at {min_confidence:.2f}: {claimed.sum()} claimed, "
              f"{(claimed & y).sum()} right ({(claimed & y).sum() / max(claimed.sum(), 1):.3f}), "
              f"{(claimed & y).sum() / max(y.sum(), 1):.3f} of the right claimed; ECE {ece(p, y):.3f}")
        for name in sorted(set(run)):
            k = run == name
            print(f"  {name:<30} {k.sum():4d} answers {y[k].sum():4d} right  claimed {claimed[k].sum():4d} "
                  f"right {(claimed[k] & y[k]).sum():4d}  ECE {ece(p[k], y[k]):.3f}")
    digest = cmhanet_py.file_hash(args.model)
    out = {"format": 1, "features": list(cmhanet_py.confidence_feature_names()), "front_ends": fronts,
           "min_confidence": min_confidence, "model_hash": digest,
           "fitted_on": sorted(os.path.basename(p) for p in glob.glob(os.path.join(args.runs, "*.json"))),
           "command": "bench/research/training_runs.sh && bench/research/fit_confidence.py RUNS"}
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
