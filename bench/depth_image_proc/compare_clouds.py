#!/usr/bin/python3
"""Compares the clouds of depth_image_proc's point_cloud_xyzrgb (/dip/points) and
ours (/ours/points) frame by frame: valid pixels, coordinates, colours."""
import time

import numpy as np
import rospy
import sensor_msgs.point_cloud2 as pc2
from sensor_msgs.msg import PointCloud2

clouds = {"dip": {}, "ours": {}}


def keep(name):
    def on_cloud(msg):
        xyz = np.array(list(pc2.read_points(msg, field_names=("x", "y", "z"), skip_nans=False)), dtype=np.float32)
        rgb = np.array(list(pc2.read_points(msg, field_names=("rgb",), skip_nans=False)), dtype=np.float32)
        clouds[name][round(msg.header.stamp.to_sec(), 4)] = (msg.width, msg.height, msg.header.frame_id, xyz,
                                                             rgb.view(np.uint32).ravel())
    return on_cloud


def main():
    rospy.init_node("compare_clouds")
    rospy.Subscriber("/dip/points", PointCloud2, keep("dip"), queue_size=50)
    rospy.Subscriber("/ours/points", PointCloud2, keep("ours"), queue_size=50)
    deadline = time.time() + 45
    while time.time() < deadline and not rospy.is_shutdown():
        time.sleep(0.5)
    common = sorted(set(clouds["dip"]) & set(clouds["ours"]))
    worst, valid_in_one, colours, valid = 0.0, 0, 0, 0
    for stamp in common:
        a, b = clouds["dip"][stamp], clouds["ours"][stamp]
        assert a[:3] == b[:3], (a[:3], b[:3])
        fa, fb = np.isfinite(a[3]).all(1), np.isfinite(b[3]).all(1)
        valid_in_one += int((fa != fb).sum())
        both = fa & fb
        valid += int(both.sum())
        worst = max(worst, float(np.abs(a[3][both] - b[3][both]).max()))
        colours += int(((a[4][both] ^ b[4][both]) & 0xFFFFFF).astype(bool).sum())
    print(f"{len(common)} frames compared ({len(clouds['dip'])} clouds from depth_image_proc, "
          f"{len(clouds['ours'])} from ours): {valid} valid points in both, {valid_in_one} pixels valid in one only, "
          f"largest coordinate difference {worst:.2g} m, {colours} colours differ")


if __name__ == "__main__":
    main()
