"""The launch files resolve with roslaunch's own loader and wire the nodelet to
each driver's topics. The camera drivers (realsense2_camera, openni2_launch) are
not installed here, so the wrappers are loaded with driver:=false: what is
checked is our side of the wiring, not the drivers'."""
import pytest
from pathlib import Path
import roslaunch.config
import roslaunch.xmlloader

from conftest import ROOT

LAUNCH = ROOT / "launch"


def load(name, *args):
    config = roslaunch.config.ROSLaunchConfig()
    loader = roslaunch.xmlloader.XmlLoader()
    loader.ignore_unset_args = False  # what `roslaunch` sets; the loader reads it on a missing arg
    loader.load(str(LAUNCH / name), config, argv=["roslaunch", *args], verbose=False)
    return config


def node(config, name):
    found = [n for n in config.nodes if n.name == name]
    assert len(found) == 1, [n.name for n in config.nodes]
    return found[0]


@pytest.mark.parametrize("launch, rgb, depth, info", [
    ("openni2.launch", "/camera/rgb/image_raw", "/camera/depth_registered/image_raw", "/camera/rgb/camera_info"),
    ("realsense.launch", "/camera/color/image_raw", "/camera/aligned_depth_to_color/image_raw",
     "/camera/color/camera_info"),
])
def test_driver_wrappers_remap_to_the_driver_topics(launch, rgb, depth, info):
    config = load(launch, "driver:=false", "model:=/tmp/m.pt")
    cmhanet = node(config, "cmhanet")
    assert cmhanet.package == "nodelet" and "cmhanet_ros/RegistrationNodelet" in cmhanet.args
    remaps = dict(cmhanet.remap_args)
    assert remaps["rgb/image"] == rgb
    assert remaps["depth/image"] == depth
    assert remaps["rgb/camera_info"] == info
    assert config.params["/cmhanet/model"].value == "/tmp/m.pt"
    # Without the driver the nodelet needs a manager of its own.
    assert "manager" in node(config, "cmhanet_manager").args


def test_openni2_without_depth_registration_reads_the_depth_camera():
    remaps = dict(node(load("openni2.launch", "driver:=false", "depth_registration:=false"), "cmhanet").remap_args)
    assert remaps["depth/image"] == "/camera/depth/image_raw"
    assert remaps["depth/camera_info"] == "/camera/depth/camera_info"
    assert remaps["rgb/camera_info"] == "/camera/rgb/camera_info"


def test_main_launch_loads_the_shipped_parameters_and_rviz_config():
    config = load("cmhanet.launch", "rviz:=true", "camera:=cam")
    # The network by default: the shipped model, found from the package.
    model = Path(config.params["/cmhanet/model"].value)
    assert model.name == "cmhanet.pt" and model.exists()
    # roslaunch drops an empty `model:=` from the command line, so the classical front end is model:=none.
    assert load("cmhanet.launch", "model:=none").params["/cmhanet/model"].value == "none"
    assert "/cmhanet/classical_fallback" in config.params
    assert dict(node(config, "cmhanet").remap_args)["rgb/image"] == "/cam/rgb/image_raw"
    rviz = node(config, "cmhanet_rviz")
    rviz_file = rviz.args.split()[-1]
    assert rviz_file.endswith("rviz/cmhanet.rviz") and (ROOT / "rviz" / "cmhanet.rviz").exists()


def test_replay_launch_needs_a_bag_and_then_resolves():
    with pytest.raises(roslaunch.core.RLException, match="bag"):
        load("replay.launch")
    config = load("replay.launch", "bag:=/tmp/x.bag", "report:=true")
    player = node(config, "player")
    assert "/tmp/x.bag" in player.args
    # playback waits for the node to subscribe, not for a guessed delay
    assert player.type == "play_when_subscribed.py" and "--topics /camera/rgb/image_raw" in " ".join(player.args.split())
    assert node(config, "replay_report").required
    assert config.params["/use_sim_time"].value is True


def test_replay_launch_takes_transports_and_topics_from_the_command_line():
    config = load("replay.launch", "bag:=/tmp/c.bag", "report:=true", "rgb_transport:=compressed",
                  "depth_transport:=compressedDepth", "depth_topic:=/camera/depth/image_raw",
                  "depth_info_topic:=/camera/depth/camera_info")
    assert config.params["/cmhanet/rgb/image_transport"].value == "compressed"
    assert config.params["/cmhanet/depth/image_transport"].value == "compressedDepth"
    # A bare camera by a named value (roslaunch drops `frame_id:=` from a command line).
    assert config.params["/cmhanet/frame_id"].value == "none"
    remaps = dict(node(config, "cmhanet").remap_args)
    assert remaps["depth/image"] == "/camera/depth/image_raw"
    assert remaps["depth/camera_info"] == "/camera/depth/camera_info"
    # Playback waits for the topics the node subscribes to: the compressed ones here.
    player = " ".join(node(config, "player").args.split())
    assert "--topics /camera/rgb/image_raw/compressed /camera/rgb/camera_info " \
           "/camera/depth/image_raw/compressedDepth --" in player
    assert "--rgb-topic '/camera/rgb/image_raw/compressed'" in node(config, "replay_report").args
