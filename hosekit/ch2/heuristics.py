"""The heuristics of thesis §2.2: the state of a cable segment read from its bounding box and the
trailing robots' speeds (§2.2.1, line following), and the quantised PID each robot runs,
unaware of the cable (§2.2.2, path following)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from hosekit import linalg, validate


# ----------------------------------------------------------------------------- line following
@dataclass(frozen=True)
class LineFollowingParams:
    """The line-following heuristic of §2.2.1.2 and its run (Fig. 2.3)."""

    leader_speed: float = 0.08
    """Speed of the remotely driven leader along the line, m/s (our choice)."""
    cruise_speed: float = 0.08
    """A trailing robot's speed when its segment is within cruising limits, m/s (thesis
    §2.2.1.3 'cruise speed'; value our choice: the leader's speed)."""
    fast_speed: float = 0.15
    """Speed when its segment is too stretched, m/s (thesis §2.2.1.3 'fast speed regime';
    value our choice)."""
    fold_ratio: float = 0.25
    """Box side ratio (width / length) above which the segment is folded and the robot waits
    for it to stretch, 'stretching' state (thesis §2.2.1.3 'straight threshold'; value our
    choice)."""
    taut_ratio: float = 0.06
    """Ratio below which the segment is too stretched and the robot speeds up to shrink it,
    'shrinking' state (thesis §2.2.1.3; value our choice)."""
    duration: float = 30.0
    """Length of the run, s (our choice: the leader covers 2.4 m of the 3 m camera field,
    thesis §2.2.1.1)."""
    initial_chord: float = 0.42
    """Initial distance between consecutive robots, m (our choice: both segments folded, as in
    Fig. 2.3a)."""
    control_period: float = 0.1
    """Perception and control period, s (our choice: a 10 Hz camera loop)."""

    def __post_init__(self):
        for f in fields(self):
            validate.positive(f.name, getattr(self, f.name))
        if not self.taut_ratio < self.fold_ratio:
            raise ValueError(f"taut_ratio must be < fold_ratio, got {self.taut_ratio!r} >= "
                             f"{self.fold_ratio!r}")


@dataclass
class SegmentBox:
    """The rectangle enclosing a hose segment in the frame of a heading (Fig. 2.2)."""

    length: float
    """Side along the heading, m."""
    width: float
    """Side across the heading, m."""
    ratio: float
    """``width / length`` (inf for a segment with no extent along the heading)."""
    corners: np.ndarray
    """The rectangle's corners in world coordinates, m, ``(4, 2)``."""


def segment_box(points, heading: float) -> SegmentBox:
    """Bounding box of a hose segment (a polyline ``(m, 2)``) with sides along and across
    ``heading`` (rad), and the ratio of its sides, the measure of §2.2.1.2 (Fig. 2.2).

    A straight segment along the heading has ratio 0; the more the segment folds (the closer
    its robots), the larger the ratio. The thesis measures the box in the camera image; we
    align it with the leader's heading, which is the line's direction in the experiment.
    """
    poly = np.asarray(points, dtype=float)
    if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 2:
        raise ValueError(f"points must have shape (m >= 2, 2), got {np.shape(points)}")
    if not (np.all(np.isfinite(poly)) and math.isfinite(heading)):
        raise ValueError("points and heading must be finite")
    along = np.array([math.cos(heading), math.sin(heading)])
    across = np.array([-along[1], along[0]])
    a, b = linalg.matmul(poly, along), linalg.matmul(poly, across)
    length, width = float(a.max() - a.min()), float(b.max() - b.min())
    ratio = width / length if length > 1e-12 else math.inf
    corners = np.array([a.min() * along + b.min() * across, a.max() * along + b.min() * across,
                        a.max() * along + b.max() * across, a.min() * along + b.max() * across])
    return SegmentBox(length, width, ratio, corners)


STATES = ("stretching", "advancing", "shrinking")
"""Fig. 2.3's robot states: waiting for a folded segment to stretch, cruising, speeding up to
shrink a too stretched segment."""


def segment_state(ratio: float, params: LineFollowingParams) -> str:
    """State of a trailing robot from its segment's box ratio (§2.2.1.2–2.2.1.3)."""
    if not (isinstance(ratio, (int, float)) and not math.isnan(ratio) and ratio >= 0):
        raise ValueError(f"ratio must be a number >= 0 (inf allowed), got {ratio!r}")
    if ratio > params.fold_ratio:
        return "stretching"
    if ratio < params.taut_ratio:
        return "shrinking"
    return "advancing"


def follower_speed(state: str, params: LineFollowingParams) -> float:
    """Speed (m/s) of a trailing robot in ``state``: 0, cruise or fast."""
    speeds = {"stretching": 0.0, "advancing": params.cruise_speed,
              "shrinking": params.fast_speed}
    if state not in speeds:
        raise ValueError(f"state must be one of {STATES}, got {state!r}")
    return speeds[state]


