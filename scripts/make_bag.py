#!/usr/bin/python3
"""Writes a rosbag from a 7-Scenes-layout folder (default: the shipped frames):
rgb8 Image, 16UC1 depth Image and CameraInfo at --rate Hz on openni2-style
topics, and the ground-truth camera pose on /tf as gt_world -> gt_camera (a
tree of its own, so it never mixes with the node's odom -> camera).

--first/--last pick a range of frame numbers; --cover AT,COUNT,SKIP makes a
stress bag: from the AT-th frame written, COUNT frames with every depth pixel 0
(the lens covered; colour and ground truth as recorded), then the recording
goes on SKIP frames later than where it was covered (the camera moved meanwhile).
--compressed writes image_transport's compressed topics instead of raw images:
JPEG colour on <rgb>/compressed, PNG depth with compressedDepth's 12-byte header
on <depth>/compressedDepth (as a RealSense is usually recorded)."""
import argparse
import glob
import io
import os
import re
import struct

import numpy as np
import rosbag
import rospy
from geometry_msgs.msg import TransformStamped
from PIL import Image as PilImage
from sensor_msgs.msg import CameraInfo, CompressedImage, Image
from tf2_msgs.msg import TFMessage

OPTICAL_FRAME = "camera_rgb_optical_frame"
START = 1000.0  # seconds: bag time of the first frame


def frame_numbers(folder):
    names = glob.glob(os.path.join(folder, "frame-*.depth.png"))
    return sorted(int(re.search(r"frame-(\d+)", n).group(1)) for n in names)


def stamp_of(index, rate):
    return rospy.Time.from_sec(START + index / rate)


def image_msg(array, encoding, stamp):
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = OPTICAL_FRAME
    msg.height, msg.width = array.shape[:2]
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = array.strides[0]
    msg.data = array.tobytes()
    return msg


def compressed_msg(array, stamp, fmt, codec, prefix=b"", **options):
    """CompressedImage of `array` encoded by PIL as `codec`, after `prefix`."""
    msg = CompressedImage()
    msg.header.stamp = stamp
    msg.header.frame_id = OPTICAL_FRAME
    msg.format = fmt
    out = io.BytesIO()
    PilImage.fromarray(array).save(out, format=codec, **options)
    msg.data = prefix + out.getvalue()
    return msg


def compressed_colour_msg(array, stamp):
    return compressed_msg(array, stamp, "rgb8; jpeg compressed bgr8", "JPEG", quality=90)


def compressed_depth_msg(depth_mm, stamp):
    # compressedDepth's ConfigHeader (format, depthQuantA, depthQuantB), then the PNG.
    return compressed_msg(depth_mm.astype(np.uint16), stamp, "16UC1; compressedDepth png", "PNG",
                          prefix=struct.pack("<iff", 0, 0.0, 0.0))


def info_msg(K, width, height, stamp):
    msg = CameraInfo()
    msg.header.stamp = stamp
    msg.header.frame_id = OPTICAL_FRAME
    msg.width, msg.height = width, height
    msg.distortion_model = "plumb_bob"
    msg.D = [0.0] * 5
    msg.K = [K[0, 0], 0.0, K[0, 2], 0.0, K[1, 1], K[1, 2], 0.0, 0.0, 1.0]
    msg.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.P = [K[0, 0], 0.0, K[0, 2], 0.0, 0.0, K[1, 1], K[1, 2], 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


def pose_msg(pose, stamp):
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = "gt_world"
    t.child_frame_id = "gt_camera"
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = pose[:3, 3]
    R = pose[:3, :3]
    # Rotation matrix -> quaternion (R is orthonormal, trace branch is enough for KinectFusion poses
    # except near 180 deg; use the robust form).
    w = np.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = np.copysign(np.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    n = np.linalg.norm([w, x, y, z])
    t.transform.rotation.w, t.transform.rotation.x = w / n, x / n
    t.transform.rotation.y, t.transform.rotation.z = y / n, z / n
    return TFMessage([t])


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", default=os.path.join(here, "..", "test", "data"))
    parser.add_argument("--out", required=True)
    parser.add_argument("--rate", type=float, default=30.0)
    parser.add_argument("--camera", default="camera")
    parser.add_argument("--first", type=int, default=None, help="first frame number")
    parser.add_argument("--last", type=int, default=None, help="last frame number")
    parser.add_argument("--cover", default="", help="AT,COUNT,SKIP: a covered lens, then a jump (see above)")
    parser.add_argument("--compressed", action="store_true", help="compressed / compressedDepth topics")
    args = parser.parse_args()

    K = np.loadtxt(os.path.join(args.frames, "camera-intrinsics.txt"))
    numbers = [n for n in frame_numbers(args.frames)
               if (args.first is None or n >= args.first) and (args.last is None or n <= args.last)]
    covered = set()
    if args.cover:
        at, count, skip = (int(v) for v in args.cover.split(","))
        covered = {numbers[i] for i in range(at, at + count)}
        # Covered frames keep their own content; after them the camera is SKIP frames on.
        numbers = numbers[:at + count] + numbers[at + skip:]
    rgb_topic = f"/{args.camera}/rgb/image_raw"
    info_topic = f"/{args.camera}/rgb/camera_info"
    depth_topic = f"/{args.camera}/depth_registered/image_raw"
    tmp = args.out + ".tmp"
    with rosbag.Bag(tmp, "w") as bag:
        for index, number in enumerate(numbers):
            base = os.path.join(args.frames, f"frame-{number:06d}")
            stamp = stamp_of(index, args.rate)
            rgb = np.asarray(PilImage.open(base + ".color.jpg").convert("RGB"))
            depth = np.asarray(PilImage.open(base + ".depth.png")).astype("<u2")
            if number in covered:
                depth = np.zeros_like(depth)
            pose = np.loadtxt(base + ".pose.txt")
            if args.compressed:
                bag.write(rgb_topic + "/compressed", compressed_colour_msg(rgb, stamp), stamp)
                bag.write(depth_topic + "/compressedDepth", compressed_depth_msg(depth, stamp), stamp)
            else:
                bag.write(rgb_topic, image_msg(rgb, "rgb8", stamp), stamp)
                bag.write(depth_topic, image_msg(depth, "16UC1", stamp), stamp)
            bag.write(info_topic, info_msg(K, rgb.shape[1], rgb.shape[0], stamp), stamp)
            bag.write("/tf", pose_msg(pose, stamp), stamp)
    os.replace(tmp, args.out)
    if covered:
        print(f"covered lens (depth 0): frames {min(covered)}-{max(covered)}, then from frame "
              f"{numbers[numbers.index(max(covered)) + 1]} on")
    print(f"wrote {args.out}: {len(numbers)} frames ({numbers[0]}-{numbers[-1]}) at {args.rate} Hz on "
          f"{rgb_topic}, {info_topic}, {depth_topic}; ground truth on /tf gt_world -> gt_camera")


if __name__ == "__main__":
    main()
