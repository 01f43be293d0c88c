#!/usr/bin/python3
"""rostest on the covered-lens bag (stress.test): tracking, then LOST while the
lens is covered and no tf, then relocalised by the network against the keyframe
store once the view is back (40 frames on from where it was covered), with the
poses after it near the ground truth; the keyframes were checked by the network."""
import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from cmhanet_ros.msg import RegistrationStatus
from diagnostic_msgs.msg import DiagnosticArray
from tf2_msgs.msg import TFMessage

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from trajectory import errors_against_truth, matrix  # noqa: E402

CAMERA = "camera_rgb_optical_frame"
# As in test_replay.py: the ground truth's own offset on these frames is up to a few
# cm; a relocalised pose adds one global registration (median 1.3 cm on the pairs).
MAX_TRANSLATION_M = 0.10


class Stress(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_stress")
        cls.lock = threading.Lock()
        cls.odom, cls.truth, cls.status, cls.diagnostics = {}, {}, [], {}
        cls.last_message = None
        rospy.Subscriber("/tf", TFMessage, cls.on_tf, queue_size=200)
        rospy.Subscriber("/cmhanet/status", RegistrationStatus, cls.on_status, queue_size=200)
        rospy.Subscriber("/diagnostics", DiagnosticArray, cls.on_diagnostics, queue_size=20)
        deadline = time.time() + 200
        while time.time() < deadline:
            with cls.lock:
                if cls.last_message is not None and time.time() - cls.last_message > 6.0 and cls.status:
                    break
            time.sleep(0.2)

    @classmethod
    def on_tf(cls, msg):
        with cls.lock:
            for t in msg.transforms:
                stamp = round(t.header.stamp.to_sec(), 4)
                if t.header.frame_id == "odom" and t.child_frame_id == CAMERA:
                    cls.odom[stamp] = matrix(t.transform)
                elif t.header.frame_id == "gt_world":
                    cls.truth[stamp] = matrix(t.transform)
                    cls.last_message = time.time()

    @classmethod
    def on_status(cls, msg):
        with cls.lock:
            cls.status.append(msg)
            cls.last_message = time.time()

    @classmethod
    def on_diagnostics(cls, msg):
        with cls.lock:
            for s in msg.status:
                if "registration" in s.name:
                    cls.diagnostics.update({kv.key: kv.value for kv in s.values})

    def test_lost_while_covered_then_relocalised(self):
        states = [s for s in self.status if s.stage_names]
        covered = [s for s in states if "no valid pixel" in s.message]
        self.assertGreaterEqual(len(covered), 10, "the covered frames were not reported LOST")
        self.assertTrue(all(s.state == RegistrationStatus.LOST and not s.success for s in covered))
        first_covered = states.index(covered[0])
        self.assertTrue(all(s.success for s in states[:first_covered]), "lost before the lens was covered")
        after = states[states.index(covered[-1]) + 1:]
        self.assertTrue(any(s.success for s in after), "never tracked again after the lens was uncovered")
        self.assertGreaterEqual(self.status[-1].relocalisations, 1)
        self.assertEqual(self.status[-1].frames_lost, sum(not s.success for s in states))

    def test_no_tf_while_lost(self):
        lost = {round(s.header.stamp.to_sec(), 4) for s in self.status if s.stage_names and not s.success}
        self.assertTrue(lost)
        self.assertEqual(lost & set(self.odom), set())

    def test_poses_after_relocalisation_near_the_truth(self):
        errors = errors_against_truth(self.odom, self.truth)
        self.assertGreaterEqual(len(errors), 30)
        self.assertLess(max(e[2] for e in errors), MAX_TRANSLATION_M, [round(e[2], 3) for e in errors][-12:])

    def test_keyframes_checked_by_the_network(self):
        self.assertEqual(self.diagnostics.get("front end"), "cmhanet")
        last = self.status[-1]
        self.assertGreaterEqual(last.keyframe_checks, 1)
        self.assertEqual(last.keyframe_disagreements, 0)


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "stress", Stress)
