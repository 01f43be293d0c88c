"""Training pairs from the training scenes (7-Scenes redkitchen 0-699, TUM
fr1/rpy; never a validation frame), with camera / sensor randomisation and
synthetic second views (sensors.py), and the network inputs built by the C++
core (cmhanet_py)."""
import math
import os
import random
from typing import Dict, List, Tuple

import numpy as np
import torch
from PIL import Image, ImageFilter

import cmhanet_py

from .planar_scene import planes_only
from .sensors import look_around, render_view, resample_camera, sensor_noise


def read_pairs(path: str, min_overlap: float, max_frame: int) -> List[Tuple[int, int, float, np.ndarray]]:
    pairs = []
    for i, j, overlap, T in cmhanet_py.read_pairs(path):
        if max(i, j) > max_frame:
            raise ValueError(f"{path}: pair {i} {j} uses a frame above {max_frame} (validation frames)")
        if overlap >= min_overlap:
            pairs.append((i, j, overlap, T))
    return pairs


def training_pairs(cfg: Dict, root: str = "."):
    """Every training scene's pairs as (loader, i, j, overlap, T_j_i)."""
    d = cfg["data"]
    out = []
    for src in d["sources"]:
        loader = FrameLoader(os.path.join(root, src["frames"]))
        pairs = read_pairs(os.path.join(root, src["pairs"]), d["min_overlap"], int(src["max_frame"]))
        out += [(loader,) + p for p in pairs]
    return out


def split_held_in(pairs, every: int):
    """Every `every`-th pair is held in for periodic validation during training."""
    train = [p for k, p in enumerate(pairs) if k % every != 0]
    held = [p for k, p in enumerate(pairs) if k % every == 0]
    return train, held


def random_rotation(max_deg: float, rng: random.Random, exact: bool = False) -> np.ndarray:
    """A rotation about a random axis by up to max_deg (exactly max_deg when exact)."""
    axis = np.array([rng.gauss(0, 1) for _ in range(3)])
    axis /= np.linalg.norm(axis) + 1e-12
    angle = math.radians(max_deg if exact else rng.uniform(-max_deg, max_deg))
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


def augment_frame(depth: np.ndarray, color: np.ndarray, K: np.ndarray, aug: Dict, rng: random.Random):
    """Another camera (intrinsics, resolution), another sensor's depth noise, missing
    patches and colour jitter. Returns depth, colour and the new K."""
    if rng.random() < float(aug["camera"]["probability"]):
        depth, color, K = resample_camera(depth, color, K, aug["camera"], rng)
    kind = rng.choice(list(aug["sensors"]))
    depth = sensor_noise(depth, K[0, 0], kind, rng.uniform(0.5, 1.5), rng)
    size = int(aug["drop_patch_size"]) * depth.shape[1] // 640
    for _ in range(int(aug["drop_patches"])):
        r, c = rng.randrange(0, depth.shape[0] - size), rng.randrange(0, depth.shape[1] - size)
        depth[r:r + size, c:c + size] = 0.0
    jitter = float(aug["color_jitter"])
    gain = 1.0 + rng.uniform(-jitter, jitter)
    bias = rng.uniform(-jitter, jitter) * 64
    color = np.clip(color.astype(np.float32) * gain + bias, 0, 255).astype(np.uint8)
    return depth, color, K


def without_texture(color: np.ndarray, aug: Dict, rng: random.Random) -> np.ndarray:
    """The colour image blurred to its low frequencies and its contrast lowered: the
    look of a room with structure but little texture, where the image can only say
    which large surface is which and the geometry must do the rest."""
    sigma = float(aug["textureless_blur"]) * color.shape[1] / 640
    blurred = np.asarray(Image.fromarray(color).filter(ImageFilter.GaussianBlur(sigma)), np.float32)
    contrast = rng.uniform(0.3, 1.0)
    mean = blurred.mean(axis=(0, 1), keepdims=True)
    return np.clip(mean + (blurred - mean) * contrast, 0, 255).astype(np.uint8)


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
    """pairs: (loader, i, j, overlap, T_j_i) as training_pairs returns them."""

    def __init__(self, pairs, cfg: Dict, augment: bool, seed: int = 0, probe_rotation_deg: float = 0.0):
        """probe_rotation_deg (without augment): each pair's source turned by exactly this
        angle about an axis fixed by the pair's index, a large motion the recorded pairs
        rarely hold, to see whether the network has learnt to expect small ones."""
        self.pairs = pairs
        self.cfg = cfg
        self.augment = augment
        self.rng = random.Random(seed)
        self.probe_rotation_deg = float(probe_rotation_deg)

    def __len__(self):
        return len(self.pairs)

    def synthetic_target(self, depth, color, K):
        """A second view rendered from the source frame itself (exact T), retried until
        it sees enough of the source to share superpoints."""
        view = self.cfg["augmentation"]["synthetic_view"]
        for _ in range(5):
            T = look_around(depth, K, view, self.rng)
            d, c, seen = render_view(depth, color, K, T)
            if seen >= float(view["min_overlap"]):
                return d, c, T, seen
        return depth.copy(), color.copy(), np.eye(4), 1.0

    def planes_of(self, depth, K):
        """The frame's 3 or 4 largest planes only (training/planar_scene.py): the
        cabinet set's kind of scene, a few flat faces that pin a pose down only where
        they meet."""
        count = self.rng.choice((3, 4))
        return planes_only(depth, K, np.random.default_rng(self.rng.randrange(2**32)), count)[0]

    def sample(self, index: int):
        loader, i, j, overlap, T_j_i = self.pairs[index]
        di, ci = loader.load(i)
        Ki = Kj = loader.K
        T_aug = np.eye(4)
        if self.augment:
            aug = self.cfg["augmentation"]
            share = float(aug.get("planar", 0.0))
            planar = share > 0 and self.rng.random() < share  # the scene, so both views (no draw at 0: old runs replay)
            if planar:
                di = self.planes_of(di, loader.K)
            if self.rng.random() < float(aug["synthetic_view"]["probability"]):
                dj, cj, T_j_i, overlap = self.synthetic_target(di, ci, loader.K)
            else:
                dj, cj = loader.load(j)
                if planar:
                    dj = self.planes_of(dj, loader.K)
            di, ci, Ki = augment_frame(di, ci, loader.K, aug, self.rng)
            dj, cj, Kj = augment_frame(dj, cj, loader.K, aug, self.rng)
            if planar or self.rng.random() < float(aug.get("textureless", 0.0)):
                ci, cj = without_texture(ci, aug, self.rng), without_texture(cj, aug, self.rng)
            T_aug = random_rotation(float(aug["source_rotation_deg"]), self.rng)
        else:
            dj, cj = loader.load(j)
            if self.probe_rotation_deg > 0:
                T_aug = random_rotation(self.probe_rotation_deg, random.Random(index), exact=True)
        source = frame_inputs(di, ci, Ki, T_aug, self.cfg)
        target = frame_inputs(dj, cj, Kj, np.eye(4), self.cfg)
        T = torch.from_numpy((T_j_i @ np.linalg.inv(T_aug)).astype(np.float32))
        return {"source": source, "target": target, "T": T, "i": i, "j": j, "overlap": overlap}
