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
on <depth>/compressedDepth (as a RealSense is usually recorded).
--unregistered writes depth as a sensor with depth_registration:=false gives it:
the recorded depth re-rendered into a depth camera of its own (320x240, other
intrinsics, 2.5 cm to the side and turned 1 degree) on /<camera>/depth/image_raw
and /<camera>/depth/camera_info in camera_depth_optical_frame, and the
colour <- depth transform latched on /tf_static.
--round-trip goes there and back: the even-numbered frames of the range forward, then
the odd-numbered ones backward, so the camera returns to where it started on real
frames that are not the ones it left (a loop for loop closing)."""
import argparse
import glob
import io
import os
import re
import struct
import sys

import numpy as np
import rosbag
import rospy
from geometry_msgs.msg import TransformStamped
from PIL import Image as PilImage
from sensor_msgs.msg import CameraInfo, CompressedImage, Image
from tf2_msgs.msg import TFMessage

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from trajectory import quaternion_from_matrix  # noqa: E402

OPTICAL_FRAME = "camera_rgb_optical_frame"
DEPTH_FRAME = "camera_depth_optical_frame"
# The unregistered depth camera: its intrinsics (320x240) and colour <- depth.
DEPTH_K = np.array([[290.0, 0.0, 161.0], [0.0, 292.0, 118.0], [0.0, 0.0, 1.0]])
DEPTH_SIZE = (320, 240)
DEPTH_YAW = np.radians(1.0)
T_COLOR_DEPTH = np.array([[np.cos(DEPTH_YAW), 0.0, np.sin(DEPTH_YAW), -0.025], [0.0, 1.0, 0.0, 0.0],
                          [-np.sin(DEPTH_YAW), 0.0, np.cos(DEPTH_YAW), 0.0], [0.0, 0.0, 0.0, 1.0]])
START = 1000.0  # seconds: bag time of the first frame


def frame_numbers(folder):
    names = glob.glob(os.path.join(folder, "frame-*.depth.png"))
    return sorted(int(re.search(r"frame-(\d+)", n).group(1)) for n in names)


def stamp_of(index, rate):
    return rospy.Time.from_sec(START + index / rate)


def image_msg(array, encoding, stamp, frame=OPTICAL_FRAME):
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = frame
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


def info_msg(K, width, height, stamp, frame=OPTICAL_FRAME):
    msg = CameraInfo()
    msg.header.stamp = stamp
    msg.header.frame_id = frame
    msg.width, msg.height = width, height
    msg.distortion_model = "plumb_bob"
    msg.D = [0.0] * 5
    msg.K = [K[0, 0], 0.0, K[0, 2], 0.0, K[1, 1], K[1, 2], 0.0, 0.0, 1.0]
    msg.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.P = [K[0, 0], 0.0, K[0, 2], 0.0, 0.0, K[1, 1], K[1, 2], 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


def render_depth_camera(depth_mm, K):
    """The colour-registered depth seen by the depth camera (DEPTH_K, T_COLOR_DEPTH):
    every pixel moved into it and splatted, the nearest surface kept."""
    v, u = np.nonzero(depth_mm)
    z = depth_mm[v, u].astype(np.float64) / 1000.0
    points = np.stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z, np.ones_like(z)])
    d = np.linalg.inv(T_COLOR_DEPTH) @ points
    front = d[2] > 0.1
    d = d[:, front]
    ud = np.round(DEPTH_K[0, 0] * d[0] / d[2] + DEPTH_K[0, 2]).astype(int)
    vd = np.round(DEPTH_K[1, 1] * d[1] / d[2] + DEPTH_K[1, 2]).astype(int)
    inside = (ud >= 0) & (ud < DEPTH_SIZE[0]) & (vd >= 0) & (vd < DEPTH_SIZE[1])
    ud, vd, zd = ud[inside], vd[inside], d[2, inside]
    order = np.argsort(-zd)  # far first: the nearest write to a pixel is the last
    out = np.zeros((DEPTH_SIZE[1], DEPTH_SIZE[0]), dtype="<u2")
    out[vd[order], ud[order]] = np.round(zd[order] * 1000.0).astype("<u2")
    return out


def transform_msg(T, parent, child, stamp):
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = T[:3, 3]
    # KinectFusion poses come near a half turn: the robust form.
    q = t.transform.rotation
    q.x, q.y, q.z, q.w = quaternion_from_matrix(T[:3, :3])
    return t


def pose_msg(pose, stamp):
    return TFMessage([transform_msg(pose, "gt_world", "gt_camera", stamp)])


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
    parser.add_argument("--unregistered", action="store_true", help="depth in a camera of its own (see above)")
    parser.add_argument("--round-trip", action="store_true", help="even frames forward, odd frames back (see above)")
    args = parser.parse_args()

    K = np.loadtxt(os.path.join(args.frames, "camera-intrinsics.txt"))
    numbers = [n for n in frame_numbers(args.frames)
               if (args.first is None or n >= args.first) and (args.last is None or n <= args.last)]
    if args.round_trip:
        numbers = [n for n in numbers if n % 2 == 0] + [n for n in reversed(numbers) if n % 2 == 1]
    covered = set()
    if args.cover:
        at, count, skip = (int(v) for v in args.cover.split(","))
        covered = {numbers[i] for i in range(at, at + count)}
        # Covered frames keep their own content; after them the camera is SKIP frames on.
        numbers = numbers[:at + count] + numbers[at + skip:]
    rgb_topic = f"/{args.camera}/rgb/image_raw"
    info_topic = f"/{args.camera}/rgb/camera_info"
    depth_topic = f"/{args.camera}/depth_registered/image_raw"
    if args.unregistered:
        depth_topic = f"/{args.camera}/depth/image_raw"
        depth_info_topic = f"/{args.camera}/depth/camera_info"
    tmp = args.out + ".tmp"
    with rosbag.Bag(tmp, "w") as bag:
        if args.unregistered:
            first = stamp_of(0, args.rate)
            static = TFMessage([transform_msg(T_COLOR_DEPTH, OPTICAL_FRAME, DEPTH_FRAME, first)])
            # Latched, as a driver's static publisher is: rosbag play latches it again.
            header = {"callerid": "/make_bag", "topic": "/tf_static", "type": static._type,
                      "md5sum": static._md5sum, "message_definition": static._full_text, "latching": "1"}
            bag.write("/tf_static", static, first, connection_header=header)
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
            elif args.unregistered:
                bag.write(rgb_topic, image_msg(rgb, "rgb8", stamp), stamp)
                bag.write(depth_topic, image_msg(render_depth_camera(depth, K), "16UC1", stamp, DEPTH_FRAME), stamp)
                bag.write(depth_info_topic, info_msg(DEPTH_K, *DEPTH_SIZE, stamp, DEPTH_FRAME), stamp)
            else:
                bag.write(rgb_topic, image_msg(rgb, "rgb8", stamp), stamp)
                bag.write(depth_topic, image_msg(depth, "16UC1", stamp), stamp)
            bag.write(info_topic, info_msg(K, rgb.shape[1], rgb.shape[0], stamp), stamp)
            bag.write("/tf", pose_msg(pose, stamp), stamp)
    os.replace(tmp, args.out)
    if covered:
        print(f"covered lens (depth 0): frames {min(covered)}-{max(covered)}, then from frame "
              f"{numbers[numbers.index(max(covered)) + 1]} on")
    span = "-".join(str(n) for n in dict.fromkeys([numbers[0], max(numbers), numbers[-1]]))  # there and back: 3
    print(f"wrote {args.out}: {len(numbers)} frames ({span}) at {args.rate} Hz on "
          f"{rgb_topic}, {info_topic}, {depth_topic}; ground truth on /tf gt_world -> gt_camera")


if __name__ == "__main__":
    main()
