"""The command-line tools on the shipped frames: output formats other tools
rely on, exit codes, and agreement between the C++ and Python band summaries."""
import json
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "bench"))
from bench_table import summarise  # noqa: E402

RECORD_KEYS = {"i", "j", "overlap", "rre_deg", "rte_m", "time_s", "success", "front_end", "fitness", "rmse"}
OUR_RECORD_KEYS = RECORD_KEYS | {"true_inlier_ratio", "correspondences", "inliers", "inlier_ratio",
                                  "rival_fitness_ratio", "rejection"}


def run(args, expect=0):
    proc = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert proc.returncode == expect, proc.stderr + proc.stdout
    return proc


def test_register_json_is_a_rigid_transform_close_to_truth(tool, data):
    out = json.loads(run([tool("cmhanet_register"), "--frames", str(data), "--source", "110",
                          "--target", "130", "--json"]).stdout)
    T = np.array(out["T_target_source"])
    assert T.shape == (4, 4)
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6)
    assert out["success"] is True
    assert out["ground_truth"]["rre_deg"] < 5.0
    assert out["ground_truth"]["rte_m"] < 0.1
    assert {"points", "normals", "fpfh", "match", "ransac", "icp", "uniqueness"} <= set(out["timings_s"])
    assert out["rival_fitness_ratio"] == 0.0  # the uniqueness check ran and found no rival
    off = json.loads(run([tool("cmhanet_register"), "--frames", str(data), "--source", "110",
                          "--target", "130", "--json", "--uniqueness-check", "false"]).stdout)
    assert off["success"] is True and off["rival_fitness_ratio"] is None
    assert "uniqueness" not in off["timings_s"]
    np.testing.assert_allclose(np.array(off["T_target_source"]), T, atol=1e-12)


def test_register_bad_folder_names_the_field(tool, tmp_path):
    proc = run([tool("cmhanet_register"), "--frames", str(tmp_path), "--source", "1", "--target", "2"], expect=2)
    assert "frames" in proc.stderr


def test_register_unknown_frame_is_an_error(tool, data):
    proc = run([tool("cmhanet_register"), "--frames", str(data), "--source", "5", "--target", "120"], expect=2)
    assert "no frame number 5" in proc.stderr


def test_bench_json_records_and_bands(tool, data, tmp_path):
    out = tmp_path / "bench.json"
    proc = run([tool("cmhanet_bench"), "--frames", str(data), "--pairs", str(data / "pairs.txt"),
                "--limit", "6", "--json", str(out)])
    assert "method: classical/ransac+icp" in proc.stdout
    result = json.loads(out.read_text())
    assert result["method"] == "classical/ransac+icp"
    assert len(result["pairs"]) == 6
    for record in result["pairs"]:
        assert OUR_RECORD_KEYS <= set(record)
        assert record["success"] == (record["rre_deg"] < 15 and record["rte_m"] < 0.3)
    # The Python summary (used for the peers) agrees with the C++ one.
    python_bands = summarise(result["pairs"])
    for band, values in result["bands"].items():
        for key, value in values.items():
            assert python_bands[band][key] == pytest.approx(value), (band, key)


def test_bench_fragment_mode_reads_gt_log(tool, data):
    proc = run([tool("cmhanet_bench"), "--frames", str(data / "3dlomatch"), "--pairs",
                str(data / "3dlomatch" / "gt.log"), "--verbose"])
    # gt.log "21 34": fragment 34 is the source, 21 the target.
    assert "frame 34 -> 21" in proc.stdout
    assert "<0.3" in proc.stdout


