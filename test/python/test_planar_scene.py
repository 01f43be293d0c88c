"""training/planar_scene.py and bench/research/make_planar_set.py: a frame reduced to its
largest planes must keep exactly the pixels on them (a plane stays whole, clutter
goes), and the benchmark set must keep the recording's ground truth and refuse
validation frames."""
import subprocess
import sys

import numpy as np
from PIL import Image

from conftest import ROOT
from training.data import FrameLoader
from training.planar_scene import back_project, planes_only

SCRIPT = str(ROOT / "bench" / "research" / "make_planar_set.py")


def test_a_flat_wall_is_kept_whole():
    K = np.array([[525.0, 0, 319.5], [0, 525.0, 239.5], [0, 0, 1]])
    depth = np.full((480, 640), 2.0, np.float32)
    kept, share = planes_only(depth, K, np.random.default_rng(0), 3)
    assert share > 0.999 and np.count_nonzero(kept) == np.count_nonzero(depth)


def test_a_kitchen_frame_keeps_its_planes_and_loses_its_clutter(data):
    loader = FrameLoader(str(data))
    depth, _ = loader.load(100)
    one, share_one = planes_only(depth, loader.K, np.random.default_rng(1), 1)
    three, share_three = planes_only(depth, loader.K, np.random.default_rng(1), 3)
    assert 0.2 < share_one < share_three < 0.95  # the kitchen is more than three planes
    assert np.all((three == 0) | (three == depth))  # kept pixels keep their depth
    # What is left is planes only: reduced again, it keeps nearly all of itself.
    again, share_again = planes_only(three, loader.K, np.random.default_rng(2), 3)
    assert share_again > 0.95
    # The one-plane frame is flat: its points fit one plane to within a few cm.
    points, _ = back_project(one, loader.K)
    centred = points - points.mean(axis=0)
    assert np.linalg.svd(centred, compute_uv=False)[2] / np.sqrt(len(points)) < 0.02


def test_the_planar_set_keeps_the_recorded_ground_truth(tool, data, tmp_path):
    pairs = tmp_path / "pairs.txt"
    subprocess.run([tool("cmhanet_make_pairs"), "--frames", str(data), "--gaps", "5,10", "--stride", "10",
                    "--out", str(pairs)], check=True, capture_output=True, timeout=120)
    rows = {(int(r[0]), int(r[1])): r for r in (line.split() for line in open(pairs) if not line.startswith("#"))}
    out = tmp_path / "planar"
    subprocess.run([sys.executable, SCRIPT, "--frames", str(data), "--pairs", str(pairs), "--out", str(out)],
                   check=True, capture_output=True, text=True, timeout=300)
    made = [line.split() for line in open(out / "pairs.txt") if not line.startswith("#")]
    assert made
    # The runtime's own overlap of the cropped frames, from their pose files (the set
    # holds every fifth frame, so its gaps of 1 and 2 are the pairs' 5 and 10).
    subprocess.run([tool("cmhanet_make_pairs"), "--frames", str(out), "--gaps", "1,2", "--stride", "1",
                    "--out", str(tmp_path / "check.txt")], check=True, capture_output=True, timeout=120)
    check = {(int(r[0]), int(r[1])): float(r[2])
             for r in (line.split() for line in open(tmp_path / "check.txt") if not line.startswith("#"))}
    for r in made:
        original = rows[(int(r[0]), int(r[1]))]
        assert r[3:19] == original[3:19]
        assert abs(check[(int(r[0]), int(r[1]))] - float(r[2])) < 0.01
        cropped = np.asarray(Image.open(out / f"frame-{int(r[0]):06d}.depth.png"))
        whole = np.asarray(Image.open(data / f"frame-{int(r[0]):06d}.depth.png"))
        assert 0 < np.count_nonzero(cropped) < np.count_nonzero(whole)


def test_the_planar_set_refuses_validation_frames(data, tmp_path):
    pairs = tmp_path / "pairs.txt"
    pairs.write_text("100 800 0.5 " + " ".join(str(x) for x in np.eye(4).reshape(-1)) + "\n")
    proc = subprocess.run([sys.executable, SCRIPT, "--frames", str(data), "--pairs", str(pairs),
                           "--out", str(tmp_path / "planar")], capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "validation" in proc.stderr
    assert not (tmp_path / "planar").exists()
