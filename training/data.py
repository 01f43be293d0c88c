"""Training pairs from the 7-Scenes frames 0-699 (never the validation frames),
with augmentation, and the network inputs built by the C++ core (cmhanet_py)."""
import math
import os
import random
from typing import Dict, List, Tuple

import numpy as np
import torch
from PIL import Image

import cmhanet_py


def read_pairs(path: str, min_overlap: float, max_frame: int) -> List[Tuple[int, int, float, np.ndarray]]:
    pairs = []
    for line in open(path):
        if not line.strip() or line.startswith("#"):
            continue
        v = line.split()
        i, j, overlap = int(v[0]), int(v[1]), float(v[2])
        if max(i, j) > max_frame:
            raise ValueError(f"{path}: pair {i} {j} uses a frame above {max_frame} (validation frames)")
        if overlap >= min_overlap:
            pairs.append((i, j, overlap, np.array(v[3:19], float).reshape(4, 4)))
    return pairs


def split_held_in(pairs, every: int):
    """Every `every`-th pair is held in for periodic validation during training."""
    train = [p for k, p in enumerate(pairs) if k % every != 0]
    held = [p for k, p in enumerate(pairs) if k % every == 0]
    return train, held


def random_rotation(max_deg: float, rng: random.Random) -> np.ndarray:
    axis = np.array([rng.gauss(0, 1) for _ in range(3)])
    axis /= np.linalg.norm(axis) + 1e-12
    angle = math.radians(rng.uniform(-max_deg, max_deg))
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    R = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K
    T = np.eye(4)
    T[:3, :3] = R
    return T


class FrameLoader:
    def __init__(self, folder: str):
        self.folder = folder
        self.K = np.loadtxt(os.path.join(folder, "camera-intrinsics.txt"))

    def load(self, number: int):
        base = os.path.join(self.folder, f"frame-{number:06d}")
        depth = np.asarray(Image.open(base + ".depth.png")).astype(np.float32) * 0.001
        color = np.asarray(Image.open(base + ".color.jpg").convert("RGB"))
        return depth, color


def augment_frame(depth: np.ndarray, color: np.ndarray, aug: Dict, rng: random.Random):
    depth = depth.copy()
    noise = np.random.default_rng(rng.randrange(1 << 30)).normal(0.0, 1.0, depth.shape).astype(np.float32)
    depth = np.where(depth > 0, depth + noise * aug["depth_noise"] * depth * depth, 0.0).astype(np.float32)
    size = int(aug["drop_patch_size"])
    for _ in range(int(aug["drop_patches"])):
        r, c = rng.randrange(0, depth.shape[0] - size), rng.randrange(0, depth.shape[1] - size)
        depth[r:r + size, c:c + size] = 0.0
    jitter = float(aug["color_jitter"])
    gain = 1.0 + rng.uniform(-jitter, jitter)
    bias = rng.uniform(-jitter, jitter) * 64
    color = np.clip(color.astype(np.float32) * gain + bias, 0, 255).astype(np.uint8)
    return depth, color


def frame_inputs(depth: np.ndarray, color: np.ndarray, K: np.ndarray, T_points_cam: np.ndarray, cfg: Dict):
    """Depth (metres) + colour -> the encoder's inputs. Points are moved by
    T_points_cam (augmentation); the model projects them back with its inverse."""
    p = cfg["pyramid"]
    points = cmhanet_py.depth_to_points(depth, K, cfg["data"]["depth_min"], cfg["data"]["depth_max"])
    points = cmhanet_py.grid_subsample(points, p["voxel"])
    points = (points @ T_points_cam[:3, :3].T.astype(np.float32) + T_points_cam[:3, 3].astype(np.float32))
    points = np.ascontiguousarray(points, dtype=np.float32)
    pyr = cmhanet_py.build_pyramid(points, p["num_stages"], p["voxel"], p["radius_factor"], p["neighbor_limits"])
    return {
        "points": [torch.from_numpy(np.asarray(x, np.float32)) for x in pyr["points"]],
        "neighbors": [torch.from_numpy(np.asarray(x, np.int64)) for x in pyr["neighbors"]],
        "subsampling": [torch.from_numpy(np.asarray(x, np.int64)) for x in pyr["subsampling"]],
        "upsampling": [torch.from_numpy(np.asarray(x, np.int64)) for x in pyr["upsampling"]],
        "image": torch.from_numpy(np.array(color)).permute(2, 0, 1).float() / 255.0,
        "K": torch.from_numpy(K.astype(np.float32)),
        "T_cam_points": torch.from_numpy(np.linalg.inv(T_points_cam).astype(np.float32)),
    }


class PairDataset:
    def __init__(self, pairs, cfg: Dict, augment: bool, seed: int = 0):
        self.pairs = pairs
        self.cfg = cfg
        self.augment = augment
        self.loader = FrameLoader(cfg["data"]["frames"])
        self.rng = random.Random(seed)

    def __len__(self):
        return len(self.pairs)

    def sample(self, index: int):
        i, j, overlap, T_j_i = self.pairs[index]
        (di, ci), (dj, cj) = self.loader.load(i), self.loader.load(j)
        T_aug = np.eye(4)
        if self.augment:
            aug = self.cfg["augmentation"]
            di, ci = augment_frame(di, ci, aug, self.rng)
            dj, cj = augment_frame(dj, cj, aug, self.rng)
            T_aug = random_rotation(float(aug["source_rotation_deg"]), self.rng)
        source = frame_inputs(di, ci, self.loader.K, T_aug, self.cfg)
        target = frame_inputs(dj, cj, self.loader.K, np.eye(4), self.cfg)
        T = torch.from_numpy((T_j_i @ np.linalg.inv(T_aug)).astype(np.float32))
        return {"source": source, "target": target, "T": T, "i": i, "j": j, "overlap": overlap}
