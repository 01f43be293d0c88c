#!/usr/bin/python3
"""rostest (unregistered.test): depth that is not registered to colour (its own
320x240 camera, 2.5 cm to the side) is used through the depth camera_info and
tf: no frame is refused (as registered depth its size would be), every frame is
tracked, and the colour camera's trajectory matches the ground truth as the
registered bag's does. The network checks the keyframes and agrees, and the
~register service cross-checks it with the classical front end."""
import time
import unittest

import rospy
import rostest
from cmhanet_ros.srv import AddKeyframe, Register
from tf2_msgs.msg import TFMessage

from track_recorder import TrackRecorder

CAMERA = "camera_rgb_optical_frame"  # a bare camera moves the colour camera; depth is placed on it by tf
MAX_TRANSLATION_M = 0.08  # as test_replay.py: the ground truth's own offset on these frames


class Unregistered(unittest.TestCase):
    def test_coloured_through_the_depth_camera_and_tracked(self):
        rospy.init_node("test_unregistered")
        run = TrackRecorder(CAMERA)
        published = set()
        rospy.Subscriber("/tf", TFMessage, lambda m: published.update(
            (t.header.frame_id, t.child_frame_id) for t in m.transforms), queue_size=200)
        rospy.wait_for_service("/cmhanet/add_keyframe", timeout=60)
        add = rospy.ServiceProxy("/cmhanet/add_keyframe", AddKeyframe)
        deadline = time.time() + 60
        while time.time() < deadline and len(run.statuses) < 40:
            time.sleep(0.01)
        first = add()  # half way through the bag, and
        run.wait_until_quiet()
        second = add()  # its last frame, about a second of motion later
        self.assertTrue(run.statuses, "no status: the unregistered inputs were not synchronised")
        last = run.statuses[-1]
        problems = [s.message for s in run.statuses if not s.success][:3]
        # None refused: before the depth camera_info or the static transform has
        # come, a frame waits (skipped), it is not bad input.
        self.assertEqual(last.frames_rejected, 0, problems)
        self.assertEqual(last.frames_lost, 0, problems)
        self.assertGreaterEqual(last.frames_processed, 60, problems)
        # The colour frame moves under odom; the depth frame keeps the driver's parent.
        self.assertEqual(run.parents, {"odom"})
        self.assertNotIn(("odom", "camera_depth_optical_frame"), published)
        errors = run.errors()
        self.assertGreaterEqual(len(errors), 60)
        self.assertLess(max(e[2] for e in errors), MAX_TRANSLATION_M)
        self.assertGreaterEqual(run.statuses[-1].keyframe_checks, 1)
        self.assertEqual(run.statuses[-1].keyframe_disagreements, 0)
        # ~register_cross_check (default): both front ends register the pair and
        # the answer says which was kept.
        self.assertTrue(first.success and second.success, first.message + second.message)
        register = rospy.ServiceProxy("/cmhanet/register", Register)
        res = register(source_id=second.id, target_id=first.id)
        self.assertTrue(res.success, res.message)
        self.assertIn("both front ends passed", res.message)
        self.assertTrue(any(name.startswith("fallback ") for name in res.stage_names), res.stage_names)


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "unregistered", Unregistered)
