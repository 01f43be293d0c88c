"""The install space (`catkin_make install`, run by scripts/test.sh into
build/ws/.install): the tools start from there, find their shared libraries and the
installed model by default, and the launch files, config and replay report are there."""
import json
import os
import subprocess

import pytest

from conftest import ROOT

INSTALL = ROOT / "build" / "ws" / ".install"
pytestmark = pytest.mark.skipif(not (INSTALL / "lib" / "cmhanet_ros").is_dir(),
                                reason="no install space (scripts/test.sh makes one)")


def test_installed_tool_uses_the_installed_model(data):
    env = dict(os.environ, LD_LIBRARY_PATH=f"{INSTALL / 'lib'}:{os.environ.get('LD_LIBRARY_PATH', '')}")
    proc = subprocess.run([str(INSTALL / "lib" / "cmhanet_ros" / "cmhanet_register"), "--frames", str(data),
                           "--source", "100", "--target", "110", "--method", "cmhanet", "--json"],
                          capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["success"] and out["front_end"] == "cmhanet"
    assert out["model"] == str((INSTALL / "share" / "cmhanet_ros" / "models" / "cmhanet.pt").resolve())


def test_install_space_holds_what_the_launch_files_need():
    share = INSTALL / "share" / "cmhanet_ros"
    for path in ("launch/cmhanet.launch", "launch/replay.launch", "config/cmhanet.yaml", "models/cmhanet.pt",
                 "nodelet_plugins.xml", "package.xml"):
        assert (share / path).is_file(), path
    lib = INSTALL / "lib" / "cmhanet_ros"
    for program in ("registration_node", "cmhanet_register", "cmhanet_bench", "replay_report.py",
                    "play_when_subscribed.py"):
        assert os.access(lib / program, os.X_OK), program


def test_installed_replay_launch_tracks_the_shipped_bag(tmp_path):
    """roslaunch from the install space alone (its setup.bash, nothing of the
    source tree on the paths): the installed node, model, config, player and
    report replay the shipped bag and track it."""
    bag = ROOT / "build" / "test_frames.bag"
    if not bag.is_file():
        pytest.skip("no shipped bag (scripts/test.sh makes one)")
    report = tmp_path / "replay.json"
    port = 11471  # a master of its own: the rostests' may still be going down
    command = (f"source '{INSTALL / 'setup.bash'}' && export ROS_MASTER_URI=http://localhost:{port} && "
               f"roslaunch -p {port} cmhanet_ros replay.launch bag:='{bag}' report:=true "
               f"report_json:='{report}' output:=log rate:=0.5")
    env = {"HOME": os.environ.get("HOME", "/root"), "PATH": "/usr/bin:/bin"}
    proc = subprocess.run(["bash", "-c", command], capture_output=True, text=True, timeout=300, env=env)
    assert report.is_file(), proc.stdout[-3000:] + proc.stderr[-3000:]
    result = json.loads(report.read_text())
    assert result["frames_in_bag"] == 80
    assert result["tracked"] >= 60, result
    assert result["rmse_m"] < 0.08  # as test_replay.py: the ground truth's own offset on these frames