def test_bench_rejects_malformed_pairs(tool, data, tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("100 101 0.9 1 0 0\n")
    proc = run([tool("cmhanet_bench"), "--frames", str(data), "--pairs", str(bad)], expect=2)
    assert "pairs" in proc.stderr


def test_open3d_peer_writes_the_same_format(data, tmp_path):
    out = tmp_path / "open3d.json"
    run(["/usr/bin/python3", str(ROOT / "bench" / "peers.py"), "--frames", str(data), "--pairs",
         str(data / "pairs.txt"), "--limit", "2", "--json", str(out)])
    result = json.loads(out.read_text())
    assert result["method"].startswith("open3d")
    assert len(result["pairs"]) == 2
    assert all(RECORD_KEYS <= set(r) for r in result["pairs"])
    assert all(r["success"] for r in result["pairs"])  # gap-1 pairs: trivially registrable


@pytest.mark.parametrize("option, value, words", [
    ("--source", "abc", "--source expects a whole number"),
    ("--source", "99999999999999", "--source must be in [0, 1073741824]"),
    ("--source", "-3", "--source must be in"),
    ("--threads", "-5", "--threads must be in [1, 256]"),
    ("--threads", "1.5", "--threads expects a whole number"),
    ("--voxel", "nan", "--voxel expects a number"),
    ("--voxel", "0", "--voxel must be in"),
    ("--depth-max", "0.05", "need depth_min < depth_max"),
    ("--lgr-consensus-matches", "2", "--lgr-consensus-matches must be in [3, 100000]"),
    ("--uniqueness-probe-deg", "120", "--uniqueness-probe-deg must be in [0, 90]"),
    ("--uniqueness-fitness-ratio", "-1", "--uniqueness-fitness-ratio must be in"),
])
def test_register_refuses_bad_numbers_naming_the_option(tool, data, option, value, words):
    args = {"--source": "110", "--target": "130", option: value}
    proc = run([tool("cmhanet_register"), "--frames", str(data)] + [w for kv in args.items() for w in kv], expect=2)
    assert words in proc.stderr


@pytest.mark.parametrize("name", ["cmhanet_register", "cmhanet_bench", "cmhanet_track", "cmhanet_tracker_quality",
                                  "cmhanet_make_pairs"])
def test_every_option_the_usage_names_is_accepted(tool, name, tmp_path):
    """The usage text and the parser are two lists: an option shown in --help but
    missing from the parser fails as 'unknown option'. Each named option gets a bad
    value and a folder that does not exist, so the tool stops at once, but never at
    the option's name."""
    usage = run([tool(name), "--help"]).stdout
    options = sorted(set(re.findall(r"--[a-z][a-z0-9-]+", usage)) - {"--help"})
    assert len(options) >= 3, usage
    for option in options:
        proc = subprocess.run([tool(name), "--frames", str(tmp_path / "missing"), option, "nan"],
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode != 0, option
        assert "unknown option" not in proc.stderr, (option, proc.stderr[:300])


@pytest.mark.parametrize("suffix, words", [("color.jpg", "JPEG is truncated"), ("depth.png", "PNG is truncated")])
def test_register_refuses_a_truncated_image(tool, data, tmp_path, suffix, words):
    """libjpeg / libpng only warn about a file cut short and fill in the rest."""
    for name in ["camera-intrinsics.txt"] + [f"frame-{n:06d}.{k}" for n in (110, 130)
                                               for k in ("color.jpg", "depth.png", "pose.txt")]:
        shutil.copy(data / name, tmp_path / name)
    cut = tmp_path / f"frame-000130.{suffix}"
    cut.write_bytes(cut.read_bytes()[: cut.stat().st_size // 2])
    proc = run([tool("cmhanet_register"), "--frames", str(tmp_path), "--source", "110", "--target", "130"], expect=2)
    assert words in proc.stderr and str(cut) in proc.stderr


def test_bench_dense_tracks_small_motions_from_identity(tool, data, tmp_path):
    """--dense: the frame-rate depth-image tracker on the first pairs (1-frame gaps at
    30 Hz) registers them, claims them, and says which front end answered."""
    out = tmp_path / "dense.json"
    proc = subprocess.run([tool("cmhanet_bench"), "--frames", str(data), "--pairs", str(data / "pairs.txt"),
                           "--limit", "3", "--dense", "--json", str(out)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "dense depth-image tracker" in proc.stdout
    pairs = json.load(open(out))["pairs"]
    assert len(pairs) == 3 and all(p["front_end"] == "dense" for p in pairs)
    assert all(p["success"] and p["claimed_success"] for p in pairs)
    assert all(p["rre_deg"] < 1.0 and p["rte_m"] < 0.02 for p in pairs)


def loaded_libraries(args):
    """The shared objects the dynamic loader opened while running `args`."""
    proc = subprocess.run(args, capture_output=True, text=True, timeout=600, env=dict(os.environ, LD_DEBUG="files"))
    assert proc.returncode == 0, proc.stderr[-2000:]
    return {line.split("file=")[1].split()[0] for line in proc.stderr.splitlines() if "file=" in line}


def test_libtorch_is_loaded_only_with_a_model(tool, data):
    """The classical front end never loads the CMHANet runtime nor libtorch; the network opens both."""
    pair = ["--frames", str(data), "--source", "110", "--target", "100"]
    classical = loaded_libraries([tool("cmhanet_register"), *pair, "--method", "classical"])
    assert not any("libtorch" in name or "libcmhanet_model" in name for name in classical), sorted(classical)
    network = loaded_libraries([tool("cmhanet_register"), *pair, "--method", "cmhanet"])
    assert any("libcmhanet_model" in name for name in network)
    assert any("libtorch" in name for name in network)


def test_tracker_quality_rows_hold_the_test_inputs_and_the_true_error(tool, data, tmp_path):
    """cmhanet_tracker_quality (what bench/research/fit_tracker.py fits the tracker's quality test
    on): one row per start, the constant-velocity start only where the frame one gap
    back exists, and one-frame steps tracked to within a centimetre and a degree, which the default test keeps."""
    out = tmp_path / "quality.csv"
    run([tool("cmhanet_tracker_quality"), "--frames", str(data), "--first", "100", "--anchor-every", "20",
         "--gaps", "1,30", "--csv", str(out)])
    import csv
    rows = list(csv.DictReader(out.open()))
    assert {"inlier_fraction", "rmse", "conditioning", "error_m", "error_deg", "step_m", "step_deg"} <= set(rows[0])
    starts = {(int(r["target"]), int(r["gap"])): set() for r in rows}
    for r in rows:
        starts[(int(r["target"]), int(r["gap"]))].add(r["start"])
    assert starts[(100, 1)] == {"still"} and starts[(140, 30)] == {"still", "velocity"}
    one_frame = [r for r in rows if r["gap"] == "1"]
    assert len(one_frame) >= 4
    for r in one_frame:
        assert float(r["error_m"]) < 0.01 and float(r["error_deg"]) < 1.0 and float(r["inlier_fraction"]) > 0.35


def test_cross_check_runs_both_front_ends_and_keeps_one(tool, data):
    """With --cross-check the classical front end registers the pair beside the
    network even when the network passes; the answer says both passed and which was kept."""
    pair = [tool("cmhanet_register"), "--frames", str(data), "--source", "100", "--target", "120",
            "--method", "cmhanet", "--json"]
    plain = json.loads(run(pair).stdout)
    assert plain["success"] and plain["front_end"] == "cmhanet"
    assert not any(stage.startswith("fallback ") for stage in plain["timings_s"])
    checked = json.loads(run(pair + ["--cross-check", "true"]).stdout)
    assert checked["success"], checked["message"]
    assert "both front ends passed" in checked["message"]
    assert checked["front_end"] in ("cmhanet", "classical (cross-check)")
    assert any(stage.startswith("fallback ") for stage in checked["timings_s"])
    kept = "classical" if checked["front_end"] != "cmhanet" else "network"
    assert f"kept the {kept} result" in checked["message"]
