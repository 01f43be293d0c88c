#!/usr/bin/python3
"""Open3D RGB-D odometry (hybrid photometric + geometric term, frame to frame)
on the same frames as the replay benchmark, processed at the same stride as the
node managed live, so both trajectories are compared at the same stamps.
Prints and writes the trajectory error against the ground-truth poses."""
import argparse
import glob
import json
import os
import re
import time

import cmhanet_py
import numpy as np
import open3d as o3d


def load(folder, number, K):
    base = os.path.join(folder, f"frame-{number:06d}")
    color = o3d.io.read_image(base + ".color.jpg")
    depth = o3d.io.read_image(base + ".depth.png")
    rgbd = o3d.geometry.RGBDImage.create_from_color_and_depth(color, depth, depth_scale=1000.0, depth_trunc=4.0,
                                                              convert_rgb_to_intensity=True)
    return rgbd, np.loadtxt(base + ".pose.txt")


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", required=True)
    parser.add_argument("--numbers", help="comma-separated frame numbers (default: all)")
    parser.add_argument("--json")
    args = parser.parse_args()
    K = np.loadtxt(os.path.join(args.frames, "camera-intrinsics.txt"))
    if args.numbers:
        numbers = [int(n) for n in args.numbers.split(",")]
    else:
        numbers = sorted(int(re.search(r"frame-(\d+)", n).group(1))
                         for n in glob.glob(os.path.join(args.frames, "frame-*.depth.png")))
    intrinsic = o3d.camera.PinholeCameraIntrinsic(640, 480, K[0, 0], K[1, 1], K[0, 2], K[1, 2])
    option = o3d.pipelines.odometry.OdometryOption()
    jacobian = o3d.pipelines.odometry.RGBDOdometryJacobianFromHybridTerm()

    previous, truth0 = load(args.frames, numbers[0], K)
    pose = np.eye(4)  # camera -> first camera
    errors, times = [(0.0, 0.0)], []
    for number in numbers[1:]:
        current, truth = load(args.frames, number, K)
        start = time.perf_counter()
        ok, T_prev_cur, _ = o3d.pipelines.odometry.compute_rgbd_odometry(
            current, previous, intrinsic, np.eye(4), jacobian, option)
        times.append(time.perf_counter() - start)
        if ok:
            pose = pose @ T_prev_cur
        gt = np.linalg.inv(truth0) @ truth
        errors.append((cmhanet_py.rotation_error_deg(pose, gt), cmhanet_py.translation_error_m(pose, gt)))
        previous = current
    trans = np.array([e[1] for e in errors])
    result = {"method": "open3d rgbd odometry (hybrid)", "poses": len(errors),
              "ate_rmse_m": float(np.sqrt(np.mean(trans ** 2))), "max_translation_error_m": float(trans.max()),
              "max_rotation_error_deg": max(e[0] for e in errors),
              "median_time_s": float(np.median(times)) if times else 0.0}
    print(f"{result['method']}: RMSE {result['ate_rmse_m']:.3f} m, worst {result['max_translation_error_m']:.3f} m / "
          f"{result['max_rotation_error_deg']:.2f} deg over {result['poses']} poses, "
          f"median {1000 * result['median_time_s']:.0f} ms per frame")
    if args.json:
        with open(args.json, "w") as out:
            json.dump(result, out, indent=1)


if __name__ == "__main__":
    main()
