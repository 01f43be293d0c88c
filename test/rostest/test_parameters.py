#!/usr/bin/python3
"""rostest (parameters.test): each bad parameter is refused by name in the
diagnostics and keeps its default; the good ones around it are taken (frame_id,
odom_frame_id), the misspelt one is named, and the node tracks a good frame,
its camera placed on the base by scripts/static_transform.py."""
import sys
import os
import time
import unittest

import rospy
import rostest
from cmhanet_ros.msg import RegistrationStatus
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import CameraInfo, Image
from tf2_msgs.msg import TFMessage

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_bag import OPTICAL_FRAME, image_msg, info_msg  # noqa: E402
from test_bad_input import shipped  # noqa: E402

BASE = "base_checked"
REFUSED = ["max_keyframes", "initial_pose", "topic_queue_size", "estimator", "lost_retry_seconds", "threads",
           "voxel", "icp_voxel", "depth_min/depth_max", "sync_queue_size", "approx_sync_max_interval",
           "keyframe_delta_trans", "keyframe_delta_angle", "wait_for_transform_duration", "min_overlap", "max_rmse"]


class Parameters(unittest.TestCase):
    def test_each_bad_parameter_alone_keeps_its_default(self):
        rospy.init_node("test_parameters")
        values, tf_parents, statuses = {}, set(), []
        rospy.Subscriber("/diagnostics", DiagnosticArray,
                         lambda m: [values.update({kv.key: kv.value for kv in s.values}) for s in m.status
                                    if "cmhanet" in s.name], queue_size=20)
        rospy.Subscriber("/tf", TFMessage, lambda m: tf_parents.update(
            t.header.frame_id for t in m.transforms if t.child_frame_id == BASE), queue_size=20)
        rospy.Subscriber("/cmhanet/status", RegistrationStatus, statuses.append, queue_size=20)
        deadline = time.time() + 30
        while time.time() < deadline and "parameters refused" not in values:
            time.sleep(0.2)
        problems = [v for k, v in values.items() if k.startswith("parameter problem ")]
        self.assertEqual(int(values["parameters refused"]), len(REFUSED), problems)
        for name in REFUSED:
            self.assertTrue(any(p.startswith(name + ":") for p in problems), (name, problems))
        self.assertTrue(any("keeping the default 100" in p for p in problems if p.startswith("max_keyframes")))
        self.assertIn("frame_idd", values["parameters not this node's (ignored)"])
        self.assertEqual(values["moving frame"], BASE)
        self.assertEqual(values["odom frame"], "odom_checked")

        rgb_pub = rospy.Publisher("/rgb/image", Image, queue_size=5)
        info_pub = rospy.Publisher("/rgb/camera_info", CameraInfo, queue_size=5)
        depth_pub = rospy.Publisher("/depth/image", Image, queue_size=5)
        deadline = time.time() + 30
        while time.time() < deadline and depth_pub.get_num_connections() == 0:
            time.sleep(0.1)
        rgb, depth, K = shipped(100)
        stamp = rospy.Time.now()
        info_pub.publish(info_msg(K, rgb.shape[1], rgb.shape[0], stamp))
        rgb_pub.publish(image_msg(rgb, "rgb8", stamp))
        depth_pub.publish(image_msg(depth, "16UC1", stamp))
        deadline = time.time() + 30
        while time.time() < deadline and not any(s.header.stamp == stamp for s in statuses):
            time.sleep(0.1)
        mine = [s for s in statuses if s.header.stamp == stamp]
        self.assertTrue(mine and mine[-1].success, [s.message for s in statuses])
        time.sleep(0.5)
        self.assertEqual(tf_parents, {"odom_checked"})
        # odom is where the base was at the first frame: z up, the camera looking along x.
        from tf2_ros import Buffer, TransformListener
        buffer = Buffer()
        TransformListener(buffer)
        t = buffer.lookup_transform(BASE, OPTICAL_FRAME, rospy.Time(0), rospy.Duration(5.0))
        self.assertAlmostEqual(t.transform.translation.z, 0.5, places=6)
        self.assertAlmostEqual(abs(t.transform.rotation.w), 0.5, places=6)


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "parameters", Parameters)
