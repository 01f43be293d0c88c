#!/usr/bin/python3
"""rostest on the round-trip bag: the node closes at least one loop, publishes
map -> odom (REP 105) for the tracked frames, and its final map (~map_path) is as
near the ground truth as the odometry at the same keyframes (the TUM benchmark's
Horn-aligned ATE). Not "nearer": over these 80 frames both are about 2 cm from
the ground truth, within its own offsets here (test_replay.py: up to 1.5 deg on
frames 120-135), so the comparison allows MAP_SLACK_M. That the graph takes out
drift is measured where there is drift to take out (doc/decisions/pose-graph.md:
redkitchen 0-699 and TUM fr1/rpy), and PoseGraph.* checks it on a known circle."""
import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from cmhanet_ros.msg import RegistrationStatus
from nav_msgs.msg import Path
from tf2_msgs.msg import TFMessage

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from trajectory import absolute_trajectory_error, matrix, pose_matrix  # noqa: E402

FRAMES = 80  # in the bag (scripts/make_bag.py --round-trip over the shipped frames)
MAP_SLACK_M = 0.01
CAMERA = "camera_rgb_optical_frame"


class LoopClosure(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_loop_closure")
        cls.lock = threading.Lock()
        cls.odom, cls.truth, cls.map_odom, cls.status, cls.map_path = {}, {}, {}, [], None
        rospy.Subscriber("/tf", TFMessage, cls.on_tf, queue_size=500)
        rospy.Subscriber("/cmhanet/status", RegistrationStatus, cls.on_status, queue_size=500)
        rospy.Subscriber("/cmhanet/map_path", Path, cls.on_map_path, queue_size=5)
        # Every frame processed, then the keyframe checks and loop searches settle
        # (they run behind the tracker), or the time limit.
        deadline = time.time() + 240
        last_change, last = time.time(), None
        while time.time() < deadline and not rospy.is_shutdown():
            with cls.lock:
                s = cls.status[-1] if cls.status else None
            now = (s.frames_processed, s.keyframe_checks, s.loop_candidates) if s else None
            if now != last:
                last, last_change = now, time.time()
            if s and s.frames_processed >= FRAMES and time.time() - last_change > 8.0:
                break
            time.sleep(0.2)

    @classmethod
    def on_tf(cls, msg):
        with cls.lock:
            for t in msg.transforms:
                stamp = round(t.header.stamp.to_sec(), 4)
                if t.header.frame_id == "odom" and t.child_frame_id == CAMERA:
                    cls.odom[stamp] = matrix(t.transform)
                elif t.header.frame_id == "map" and t.child_frame_id == "odom":
                    cls.map_odom[stamp] = matrix(t.transform)
                elif t.header.frame_id == "gt_world":
                    cls.truth[stamp] = matrix(t.transform)

    @classmethod
    def on_status(cls, msg):
        with cls.lock:
            cls.status.append(msg)

    @classmethod
    def on_map_path(cls, msg):
        with cls.lock:
            cls.map_path = {round(p.header.stamp.to_sec(), 4): pose_matrix(p.pose) for p in msg.poses}

    def test_a_loop_closes_and_the_map_keeps_to_the_truth(self):
        with self.lock:
            last = self.status[-1]
            map_path, odom, truth = dict(self.map_path or {}), dict(self.odom), dict(self.truth)
        self.assertGreaterEqual(last.frames_processed, FRAMES)
        self.assertGreaterEqual(last.loop_closures_accepted, 1,
                                f"{last.loop_candidates} candidates, {last.loop_closures_verified} verified")
        self.assertGreater(len(map_path), 5, "no ~map_path with the graph's keyframes")
        # The shipped model has its confidence file: the last check's p(right) comes with the status.
        self.assertTrue(0.0 <= last.global_confidence <= 1.0, last.global_confidence)
        odom_at_keyframes = {s: odom[s] for s in map_path if s in odom}
        self.assertEqual(len(odom_at_keyframes), len(map_path), "map keyframes at stamps the odometry never had")
        in_map, n = absolute_trajectory_error(map_path, truth)
        by_odometry, _ = absolute_trajectory_error(odom_at_keyframes, truth)
        self.assertEqual(n, len(map_path))
        self.assertLess(in_map, by_odometry + MAP_SLACK_M, f"map {in_map:.4f} m against odometry {by_odometry:.4f} m")

    def test_map_to_odom_is_published_with_every_tracked_frame(self):
        with self.lock:
            odom, map_odom = set(self.odom), set(self.map_odom)
        self.assertGreaterEqual(len(odom), FRAMES * 0.95)
        self.assertEqual(odom - map_odom, set(), "tracked frames without map -> odom at their stamp")


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "loop_closure", LoopClosure)
