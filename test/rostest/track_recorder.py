"""What a replay rostest watches: the node's odom -> child poses and the bag's
ground truth on /tf, and the node's status messages, until tf goes quiet.
`on_truth(stamp, world <- camera)` is called for each ground-truth pose."""
import os
import sys
import threading
import time

import rospy
from cmhanet_ros.msg import RegistrationStatus
from tf2_msgs.msg import TFMessage

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from trajectory import errors_against_truth, matrix  # noqa: E402


class TrackRecorder:
    def __init__(self, child, on_truth=None):
        self.child = child
        self.on_truth = on_truth
        self.parents = set()  # every frame the node published `child` under
        self.lock = threading.Lock()
        self.odom, self.truth, self.statuses = {}, {}, []
        self.last_tf = None
        rospy.Subscriber("/tf", TFMessage, self.on_tf, queue_size=200)
        rospy.Subscriber("/cmhanet/status", RegistrationStatus, self.statuses.append, queue_size=200)

    def on_tf(self, msg):
        with self.lock:
            self.last_tf = time.time()
            for t in msg.transforms:
                stamp = round(t.header.stamp.to_sec(), 4)
                if t.child_frame_id == self.child:
                    self.parents.add(t.header.frame_id)
                if t.header.frame_id == "odom" and t.child_frame_id == self.child:
                    self.odom[stamp] = matrix(t.transform)
                elif t.header.frame_id == "gt_world":
                    self.truth[stamp] = matrix(t.transform)
                    if self.on_truth:
                        self.on_truth(t.header.stamp, self.truth[stamp])

    def errors(self):
        """[(stamp, rotation deg, translation m)] of odom -> child against the ground truth."""
        with self.lock:
            return errors_against_truth(dict(self.odom), dict(self.truth))

    def wait_until_quiet(self, timeout_s=120.0, quiet_s=5.0):
        """Returns once tf has been silent for quiet_s after the first message, or at the timeout."""
        deadline = time.time() + timeout_s
        while time.time() < deadline:
            with self.lock:
                if self.last_tf is not None and time.time() - self.last_tf > quiet_s:
                    return
            time.sleep(0.2)
