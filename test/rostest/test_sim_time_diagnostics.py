#!/usr/bin/python3
"""rostest: on sim time with no /clock, the node's diagnostics keep coming (paced
by wall time) and turn to WARN with the reason no frame arrives."""
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus


class SimTimeDiagnostics(unittest.TestCase):
    def test_diagnostics_explain_without_a_clock(self):
        rospy.init_node("test_sim_time_diagnostics")
        arrays = []
        rospy.Subscriber("/diagnostics", DiagnosticArray, arrays.append, queue_size=100)
        deadline = time.time() + 60  # wall time: rospy.sleep would wait for a clock forever

        def warnings():
            return [s for a in arrays for s in a.status
                    if "registration" in s.name and s.level == DiagnosticStatus.WARN]

        while time.time() < deadline and not warnings():
            time.sleep(0.2)
        self.assertTrue(arrays, "no diagnostics at all while /clock is missing")
        found = warnings()
        self.assertTrue(found, [s.message for a in arrays for s in a.status])
        self.assertIn("rgb/image", found[-1].message)
        count = len(arrays)
        time.sleep(3.0)
        self.assertGreater(len(arrays), count, "diagnostics stopped")


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "sim_time_diagnostics", SimTimeDiagnostics)
