"""The package passes catkin_lint with warnings on: no error and no warning that
CMakeLists.txt does not justify where it ignores it (a `#catkin_lint:` pragma)."""
import os
import subprocess
import xml.etree.ElementTree as ET

from conftest import ROOT


def test_catkin_lint_is_clean():
    env = dict(os.environ, PATH="/usr/bin:" + os.environ.get("PATH", ""))
    # Only the tracked tree: build outputs and training runs are not the package.
    out = subprocess.run(["catkin_lint", "-W1", "--xml", "--pkg", "cmhanet_ros", str(ROOT)],
                         capture_output=True, text=True, env=env, check=False).stdout
    problems = [(p.tag, p.findtext("id"), p.findtext("text")) for p in ET.fromstring(out)
                if p.tag in ("error", "warning")]
    problems = [p for p in problems if "training/runs/" not in p[2] and "/build/" not in p[2]]
    assert problems == []


# The system keys of package.xml, each checked by hand against ros/rosdistro
# (rosdep/base.yaml at 8f8e55cd, python.yaml at 662921b9) with the Debian package it
# resolves to on bookworm. There is no rosdep database on this machine, so the
# list is the record; a key added to package.xml must be checked and added here.
ROSDEP_KEYS = {
    "eigen": "libeigen3-dev",
    "libopencv-dev": "libopencv-dev",
    "libpcl-all-dev": "libpcl-dev",
    "libnanoflann-dev": "libnanoflann-dev",
    "libceres-dev": "libceres-dev",
    "nlohmann-json-dev": "nlohmann-json3-dev",
    "pybind11-dev": "pybind11-dev",
    "gtest": "libgtest-dev",
    "python3-yaml": "python3-yaml",
    "python3-tqdm": "python3-tqdm",
    "python3-matplotlib": "python3-matplotlib",
    "python3-pil": "python3-pil",
    "python3-pytest": "python3-pytest",
    "python3-numpy": "python3-numpy",
}
DEPENDENCY_TAGS = ("depend", "build_depend", "buildtool_depend", "exec_depend", "test_depend", "build_export_depend")


def installed(debian_package):
    out = subprocess.run(["dpkg-query", "-W", "-f=${Status}", debian_package], capture_output=True, text=True)
    return "install ok installed" in out.stdout


def test_every_dependency_is_a_ros_package_or_a_checked_rosdep_key():
    manifest = ET.parse(ROOT / "package.xml").getroot()
    names = sorted({e.text.strip() for tag in DEPENDENCY_TAGS for e in manifest.iter(tag)})
    env = dict(os.environ, PATH="/usr/bin:" + os.environ.get("PATH", ""))
    unknown, missing = [], []
    for name in names:
        if subprocess.run(["rospack", "find", name], capture_output=True, env=env).returncode == 0:
            continue  # a ROS package (rosdep resolves it from the distribution)
        if name not in ROSDEP_KEYS:
            unknown.append(name)
        elif not installed(ROSDEP_KEYS[name]):
            missing.append(ROSDEP_KEYS[name])  # scripts/setup.sh must install what the key resolves to
    assert unknown == [], "not a ROS package and not a checked rosdep key"
    assert missing == [], "rosdep keys whose Debian package scripts/setup.sh did not install"
