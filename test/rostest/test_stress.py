#!/usr/bin/python3
"""rostest on the covered-lens bag (stress.test): tracking, then LOST while the
lens is covered and no tf, then relocalised by the network against the keyframe
store once the view is back (40 frames on from where it was covered), with the
poses after it near the ground truth; the keyframes were checked by the network."""
import threading
import unittest

import rospy
import rostest
from cmhanet_ros.msg import RegistrationStatus
from diagnostic_msgs.msg import DiagnosticArray
from track_recorder import TrackRecorder

CAMERA = "camera_rgb_optical_frame"
# As in test_replay.py: the ground truth's own offset on these frames is up to a few
# cm; a relocalised pose adds one global registration (median 1.3 cm on the pairs).
MAX_TRANSLATION_M = 0.10


class Stress(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_stress")
        cls.lock = threading.Lock()
        cls.diagnostics = {}
        rospy.Subscriber("/diagnostics", DiagnosticArray, cls.on_diagnostics, queue_size=20)
        cls.recorder = TrackRecorder(CAMERA)
        # The bag's ground truth keeps /tf busy while the node is LOST: quiet = the bag is over.
        cls.recorder.wait_until_quiet(timeout_s=200.0, quiet_s=6.0)
        cls.status = list(cls.recorder.statuses)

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
        self.assertEqual(lost & set(self.recorder.odom), set())

    def test_poses_after_relocalisation_near_the_truth(self):
        errors = self.recorder.errors()
        self.assertGreaterEqual(len(errors), 30)
        self.assertLess(max(e[2] for e in errors), MAX_TRANSLATION_M, [round(e[2], 3) for e in errors][-12:])

    def test_keyframes_checked_by_the_network(self):
        self.assertEqual(self.diagnostics.get("front end"), "cmhanet")
        last = self.status[-1]
        self.assertGreaterEqual(last.keyframe_checks, 1)
        self.assertEqual(last.keyframe_disagreements, 0)


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "stress", Stress)
