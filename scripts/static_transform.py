#!/usr/bin/python3
"""Publishes one static transform on /tf_static, as tf2_ros's
static_transform_publisher does (Debian's ROS packages lack it):

    static_transform.py x y z yaw pitch roll parent child

x y z in metres, yaw pitch roll in radians (about z, then y, then x), the
transform of `child` in `parent`; e.g. where a camera sits on a robot:

    rosrun cmhanet_ros static_transform.py 0.1 0 0.5 -1.5708 0 -1.5708 base_link camera_rgb_optical_frame"""
import math
import sys

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped


def quaternion(yaw, pitch, roll):
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def main():
    args = rospy.myargv()[1:]
    if len(args) != 8:
        sys.exit(__doc__)
    try:
        values = [float(a) for a in args[:6]]
    except ValueError:
        sys.exit(f"static_transform.py: x y z yaw pitch roll must be numbers, got {' '.join(args[:6])}")
    if not all(math.isfinite(v) for v in values):
        sys.exit("static_transform.py: x y z yaw pitch roll must be finite")
    rospy.init_node("static_transform", anonymous=True)
    t = TransformStamped()
    t.header.stamp = rospy.Time.now()
    t.header.frame_id, t.child_frame_id = args[6], args[7]
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = values[:3]
    q = quaternion(*values[3:])
    t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w = q
    broadcaster = tf2_ros.StaticTransformBroadcaster()
    broadcaster.sendTransform(t)
    rospy.spin()


if __name__ == "__main__":
    main()
