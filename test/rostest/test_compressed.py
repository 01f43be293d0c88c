#!/usr/bin/python3
"""rostest (compressed.test): a bag with only compressed / compressedDepth image
topics is decoded by the node and tracked like the raw one."""
import unittest

import rospy
import rostest

from track_recorder import TrackRecorder

CAMERA = "camera_rgb_optical_frame"
MAX_TRANSLATION_M = 0.08  # as test_replay.py: the ground truth's own offset on these frames


class Compressed(unittest.TestCase):
    def test_decoded_and_tracked(self):
        rospy.init_node("test_compressed")
        run = TrackRecorder(CAMERA)
        run.wait_until_quiet()
        self.assertTrue(run.statuses, "no status: the compressed topics were not decoded")
        self.assertEqual(run.statuses[-1].frames_rejected, 0, [s.message for s in run.statuses if not s.success][:3])
        self.assertGreaterEqual(len([s for s in run.statuses if s.success]), 30)
        errors = run.errors()
        self.assertGreaterEqual(len(errors), 30)
        self.assertLess(max(e[2] for e in errors), MAX_TRANSLATION_M)


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "compressed", Compressed)
