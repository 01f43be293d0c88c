#!/usr/bin/env python3
"""Writes a benchmark set of synthetic second views: each source frame of a
training scene, seen once more from a camera that orbits it, its own depth
re-rendered there (training/sensors.py's z-buffered splats, so occlusions are
real and the ground truth exact at any overlap).

Why: checks made from other sensors' frames pair real frames with such
re-rendered views, and no recorded set here has that kind of pair. Built from
training frames only (redkitchen 0-699, TUM fr1/rpy), so it can be tuned on.

The folder is in the 7-Scenes layout cmhanet_bench reads (one camera-intrinsics.txt,
frame-XXXXXX.{color.png,depth.png,pose.txt}); source k is frame 10 k, its views
10 k + 1 ..., posed so that T_j_i = inv(pose_j) pose_i is the render's motion.
--lens FX[,half] first resamples every source through another pinhole (and
320x240), as another camera would have seen the scene; --noise gives the
rendered views a sensor family's depth noise (the sources keep their real noise).
Overlap is the data README's: share of source points (5 cm voxels) with a view
point within 5 cm after T; views are drawn until each band has its quota.

usage: make_synthetic_views.py --frames DIR --sources 30,130 --out DIR [--lens 520,half]
       [--noise none|kinect|realsense|tof] [--quota 3,3,2] [--max-frame 699] [--seed 0]
"""
import argparse
import os
import random
import sys

import numpy as np
from PIL import Image

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import cmhanet_py  # noqa: E402  (the workspace's module: run through scripts/with_ros.sh)

from training.data import FrameLoader  # noqa: E402
from training.sensors import look_around, render_view, resample_camera, sensor_noise  # noqa: E402

BANDS = ((0.6, 1.01), (0.3, 0.6), (0.1, 0.3))  # >= 0.6, 0.3-0.6, 0.1-0.3 (below 0.1 hardly anything is shared)
# How far the camera orbits while a band still needs views: wider for less overlap,
# so few draws are wasted (training's own views go up to 60 deg / 0.5 m).
ORBITS = ({"max_angle_deg": 35.0, "max_translation": 0.3}, {"max_angle_deg": 60.0, "max_translation": 0.5},
          {"max_angle_deg": 90.0, "max_translation": 0.8})


def overlap(depth_i, depth_j, K, T_j_i):
    """The data README's overlap, by the core's own overlapRatio (as cmhanet_make_pairs
    computes it), with the runtime's depth range and voxels."""
    try:
        pi = cmhanet_py.grid_subsample(cmhanet_py.depth_to_points(depth_i, K), 0.05)
        pj = cmhanet_py.grid_subsample(cmhanet_py.depth_to_points(depth_j, K), 0.05)
    except ValueError:  # a view that sees nothing in range: no overlap
        return 0.0
    return cmhanet_py.overlap_ratio(pi, pj, T_j_i)


def write_frame(out, number, depth, color, pose):
    base = os.path.join(out, f"frame-{number:06d}")
    Image.fromarray(np.round(depth * 1000.0).astype(np.uint16)).save(base + ".depth.png")
    Image.fromarray(color).save(base + ".color.png")
    np.savetxt(base + ".pose.txt", pose, fmt="%.9f")


def write_pairs(out, header, lines):
    """pairs.txt as cmhanet_bench reads it: one comment line, then one pair per line."""
    with open(os.path.join(out, "pairs.txt"), "w") as f:
        f.write(f"# {header}\n")
        f.write("\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", required=True)
    ap.add_argument("--sources", required=True, help="comma-separated frame numbers (training frames)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--lens", default="", help="FX[,half]: resample the sources through this pinhole")
    ap.add_argument("--noise", default="none", choices=["none", "kinect", "realsense", "tof"])
    ap.add_argument("--quota", default="3,3,2", help="views per source in >= 0.6, 0.3-0.6, 0.1-0.3")
    ap.add_argument("--max-frame", type=int, default=699, help="refuse sources above (validation frames)")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()

    sources = [int(s) for s in a.sources.split(",")]
    if max(sources) > a.max_frame:
        sys.exit(f"refusing source frame {max(sources)}: above --max-frame {a.max_frame} (validation frames)")
    quota = [int(q) for q in a.quota.split(",")]
    rng = random.Random(a.seed)
    loader = FrameLoader(a.frames)
    os.makedirs(a.out, exist_ok=True)
    K_out, lines = None, []
    for k, number in enumerate(sources):
        depth, color = loader.load(number)
        K = loader.K
        if a.lens:
            fx, *half = a.lens.split(",")
            cam = {"fx": (float(fx), float(fx)), "principal_shift": 0.0, "half_resolution": 1.0 if half else 0.0}
            depth, color, K = resample_camera(depth, color, K, cam, rng)
        if K_out is None:
            K_out = K
        write_frame(a.out, 10 * k, depth, color, np.eye(4))
        left, v = list(quota), 0
        for _ in range(200):
            if not any(left):
                break
            T = look_around(depth, K, ORBITS[next(b for b, n in enumerate(left) if n)], rng)
            d, c, _ = render_view(depth, color, K, T)
            if a.noise != "none":
                d = sensor_noise(d, K[0, 0], a.noise, 1.0, rng)
            ov = overlap(depth, d, K, T)
            band = next((b for b, (lo, hi) in enumerate(BANDS) if lo <= ov < hi), None)
            if band is None or left[band] == 0:
                continue
            left[band] -= 1
            v += 1
            write_frame(a.out, 10 * k + v, d, c, np.linalg.inv(T))
            lines.append(f"{10 * k} {10 * k + v} {ov:.3f} " + " ".join(f"{x:.8f}" for x in T.reshape(-1)))
        if any(left):
            print(f"source {number}: bands short by {left} after 200 draws", file=sys.stderr)
    np.savetxt(os.path.join(a.out, "camera-intrinsics.txt"), K_out, fmt="%.6f")
    write_pairs(a.out, f"synthetic views of {a.frames} frames {a.sources}, lens '{a.lens}', noise {a.noise}, "
                f"seed {a.seed}", lines)
    print(f"{len(lines)} pairs in {a.out}/pairs.txt")


if __name__ == "__main__":
    main()
