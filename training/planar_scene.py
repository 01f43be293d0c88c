"""A frame reduced to its largest planes: the kind of scene the TUM fr3 cabinet set
is (a few flat faces without texture), made from training frames.

Why: on the cabinet set the network alone trails the classical front end, and no
training scene looks like it: both rooms are cluttered (ICP conditioning medians
0.07-0.13 against the cabinet's 0.0075). Keeping only the pixels on a frame's few
largest planes (a floor, a wall, cupboard doors) gives scenes whose geometry pins a
pose down only through where the faces meet, from real depth and real noise. Used
for training (augmentation.planar) and for a tunable benchmark set
(bench/research/make_planar_set.py); never on a validation frame."""
from typing import List, Tuple

import numpy as np


def back_project(depth: np.ndarray, K: np.ndarray, depth_min: float = 0.1, depth_max: float = 4.0):
    """Camera-frame points of the valid pixels, and those pixels' flat indices."""
    valid = (depth > depth_min) & (depth < depth_max)
    index = np.flatnonzero(valid)
    v, u = np.divmod(index, depth.shape[1])
    z = depth.reshape(-1)[index].astype(np.float64)
    points = np.stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z], axis=1)
    return points, index


def fit_plane(points: np.ndarray) -> Tuple[np.ndarray, float]:
    """Least-squares plane (unit normal n, offset d with n.x + d = 0)."""
    centroid = points.mean(axis=0)
    normal = np.linalg.svd(points - centroid, full_matrices=False)[2][2]
    return normal, -float(normal @ centroid)


def largest_planes(points: np.ndarray, rng: np.random.Generator, count: int, distance: float = 0.02,
                   min_share: float = 0.05, iterations: int = 200) -> List[Tuple[np.ndarray, float]]:
    """Up to `count` planes, largest first (RANSAC, then a refit on the inliers; each
    plane's inliers are removed before the next is sought). A plane holding fewer than
    min_share of the points ends the search."""
    planes, left = [], points
    for _ in range(count):
        if len(left) < max(3, min_share * len(points)):
            break
        samples = left[rng.integers(0, len(left), size=(iterations, 3))]
        normals = np.cross(samples[:, 1] - samples[:, 0], samples[:, 2] - samples[:, 0])
        norms = np.linalg.norm(normals, axis=1)
        ok = norms > 1e-9
        if not ok.any():
            break
        normals = normals[ok] / norms[ok, None]
        offsets = -np.einsum("ij,ij->i", normals, samples[ok, 0])
        support = (np.abs(left @ normals.T + offsets) < distance).sum(axis=0)
        best = int(np.argmax(support))
        if support[best] < min_share * len(points):
            break
        inliers = np.abs(left @ normals[best] + offsets[best]) < distance
        normal, offset = fit_plane(left[inliers])
        inliers = np.abs(left @ normal + offset) < distance
        planes.append((normal, offset))
        left = left[~inliers]
    return planes


def planes_only(depth: np.ndarray, K: np.ndarray, rng: np.random.Generator, count: int,
                distance: float = 0.025, fit_points: int = 6000) -> Tuple[np.ndarray, float]:
    """The depth image with every pixel off the frame's `count` largest planes set to 0,
    and the share of valid pixels kept. Planes are fitted on a random subset of the
    points (fast: a frame takes a few tens of milliseconds)."""
    points, index = back_project(depth, K)
    if len(points) < 100:
        return depth.copy(), 1.0
    subset = points[rng.choice(len(points), size=min(fit_points, len(points)), replace=False)]
    planes = largest_planes(subset, rng, count)
    if not planes:
        return depth.copy(), 1.0
    normals = np.stack([n for n, _ in planes], axis=1)
    offsets = np.array([d for _, d in planes])
    on_plane = (np.abs(points @ normals + offsets) < distance).any(axis=1)
    out = depth.copy().reshape(-1)
    out[index[~on_plane]] = 0.0
    return out.reshape(depth.shape), float(on_plane.mean())
