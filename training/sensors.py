"""Camera and sensor randomisation for training, so the network cannot learn one
camera: new intrinsics and resolution (the frame is resampled as another lens
would have seen it), depth noise of three sensor families, and synthetic
second views re-rendered from a frame's own depth (exact ground truth at any
overlap). Everything works on depth in metres (0 = invalid) and RGB uint8."""
import math
import random
from typing import Dict, Tuple

import numpy as np
from PIL import Image


def resample_camera(depth: np.ndarray, color: np.ndarray, K: np.ndarray, cam: Dict,
                    rng: random.Random) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The same scene through another pinhole: focal length drawn from cam["fx"]
    (at 640 px width), principal point moved by up to cam["principal_shift"] px,
    output 640x480 or (with probability cam["half_resolution"]) 320x240. Depth is
    resampled nearest-neighbour (interpolating it would invent surfaces), colour
    bilinearly; pixels the old image did not see are invalid / black."""
    fx_new = rng.uniform(*cam["fx"])
    s = fx_new / K[0, 0]
    shift = float(cam["principal_shift"])
    cx_new = 319.5 + rng.uniform(-shift, shift)
    cy_new = 239.5 + rng.uniform(-shift, shift)
    # PIL's affine maps output pixel (x, y) to input (a x + b y + c, d x + e y + f).
    affine = (1.0 / s, 0.0, K[0, 2] - cx_new / s, 0.0, 1.0 / s, K[1, 2] - cy_new / s)
    size = (640, 480)
    new_depth = np.asarray(Image.fromarray(depth.astype(np.float32), mode="F").transform(
        size, Image.AFFINE, affine, resample=Image.NEAREST, fillcolor=0.0))
    new_color = np.asarray(Image.fromarray(color).transform(size, Image.AFFINE, affine, resample=Image.BILINEAR))
    K_new = np.array([[fx_new, 0.0, cx_new], [0.0, fx_new * K[1, 1] / K[0, 0], cy_new], [0.0, 0.0, 1.0]])
    if rng.random() < float(cam["half_resolution"]):
        new_depth = new_depth[::2, ::2]  # what a 320x240 depth mode delivers: every other ray
        new_color = np.asarray(Image.fromarray(new_color).resize((320, 240), Image.BILINEAR))
        K_new = K_new.copy()
        K_new[:2, :] *= 0.5
        K_new[0, 2] -= 0.25  # pixel centres of the halved grid
        K_new[1, 2] -= 0.25
    return np.ascontiguousarray(new_depth, np.float32), np.ascontiguousarray(new_color), K_new


def depth_edges(depth: np.ndarray, jump: float) -> np.ndarray:
    """Pixels next to a depth discontinuity larger than jump * z (or next to a hole)."""
    d = np.pad(depth, 1, mode="edge")
    centre = d[1:-1, 1:-1]
    edge = np.zeros(depth.shape, bool)
    for dy, dx in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        other = d[1 + dy:d.shape[0] - 1 + dy, 1 + dx:d.shape[1] - 1 + dx]
        edge |= (np.abs(other - centre) > jump * centre) | ((other == 0) != (centre == 0))
    return edge & (depth > 0)


def sensor_noise(depth: np.ndarray, fx: float, kind: str, scale: float, rng: random.Random) -> np.ndarray:
    """Depth as a sensor of the given family would return it.
    kinect: structured light, axial sigma 1.2 mm + 1.9 mm (z - 0.4)^2 (Nguyen et al. 2012), disparity
            quantised in 1/8 px steps over a 7.5 cm baseline;
    realsense: active stereo, sigma growing with z^2, holes along depth edges and speckle
               dropout, 1 mm units;
    tof: time of flight, nearly constant sigma and flying pixels (foreground / background
         mixtures) along edges."""
    gen = np.random.default_rng(rng.randrange(1 << 30))
    valid = depth > 0
    z = depth.astype(np.float64)
    n = gen.standard_normal(depth.shape)
    if kind == "kinect":
        z = z + n * scale * (0.0012 + 0.0019 * (z - 0.4) ** 2)
        step = fx * 0.075 * 8.0  # disparity in 1/8 px
        z = np.where(z > 0, step / np.maximum(np.round(step / np.maximum(z, 1e-3)), 1.0), 0.0)
    elif kind == "realsense":
        z = z + n * scale * 0.004 * z * z
        holes = depth_edges(depth, 0.03)
        holes |= np.roll(holes, rng.choice((-2, -1, 1, 2)), axis=1)  # the shadow side of the stereo pair
        holes |= gen.random(depth.shape) < 0.02 * scale
        z = np.where(holes, 0.0, np.round(z * 1000.0) / 1000.0)
    elif kind == "tof":
        z = z + n * scale * (0.003 + 0.002 * z)
        edges = depth_edges(depth, 0.05)
        mix = gen.random(depth.shape)
        behind = np.maximum(depth, np.roll(depth, 1, axis=1))
        z = np.where(edges, mix * z + (1 - mix) * behind, z)
    elif kind != "none":
        raise ValueError(f"unknown sensor kind {kind!r}")
    return np.where(valid & (z > 0), z, 0.0).astype(np.float32)


def look_around(depth: np.ndarray, K: np.ndarray, view: Dict, rng: random.Random) -> np.ndarray:
    """A camera pose for a synthetic second view: the camera orbits the scene point at
    the median depth by up to view["max_angle_deg"], plus a translation of up to
    view["max_translation"] m. Returns T_new_old (old camera points -> new camera)."""
    z = float(np.median(depth[depth > 0])) if np.any(depth > 0) else 1.5
    pivot = np.array([0.0, 0.0, z])
    axis = np.array([rng.gauss(0, 1), rng.gauss(0, 1), 0.3 * rng.gauss(0, 1)])
    axis /= np.linalg.norm(axis) + 1e-12
    angle = math.radians(rng.uniform(5.0, float(view["max_angle_deg"])))
    A = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    R = np.eye(3) + math.sin(angle) * A + (1 - math.cos(angle)) * A @ A
    t = np.array([rng.uniform(-1, 1) for _ in range(3)]) * float(view["max_translation"])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = pivot - R @ pivot + t
    return T


def render_view(depth: np.ndarray, color: np.ndarray, K: np.ndarray,
                T_new_old: np.ndarray, max_splat: int = 8) -> Tuple[np.ndarray, np.ndarray, float]:
    """Re-renders a frame from another pose: every valid pixel becomes a square
    surface element, z-buffered (the nearest surface wins), so occlusions and
    disocclusions are those of a real second camera. Colour comes along with its
    pixel. An element is as wide as its pixel's footprint in the new view (z_old /
    z_new pixels, rounded up after adding half a pixel; at least 2), as a surface
    mesh would be drawn: with fixed 2x2 splats a camera that moved closer would see
    the surface as a grid of dots with holes, which no real sensor returns. Returns
    depth, colour and the share of the old frame's pixels seen."""
    h, w = depth.shape
    v, u = np.nonzero(depth > 0)
    z = depth[v, u].astype(np.float64)
    pts = np.stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z], axis=1)
    cam = pts @ T_new_old[:3, :3].T + T_new_old[:3, 3]
    rgb = color[v, u] if color.shape[:2] == depth.shape else color[(v * color.shape[0]) // h,
                                                                  (u * color.shape[1]) // w]
    front = cam[:, 2] > 0.1
    cam, rgb, z = cam[front], rgb[front], z[front]
    pu = K[0, 0] * cam[:, 0] / cam[:, 2] + K[0, 2]
    pv = K[1, 1] * cam[:, 1] / cam[:, 2] + K[1, 2]
    size = np.clip(np.ceil(z / cam[:, 2] + 0.5), 2, max_splat).astype(np.int64)
    u0 = np.floor(pu - (size - 2) / 2).astype(np.int64)
    v0 = np.floor(pv - (size - 2) / 2).astype(np.int64)
    pixel, depth_of, source = [], [], []
    for s in np.unique(size):
        group = np.nonzero(size == s)[0]
        for du in range(s):
            for dv in range(s):
                uu, vv = u0[group] + du, v0[group] + dv
                ok = (uu >= 0) & (uu < w) & (vv >= 0) & (vv < h)
                pixel.append(vv[ok] * w + uu[ok])
                depth_of.append(cam[group[ok], 2])
                source.append(group[ok])
    pixel, depth_of, source = np.concatenate(pixel), np.concatenate(depth_of), np.concatenate(source)
    order = np.lexsort((depth_of, pixel))
    pixel, depth_of, source = pixel[order], depth_of[order], source[order]
    first = np.ones(len(pixel), bool)
    first[1:] = pixel[1:] != pixel[:-1]
    out_depth = np.zeros(h * w, np.float32)
    out_color = np.zeros((h * w, 3), np.uint8)
    out_depth[pixel[first]] = depth_of[first]
    out_color[pixel[first]] = rgb[source[first]]
    seen = len(np.unique(source[first])) / max(len(v), 1)
    return out_depth.reshape(h, w), out_color.reshape(h, w, 3), seen
