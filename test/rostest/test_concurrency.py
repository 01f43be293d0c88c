#!/usr/bin/python3
"""rostest: add_keyframe, register and reset from three client threads at once,
against a node that is tracking a looping bag (worker thread) and publishing
diagnostics (watchdog thread). Every call must be answered (a transform or a
reason), the store (max_keyframes 4) keeps evicting, and afterwards new
keyframes register and frames still track. reset clears the store, so ids start
again from 0 after it."""
import threading
import time
import unittest

import rospy
import rostest
from cmhanet_ros.msg import RegistrationStatus
from cmhanet_ros.srv import AddKeyframe, Register
from diagnostic_msgs.msg import DiagnosticArray
from std_srvs.srv import Empty, Trigger

ROUNDS = 12


class Concurrency(unittest.TestCase):
    def test_services_from_three_threads_while_tracking(self):
        rospy.init_node("test_concurrency")
        scale = float(rospy.get_param("/concurrency_timeout_scale", 1.0))
        statuses, diagnostics = [], []
        rospy.Subscriber("/cmhanet/status", RegistrationStatus, statuses.append, queue_size=100)
        rospy.Subscriber("/diagnostics", DiagnosticArray, diagnostics.append, queue_size=100)
        for name in ("add_keyframe", "register", "reset", "pause", "resume"):
            rospy.wait_for_service(f"/cmhanet/{name}", timeout=120 * scale)
        deadline = time.time() + 120 * scale
        while time.time() < deadline and not any(s.success for s in statuses):
            time.sleep(0.1)
        self.assertTrue(any(s.success for s in statuses), "no frame registered before the storm")

        ids, answers, errors = [], [], []
        lock = threading.Lock()

        def guard(body):
            def run():
                try:
                    body()
                except Exception as e:  # noqa: BLE001 - any failure is the test's result
                    with lock:
                        errors.append(repr(e))
            return threading.Thread(target=run)

        def adder():
            add = rospy.ServiceProxy("/cmhanet/add_keyframe", AddKeyframe)
            for _ in range(ROUNDS):
                res = add()
                if res.success:
                    with lock:
                        ids.append(res.id)

        def registrar():
            register = rospy.ServiceProxy("/cmhanet/register", Register)
            for _ in range(ROUNDS):
                deadline = time.time() + 60 * scale
                while time.time() < deadline:
                    with lock:
                        known = list(ids[-2:])
                    if len(known) == 2:
                        break
                    time.sleep(0.05)
                res = register(source_id=known[0], target_id=known[-1])
                with lock:
                    answers.append(res)

        def resetter():
            reset = rospy.ServiceProxy("/cmhanet/reset", Trigger)
            for _ in range(ROUNDS // 3):
                self.assertTrue(reset().success)
                time.sleep(0.5)

        threads = [guard(f) for f in (adder, registrar, resetter)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=240 * scale)
        self.assertFalse(any(t.is_alive() for t in threads), "a service call never returned")
        self.assertEqual(errors, [])
        self.assertGreaterEqual(len(ids), ROUNDS // 2, "add_keyframe mostly failed")
        self.assertTrue(answers, "register was never called")
        for res in answers:  # a transform, or a reason (an id evicted or cleared by reset is named)
            self.assertTrue(res.success or res.message, res)
        # After the storm: two new keyframes are stored and register against each other.
        # Tracking is paused meanwhile and the checks already queued are given time to
        # finish: the store holds 4 keyframes here, and a check stored between the two
        # calls evicted the first (under ThreadSanitizer: "unknown keyframe id 18").
        rospy.ServiceProxy("/cmhanet/pause", Empty)()
        time.sleep(2 * scale)
        add = rospy.ServiceProxy("/cmhanet/add_keyframe", AddKeyframe)
        first, second = add(), add()
        self.assertTrue(first.success and second.success, (first.message, second.message))
        self.assertGreater(second.id, first.id)
        res = rospy.ServiceProxy("/cmhanet/register", Register)(source_id=first.id, target_id=second.id)
        self.assertNotIn("unknown", res.message)
        rospy.ServiceProxy("/cmhanet/resume", Empty)()
        statuses.clear()
        deadline = time.time() + 60 * scale
        while time.time() < deadline and not any(s.success for s in statuses):
            time.sleep(0.1)
        self.assertTrue(any(s.success for s in statuses), "no frame registered after the storm")
        self.assertTrue(any(d.status for d in diagnostics), "no diagnostics published")


if __name__ == "__main__":
    rostest.rosrun("cmhanet_ros", "concurrency", Concurrency)
