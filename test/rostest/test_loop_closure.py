#!/usr/bin/python3
"""rostest on the round-trip bag: the node closes at least one loop, publishes
map -> odom (REP 105) for the tracked frames, and its final map (~map_path) is as
near the ground truth as the odometry at the same keyframes (the TUM benchmark's
Horn-aligned ATE). Not "nearer": over these 80 frames both are about 2 cm from
the ground truth, within its own offsets here (test_replay.py: up to 1.5 deg on
frames 120-135), so the comparison allows MAP_SLACK_M. That the graph takes out
drift is measured where there is drift to take out (doc/decisions/pose-graph.md:
redkitchen 0-699 and TUM fr1/rpy), and PoseGraph.* checks it on a known circle.
Last, the map round trip: ~save_map, ~load_map of what it wrote, and the bag
played again (the clock goes back, the odometry restarts): map -> odom waits
until the node is localised in the loaded map, and then puts the frames where
the first pass's map had them."""
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from cmhanet_ros.msg import RegistrationStatus
from cmhanet_ros.srv import MapFile
from nav_msgs.msg import Path
from tf2_msgs.msg import TFMessage

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from trajectory import absolute_trajectory_error, matrix, pose_matrix  # noqa: E402

FRAMES = 80  # in the bag (scripts/make_bag.py --round-trip over the shipped frames)
MAP_SLACK_M = 0.01
# The second pass's frames in the map against the first pass's map at its keyframes
# (the same frames, so the same places): the 3 cm map round trip.
ROUND_TRIP_M = 0.03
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
        cls.settle(FRAMES)

    @classmethod
    def settle(cls, frames):
        """Until `frames` are processed and the keyframe checks and loop searches
        settle (they run behind the tracker), or a time limit."""
        deadline = time.time() + 240
        last_change, last = time.time(), None
        while time.time() < deadline and not rospy.is_shutdown():
            with cls.lock:
                s = cls.status[-1] if cls.status else None
            now = (s.frames_processed, s.keyframe_checks, s.loop_candidates, s.map_localised) if s else None
            if now != last:
                last, last_change = now, time.time()
            if s and s.frames_processed >= frames and time.time() - last_change > 8.0:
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


    def test_z_the_map_is_saved_loaded_and_localised_in_again(self):
        with self.lock:
            first_map = dict(self.map_path or {})
            processed = self.status[-1].frames_processed
        directory = tempfile.mkdtemp(prefix="cmhanet_map_")
        try:
            path = os.path.join(directory, "map")
            rospy.wait_for_service("/cmhanet/save_map", timeout=10)
            saved = rospy.ServiceProxy("/cmhanet/save_map", MapFile)(path=path)
            self.assertTrue(saved.success, saved.message)
            # The way back passes the keyframes of the way out: the map keeps one of each place.
            self.assertGreater(saved.keyframes, 3, saved.message)
            self.assertLessEqual(saved.keyframes, len(first_map), saved.message)
            size = sum(os.path.getsize(os.path.join(root, f)) for root, _, files in os.walk(path) for f in files)
            self.assertLess(size / saved.keyframes, 2e6, "bytes per keyframe on disk")
            refused = rospy.ServiceProxy("/cmhanet/load_map", MapFile)(path=os.path.join(directory, "nothing"))
            self.assertFalse(refused.success)
            self.assertIn("no map.yaml", refused.message)
            loaded = rospy.ServiceProxy("/cmhanet/load_map", MapFile)(path=path)
            self.assertTrue(loaded.success, loaded.message)
            self.assertEqual(loaded.keyframes, saved.keyframes)
            # The second pass: its own record of tf and the status.
            with self.lock:
                self.odom.clear()
                self.map_odom.clear()
                del self.status[:]
            subprocess.run(["rosbag", "play", "--clock", "-q", "--rate", "0.2", rospy.get_param("/test_bag")],
                           check=True, timeout=200)
            self.settle(processed + FRAMES)
        finally:
            shutil.rmtree(directory, ignore_errors=True)
        with self.lock:
            statuses, odom, map_odom = list(self.status), dict(self.odom), dict(self.map_odom)
        self.assertGreater(len(statuses), FRAMES * 0.9)
        self.assertEqual(statuses[-1].map_keyframes, saved.keyframes)
        self.assertTrue(statuses[-1].map_localised, "not localised in the loaded map")
        first = min(s.header.stamp.to_sec() for s in statuses if s.success)
        self.assertNotIn(round(first, 4), map_odom, "map -> odom before the node was localised in the map")
        self.assertGreater(len(map_odom), FRAMES * 0.8, "map -> odom not published once localised")
        errors = [np.linalg.norm((map_odom[s] @ odom[s])[:3, 3] - T[:3, 3])
                  for s, T in first_map.items() if s in map_odom and s in odom]
        self.assertGreater(len(errors), len(first_map) * 0.8)
        rms = float(np.sqrt(np.mean(np.square(errors))))
        self.assertLess(rms, ROUND_TRIP_M, f"second pass {rms:.4f} m from the first pass's map")


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "loop_closure", LoopClosure)
