#!/usr/bin/python3
"""rostest on the shipped bag: (a) tf odom -> camera for the replayed frames,
(b) trajectory error against the ground truth in the bag, (c) ~register between
two keyframes, (d) the nodelet in a manager shared with another nodelet, fed by it,
(e) status counts and timings, (f) every display of rviz/cmhanet.rviz gets data,
(g) the trajectory (~path) follows the odometry and the keyframe cloud is coloured."""
import math
import os
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import yaml
import rostest
from cmhanet_ros.msg import RegistrationStatus
from cmhanet_ros.srv import AddKeyframe, Register
import tf2_ros
from geometry_msgs.msg import Transform, TransformStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import Image, PointCloud2
from tf2_msgs.msg import TFMessage

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from trajectory import errors_against_truth, matrix, rotation_deg  # noqa: E402

CAMERA = "camera_rgb_optical_frame"
BASE = "base_link"
# base_link <- camera, as static_base_to_camera() publishes it.
T_BASE_CAMERA = np.array([[0.0, 0.0, 1.0, 0.1], [-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.5], [0.0, 0.0, 0.0, 1.0]])
# Registration of the shipped pairs (make demo: cmhanet_bench on test/data/pairs.txt)
# has a median error of 0.5 deg / 1.3 cm, 1-3 cm / 1-2.5 deg at 10-40 frame gaps and
# at most 2.6 deg / 6.8 cm at 60; Open3D's ICP lands on the same poses (bench/peers.py),
# so this is the ground truth's own offset, not noise. Over this 80-frame run the
# keyframe chain spans a few such steps.
MAX_TRANSLATION_M = 0.08
# Bag layout (scripts/make_bag.py): frame k of the shipped run at 1000 + k / 30 s.
BAG_START, BAG_RATE = 1000.0, 30.0
# ~register is checked on frames ~160 and ~168, where ICP and the ground truth agree to
# 0.1-0.3 deg (frames 120-135 carry a 1.5 deg ground-truth offset, see above).
KEYFRAME_INDICES = (60, 68)
MAX_ROTATION_DEG = 4.0
# cmhanet.rviz for a robot (z-up odom), replay.rviz for a bare camera: the same displays, other views.
RVIZ_CONFIGS = [os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "rviz", name)
                for name in ("cmhanet.rviz", "replay.rviz")]


def static_base_to_camera():
    """The robot's base_link carries the camera 0.1 m forward and 0.5 m up, its
    optical axis along base x (the usual optical rotation): T_BASE_CAMERA."""
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = BASE, CAMERA
    t.transform.translation.x, t.transform.translation.z = 0.1, 0.5
    t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w = -0.5, 0.5, -0.5, 0.5
    return t


def rviz_displays(path):
    """(fixed frame, {topic: display class}) of an RViz config."""
    with open(path) as f:
        config = yaml.safe_load(f)["Visualization Manager"]
    topics = {}
    for display in config["Displays"]:
        for key in ("Topic", "Marker Topic", "Image Topic"):
            if display.get(key):
                topics[display[key]] = display["Class"]
    return config["Global Options"]["Fixed Frame"], topics


