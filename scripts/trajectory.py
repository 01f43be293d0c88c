"""Pose helpers shared by the replay test, the replay report and the trajectory
evaluation (`scripts/with_ros.sh /usr/bin/python3 scripts/trajectory.py EST.tum TRUTH.tum`)."""
from types import SimpleNamespace

import numpy as np


def quaternion_matrix(q, t):
    """4x4 from a geometry_msgs quaternion and point / vector."""
    x, y, z, w = q.x, q.y, q.z, q.w
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = [t.x, t.y, t.z]
    return T


def matrix(transform):
    """geometry_msgs/Transform -> 4x4."""
    return quaternion_matrix(transform.rotation, transform.translation)


def pose_matrix(pose):
    """geometry_msgs/Pose -> 4x4."""
    return quaternion_matrix(pose.orientation, pose.position)


def rotation_deg(T):
    """The angle of T's rotation, degrees."""
    import cmhanet_py  # here: make_bag.py, run before the workspace is sourced, imports this module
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


# ---- the TUM RGB-D benchmark's trajectory format and metrics -------------------
# Sturm et al., IROS 2012: "timestamp tx ty tz qx qy qz qw" per line; the absolute
# trajectory error (ATE) after the rigid alignment of Horn (1987), no scale, as
# evaluate_ate.py; the relative pose error (RPE) over a fixed time, as evaluate_rpe.py.

def pose_from_tum(values):
    tx, ty, tz, qx, qy, qz, qw = values
    n = np.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    return quaternion_matrix(SimpleNamespace(x=qx / n, y=qy / n, z=qz / n, w=qw / n), SimpleNamespace(x=tx, y=ty, z=tz))


def quaternion_from_matrix(R):
    """(x, y, z, w) of a rotation matrix, unit length; the robust form (poses near a half turn)."""
    w = np.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = np.copysign(np.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    n = np.linalg.norm([x, y, z, w])
    return x / n, y / n, z / n, w / n


def tum_line(stamp, T):
    x, y, z, w = quaternion_from_matrix(T[:3, :3])
    t = T[:3, 3]
    return f"{stamp:.6f} {t[0]:.6f} {t[1]:.6f} {t[2]:.6f} {x:.6f} {y:.6f} {z:.6f} {w:.6f}"


def read_tum(path):
    """{stamp: 4x4} from a TUM trajectory file (comments and blank lines skipped)."""
    poses = {}
    with open(path) as f:
        for line in f:
            words = line.replace(",", " ").split()
            if not words or words[0].startswith("#"):
                continue
            poses[float(words[0])] = pose_from_tum([float(w) for w in words[1:8]])
    return poses


def write_tum(path, poses):
    with open(path, "w") as f:
        f.write("# timestamp tx ty tz qx qy qz qw\n")
        for stamp in sorted(poses):
            f.write(tum_line(stamp, poses[stamp]) + "\n")


def associate(estimated, truth, max_difference=0.02):
    """[(estimated stamp, truth stamp)]: each estimate with the nearest ground truth
    within max_difference seconds, each used once (evaluate_ate.py's associate)."""
    truth_stamps = np.array(sorted(truth))
    if truth_stamps.size == 0:
        return []
    candidates = []
    for s in estimated:
        k = int(np.clip(np.searchsorted(truth_stamps, s), 1, len(truth_stamps) - 1)) if len(truth_stamps) > 1 else 0
        for t in truth_stamps[max(0, k - 1):k + 1]:
            if abs(s - t) < max_difference:
                candidates.append((abs(s - t), s, float(t)))
    pairs, used_e, used_t = [], set(), set()
    for _, s, t in sorted(candidates):
        if s not in used_e and t not in used_t:
            used_e.add(s)
            used_t.add(t)
            pairs.append((s, t))
    return sorted(pairs)


def horn_alignment(model, data):
    """R, t minimising sum |R model_i + t - data_i|^2 (3xN each): Horn's closed form."""
    mu_m, mu_d = model.mean(axis=1, keepdims=True), data.mean(axis=1, keepdims=True)
    W = (data - mu_d) @ (model - mu_m).T
    U, _, Vt = np.linalg.svd(W)
    S = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        S[2, 2] = -1
    R = U @ S @ Vt
    return R, (mu_d - R @ mu_m).ravel()


def absolute_trajectory_error(estimated, truth, max_difference=0.02):
    """ATE RMSE (m) of the positions after Horn's alignment, and how many poses it
    compared; (nan, 0) when fewer than three pairs associate."""
    pairs = associate(estimated, truth, max_difference)
    if len(pairs) < 3:
        return float("nan"), len(pairs)
    model = np.array([estimated[s][:3, 3] for s, _ in pairs]).T
    data = np.array([truth[t][:3, 3] for _, t in pairs]).T
    R, t = horn_alignment(model, data)
    residual = R @ model + t[:, None] - data
    return float(np.sqrt(np.mean(np.sum(residual * residual, axis=0)))), len(pairs)


def relative_pose_error(estimated, truth, delta=1.0, max_difference=0.02):
    """RPE translation RMSE (m) over `delta` seconds: for every associated pose i,
    the first j at least delta later; error = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j). Also
    the number of pairs; (nan, 0) when none."""
    pairs = associate(estimated, truth, max_difference)
    errors = []
    for a, (si, ti) in enumerate(pairs):
        later = [p for p in pairs[a + 1:] if p[1] - ti >= delta]
        if not later:
            break
        sj, tj = later[0]
        step_truth = np.linalg.inv(truth[ti]) @ truth[tj]
        step_estimate = np.linalg.inv(estimated[si]) @ estimated[sj]
        error = np.linalg.inv(step_truth) @ step_estimate
        errors.append(float(np.linalg.norm(error[:3, 3])))
    if not errors:
        return float("nan"), 0
    return float(np.sqrt(np.mean(np.square(errors)))), len(errors)


def main():
    import argparse
    parser = argparse.ArgumentParser(description="ATE (Horn-aligned) and RPE over --delta seconds of a TUM-format "
                                     "trajectory against the ground truth, by the TUM RGB-D benchmark's definitions.")
    parser.add_argument("estimated")
    parser.add_argument("truth")
    parser.add_argument("--delta", type=float, default=1.0, help="RPE interval, seconds")
    parser.add_argument("--max-difference", type=float, default=0.02, help="association, seconds")
    args = parser.parse_args()
    estimated, truth = read_tum(args.estimated), read_tum(args.truth)
    ate, n = absolute_trajectory_error(estimated, truth, args.max_difference)
    rpe, m = relative_pose_error(estimated, truth, args.delta, args.max_difference)
    print(f"ATE {ate:.4f} m over {n} poses; RPE {rpe:.4f} m over {args.delta:g} s ({m} pairs)")


if __name__ == "__main__":
    main()
