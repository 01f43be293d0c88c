"""Pose helpers shared by the replay test and the replay report."""
import cmhanet_py
import numpy as np


def matrix(transform):
    """geometry_msgs/Transform -> 4x4."""
    q = transform.rotation
    x, y, z, w = q.x, q.y, q.z, q.w
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = [transform.translation.x, transform.translation.y, transform.translation.z]
    return T


def rotation_deg(T):
    """The angle of T's rotation, degrees."""
    return cmhanet_py.rotation_error_deg(np.asarray(T, float), np.eye(4))


def errors_against_truth(estimated, truth):
    """estimated, truth: {stamp: 4x4}. Both trajectories are expressed relative to
    their first common stamp (the node's odom origin is its first frame).
    Returns [(stamp, rotation error deg, translation error m)]."""
    stamps = sorted(set(estimated) & set(truth))
    if not stamps:
        return []
    e0, g0 = np.linalg.inv(estimated[stamps[0]]), np.linalg.inv(truth[stamps[0]])
    out = []
    for s in stamps:
        delta = np.linalg.inv(g0 @ truth[s]) @ (e0 @ estimated[s])
        out.append((s, rotation_deg(delta), float(np.linalg.norm(delta[:3, 3]))))
    return out
