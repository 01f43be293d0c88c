#!/usr/bin/python3
"""Watches a bag replay through the node and reports it: per-keyframe errors
against the ground truth on /tf (gt_world -> gt_camera), a summary (frames
received / processed / dropped, stamp-to-tf latency median and p95, trajectory
error; with loop closing also the map's: the TUM benchmark's Horn-aligned ATE and
RPE over 1 s of the odometry, of each frame in the map as it was published then
(map -> odom on tf), and of the final map's keyframes (~map_path)), a PNG of
estimated against true trajectory, a JSON for make bench, and with --tum PREFIX
the trajectories in TUM format.
Exits when the replay has been silent for --idle seconds (wall time); with
exit status 1 when the node said nothing (a replay that tracked nothing is no
result)."""
import argparse
import json
import os
import sys
import threading
import time

import numpy as np
import rospy
from cmhanet_ros.msg import RegistrationStatus
from nav_msgs.msg import Odometry, Path
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from trajectory import (absolute_trajectory_error, errors_against_truth, matrix,  # noqa: E402
                        pose_matrix, relative_pose_error, write_tum)


class Report:
    def __init__(self, args):
        self.args = args
        self.lock = threading.Lock()
        self.estimated, self.truth, self.statuses = {}, {}, []
        self.position_covariance = {}  # stamp -> 3x3 of the position in odom (the odom message's)
        self.last_message = None
        self.map_odom = {}  # stamp -> map <- odom published then
        self.map_path = None  # the latest ~map_path: {stamp: map <- keyframe camera}
        rospy.Subscriber("/tf", TFMessage, self.on_tf, queue_size=200)
        rospy.Subscriber(args.map_path, Path, self.on_map_path, queue_size=2)
        self.closures_in_map = 0  # lines in the latest ~loop_closures (later than the last status)
        rospy.Subscriber(args.loop_closures, MarkerArray, self.on_loop_closures, queue_size=2)
        rospy.Subscriber(args.odom_topic, Odometry, self.on_odom, queue_size=200)
        rospy.Subscriber(args.status, RegistrationStatus, self.on_status, queue_size=200)

    def on_tf(self, msg):
        with self.lock:
            self.last_message = time.time()
            for t in msg.transforms:
                stamp = round(t.header.stamp.to_sec(), 4)
                if t.header.frame_id == self.args.odom_frame:
                    self.estimated[stamp] = matrix(t.transform)
                elif t.header.frame_id == self.args.map_frame and t.child_frame_id == self.args.odom_frame:
                    self.map_odom[stamp] = matrix(t.transform)
                elif t.header.frame_id == "gt_world":
                    self.truth[stamp] = matrix(t.transform)

    def on_map_path(self, msg):
        poses = {}
        for p in msg.poses:
            poses[round(p.header.stamp.to_sec(), 4)] = pose_matrix(p.pose)
        with self.lock:
            self.map_path = poses

    def on_loop_closures(self, msg):
        with self.lock:
            self.closures_in_map = sum(len(m.points) // 2 for m in msg.markers if m.action == m.ADD)

    def in_map(self):
        """Each frame where the map had it when it was published: map <- odom at its stamp, times odom <- frame."""
        return {s: self.map_odom[s] @ T for s, T in self.estimated.items() if s in self.map_odom}

    def trajectory_metrics(self):
        """The TUM benchmark's ATE (Horn-aligned) and RPE over 1 s of the odometry, of the
        frames in the map as published, and of the final map's keyframes beside the
        odometry at the same stamps; None where there is nothing to compare."""
        def ate(poses):
            value, n = absolute_trajectory_error(poses, self.truth)
            return value if n >= 3 else None

        def rpe(poses):
            value, n = relative_pose_error(poses, self.truth, 1.0)
            return value if n >= 1 else None
        in_map = self.in_map()
        keyframes = self.map_path or {}
        odom_at_keyframes = {s: self.estimated[s] for s in keyframes if s in self.estimated}
        return {"ate_m": ate(self.estimated), "rpe_1s_m": rpe(self.estimated),
                "map_ate_m": ate(in_map) if in_map else None, "map_rpe_1s_m": rpe(in_map) if in_map else None,
                "map_keyframes": len(keyframes), "map_loop_closures": self.closures_in_map,
                "map_keyframe_ate_m": ate(keyframes) if keyframes else None,
                "odom_keyframe_ate_m": ate(odom_at_keyframes) if odom_at_keyframes else None}

    def write_tum(self, prefix):
        write_tum(prefix + ".truth.tum", self.truth)
        write_tum(prefix + ".odom.tum", self.estimated)
        if self.map_odom:
            write_tum(prefix + ".map.tum", self.in_map())
        if self.map_path:
            write_tum(prefix + ".keyframes.tum", self.map_path)

    def on_odom(self, msg):
        C = np.array(msg.pose.covariance).reshape(6, 6)[:3, :3]
        if C[0, 0] >= 9999.0:  # a null odometry (rtabmap's "no pose")
            return
        with self.lock:
            self.position_covariance[round(msg.header.stamp.to_sec(), 4)] = C

    def covariance_coverage(self):
        """The share of per-axis position errors in odom within 2 sigma of the published
        covariance (a filter fusing odom trusts it), over the frames with both."""
        stamps = sorted(set(self.estimated) & set(self.truth) & set(self.position_covariance))
        if not stamps:
            return None
        first = stamps[0]
        to_odom = self.estimated[first] @ np.linalg.inv(self.truth[first])  # truth laid onto odom at the first frame
        within = []
        for s in stamps:
            error = self.estimated[s][:3, 3] - (to_odom @ self.truth[s])[:3, 3]
            sigma = np.sqrt(np.maximum(np.diag(self.position_covariance[s]), 0.0))
            within.extend(np.abs(error) <= 2.0 * sigma)
        return float(np.mean(within))

    def on_status(self, msg):
        with self.lock:
            self.last_message = time.time()
            self.statuses.append(msg)

    def wait(self):
        start = time.time()
        while not rospy.is_shutdown() and time.time() - start < self.args.timeout:
            with self.lock:
                quiet = self.last_message is not None and time.time() - self.last_message > self.args.idle
            if quiet:
                return
            time.sleep(0.2)

    def summary(self):
        tracked = [s for s in self.statuses if s.stage_names]
        errors = errors_against_truth(self.estimated, self.truth)
        keyframe_stamps, seen = [], set()
        for s in tracked:
            if s.success and s.keyframe_id not in seen:
                seen.add(s.keyframe_id)
                keyframe_stamps.append((s.keyframe_id, round(s.header.stamp.to_sec(), 4)))
        by_stamp = {e[0]: e for e in errors}
        recovery = self.recovery_seconds(tracked)
        latencies = np.array([s.latency_seconds for s in tracked if s.success]) if tracked else np.zeros(0)
        last = self.statuses[-1] if self.statuses else None
        tracker_ms = [1000 * sum(t for n, t in zip(s.stage_names, s.stage_seconds) if n in ("pyramid", "dense_track"))
                      for s in tracked if "dense_track" in s.stage_names]
        lost_stamps = {round(s.header.stamp.to_sec(), 4) for s in tracked if not s.success}
        method = "classical" if self.args.model in ("", "none") else "cmhanet"
        in_bag = self.frames_in_bag()
        rmse = float(np.sqrt(np.mean([e[2] ** 2 for e in errors]))) if errors else None
        return {
            # The names other tools read (issue #12).
            "method": method,
            "bag": os.path.basename(self.args.bag),
            "frames": in_bag,
            "synchronised": last.frames_received if last else 0,
            "tracked": int(sum(s.success for s in tracked)),
            "dropped": last.frames_dropped if last else 0,
            "lost": int(sum(not s.success for s in tracked)),
            "relocalised": last.relocalisations if last else 0,
            "latency_median_ms": 1000 * float(np.median(latencies)) if latencies.size else None,
            "latency_p95_ms": 1000 * float(np.percentile(latencies, 95)) if latencies.size else None,
            "tracker_ms_median": float(np.median(tracker_ms)) if tracker_ms else None,
            "stage_ms_median": {name: float(np.median([1000 * t for s in tracked for n, t in
                                                       zip(s.stage_names, s.stage_seconds) if n == name]))
                                for name in ("pyramid", "dense_track")
                                if any(name in s.stage_names for s in tracked)},
            "rmse_m": rmse,
            "position_within_2sigma": self.covariance_coverage(),
            "worst_m": max((e[2] for e in errors), default=None),
            "worst_deg": max((e[1] for e in errors), default=None),
            # More detail.
            "recovery_s_max": max(recovery) if recovery else None,
            "losses": len(recovery),
            "tf_while_lost": len(lost_stamps & set(self.estimated)),
            "keyframe_checks": last.keyframe_checks if last else 0,
            "keyframe_disagreements": last.keyframe_disagreements if last else 0,
            "frames_in_bag": in_bag,
            "frames_received": last.frames_received if last else 0,
            "frames_processed": last.frames_processed if last else 0,
            "frames_dropped": last.frames_dropped if last else 0,
            "frames_rejected": last.frames_rejected if last else 0,
            "tracked": int(sum(s.success for s in tracked)),
            "lost": int(sum(not s.success for s in tracked)),
            "latency_median_s": float(np.median(latencies)) if latencies.size else None,
            "latency_p95_s": float(np.percentile(latencies, 95)) if latencies.size else None,
            "ate_rmse_m": rmse,
            "max_translation_error_m": max((e[2] for e in errors), default=None),
            "max_rotation_error_deg": max((e[1] for e in errors), default=None),
            "keyframes": [{"id": k, "stamp": s, "rre_deg": by_stamp[s][1], "rte_m": by_stamp[s][2]}
                          for k, s in keyframe_stamps if s in by_stamp],
            "trajectory": [{"stamp": e[0], "rre_deg": e[1], "rte_m": e[2]} for e in errors],
            "loop_candidates": last.loop_candidates if last else 0,
            "loop_closures_verified": last.loop_closures_verified if last else 0,
            "loop_closures_accepted": last.loop_closures_accepted if last else 0,
            "loop_closures_rejected": last.loop_closures_rejected if last else 0,
            "map_odom_published": len(self.map_odom),
            "map_keyframes_loaded": last.map_keyframes if last else 0,
            "map_localised": bool(last.map_localised) if last else False,
            "map_localised_after_s": self.localised_after(),
        } | self.trajectory_metrics()

    def frames_in_bag(self):
        """The colour images in the bag (what a late start or lost frames cannot
        change); the ground-truth poses received when the bag cannot be read."""
        if self.args.bag and self.args.rgb_topic and os.path.exists(self.args.bag):
            try:
                import rosbag
                with rosbag.Bag(self.args.bag) as bag:
                    count = bag.get_message_count(topic_filters=[self.args.rgb_topic])
                if count:
                    return count
            except Exception as e:  # noqa: BLE001 - an unreadable bag: say so, count what came
                print(f"replay_report: cannot count the frames of {self.args.bag}: {e}", file=sys.stderr)
        return len(self.truth)

    def localised_after(self):
        """With a loaded map: seconds of bag time from the first status to the first
        map -> odom (the node publishes it once localised); None without either."""
        if not self.statuses or not self.statuses[-1].map_keyframes or not self.map_odom:
            return None
        return min(self.map_odom) - self.statuses[0].header.stamp.to_sec()

    @staticmethod
    def recovery_seconds(statuses):
        """Per loss: seconds from the first lost frame that had depth to look at
        (not a covered lens) to the next tracked frame; 0 when tracking came back
        as soon as the view did. A loss still open at the end counts to the last frame."""
        out, start, open_loss = [], None, False
        for s in statuses:
            stamp = s.header.stamp.to_sec()
            if not s.success:
                open_loss = True
                if start is None and "no valid pixel" not in s.message:
                    start = stamp
            elif open_loss:
                out.append(stamp - start if start is not None else 0.0)
                start, open_loss = None, False
        if open_loss and statuses:
            out.append(statuses[-1].header.stamp.to_sec() - start if start is not None else float("inf"))
        return out

    def plot(self, path):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        stamps = sorted(set(self.estimated) & set(self.truth))
        if not stamps:
            return
        e0, g0 = np.linalg.inv(self.estimated[stamps[0]]), np.linalg.inv(self.truth[stamps[0]])
        est = np.array([(e0 @ self.estimated[s])[:3, 3] for s in stamps])
        gt = np.array([(g0 @ self.truth[s])[:3, 3] for s in stamps])
        fig, axes = plt.subplots(1, 2, figsize=(10, 4.5))
        for ax, (a, b, name) in zip(axes, [(0, 2, "x-z (top view)"), (0, 1, "x-y")]):
            ax.plot(gt[:, a], gt[:, b], "k.-", label="ground truth")
            ax.plot(est[:, a], est[:, b], "r.-", label="cmhanet_ros")
            ax.set_title(f"camera path, first frame's camera axes, {name}")
            ax.set_xlabel("xyz"[a] + " (m)")
            ax.set_ylabel("xyz"[b] + " (m)")
            ax.axis("equal")
            ax.grid(True)
            ax.legend()
        fig.tight_layout()
        fig.savefig(path, dpi=90)


def save_map(args):
    """The node's ~save_map to args.save_map: {success, keyframes, message}."""
    from cmhanet_ros.srv import MapFile
    try:
        rospy.wait_for_service(args.save_map_service, timeout=10.0)
        response = rospy.ServiceProxy(args.save_map_service, MapFile)(path=args.save_map)
    except (rospy.ROSException, rospy.ServiceException) as e:
        print(f"replay_report: {args.save_map_service} failed: {e}", file=sys.stderr)
        return {"success": False, "keyframes": 0, "message": str(e)}
    print(f"replay_report: {response.message}")
    return {"success": response.success, "keyframes": response.keyframes, "message": response.message}


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--status", default="/cmhanet/status")
    parser.add_argument("--odom-frame", default="odom")
    parser.add_argument("--odom-topic", default="/odom")
    parser.add_argument("--map-frame", default="map")
    parser.add_argument("--map-path", default="/cmhanet/map_path")
    parser.add_argument("--loop-closures", default="/cmhanet/loop_closures")
    parser.add_argument("--tum", default="", help="PREFIX: write PREFIX.{truth,odom,map,keyframes}.tum")
    parser.add_argument("--save-map", default="", help="DIRECTORY: the node's ~save_map, once the replay is over")
    parser.add_argument("--save-map-service", default="/cmhanet/save_map")
    parser.add_argument("--png", default="")
    parser.add_argument("--json", default="")
    parser.add_argument("--idle", type=float, default=5.0)
    parser.add_argument("--bag", default="")
    parser.add_argument("--rgb-topic", default="", help="the bag's colour topic, to count its frames")
    parser.add_argument("--model", default="", help="the node's model argument (none or empty = classical)")
    parser.add_argument("--timeout", type=float, default=600.0)
    parser.add_argument("--hold", type=float, default=0.0,
                        help="seconds to stay up after the report is written (the launch ends with this node): "
                             "time for a screenshot of RViz")
    args = parser.parse_args(rospy.myargv()[1:])
    rospy.init_node("replay_report")
    report = Report(args)
    report.wait()
    saved = save_map(args) if args.save_map else None
    with report.lock:
        if not report.statuses:
            print("replay_report: no status from the node: nothing was synchronised or tracked (check the topics, "
                  "transports and the node's log)", file=sys.stderr)
            sys.exit(1)
        result = report.summary()
        if saved is not None:
            result["saved_map"] = saved
        if args.tum:
            report.write_tum(args.tum)
        if args.png:
            report.plot(args.png)
    print("\nPer keyframe (error of the estimated pose against ground truth, relative to the first frame):")
    for k in result["keyframes"]:
        print(f"  keyframe {k['id']:3d}  stamp {k['stamp']:.3f}  rotation {k['rre_deg']:.2f} deg  "
              f"translation {k['rte_m']:.3f} m")
    print(f"\nSummary: {result['frames_in_bag']} frames in the bag, {result['frames_received']} synchronised, "
          f"{result['frames_processed']} processed, {result['frames_dropped']} dropped by the newest-frame policy, "
          f"{result['frames_rejected']} rejected; {result['tracked']} tracked, {result['lost']} lost, "
          f"{result['relocalised']} relocalised")
    if result["latency_median_s"] is not None:
        print(f"stamp-to-tf latency: median {1000 * result['latency_median_s']:.0f} ms, "
              f"p95 {1000 * result['latency_p95_s']:.0f} ms")
    if result["ate_rmse_m"] is not None:
        print(f"trajectory error: RMSE {result['ate_rmse_m']:.3f} m, worst {result['max_translation_error_m']:.3f} m"
              f" / {result['max_rotation_error_deg']:.2f} deg over {len(result['trajectory'])} poses")
    def metres(v):
        return "-" if v is None else f"{v:.3f} m"
    print(f"TUM ATE (Horn-aligned) / RPE over 1 s: odometry {metres(result['ate_m'])} / {metres(result['rpe_1s_m'])}"
          f", in the map as published {metres(result['map_ate_m'])} / {metres(result['map_rpe_1s_m'])}")
    if result["map_keyframes"]:
        print(f"final map: {result['map_keyframes']} keyframes, {result['map_loop_closures']} loop closures, ATE "
              f"{metres(result['map_keyframe_ate_m'])} (odometry at the same stamps "
              f"{metres(result['odom_keyframe_ate_m'])}); by the last status: {result['loop_candidates']} candidates, "
              f"{result['loop_closures_verified']} verified, {result['loop_closures_accepted']} accepted, "
              f"{result['loop_closures_rejected']} rejected by the graph")
    if result["map_keyframes_loaded"]:
        after = result["map_localised_after_s"]
        print(f"loaded map: {result['map_keyframes_loaded']} keyframes; "
              + (f"localised {after:.2f} s after the first frame" if after is not None else "not localised"))
    if result["position_within_2sigma"] is not None:
        print(f"odom covariance: {100 * result['position_within_2sigma']:.1f} % of per-axis position errors within 2 sigma")
    if args.png:
        print(f"trajectory plot: {args.png}")
    if args.json:
        with open(args.json, "w") as out:
            json.dump(result, out, indent=1)
    if args.hold > 0:
        time.sleep(args.hold)


if __name__ == "__main__":
    main()
