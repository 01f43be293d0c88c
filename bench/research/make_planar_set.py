#!/usr/bin/env python3
"""Writes a benchmark set of plane-only training pairs: each frame of a training
pair keeps only the pixels on its few largest planes (training/planar_scene.py) and
its colour is blurred to low frequencies, so a pair looks like the TUM fr3 cabinet
set (a few flat faces without texture) while its depth, noise and ground truth stay
the real recording's.

Why: the network alone trails the classical front end on the cabinet, and nothing
here that may be tuned on has such scenes. Built from training frames only
(redkitchen 0-699, TUM fr1/rpy), so it can be tuned on.

The folder is in the 7-Scenes layout cmhanet_bench reads (camera-intrinsics.txt,
frame-XXXXXX.{color.png,depth.png,pose.txt}, the frames' own numbers) with a
pairs.txt whose overlap is recomputed on the cropped frames (the data README's
definition); pairs left with less than --min-overlap are dropped. Each frame is
cropped the same way for every pair it is in (its seed is its number).

usage: make_planar_set.py --frames DIR --pairs FILE --out DIR [--planes 3] [--every 1]
       [--min-overlap 0.1] [--max-frame 699]
"""
import argparse
import os
import random
import shutil
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
from bench.make_synthetic_views import overlap, write_frame, write_pairs  # noqa: E402  (imports cmhanet_py: run through scripts/with_ros.sh)
from training.data import FrameLoader, without_texture  # noqa: E402
from training.planar_scene import planes_only  # noqa: E402

TEXTURELESS = {"textureless_blur": 12.0}  # training's blur (config.yaml augmentation.textureless_blur)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", required=True)
    ap.add_argument("--pairs", required=True, help="pairs file of training frames (i j overlap T00..T33)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--planes", type=int, default=3)
    ap.add_argument("--every", type=int, default=1, help="take every n-th pair of the file")
    ap.add_argument("--min-overlap", type=float, default=0.1)
    ap.add_argument("--max-frame", type=int, default=699, help="refuse frames above (validation frames)")
    a = ap.parse_args()

    rows = [line.split() for line in open(a.pairs) if line.strip() and not line.startswith("#")]
    rows = rows[::a.every]
    highest = max((max(int(r[0]), int(r[1])) for r in rows), default=-1)
    if highest > a.max_frame:
        sys.exit(f"refusing frame {highest}: above --max-frame {a.max_frame} (validation frames)")
    loader = FrameLoader(a.frames)
    os.makedirs(a.out, exist_ok=True)
    shutil.copy(os.path.join(a.frames, "camera-intrinsics.txt"), os.path.join(a.out, "camera-intrinsics.txt"))
    cropped, lines = {}, []

    def frame(number):
        if number not in cropped:
            depth, color = loader.load(number)
            depth, _ = planes_only(depth, loader.K, np.random.default_rng(number), a.planes)
            color = without_texture(color, TEXTURELESS, random.Random(number))
            write_frame(a.out, number, depth, color, np.loadtxt(os.path.join(a.frames, f"frame-{number:06d}.pose.txt")))
            cropped[number] = depth
        return cropped[number]

    for row in rows:
        i, j = int(row[0]), int(row[1])
        T = np.array([float(x) for x in row[3:19]]).reshape(4, 4)
        ov = overlap(frame(i), frame(j), loader.K, T)
        if ov >= a.min_overlap:
            lines.append(f"{i} {j} {ov:.3f} " + " ".join(row[3:19]))
    write_pairs(a.out, f"plane-only ({a.planes} planes, textureless) pairs of {a.pairs}, every {a.every}", lines)
    print(f"{len(lines)} of {len(rows)} pairs in {a.out}/pairs.txt")


if __name__ == "__main__":
    main()
