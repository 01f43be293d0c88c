#!/usr/bin/python3
"""rostest (guess_frame.test): with guess_frame_id the node keeps the tree one
chain, odom -> wheel_odom -> base_link: it publishes the correction odom ->
wheel_odom and never a second parent of base_link; odom -> base_link composed
through the guess follows the ground truth, and every frame is tracked."""
import os
import sys
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import TransformStamped

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from trajectory import errors_against_truth  # noqa: E402
from test_replay import T_BASE_CAMERA, static_base_to_camera  # noqa: E402
from track_recorder import TrackRecorder  # noqa: E402

GUESS, BASE = "wheel_odom", "base_link"
MAX_TRANSLATION_M = 0.08  # as test_replay.py: the ground truth's own offset on these frames


def transform_msg(T, parent, child, stamp):
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, parent, child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = T[:3, 3]
    R = T[:3, :3]
    w = np.sqrt(max(0.0, 1 + np.trace(R))) / 2  # the motions here are far from 180 deg
    t.transform.rotation.w = w
    t.transform.rotation.x = (R[2, 1] - R[1, 2]) / (4 * w)
    t.transform.rotation.y = (R[0, 2] - R[2, 0]) / (4 * w)
    t.transform.rotation.z = (R[1, 0] - R[0, 1]) / (4 * w)
    return t


class GuessFrame(unittest.TestCase):
    def test_correction_under_the_guess_frame(self):
        rospy.init_node("test_guess_frame")
        static = tf2_ros.StaticTransformBroadcaster()
        static.sendTransform(static_base_to_camera())
        wheels = tf2_ros.TransformBroadcaster()
        first, guessed = [], {}

        def publish_wheels(stamp, T_world_camera):
            # The wheels' odometry: the base's motion since the first frame, from the ground truth.
            T_world_base = T_world_camera @ np.linalg.inv(T_BASE_CAMERA)
            if not first:
                first.append(np.linalg.inv(T_world_base))
            T_guess_base = first[0] @ T_world_base
            guessed[round(stamp.to_sec(), 4)] = T_guess_base
            wheels.sendTransform(transform_msg(T_guess_base, GUESS, BASE, stamp))

        run = TrackRecorder(GUESS, on_truth=publish_wheels)
        base = TrackRecorder(BASE)
        run.wait_until_quiet()
        last = run.statuses[-1]
        self.assertEqual(last.frames_rejected, 0)
        # Every frame the worker took is tracked (a loaded machine may still drop a few).
        self.assertEqual(last.frames_lost, 0, [s.message for s in run.statuses if not s.success][:3])
        self.assertGreaterEqual(last.frames_processed, 60)
        self.assertEqual(run.parents, {"odom"})
        self.assertEqual(base.parents, {GUESS}, "base_link got a second parent")
        composed = {s: run.odom[s] @ guessed[s] for s in run.odom if s in guessed}
        truth_base = {s: T @ np.linalg.inv(T_BASE_CAMERA) for s, T in run.truth.items()}
        errors = errors_against_truth(composed, truth_base)
        self.assertGreaterEqual(len(errors), 60)
        self.assertLess(max(e[2] for e in errors), MAX_TRANSLATION_M)


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "guess_frame", GuessFrame)
