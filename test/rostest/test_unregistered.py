#!/usr/bin/python3
"""rostest (unregistered.test): depth that is not registered to colour (its own
320x240 camera, 2.5 cm to the side) is used through the depth camera_info and
tf: no frame is refused (as registered depth its size would be), every frame is
tracked, and the colour camera's trajectory matches the ground truth as the
registered bag's does. The network checks the keyframes and agrees."""
import unittest

import rospy
import rostest

from track_recorder import TrackRecorder

CAMERA = "camera_rgb_optical_frame"  # frame_id: the colour camera, placed on the depth camera by tf
MAX_TRANSLATION_M = 0.08  # as test_replay.py: the ground truth's own offset on these frames


class Unregistered(unittest.TestCase):
    def test_coloured_through_the_depth_camera_and_tracked(self):
        rospy.init_node("test_unregistered")
        run = TrackRecorder(CAMERA)
        run.wait_until_quiet()
        self.assertTrue(run.statuses, "no status: the unregistered inputs were not synchronised")
        last = run.statuses[-1]
        problems = [s.message for s in run.statuses if not s.success][:3]
        # None refused: before the depth camera_info or the static transform has
        # come, a frame waits (skipped), it is not bad input.
        self.assertEqual(last.frames_rejected, 0, problems)
        self.assertEqual(last.frames_lost, 0, problems)
        self.assertGreaterEqual(last.frames_processed, 60, problems)
        errors = run.errors()
        self.assertGreaterEqual(len(errors), 60)
        self.assertLess(max(e[2] for e in errors), MAX_TRANSLATION_M)
        self.assertGreaterEqual(run.statuses[-1].keyframe_checks, 1)
        self.assertEqual(run.statuses[-1].keyframe_disagreements, 0)


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "unregistered", Unregistered)
