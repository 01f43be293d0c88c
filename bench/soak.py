#!/usr/bin/python3
"""Soak benchmark: loops the shipped bag at 3x through the registration nodelet
in a manager for --minutes, samples the manager's RSS and threads every 30 s and
counts the tf published in every minute; prints start (minute 2) / end / growth.

    bench/soak.sh [--minutes N] [--model]"""
import argparse
import json
import os
import socket
import subprocess
import sys
import time

import rospy
from tf2_msgs.msg import TFMessage

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def free_port():
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def manager_pid(launch_pid, timeout=60):
    """The manager this soak's roslaunch started (another soak may run beside it)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        out = subprocess.run(["pgrep", "-P", str(launch_pid), "-f", "__name:=soak_manager"], capture_output=True,
                             text=True).stdout.split()
        if out:
            return int(out[0])
        time.sleep(0.5)
    raise SystemExit("soak: the manager did not start")


def sample(pid):
    fields = {}
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            key, _, value = line.partition(":")
            fields[key] = value.split()
    return int(fields["VmRSS"][0]) / 1024.0, int(fields["Threads"][0])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=float, default=30.0)
    parser.add_argument("--model", action="store_true", help="with the shipped network (default: classical)")
    parser.add_argument("--json")
    args = parser.parse_args()
    bag = os.path.join(ROOT, "build", "test_frames.bag")
    model = os.path.join(ROOT, "models", "cmhanet.pt") if args.model else "none"
    # Its own roscore on a free port: a soak runs beside a user's core or another soak.
    port = free_port()
    os.environ["ROS_MASTER_URI"] = f"http://localhost:{port}"
    launch = subprocess.Popen(["roslaunch", "-p", str(port), os.path.join(ROOT, "bench", "soak.launch"),
                               f"bag:={bag}", f"model:={model}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        pid = manager_pid(launch.pid)
        rospy.init_node("soak_monitor", anonymous=True)
        counts = {}
        started = time.time()

        def on_tf(msg):
            minute = int((time.time() - started) // 60)
            counts[minute] = counts.get(minute, 0) + sum(t.header.frame_id == "odom" for t in msg.transforms)

        rospy.Subscriber("/tf", TFMessage, on_tf, queue_size=100)
        samples = []
        while time.time() - started < args.minutes * 60:
            rss, threads = sample(pid)
            samples.append({"t_min": (time.time() - started) / 60, "rss_mb": rss, "threads": threads})
            print(f"soak: {samples[-1]['t_min']:5.1f} min  RSS {rss:7.1f} MB  threads {threads}", flush=True)
            time.sleep(30)
        rss, threads = sample(pid)
        samples.append({"t_min": (time.time() - started) / 60, "rss_mb": rss, "threads": threads})
    finally:
        launch.terminate()
        launch.wait(timeout=60)
    reference = next((s for s in samples if s["t_min"] >= 2.0), samples[0])
    end = samples[-1]
    growth = 100.0 * (end["rss_mb"] - reference["rss_mb"]) / reference["rss_mb"]
    minutes = [counts.get(m, 0) for m in range(int(args.minutes))]
    mode = "cmhanet" if args.model else "classical"
    print(f"soak ({mode}, {args.minutes:g} min, bag looped at 3x): RSS {reference['rss_mb']:.0f} MB at minute "
          f"{reference['t_min']:.1f}, {end['rss_mb']:.0f} MB at the end ({growth:+.1f} %), peak "
          f"{max(s['rss_mb'] for s in samples):.0f} MB; threads {reference['threads']} -> {end['threads']}; "
          f"tf per minute: min {min(minutes) if minutes else 0}, max {max(minutes) if minutes else 0}")
    if args.json:
        with open(args.json, "w") as out:
            json.dump({"mode": mode, "samples": samples, "tf_per_minute": minutes, "growth_percent": growth}, out)
    return 0 if minutes and min(minutes) > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