# ----------------------------------------------------------------------------- path following
@dataclass(frozen=True)
class PathFollowingParams:
    """The path-following PID of §2.2.2.2 and the runs of §2.2.2.3 (Figs. 2.4–2.7)."""

    reference_speed: float = 0.1
    """Speed of the reference positions along the path, m/s (our choice: between half and
    full speed)."""
    spacing: float = 0.5
    """Distance along the path between consecutive robots' references, m (our choice)."""
    slack: float = 0.1
    """Cable segment length over the spacing, minus 1 (our choice: the cable is nearly taut,
    a 'non-linear constraint' on the spread, thesis §2.2.2)."""
    kp: float = 2.0
    """Proportional gain, 1/s (our choice; the thesis names a PID, gives no gains). The PID's
    output is added to the reference's own velocity (a feedforward, our choice) before it is
    quantised to the three speeds."""
    ki: float = 0.0
    """Integral gain, 1/s^2 (our choice)."""
    kd: float = 0.0
    """Derivative gain, dimensionless (our choice)."""
    zero_below: float = 0.25
    """The robot stops when the PID's speed is below this fraction of full speed (thesis
    §2.2.2.2: three speed values; threshold our choice)."""
    full_above: float = 0.75
    """Full speed above this fraction of full speed, half speed in between (our choice)."""
    slow_factor: float = 0.5
    """Full speed of the slowed rear robot over the others' (Fig. 2.6; our choice)."""
    heading_noise: float = 0.2
    """Standard deviation of each robot's random heading error, rad (thesis §2.2.2.2 names
    communication noise, servo inefficiency and wheel slippage; size our choice)."""
    noise_time: float = 2.0
    """Correlation time of the heading error (an AR(1) process), s (our choice)."""
    leader_noise_scale: float = 1.0
    """The leader's heading-noise std over the others' (our choice: 1; larger values make the
    leader alone wander, to test the claim of Fig. 2.5 that its wanderings propagate)."""
    duration: float = 0.0
    """Length of the run, s; 0 runs until the leader's reference reaches the path's end."""
    control_period: float = 0.1
    """Perception and control period, s (our choice)."""

    def __post_init__(self):
        for name in ("reference_speed", "spacing", "slack", "kp", "zero_below", "full_above",
                     "slow_factor", "noise_time", "leader_noise_scale", "control_period"):
            validate.positive(name, getattr(self, name))
        for name in ("ki", "kd", "heading_noise", "duration"):
            validate.non_negative(name, getattr(self, name))
        if not self.zero_below < self.full_above <= 1.0:
            raise ValueError("zero_below < full_above <= 1 is required, got "
                             f"{self.zero_below!r}, {self.full_above!r}")
        if self.slow_factor > 1.0:
            raise ValueError(f"slow_factor must lie in (0, 1], got {self.slow_factor!r}")


def speed_level(demand: float, zero_below: float, full_above: float) -> float:
    """The three speed values of §2.2.2.2: 0, 0.5 or 1 (of full speed) for a PID speed
    ``demand`` given as a fraction of full speed."""
    if not (isinstance(demand, (int, float)) and math.isfinite(demand) and demand >= 0):
        raise ValueError(f"demand must be a finite number >= 0, got {demand!r}")
    if demand < zero_below:
        return 0.0
    return 1.0 if demand >= full_above else 0.5


class PathController:
    """Per-robot PID on the position error to the reference, quantised to zero, half and full
    speed (§2.2.2.2). Unaware of the cable."""

    def __init__(self, params: PathFollowingParams, n_robots: int):
        if not isinstance(params, PathFollowingParams):
            raise ValueError("params must be a PathFollowingParams")
        self.params = params
        self.integral = np.zeros((n_robots, 2))
        self.previous = None

    def command(self, positions, references, max_speeds, period: float,
                reference_velocities=None):
        """Velocity commands (m/s, ``(n, 2)``) and speed levels (``(n,)``, 0 / 0.5 / 1) toward
        the ``references`` (m) moving at ``reference_velocities`` (m/s, default still)."""
        p = self.params
        error = np.asarray(references, dtype=float) - np.asarray(positions, dtype=float)
        self.integral += error * period
        derivative = np.zeros_like(error) if self.previous is None else \
            (error - self.previous) / period
        self.previous = error
        demand = p.kp * error + p.ki * self.integral + p.kd * derivative
        if reference_velocities is not None:
            demand = demand + np.asarray(reference_velocities, dtype=float)
        size = np.hypot(demand[:, 0], demand[:, 1])
        levels = np.array([speed_level(float(d / v), p.zero_below, p.full_above)
                           for d, v in zip(size, max_speeds, strict=True)])
        direction = demand / np.maximum(size, 1e-12)[:, None]
        return direction * (levels * max_speeds)[:, None], levels
