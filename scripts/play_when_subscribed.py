#!/usr/bin/python3
"""Starts `rosbag play` once every listed topic has a subscriber: a replay that
waits for the node instead of guessing how long it takes to load (the nodelet
pulls in libtorch; 5 s on a loaded machine was not unusual).

    play_when_subscribed.py --topics /a /b [--timeout S] -- <rosbag play arguments>

rosbag's own --wait-for-subscribers waits for every topic in the bag, /tf
(ground truth) included, which nothing may subscribe to."""
import argparse
import os
import sys
import time

import rosgraph


def subscribed(master, topics):
    _, subscribers, _ = master.getSystemState()
    have = {topic for topic, nodes in subscribers if nodes}
    return [t for t in topics if t not in have]


def main():
    argv = sys.argv[1:]
    split = argv.index("--") if "--" in argv else len(argv)
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--topics", nargs="+", required=True)
    parser.add_argument("--timeout", type=float, default=120.0, help="then play anyway, with a warning")
    args = parser.parse_args(argv[:split])
    # roslaunch appends __name:= / __log:= remappings; rosbag must not see them twice.
    play = [a for a in argv[split + 1:] if not a.startswith("__")]
    master = rosgraph.Master("/play_when_subscribed")
    deadline = time.time() + args.timeout
    missing = args.topics
    while time.time() < deadline:
        try:
            missing = subscribed(master, args.topics)
        except OSError:  # the master is not up yet
            missing = args.topics
        if not missing:
            break
        time.sleep(0.2)
    if missing:
        print(f"play_when_subscribed: no subscriber on {' '.join(missing)} after {args.timeout:g} s; playing anyway",
              file=sys.stderr)
    os.execvp("rosbag", ["rosbag", "play"] + play)


if __name__ == "__main__":
    main()
