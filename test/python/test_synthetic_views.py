"""bench/make_synthetic_views.py: a set of re-rendered second views must be posed
the way the benchmark reads it (pose files, pairs file and overlap agree with the
C++ tools), and it must refuse validation frames."""
import subprocess
import sys

import numpy as np

import cmhanet_py
from conftest import ROOT

SCRIPT = str(ROOT / "bench" / "make_synthetic_views.py")


def read_pairs(path):
    return {(i, j): (overlap, T) for i, j, overlap, T in cmhanet_py.read_pairs(str(path))}


def test_synthetic_views_are_posed_as_the_benchmark_reads_them(tool, data, tmp_path):
    out = tmp_path / "views"
    subprocess.run([sys.executable, SCRIPT, "--frames", str(data), "--sources", "100", "--quota", "1,1,0",
                    "--seed", "3", "--out", str(out)], check=True, capture_output=True, text=True, timeout=300)
    made = read_pairs(out / "pairs.txt")
    assert sorted(made) == [(0, 1), (0, 2)]
    assert sorted(overlap >= 0.6 for overlap, _ in made.values()) == [False, True]
    assert all(0.3 <= overlap for overlap, _ in made.values())
    # cmhanet_make_pairs derives T_j_i from the pose files and the overlap by the
    # runtime's own definition: both must be what the generator wrote.
    subprocess.run([tool("cmhanet_make_pairs"), "--frames", str(out), "--gaps", "1,2", "--stride", "100",
                    "--out", str(tmp_path / "check.txt")], check=True, capture_output=True, timeout=120)
    check = read_pairs(tmp_path / "check.txt")
    for key, (overlap, T) in made.items():
        assert np.allclose(check[key][1], T, atol=1e-6)
        assert abs(check[key][0] - overlap) < 0.01
        assert not np.allclose(T, np.eye(4), atol=0.05)


def test_synthetic_views_refuse_validation_frames(data, tmp_path):
    proc = subprocess.run([sys.executable, SCRIPT, "--frames", str(data), "--sources", "100,800",
                           "--out", str(tmp_path / "views")], capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "validation" in proc.stderr
    assert not (tmp_path / "views").exists()
