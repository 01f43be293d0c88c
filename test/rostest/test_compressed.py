#!/usr/bin/python3
"""rostest (compressed.test): a bag with only compressed / compressedDepth image
topics is decoded by the node and tracked like the raw one."""
import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from cmhanet_ros.msg import RegistrationStatus
from tf2_msgs.msg import TFMessage

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from trajectory import errors_against_truth, matrix  # noqa: E402

CAMERA = "camera_rgb_optical_frame"
MAX_TRANSLATION_M = 0.08  # as test_replay.py: the ground truth's own offset on these frames


class Compressed(unittest.TestCase):
    def test_decoded_and_tracked(self):
        rospy.init_node("test_compressed")
        lock = threading.Lock()
        odom, truth, statuses = {}, {}, []
        last = [None]

        def on_tf(msg):
            with lock:
                last[0] = time.time()
                for t in msg.transforms:
                    stamp = round(t.header.stamp.to_sec(), 4)
                    if t.header.frame_id == "odom" and t.child_frame_id == CAMERA:
                        odom[stamp] = matrix(t.transform)
                    elif t.header.frame_id == "gt_world":
                        truth[stamp] = matrix(t.transform)

        rospy.Subscriber("/tf", TFMessage, on_tf, queue_size=200)
        rospy.Subscriber("/cmhanet/status", RegistrationStatus, statuses.append, queue_size=200)
        deadline = time.time() + 120
        while time.time() < deadline:
            with lock:
                if last[0] is not None and time.time() - last[0] > 5.0:
                    break
            time.sleep(0.2)
        self.assertTrue(statuses, "no status: the compressed topics were not decoded")
        self.assertEqual(statuses[-1].frames_rejected, 0, [s.message for s in statuses if not s.success][:3])
        tracked = [s for s in statuses if s.success]
        self.assertGreaterEqual(len(tracked), 30)
        errors = errors_against_truth(odom, truth)
        self.assertGreaterEqual(len(errors), 30)
        self.assertLess(max(e[2] for e in errors), MAX_TRANSLATION_M)


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "compressed", Compressed)
