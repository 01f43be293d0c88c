#!/usr/bin/python3
"""Open3D peer on the same pairs as cmhanet_bench: FPFH + RANSAC + point-to-plane ICP
with the Open3D tutorial settings (voxel 5 cm; normals 2x voxel / 30 neighbours;
FPFH 5x voxel / 100 neighbours; mutual filter; distance 1.5x voxel; edge length 0.9;
100000 iterations / 0.999; ICP on the 2.5 cm cloud, 0.4x voxel).

Time per pair = back-projection of both decoded depth images + everything after,
as in cmhanet_bench. Prints the same table; --json writes the same record format.
"""
import argparse
import json
import os
import sys
import time

import cmhanet_py
import numpy as np
import open3d as o3d

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_table import format_table, summarise  # noqa: E402

reg = o3d.pipelines.registration


def load_depth(folder, number):
    depth = np.asarray(o3d.io.read_image(os.path.join(folder, f"frame-{number:06d}.depth.png")))
    return depth.astype(np.float32) * 0.001


def back_project(depth, K, depth_min, depth_max):
    v, u = np.nonzero((depth > depth_min) & (depth <= depth_max))
    z = depth[v, u]
    points = np.stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z], axis=1)
    cloud = o3d.geometry.PointCloud()
    cloud.points = o3d.utility.Vector3dVector(points.astype(np.float64))
    return cloud


def preprocess(cloud, voxel):
    down = cloud.voxel_down_sample(voxel)
    down.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=2 * voxel, max_nn=30))
    fpfh = reg.compute_fpfh_feature(down, o3d.geometry.KDTreeSearchParamHybrid(radius=5 * voxel, max_nn=100))
    return down, fpfh


def register(source_depth, target_depth, K, args):
    voxel = args.voxel
    source = back_project(source_depth, K, args.depth_min, args.depth_max)
    target = back_project(target_depth, K, args.depth_min, args.depth_max)
    s_down, s_fpfh = preprocess(source, voxel)
    t_down, t_fpfh = preprocess(target, voxel)
    distance = 1.5 * voxel
    coarse = reg.registration_ransac_based_on_feature_matching(
        s_down, t_down, s_fpfh, t_fpfh, True, distance,
        reg.TransformationEstimationPointToPoint(False), 3,
        [reg.CorrespondenceCheckerBasedOnEdgeLength(0.9), reg.CorrespondenceCheckerBasedOnDistance(distance)],
        reg.RANSACConvergenceCriteria(100000, 0.999))
    s_fine = source.voxel_down_sample(voxel / 2)
    t_fine = target.voxel_down_sample(voxel / 2)
    for c in (s_fine, t_fine):
        c.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=voxel, max_nn=30))
    fine = reg.registration_icp(s_fine, t_fine, 0.4 * voxel, coarse.transformation,
                                reg.TransformationEstimationPointToPlane())
    return fine.transformation, fine.fitness, fine.inlier_rmse


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", required=True)
    parser.add_argument("--pairs", required=True)
    parser.add_argument("--json")
    parser.add_argument("--limit", type=int)
    parser.add_argument("--voxel", type=float, default=0.05)
    parser.add_argument("--depth-min", type=float, default=0.1)
    parser.add_argument("--depth-max", type=float, default=4.0)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    o3d.utility.random.seed(42) if hasattr(o3d.utility, "random") else None
    os.environ.setdefault("OMP_NUM_THREADS", str(args.threads))

    K = np.loadtxt(os.path.join(args.frames, "camera-intrinsics.txt"))
    pairs = cmhanet_py.read_pairs(args.pairs)[: args.limit]
    records = []
    for k, (i, j, overlap, truth) in enumerate(pairs):
        source_depth, target_depth = load_depth(args.frames, i), load_depth(args.frames, j)
        start = time.perf_counter()
        T, fitness, rmse = register(source_depth, target_depth, K, args)
        elapsed = time.perf_counter() - start
        records.append({"i": i, "j": j, "overlap": overlap, "rre_deg": cmhanet_py.rotation_error_deg(T, truth),
                        "rte_m": cmhanet_py.translation_error_m(T, truth), "time_s": elapsed,
                        "success": cmhanet_py.is_registered(T, truth),
                        "tight": cmhanet_py.is_tightly_registered(T, truth),
                        "claimed_success": fitness >= 0.1, "front_end": "open3d", "fitness": fitness,
                        "confidence": fitness,  # Open3D says no more of its answer
                        "rmse": rmse})
        done = 30 * (k + 1) // len(pairs)
        print(f"\r[{'#' * done}{'.' * (30 - done)}] {k + 1}/{len(pairs)}  {i}->{j}", end="", file=sys.stderr)
    print(file=sys.stderr)
    method = "open3d/fpfh+ransac+icp"
    bands = summarise(records)
    print(format_table(method, bands))
    if args.json:
        with open(args.json, "w") as out:
            json.dump({"method": method, "pairs": records, "bands": bands}, out, indent=1)


if __name__ == "__main__":
    main()
