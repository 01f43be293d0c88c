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
