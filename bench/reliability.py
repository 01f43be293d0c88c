#!/usr/bin/python3
"""Reliability diagram of bench runs: per bin of the confidence (10 equal bins),
the share of right answers against the confidence said, one line per run, with
each run's expected calibration error (the bench's, through cmhanet_py).

    bench/reliability.py --png OUT.png RUN.json [RUN.json ...]"""
import argparse
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from bench_table import summarise  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--png", required=True)
    parser.add_argument("runs", nargs="+")
    args = parser.parse_args()
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot([0, 1], [0, 1], color="grey", linestyle=":", label="calibrated")
    for path in args.runs:
        run = json.load(open(path))
        said = np.array([r.get("confidence") for r in run["pairs"]], dtype=float)
        right = np.array([r["success"] for r in run["pairs"]], dtype=float)
        known = ~np.isnan(said)
        if not known.any():
            continue
        said, right = said[known], right[known]
        bins = np.minimum((said * 10).astype(int), 9)
        centres = [said[bins == b].mean() for b in range(10) if (bins == b).any()]
        shares = [right[bins == b].mean() for b in range(10) if (bins == b).any()]
        ece = summarise(run["pairs"])["all"]["ece"]
        ax.plot(centres, shares, marker="o", label=f"{run['method']} (ECE {ece:.3f})")
    ax.set_xlabel("confidence said")
    ax.set_ylabel("share right (< 15°, < 0.3 m)")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(args.png, dpi=100)


if __name__ == "__main__":
    main()
