#!/usr/bin/python3
"""rostest (services.test): frames are refused with a reason until base_link ->
camera is on tf; then odom -> base_link starts at initial_pose; ~pause stops
tracking and ~resume restarts it; a covered lens publishes a null odometry
(publish_null_when_lost, rtabmap's convention: identity quaternion, 9999 on the
covariance diagonals); ~reset_to_pose starts again at the given pose and ~reset
back at initial_pose; rtabmap's service names reach the same controls."""
import math
import os
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from cmhanet_ros.msg import RegistrationStatus
from cmhanet_ros.srv import ResetPose
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image
from std_srvs.srv import Empty, Trigger
from tf2_msgs.msg import TFMessage

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_bag import OPTICAL_FRAME, image_msg, info_msg  # noqa: E402
from test_bad_input import shipped  # noqa: E402
from trajectory import matrix  # noqa: E402


class Services(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_services")
        cls.lock = threading.Lock()
        cls.statuses, cls.odom, cls.poses = [], [], {}
        rospy.Subscriber("/cmhanet/status", RegistrationStatus, cls.on_status, queue_size=100)
        rospy.Subscriber("/odom", Odometry, cls.on_odom, queue_size=100)
        rospy.Subscriber("/tf", TFMessage, cls.on_tf, queue_size=100)
        cls.rgb = rospy.Publisher("/rgb/image", Image, queue_size=5)
        cls.info = rospy.Publisher("/rgb/camera_info", CameraInfo, queue_size=5)
        cls.depth = rospy.Publisher("/depth/image", Image, queue_size=5)
        rospy.wait_for_service("/cmhanet/pause", timeout=60)
        deadline = time.time() + 30
        while time.time() < deadline and cls.depth.get_num_connections() == 0:
            time.sleep(0.1)
        cls.frames = {n: shipped(n) for n in (100, 101, 102, 103, 104)}
        cls.static_tf = None

    @classmethod
    def on_status(cls, msg):
        with cls.lock:
            cls.statuses.append(msg)

    @classmethod
    def on_odom(cls, msg):
        with cls.lock:
            cls.odom.append(msg)

    @classmethod
    def on_tf(cls, msg):
        with cls.lock:
            for t in msg.transforms:
                if t.header.frame_id == "odom" and t.child_frame_id == "base_link":
                    cls.poses[t.header.stamp.to_sec()] = matrix(t.transform)

    def send(self, number, covered=False):
        rgb, depth, K = self.frames[number]
        stamp = rospy.Time.now()
        self.info.publish(info_msg(K, rgb.shape[1], rgb.shape[0], stamp))
        self.rgb.publish(image_msg(rgb, "rgb8", stamp))
        self.depth.publish(image_msg(np.zeros_like(depth) if covered else depth, "16UC1", stamp))
        return stamp

    def status_for(self, stamp, timeout=20.0):
        deadline = time.time() + timeout
        while time.time() < deadline:
            with self.lock:
                found = [s for s in self.statuses if s.header.stamp == stamp]
            if found:
                return found[-1]
            time.sleep(0.05)
        return None

    def test_controls(self):
        # 1. No base_link -> camera on tf yet: refused, and the reason says what to publish.
        s = self.status_for(self.send(100))
        self.assertIsNotNone(s)
        self.assertFalse(s.success)
        self.assertIn("base_link", s.message)
        self.assertIn("tf", s.message)

        # 2. With the extrinsic: odom -> base_link starts at initial_pose (0.5 m along x).
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id, t.child_frame_id = "base_link", OPTICAL_FRAME
        t.transform.rotation.x, t.transform.rotation.y = -0.5, 0.5
        t.transform.rotation.z, t.transform.rotation.w = -0.5, 0.5
        self.__class__.static_tf = tf2_ros.StaticTransformBroadcaster()
        self.static_tf.sendTransform(t)
        time.sleep(1.0)
        stamp = self.send(100)
        s = self.status_for(stamp)
        self.assertTrue(s and s.success, s.message if s else "no status")
        time.sleep(0.5)
        first = self.poses[stamp.to_sec()]
        self.assertAlmostEqual(first[0, 3], 0.5, places=6)
        self.assertLess(np.abs(first[:3, :3] - np.eye(3)).max(), 1e-6)
        time.sleep(0.3)
        self.assertTrue(self.status_for(self.send(101)).success)

        # 3. Paused: a frame gets no status; resumed: the next one is tracked.
        rospy.ServiceProxy("/cmhanet/pause", Empty)()
        paused = self.send(102)
        self.assertIsNone(self.status_for(paused, timeout=2.0))
        rospy.ServiceProxy("/cmhanet/resume", Empty)()
        self.assertTrue(self.status_for(self.send(103)).success)
        # rtabmap's names for the same.
        rospy.ServiceProxy("/cmhanet/pause_odom", Empty)()
        self.assertIsNone(self.status_for(self.send(102), timeout=2.0))
        rospy.ServiceProxy("/cmhanet/resume_odom", Empty)()
        self.assertTrue(self.status_for(self.send(103)).success)

        # 4. A covered lens while tracking: LOST, no tf, and a null odometry message.
        time.sleep(0.3)
        lost = self.send(103, covered=True)
        s = self.status_for(lost)
        self.assertFalse(s.success)
        self.assertEqual(s.state, RegistrationStatus.LOST)
        time.sleep(0.5)
        with self.lock:
            null = [m for m in self.odom if m.header.stamp == lost]
        self.assertEqual(len(null), 1)
        self.assertEqual(null[0].pose.pose.orientation.w, 1.0)  # a valid quaternion ...
        self.assertEqual([null[0].pose.covariance[k * 7] for k in range(6)], [9999.0] * 6)  # ... of no weight
        self.assertEqual([null[0].twist.covariance[k * 7] for k in range(6)], [9999.0] * 6)
        self.assertNotIn(lost.to_sec(), self.poses)

        # 5. reset_to_pose: the next frame is the origin, at the given pose.
        res = rospy.ServiceProxy("/cmhanet/reset_to_pose", ResetPose)(1.0, 2.0, 0.0, 0.0, 0.0, math.pi / 2)
        self.assertTrue(res.success, res.message)
        self.assertFalse(rospy.ServiceProxy("/cmhanet/reset_to_pose", ResetPose)(
            float("nan"), 0, 0, 0, 0, 0).success)
        huge = rospy.ServiceProxy("/cmhanet/reset_to_pose", ResetPose)(1e308, 0, 0, 0, 0, 0)
        self.assertFalse(huge.success)
        self.assertIn("1e6 m", huge.message)
        stamp = self.send(104)
        self.assertTrue(self.status_for(stamp).success)
        time.sleep(0.5)
        pose = self.poses[stamp.to_sec()]
        self.assertAlmostEqual(pose[0, 3], 1.0, places=6)
        self.assertAlmostEqual(pose[1, 3], 2.0, places=6)
        self.assertAlmostEqual(pose[1, 0], 1.0, places=6)  # base x now points along odom y

        # 6. reset (and rtabmap's reset_odom): back at initial_pose, not at the last reset_to_pose.
        for service, kind in (("/cmhanet/reset", None), ("/cmhanet/reset_odom", Empty)):
            if kind is None:
                self.assertTrue(rospy.ServiceProxy(service, Trigger)().success)
            else:
                rospy.ServiceProxy(service, kind)()
            time.sleep(0.3)
            stamp = self.send(100)
            self.assertTrue(self.status_for(stamp).success, service)
            time.sleep(0.5)
            pose = self.poses[stamp.to_sec()]
            self.assertAlmostEqual(pose[0, 3], 0.5, places=6, msg=service)
            self.assertAlmostEqual(pose[1, 3], 0.0, places=6, msg=service)
        # reset_odom_to_pose: rtabmap's name for reset_to_pose.
        self.assertTrue(rospy.ServiceProxy("/cmhanet/reset_odom_to_pose", ResetPose)(0, 3.0, 0, 0, 0, 0).success)
        time.sleep(0.3)
        stamp = self.send(101)
        self.assertTrue(self.status_for(stamp).success)
        time.sleep(0.5)
        self.assertAlmostEqual(self.poses[stamp.to_sec()][1, 3], 3.0, places=6)


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "services", Services)
