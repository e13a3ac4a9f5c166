"""Noisy wheel odometry of a differential-drive robot.

The exact motion between two ticks is turned into left/right wheel travel, corrupted the
way encoders are (slightly wrong wheel radii and track width = systematic drift, plus
random slip growing with the distance rolled), and integrated back into a pose. Seeded,
so a run is reproducible."""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np


@dataclass
class OdometryNoiseParams:
    half_track: float = 0.165  # m, wheel to robot centre
    left_scale: float = 1.0008  # effective wheel radius / nominal
    right_scale: float = 0.9992
    track_scale: float = 1.02  # effective track / nominal: turns come out ~2 % short
    slip_sigma: float = 0.003  # m per sqrt(m) rolled, each wheel


def scaled_noise(base: OdometryNoiseParams, factor):
    """base with every error (wheel radii, track width, slip) `factor` times as large."""
    return dataclasses.replace(
        base, track_scale=1.0 + factor * (base.track_scale - 1.0),
        left_scale=1.0 + factor * (base.left_scale - 1.0),
        right_scale=1.0 + factor * (base.right_scale - 1.0), slip_sigma=factor * base.slip_sigma)


def relative_motion(p0, p1):
    """p1 expressed in p0's frame: (dx, dy, dyaw)."""
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    c, s = math.cos(p0[2]), math.sin(p0[2])
    return c * dx + s * dy, -s * dx + c * dy, _wrap(p1[2] - p0[2])


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


class WheelOdometry:
    def __init__(self, start_pose=(0.0, 0.0, 0.0), params=OdometryNoiseParams(), seed=1):
        self.p = params
        self.rng = np.random.default_rng(seed)
        self.pose = tuple(float(v) for v in start_pose)
        self.v = 0.0  # last linear / angular velocity estimates (for nav_msgs/Odometry)
        self.w = 0.0

    def update(self, true_prev, true_now, dt):
        """Integrate the wheel readings of the exact motion true_prev -> true_now."""
        dx, _, dyaw = relative_motion(true_prev, true_now)
        b = self.p.half_track
        dl, dr = dx - dyaw * b, dx + dyaw * b
        dl = dl * self.p.left_scale + self.rng.normal(0, self.p.slip_sigma * math.sqrt(abs(dl)))
        dr = dr * self.p.right_scale + self.rng.normal(0, self.p.slip_sigma * math.sqrt(abs(dr)))
        d = 0.5 * (dl + dr)
        dth = (dr - dl) / (2 * b * self.p.track_scale)
        x, y, th = self.pose
        mid = th + 0.5 * dth
        self.pose = (x + d * math.cos(mid), y + d * math.sin(mid), _wrap(th + dth))
        if dt > 0:
            self.v, self.w = d / dt, dth / dt
        return self.pose
