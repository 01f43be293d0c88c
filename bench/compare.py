#!/usr/bin/python3
"""Prints benchmark tables side by side; the first file is the baseline the
others' median times are divided by (ratio < 1: faster than the baseline)."""
import json
import os
import platform
import sys
from datetime import date

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_table import format_table  # noqa: E402


def main(paths):
    runs = [json.load(open(p)) for p in paths]
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    print(f"date: {date.today()}  machine: {platform.node()}, {os.cpu_count()} cores, {cpu}")
    for run in runs:
        print()
        print(format_table(run["method"], run["bands"]))
        for unit, stages in run.get("stage_median_ms", {}).items():  # ours only; the peer has no stages
            print(f"median ms per {unit:<5}:" + "".join(f"  {k} {v:.1f}" for k, v in stages.items()))
    base = runs[0]
    for run in runs[1:]:
        ratio = base["bands"]["all"]["median_time_s"] / max(run["bands"]["all"]["median_time_s"], 1e-12)
        print(f"\nmedian time per pair, {base['method']} / {run['method']}: {ratio:.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
