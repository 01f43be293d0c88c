#!/usr/bin/python3
"""rostest: load and unload the registration nodelet in a running manager while
a bag plays; the manager survives, and every load registers frames."""
import signal
import subprocess
import time
import unittest

import rosnode
import rospy
import rostest
from cmhanet_ros.msg import RegistrationStatus

REMAPS = ["rgb/image:=/camera/rgb/image_raw", "rgb/camera_info:=/camera/rgb/camera_info",
          "depth/image:=/camera/depth_registered/image_raw"]


class LoadUnload(unittest.TestCase):
    def test_cycles(self):
        rospy.init_node("test_load_unload")
        for cycle in range(3):
            statuses = []
            sub = rospy.Subscriber("/cycle/status", RegistrationStatus, statuses.append, queue_size=50)
            loader = subprocess.Popen(["rosrun", "nodelet", "nodelet", "load", "cmhanet_ros/RegistrationNodelet",
                                       "manager", "__name:=cycle"] + REMAPS)
            deadline = time.time() + 60
            while time.time() < deadline and not any(s.success for s in statuses):
                time.sleep(0.1)
            self.assertTrue(any(s.success for s in statuses), f"cycle {cycle}: no registered frame")
            loader.send_signal(signal.SIGINT)  # the loader unloads the nodelet as it exits
            self.assertEqual(loader.wait(timeout=30), 0, f"cycle {cycle}: loader")
            sub.unregister()
            time.sleep(1.0)
            self.assertTrue(rosnode.rosnode_ping("/manager", max_count=1), f"cycle {cycle}: manager died")


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "load_unload", LoadUnload)
