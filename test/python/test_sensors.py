"""Camera and sensor randomisation (training/sensors.py) on a shipped frame:
the geometry it produces must still be the scene's, with the ground truth exact."""
import random

import numpy as np
import pytest

from conftest import ROOT  # noqa: F401  (puts the repository on sys.path)
from training.data import FrameLoader
from training.sensors import look_around, render_view, resample_camera, sensor_noise

import cmhanet_py

VIEW = {"max_angle_deg": 40.0, "max_translation": 0.3, "min_overlap": 0.2}
CAMERA = {"fx": [450.0, 650.0], "principal_shift": 20.0, "half_resolution": 0.5}


@pytest.fixture(scope="module")
def frame(data):
    loader = FrameLoader(str(data))
    depth, color = loader.load(100)
    return depth, color, loader.K


def points(depth, K):
    return np.asarray(cmhanet_py.depth_to_points(depth, K, 0.1, 4.0), np.float64)


def depth_error(cloud, depth, K):
    """|z - depth at the pixel z projects to| for the points of cloud that land on a
    valid pixel: small where the image shows the same surfaces."""
    cloud = cloud[cloud[:, 2] > 0.1]
    u = np.floor(K[0, 0] * cloud[:, 0] / cloud[:, 2] + K[0, 2] + 0.5).astype(int)
    v = np.floor(K[1, 1] * cloud[:, 1] / cloud[:, 2] + K[1, 2] + 0.5).astype(int)
    inside = (u >= 0) & (u < depth.shape[1]) & (v >= 0) & (v < depth.shape[0])
    z = depth[v[inside], u[inside]]
    return np.abs(z - cloud[inside, 2])[z > 0]


def test_rendered_view_is_the_same_scene_under_the_returned_pose(frame):
    depth, color, K = frame
    rng = random.Random(7)
    T = look_around(depth, K, VIEW, rng)
    assert not np.allclose(T, np.eye(4))
    new_depth, new_color, seen = render_view(depth, color, K, T)
    assert 0.05 < seen < 1.0 and new_color.shape == color.shape
    moved = points(depth, K) @ T[:3, :3].T + T[:3, 3]
    error = depth_error(moved, new_depth, K)
    assert error.size > 0.05 * (depth > 0).sum() and np.median(error) < 0.005
    # The pose matters: the source as it was does not fit the new view.
    assert np.median(depth_error(points(depth, K), new_depth, K)) > 0.03


def test_another_lens_sees_the_same_surfaces(frame):
    depth, color, K = frame
    for seed in range(4):
        new_depth, new_color, new_K = resample_camera(depth, color, K, CAMERA, random.Random(seed))
        assert new_depth.shape == new_color.shape[:2] and new_depth.shape in ((480, 640), (240, 320))
        assert (new_depth > 0).mean() > 0.3
        error = depth_error(points(depth, K), new_depth, new_K)
        assert error.size > 1000 and np.median(error) < 0.005, (seed, new_K)


@pytest.mark.parametrize("kind", ["kinect", "realsense", "tof"])
def test_sensor_noise_keeps_holes_and_stays_small(frame, kind):
    depth = frame[0]
    noisy = sensor_noise(depth, 585.0, kind, 1.0, random.Random(3))
    assert not np.any(noisy[depth == 0])
    both = (noisy > 0) & (depth > 0)
    error = np.abs(noisy - depth)[both]
    assert both.mean() > 0.5 * (depth > 0).mean()
    assert 0 < np.median(error) < 0.02


def test_a_textureless_view_keeps_the_colours_and_loses_the_detail(frame):
    from training.data import without_texture
    _, color, _ = frame
    plain = without_texture(color, {"textureless_blur": 12.0}, random.Random(0))
    assert plain.shape == color.shape and plain.dtype == np.uint8
    # The large surfaces keep their colour on average (contrast lowered about it) ...
    assert np.abs(plain.reshape(-1, 3).mean(0) - color.reshape(-1, 3).mean(0)).max() < 5.0

    # ... while the fine texture a descriptor could match goes.
    def detail(image):
        return np.abs(np.diff(image.astype(np.float32), axis=1)).mean()

    assert detail(plain) < detail(color) / 4
