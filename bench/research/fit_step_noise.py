#!/usr/bin/python3
"""Fits the odometry's step noise model (cmhanet_ros::StepNoiseModel) to the steps
that `cmhanet_track --steps CSV` writes: per axis, sigma_t = a + b * step_m + c *
step_rad and sigma_r = d + e * step_rad, by maximum likelihood (per-axis Gaussian),
on a grid. Run it on training scenes only, e.g.

  T=build/ws/devel/lib/cmhanet_ros/cmhanet_track D=../shared/data
  $T --frames $D/7scenes-redkitchen --first 0 --last 699 --steps /tmp/rk.csv
  for a in 30 70 110 150 190 230 270 310; do   # fr1/rpy in pieces: the tracker alone
    $T --frames $D/tum-fr1-rpy --first $a --last $((a + 39)) --steps /tmp/rpy_$a.csv   # does not relocalise
  done
  bench/research/fit_step_noise.py /tmp/rk.csv /tmp/rpy_*.csv
"""
import itertools
import sys

import numpy as np


def load(paths):
    return np.concatenate([np.atleast_1d(np.genfromtxt(p, delimiter=",", names=True)) for p in paths])


def negative_log_likelihood(sigma, errors):
    return float((np.log(sigma)[:, None] + 0.5 * (errors / sigma[:, None]) ** 2).sum())


def fit(errors, size_a, size_b, grids):
    """Best (floor, per size_a, per size_b) on the grid for sigma = floor + x * size_a + y * size_b."""
    best = None
    for floor, x, y in itertools.product(*grids):
        value = negative_log_likelihood(floor + x * size_a + y * size_b, errors)
        if best is None or value < best[0]:
            best = (value, floor, x, y)
    return best[1:]


def main(paths):
    steps = load(paths)
    length, angle = steps["step_m"], np.radians(steps["step_deg"])
    et = np.stack([steps["ex"], steps["ey"], steps["ez"]], 1)
    er = np.stack([steps["eroll"], steps["epitch"], steps["eyaw"]], 1)
    t0, t_per_m, t_per_rad = fit(et, length, angle, (np.linspace(0.0005, 0.006, 23), np.linspace(0, 0.15, 31),
                                                     np.linspace(0, 0.06, 31)))
    r0, r_per_rad, _ = fit(er, angle, length, (np.radians(np.linspace(0.02, 0.4, 39)), np.linspace(0, 0.3, 31), [0.0]))
    sigma_t = t0 + t_per_m * length + t_per_rad * angle
    sigma_r = r0 + r_per_rad * angle
    print(f"{len(steps)} steps")
    print(f"tracker_step_noise: [{t0:.4f}, {t_per_m:.3f}, {t_per_rad:.3f}, {r0:.4f}, {r_per_rad:.3f}]")
    print(f"within 2 sigma: translation {np.mean(np.abs(et) < 2 * sigma_t[:, None]):.3f}, "
          f"rotation {np.mean(np.abs(er) < 2 * sigma_r[:, None]):.3f} (0.954 for a Gaussian)")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
