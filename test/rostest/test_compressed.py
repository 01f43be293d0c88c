#!/usr/bin/python3
"""rostest (compressed.test): a bag with only compressed / compressedDepth image
topics is decoded by the node and tracked like the raw one. Before the bag
plays, messages whose PNG or JPEG header claims 60000 x 60000 pixels (a few
hundred bytes; OpenCV threw from imdecode and the manager aborted) and a
truncated JPEG are refused by name, and the node goes on."""
import io
import struct
import time
import unittest

import numpy as np
import rospy
import rostest
from PIL import Image as PilImage
from sensor_msgs.msg import CompressedImage

from track_recorder import TrackRecorder


def encoded(array, fmt):
    out = io.BytesIO()
    PilImage.fromarray(array).save(out, fmt)
    return bytearray(out.getvalue())


def lying_messages():
    """(topic, message, expected words) for each bad message."""
    grey = np.zeros((48, 64), np.uint8)
    png = encoded(grey, "PNG")
    png[16:24] = struct.pack(">II", 60000, 60000)
    jpeg = encoded(np.zeros((48, 64, 3), np.uint8), "JPEG")
    sof = jpeg.index(b"\xff\xc0")
    jpeg[sof + 5:sof + 9] = struct.pack(">HH", 60000, 60000)
    depth = encoded(np.zeros((48, 64), np.uint16), "PNG")
    depth[16:24] = struct.pack(">II", 60000, 60000)
    truncated = encoded(np.zeros((480, 640, 3), np.uint8), "JPEG")[:300]
    colour, depth_topic = "/camera/rgb/image_raw/compressed", "/camera/depth_registered/image_raw/compressedDepth"
    return [(colour, CompressedImage(format="png", data=bytes(png)), "60000x60000"),
            (colour, CompressedImage(format="jpeg", data=bytes(jpeg)), "60000x60000"),
            (depth_topic, CompressedImage(format="16UC1; compressedDepth png", data=bytes(12) + bytes(depth)),
             "60000x60000"),
            (colour, CompressedImage(format="jpeg", data=bytes(truncated)), "truncated")]

CAMERA = "camera_rgb_optical_frame"
MAX_TRANSLATION_M = 0.08  # as test_replay.py: the ground truth's own offset on these frames


class Compressed(unittest.TestCase):
    def test_decoded_and_tracked(self):
        rospy.init_node("test_compressed")
        run = TrackRecorder(CAMERA)
        bad = lying_messages()
        publishers = {topic: rospy.Publisher(topic, CompressedImage, queue_size=5) for topic, _, _ in bad}
        deadline = time.time() + 30
        while time.time() < deadline and any(p.get_num_connections() == 0 for p in publishers.values()):
            time.sleep(0.1)
        for k, (topic, msg, _) in enumerate(bad):
            msg.header.stamp = rospy.Time(1 + k)
            publishers[topic].publish(msg)
            time.sleep(0.2)
        run.wait_until_quiet()
        self.assertTrue(run.statuses, "no status: the compressed topics were not decoded")
        refused = [s.message for s in run.statuses if s.header.stamp.to_sec() < 10]
        for topic, _, words in bad:
            self.assertTrue(any(topic in m and words in m for m in refused), (topic, words, refused))
        self.assertEqual(run.statuses[-1].frames_rejected, len(bad),
                         [s.message for s in run.statuses if not s.success][:6])
        self.assertGreaterEqual(len([s for s in run.statuses if s.success]), 30)
        errors = run.errors()
        self.assertGreaterEqual(len(errors), 30)
        self.assertLess(max(e[2] for e in errors), MAX_TRANSLATION_M)


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "compressed", Compressed)
