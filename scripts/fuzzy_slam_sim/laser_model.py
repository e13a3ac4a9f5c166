"""How a URG-04LX sees the simulated world: 682 beams over 240 deg, 360/1024 deg apart,
counter-clockwise from the right (steps 44..725, step 384 straight ahead), ranges in whole
millimetres, 20-4095 mm, error +-10 mm below 1 m and +-1 % beyond, occasional dropouts
(0 = no echo), more of them at grazing incidence."""

import math
from dataclasses import dataclass

import numpy as np

from .urg_device import UrgSpec


@dataclass
class UrgNoiseParams:
    min_range_mm: int = 20
    max_range_mm: int = 4095  # the URG-04LX's guaranteed range
    near_limit_mm: float = 1000.0
    near_error_mm: float = 10.0  # accuracy bound below 1 m
    far_error_fraction: float = 0.01  # accuracy bound beyond 1 m
    dropout_probability: float = 0.005  # per beam, anywhere
    grazing_cos: float = 0.17  # below this |cos(incidence)| (~80 deg) echoes get weak
    grazing_dropout_probability: float = 0.5


def beam_angles(spec: UrgSpec = UrgSpec()):
    """Angle of each measurable step relative to the sensor's x axis (radians)."""
    steps = np.arange(spec.amin, spec.amax + 1)
    return (steps - spec.afrt) * (2.0 * math.pi / spec.ares)


def render_sweep(world, laser_pose, rng, noise: UrgNoiseParams = UrgNoiseParams(),
                 spec: UrgSpec = UrgSpec()):
    """Ranges in mm (int array, one per measurable step) seen from laser_pose (x, y, yaw).

    The error is Gaussian with sigma = half the accuracy bound, clipped at the bound, so
    the spec's +-10 mm / +-1 % hold for every beam."""
    x, y, yaw = laser_pose
    angles = beam_angles(spec)
    ranges_m, cos_inc = world.cast((x, y), angles + yaw, noise.max_range_mm / 1000.0)
    r = ranges_m * 1000.0
    hit = np.isfinite(r)
    r = np.where(hit, r, 0.0)
    bound = np.where(r < noise.near_limit_mm, noise.near_error_mm, noise.far_error_fraction * r)
    err = np.clip(rng.normal(0.0, 0.5, size=r.shape) * bound, -bound, bound)
    measured = np.rint(r + err).astype(np.int64)
    p_drop = np.full(r.shape, noise.dropout_probability)
    p_drop = np.where(cos_inc < noise.grazing_cos, noise.grazing_dropout_probability, p_drop)
    dropped = rng.random(r.shape) < p_drop
    valid = hit & ~dropped & (measured >= noise.min_range_mm) & (measured <= noise.max_range_mm)
    return np.where(valid, measured, 0)


@dataclass
class SickSpec:
    """A SICK LMS 291 as CARMEN logs it: `beams` readings over `fov_deg` in front, the first
    at -fov/2 (right), ranges in metres; a beam without an echo within `max_range` reads
    `no_return` (the 8191 cm the device reports, 81.91 m in the logs)."""

    beams: int = 361
    fov_deg: float = 180.0
    max_range: float = 80.0
    no_return: float = 81.91
    sigma: float = 0.012  # m, Gaussian range noise (mm mode: ~1 cm statistical + systematic)
    dropout_probability: float = 0.002  # per beam, anywhere
    far_dropout_start: float = 50.0  # m: beyond, weak echoes are lost more and more often
    far_dropout_at_max: float = 0.3  # the dropout probability at max_range
    grazing_cos: float = 0.1  # below this |cos(incidence)| (~84 deg) echoes get weak
    grazing_dropout_probability: float = 0.5
    range_step: float = 0.0  # m: > 0 reports ranges on this grid (rounded down when floor_ranges)
    floor_ranges: bool = False
    range_bias: float = 0.0  # m added to every reported range (a calibration offset)


def sick_beam_angles(spec: SickSpec = SickSpec()):
    """Angle of each beam relative to the sensor's x axis (radians), right to left."""
    half = math.radians(spec.fov_deg) / 2.0
    return np.linspace(-half, half, spec.beams)


def render_sick_sweep(world, laser_pose, rng, spec: SickSpec = SickSpec()):
    """Ranges in metres (float array, one per beam) seen from laser_pose (x, y, yaw); beams
    without an echo (nothing within max_range, or the echo lost) read spec.no_return."""
    x, y, yaw = laser_pose
    r, cos_inc = world.cast((x, y), sick_beam_angles(spec) + yaw, spec.max_range)
    hit = np.isfinite(r)
    r = np.where(hit, r, 0.0)
    measured = r + rng.normal(0.0, spec.sigma, size=r.shape)
    if spec.range_step > 0.0:
        grid = np.floor if spec.floor_ranges else np.rint
        measured = grid(measured / spec.range_step) * spec.range_step
    measured = measured + spec.range_bias
    far = np.clip((r - spec.far_dropout_start) / (spec.max_range - spec.far_dropout_start), 0.0, 1.0)
    p_drop = spec.dropout_probability + far * spec.far_dropout_at_max
    p_drop = np.where(cos_inc < spec.grazing_cos, spec.grazing_dropout_probability, p_drop)
    dropped = rng.random(r.shape) < p_drop
    valid = hit & ~dropped & (measured > 0.0) & (measured < spec.max_range)
    return np.where(valid, measured, spec.no_return)