class Replay(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_replay")
        cls.static_tf = tf2_ros.StaticTransformBroadcaster()
        cls.static_tf.sendTransform(static_base_to_camera())
        cls.lock = threading.Lock()
        cls.odom, cls.odom_cloud, cls.truth, cls.truth_base = {}, {}, {}, {}
        cls.odom_msgs = []
        cls.status, cls.status_cloud = [], []
        cls.last_image = None
        rospy.Subscriber("/tf", TFMessage, cls.on_tf, queue_size=100)
        rospy.Subscriber("/cmhanet/status", RegistrationStatus, lambda m: cls.status.append(m), queue_size=100)
        rospy.Subscriber("/odom", Odometry, lambda m: cls.odom_msgs.append(m), queue_size=100)
        rospy.Subscriber("/odom_cloud", Odometry, cls.on_odom_cloud, queue_size=100)
        rospy.Subscriber("/cmhanet_cloud/status", RegistrationStatus, lambda m: cls.status_cloud.append(m),
                         queue_size=100)
        rospy.Subscriber("/camera/rgb/image_raw", Image, cls.on_image, queue_size=1)
        cls.path, cls.keyframe_cloud = None, None
        rospy.Subscriber("/cmhanet/path", Path, lambda m: setattr(cls, "path", m), queue_size=1)
        rospy.Subscriber("/cmhanet/keyframe_cloud", PointCloud2, lambda m: setattr(cls, "keyframe_cloud", m),
                         queue_size=1)
        cls.rviz_configs = [rviz_displays(path) for path in RVIZ_CONFIGS]
        cls.fixed_frame, cls.rviz_topics = cls.rviz_configs[0]
        cls.rviz_seen = set()
        for topic in cls.rviz_topics:
            rospy.Subscriber(topic, rospy.AnyMsg, lambda _, t=topic: cls.rviz_seen.add(t), queue_size=1)
        cls.keyframes = cls.take_keyframes()
        cls.wait_for_end()

    @classmethod
    def on_tf(cls, msg):
        with cls.lock:
            for t in msg.transforms:
                stamp = round(t.header.stamp.to_sec(), 4)
                if t.header.frame_id == "odom" and t.child_frame_id == BASE:
                    cls.odom[stamp] = matrix(t.transform)
                elif t.header.frame_id == "gt_world":
                    cls.truth[stamp] = matrix(t.transform)  # world <- camera
                    cls.truth_base[stamp] = cls.truth[stamp] @ np.linalg.inv(T_BASE_CAMERA)  # world <- base

    @classmethod
    def on_odom_cloud(cls, msg):
        with cls.lock:
            cls.odom_cloud[round(msg.header.stamp.to_sec(), 4)] = matrix(
                Transform(msg.pose.pose.position, msg.pose.pose.orientation))

    @classmethod
    def on_image(cls, msg):
        cls.last_image = time.time()
        cls.last_index = round((msg.header.stamp.to_sec() - BAG_START) * BAG_RATE)

    @classmethod
    def take_keyframes(cls):
        rospy.wait_for_service("/cmhanet/add_keyframe", timeout=60)
        add = rospy.ServiceProxy("/cmhanet/add_keyframe", AddKeyframe)
        keyframes = []
        for index in KEYFRAME_INDICES:
            deadline = time.time() + 60
            while time.time() < deadline and getattr(cls, "last_index", -1) < index:
                time.sleep(0.005)
            keyframes.append(add())  # the latest synchronised frame: this one or the next
        return keyframes

    @classmethod
    def wait_for_end(cls):
        deadline = time.time() + 120
        while time.time() < deadline:
            if cls.last_image is not None and time.time() - cls.last_image > 4.0:
                return
            time.sleep(0.2)

    def test_a_tf_is_published_for_replayed_frames(self):
        self.assertGreaterEqual(len(self.odom), 5, "too few odom -> camera transforms")
        truth_stamps = set(self.truth)
        self.assertTrue(set(self.odom) <= truth_stamps, "tf stamps must be the frames' stamps")
        self.assertGreaterEqual(sum(s.success for s in self.status), 5)

    def test_b_trajectory_error_within_tolerance(self):
        # REP 105: odom -> base_link, checked against the ground truth in base axes.
        errors = errors_against_truth(self.odom, self.truth_base)
        self.assertGreaterEqual(len(errors), 5)
        worst_rot = max(e[1] for e in errors)
        worst_trans = max(e[2] for e in errors)
        rospy.loginfo("trajectory: %d poses, worst %.2f deg / %.3f m", len(errors), worst_rot, worst_trans)
        self.assertLess(worst_trans, MAX_TRANSLATION_M)
        self.assertLess(worst_rot, MAX_ROTATION_DEG)
        # The camera moved: a node that publishes identity would not pass.
        path = max(np.linalg.norm((np.linalg.inv(self.truth[min(self.odom)]) @ self.truth[s])[:3, 3])
                   for s in self.odom)
        self.assertGreater(path, 0.05)
        # odom is where the base was at the first frame (z up for this base), not the optical frame.
        first = self.odom[min(self.odom)]
        self.assertLess(np.abs(first - np.eye(4)).max(), 1e-6)

    def test_b2_odometry_covariance_grows_and_twist_is_estimated(self):
        msgs = [m for m in self.odom_msgs if m.header.stamp.to_sec() > 0]
        self.assertGreaterEqual(len(msgs), 10)
        self.assertTrue(all(m.child_frame_id == BASE and m.header.frame_id == "odom" for m in msgs))
        variance = [m.pose.covariance[0] + m.pose.covariance[7] + m.pose.covariance[14] for m in msgs]
        self.assertGreater(variance[-1], variance[1])  # accumulated along the keyframe chain
        with_twist = [m for m in msgs if 0 < m.twist.covariance[0] < 9999]  # 9999: no motion known yet
        self.assertGreaterEqual(len(with_twist), len(msgs) // 2)
        speeds = [np.linalg.norm([m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.linear.z])
                  for m in with_twist]
        self.assertGreater(max(speeds), 0.01)  # the camera moves ...
        self.assertLess(max(speeds), 2.0)  # ... at hand-held speed

    def test_c_register_between_keyframes(self):
        first, second = self.keyframes
        self.assertTrue(first.success and second.success, first.message + second.message)
        self.assertNotEqual(first.stamp, second.stamp)
        register = rospy.ServiceProxy("/cmhanet/register", Register)
        res = register(source_id=second.id, target_id=first.id)
        self.assertTrue(res.success, res.message)
        s, t = round(second.stamp.to_sec(), 4), round(first.stamp.to_sec(), 4)
        truth = np.linalg.inv(self.truth[t]) @ self.truth[s]
        delta = np.linalg.inv(truth) @ matrix(res.transform)
        self.assertLess(rotation_deg(delta), 2.0)
        self.assertLess(np.linalg.norm(delta[:3, 3]), 0.05)
        self.assertEqual(len(res.covariance), 36)
        self.assertGreater(len(res.correspondences.correspondences), res.inliers - 1)
        self.assertGreater(res.inliers, 0)
        unknown = register(source_id=999, target_id=first.id)
        self.assertFalse(unknown.success)
        self.assertIn("unknown keyframe id 999", unknown.message)

    def test_d_cloud_input_from_a_nodelet_in_the_same_manager(self):
        tracked = [s for s in self.status_cloud if s.success]
        self.assertGreaterEqual(len(tracked), 3, "the cloud-fed nodelet did not track")
        errors = errors_against_truth(self.odom_cloud, self.truth_base)
        self.assertGreaterEqual(len(errors), 3)
        self.assertLess(max(e[2] for e in errors), MAX_TRANSLATION_M)

    def test_e_status_reports_counts_and_timings(self):
        last = self.status[-1]
        self.assertGreater(last.frames_processed, 0)
        self.assertGreaterEqual(last.frames_received, last.frames_processed)
        self.assertEqual(last.frames_rejected, 0)
        timed = [s for s in self.status if s.stage_names]
        self.assertTrue(timed)
        self.assertIn("dense_track", timed[-1].stage_names)
        self.assertEqual(len(timed[-1].stage_names), len(timed[-1].stage_seconds))

    def test_e2_every_processed_frame_is_tracked_and_keyframes_are_checked(self):
        """Played slowly (rate 0.2): the frame-rate tracker tracks every frame it
        takes, and the global front end (its own thread) checks the keyframes
        against each other and agrees with the tracked steps on these easy frames."""
        for statuses in (self.status, self.status_cloud):
            last = statuses[-1]
            self.assertEqual(last.frames_lost, 0, [s.message for s in statuses if not s.success][:3])
            self.assertTrue(all(s.front_end == "dense_tracker" for s in statuses if s.success))
            self.assertGreaterEqual(last.keyframe_checks, 1)
            self.assertEqual(last.keyframe_disagreements, 0)
            self.assertEqual(last.keyframe_disagreements_kept, 0)  # none to keep
            # The classical front end without a model file has no confidence file beside one.
            self.assertTrue(math.isnan(last.global_confidence), last.global_confidence)
        tracked = [s for s in self.status if s.success]
        self.assertEqual(len(tracked), self.status[-1].frames_processed)
        self.assertGreaterEqual(len(self.odom), len(tracked) - 1)  # one tf per tracked frame

    def test_f_every_rviz_display_gets_data(self):
        self.assertGreaterEqual(len(self.rviz_topics), 4, self.rviz_topics)
        silent = {t: c for t, c in self.rviz_topics.items() if t not in self.rviz_seen}
        self.assertEqual(silent, {}, "RViz displays (rviz/*.rviz) with no messages in the replay")
        self.assertEqual(self.fixed_frame, "odom")
        self.assertEqual(self.rviz_configs[1], self.rviz_configs[0], "replay.rviz shows other topics than cmhanet.rviz")
        self.assertTrue(self.odom, "no tf from the fixed frame 'odom'")

    def test_g_path_follows_the_odometry_and_the_keyframe_cloud_is_coloured(self):
        self.assertIsNotNone(self.path, "no ~path")
        self.assertEqual(self.path.header.frame_id, "odom")
        odom = {round(m.header.stamp.to_sec(), 4): m for m in self.odom_msgs if m.header.stamp.to_sec() > 0}
        # Every pose of the path is a published odometry pose (of base_link, in odom),
        # and the path is out every 5th pose (latched): all but the last few are in it.
        self.assertGreaterEqual(len(self.path.poses), len(odom) - 5)
        self.assertTrue(odom, "no /odom")
        # The node may publish its first poses before this test's /odom subscriber is
        # connected (the latched path still holds them): those are not checked.
        first_heard = min(odom)
        checked = 0
        for pose in self.path.poses:
            stamp = round(pose.header.stamp.to_sec(), 4)
            if stamp < first_heard:
                continue
            checked += 1
            self.assertIn(stamp, odom)
            p, q = pose.pose.position, odom[stamp].pose.pose.position
            self.assertAlmostEqual(p.x, q.x, places=6)
            self.assertAlmostEqual(p.z, q.z, places=6)
        self.assertGreaterEqual(checked, len(odom) - 5)
        cloud = self.keyframe_cloud
        self.assertIsNotNone(cloud, "no ~keyframe_cloud")
        self.assertEqual(cloud.header.frame_id, "odom")
        self.assertIn("rgb", [f.name for f in cloud.fields])
        self.assertGreater(cloud.width * cloud.height, 20000)  # half resolution of 640x480, valid depth


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "replay", Replay)
