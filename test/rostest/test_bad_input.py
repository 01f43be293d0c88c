#!/usr/bin/python3
"""rostest (e): wrong encodings, missing camera_info, empty depth, a step that
wraps in 32 bits or that cv::Mat refuses, a 1x1 image, stamp 0, an empty or
malformed frame_id, a driver's frame that frame_id "" would take over, unknown
keyframe ids and NaN or non-unit initial guesses leave the node alive with a
status that says why."""
import os
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
from cmhanet_ros.msg import RegistrationStatus
from cmhanet_ros.srv import AddKeyframe, Register
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
from sensor_msgs.msg import CameraInfo, Image
from tf2_msgs.msg import TFMessage
import tf2_ros

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
from make_bag import image_msg, info_msg  # noqa: E402
from PIL import Image as PilImage  # noqa: E402

DATA = os.path.join(ROOT, "test", "data")


def shipped(number):
    base = os.path.join(DATA, f"frame-{number:06d}")
    rgb = np.asarray(PilImage.open(base + ".color.jpg").convert("RGB"))
    depth = np.asarray(PilImage.open(base + ".depth.png")).astype("<u2")
    return rgb, depth, np.loadtxt(os.path.join(DATA, "camera-intrinsics.txt"))


class BadInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_bad_input")
        cls.statuses = []
        cls.diagnostics = []
        rospy.Subscriber("/cmhanet/status", RegistrationStatus, cls.statuses.append, queue_size=100)
        rospy.Subscriber("/diagnostics", DiagnosticArray, cls.diagnostics.append, queue_size=20)
        cls.rgb = rospy.Publisher("/rgb/image", Image, queue_size=5)
        cls.info = rospy.Publisher("/rgb/camera_info", CameraInfo, queue_size=5)
        cls.depth = rospy.Publisher("/depth/image", Image, queue_size=5)
        rospy.wait_for_service("/cmhanet/add_keyframe", timeout=60)
        deadline = time.time() + 30
        while time.time() < deadline and cls.depth.get_num_connections() == 0:
            time.sleep(0.1)
        cls.frames = {n: shipped(n) for n in (100, 110)}

    def send(self, rgb, depth, K=None, send_info=True):
        stamp = rospy.Time.now()
        if send_info:
            K = self.frames[100][2] if K is None else K
            self.info.publish(info_msg(K, rgb.width, rgb.height, stamp))
        rgb.header.stamp = depth.header.stamp = stamp
        self.rgb.publish(rgb)
        self.depth.publish(depth)

    def wait_for(self, predicate, timeout=30.0):
        deadline = time.time() + timeout
        while time.time() < deadline:
            for s in list(self.statuses):
                if predicate(s):
                    return s
            time.sleep(0.05)
        self.fail("no matching status; last: " + "; ".join(s.message for s in self.statuses[-3:]))

    def good(self, number):
        rgb, depth, _ = self.frames[number]
        return image_msg(rgb, "rgb8", rospy.Time.now()), image_msg(depth, "16UC1", rospy.Time.now())

    def test_1_wrong_depth_encoding(self):
        rgb, _ = self.good(100)
        wrong = image_msg(self.frames[100][0], "rgb8", rospy.Time.now())  # colour sent as depth
        self.statuses.clear()
        self.send(rgb, wrong)
        s = self.wait_for(lambda s: "depth/image.encoding" in s.message)
        self.assertFalse(s.success)
        self.assertIn("16UC1", s.message)
        self.assertGreaterEqual(s.frames_rejected, 1)

    def test_2_empty_depth(self):
        rgb, _ = self.good(100)
        zeros = image_msg(np.zeros((480, 640), "<u2"), "16UC1", rospy.Time.now())
        self.statuses.clear()
        self.send(rgb, zeros)
        s = self.wait_for(lambda s: "no valid pixel" in s.message)
        self.assertFalse(s.success)

    def test_3_uncalibrated_camera_info(self):
        rgb, depth = self.good(100)
        self.statuses.clear()
        self.send(rgb, depth, K=np.zeros((3, 3)))
        s = self.wait_for(lambda s: "rgb/camera_info.K" in s.message)
        self.assertIn("not calibrated", s.message)

    def test_4_missing_camera_info(self):
        self.statuses.clear()
        deadline = time.time() + 6.0  # warn_period is 2 s
        while time.time() < deadline:
            rgb, depth = self.good(100)
            self.send(rgb, depth, send_info=False)
            time.sleep(0.1)
        s = self.wait_for(lambda s: "rgb/camera_info" in s.message and "nothing" in s.message, timeout=10)
        self.assertFalse(s.success)

    def test_5_unknown_keyframe_id(self):
        register = rospy.ServiceProxy("/cmhanet/register", Register)
        res = register(source_id=12345, target_id=0)
        self.assertFalse(res.success)
        self.assertIn("unknown keyframe id", res.message)

    def test_0_unloadable_model_falls_back_to_classical(self):
        deadline = time.time() + 20
        values = {}
        while time.time() < deadline and "model problem" not in values:
            for msg in list(self.diagnostics):
                for status in msg.status:
                    values.update({kv.key: kv.value for kv in status.values})
            time.sleep(0.2)
        self.assertIn("/nonexistent/cmhanet.pt", values.get("model problem", ""))
        self.assertIn("does not exist", values["model problem"])
        self.assertEqual(values["front end"], "classical")

    def test_5a_step_that_wraps_in_32_bits(self):
        """64 x 64 with step 2^26 + 128: step x height wraps to the 8192 bytes sent."""
        rgb, depth = self.good(100)
        rgb.width = rgb.height = depth.width = depth.height = 64
        rgb.step = (1 << 26) + 128
        rgb.data = bytes(8192)
        depth.step = 128
        depth.data = bytes(128 * 64)
        self.statuses.clear()
        self.send(rgb, depth, K=np.array([[60.0, 0, 32], [0, 60.0, 32], [0, 0, 1]]))
        s = self.wait_for(lambda s: "rgb/image.data" in s.message)
        self.assertIn("fewer than step x height", s.message)

    def test_5b_stamp_zero_is_refused(self):
        rgb, depth = self.good(100)
        self.statuses.clear()
        stamp = rospy.Time(0)
        self.info.publish(info_msg(self.frames[100][2], rgb.width, rgb.height, stamp))
        rgb.header.stamp = depth.header.stamp = stamp
        self.rgb.publish(rgb)
        self.depth.publish(depth)
        self.wait_for(lambda s: "stamp is 0" in s.message)

    def refused_in_frame(self, frame_id, words):
        """A good frame sent in `frame_id` gets a status holding `words`."""
        rgb, depth = self.good(100)
        rgb.header.frame_id = depth.header.frame_id = frame_id
        self.statuses.clear()
        self.send(rgb, depth)
        return self.wait_for(lambda s: words in s.message)

    def test_5c_empty_frame_id_is_refused(self):
        self.refused_in_frame("", "frame_id is empty")

    def test_5d_depth_step_that_cv_mat_refuses(self):
        """2 x width + 1 bytes a row: cv_bridge's cv::Mat threw and the manager aborted."""
        rgb, depth = self.good(100)
        depth.step = 2 * depth.width + 1
        depth.data = bytes(depth.step * depth.height)
        self.statuses.clear()
        self.send(rgb, depth)
        s = self.wait_for(lambda s: "depth/image.step" in s.message)
        self.assertIn("not a multiple", s.message)

    def test_5e_one_pixel_image(self):
        rgb = image_msg(np.zeros((1, 1, 3), np.uint8), "rgb8", rospy.Time.now())
        depth = image_msg(np.full((1, 1), 1000, "<u2"), "16UC1", rospy.Time.now())
        self.statuses.clear()
        self.send(rgb, depth)
        s = self.wait_for(lambda s: "smaller than" in s.message)
        self.assertGreaterEqual(s.frames_rejected, 1)

    def test_5f_malformed_frame_id(self):
        self.refused_in_frame("/bad frame//x", "rgb/image.header.frame_id")

    def test_5g_a_drivers_frame_is_not_taken_over(self):
        """frame_id "": the image's frame moves under odom, unless tf already gives it another parent."""
        published = []
        sub = rospy.Subscriber("/tf", TFMessage,
                               lambda m: published.extend(t.child_frame_id for t in m.transforms), queue_size=50)
        t = tf2_ros.StaticTransformBroadcaster()
        static = TransformStamped()
        static.header.stamp = rospy.Time.now()
        static.header.frame_id, static.child_frame_id = "driver_link", "driver_optical_frame"
        static.transform.rotation.w = 1.0
        t.sendTransform(static)
        time.sleep(1.0)
        s = self.refused_in_frame("driver_optical_frame", "already has the parent 'driver_link'")
        self.assertFalse(s.success)
        time.sleep(0.5)
        sub.unregister()
        self.assertNotIn("driver_optical_frame", published)

    def test_6_still_registers_good_frames(self):
        self.statuses.clear()
        for number in (100, 110):
            rgb, depth = self.good(number)
            self.send(rgb, depth)
            time.sleep(1.5)  # let the worker take each frame (newest-frame policy)
        s = self.wait_for(lambda s: s.success and s.inliers > 0, timeout=30)
        self.assertEqual(s.state, RegistrationStatus.TRACKING)
        add = rospy.ServiceProxy("/cmhanet/add_keyframe", AddKeyframe)
        self.assertTrue(add().success)

    def test_7_register_refuses_a_nan_or_non_unit_guess(self):
        add = rospy.ServiceProxy("/cmhanet/add_keyframe", AddKeyframe)
        first, second = add(), add()
        self.assertTrue(first.success and second.success, first.message + second.message)
        register = rospy.ServiceProxy("/cmhanet/register", Register)
        guess = Transform(translation=Vector3(float("nan"), 0, 0), rotation=Quaternion(0, 0, 0, 1))
        res = register(source_id=first.id, target_id=second.id, use_initial_guess=True, initial_guess=guess)
        self.assertFalse(res.success)
        self.assertIn("NaN", res.message)
        guess = Transform(translation=Vector3(0, 0, 0), rotation=Quaternion(0, 0, 0, 0))
        res = register(source_id=first.id, target_id=second.id, use_initial_guess=True, initial_guess=guess)
        self.assertFalse(res.success)
        self.assertIn("unit quaternion", res.message)
        res = register(source_id=first.id, target_id=second.id)  # and the store still answers
        self.assertTrue(res.success, res.message)


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "bad_input", BadInput)
