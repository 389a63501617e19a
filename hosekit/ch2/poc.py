"""The proof-of-concept experiments of thesis §2.2, reproduced in simulation on the GEDS hose.

Three holonomic mobile robots hold a cable at its two ends and its middle (the SR1 robots of
§2.2, attached through bearings, so the cable exerts a force but no torque on them):

- §2.2.1 *following a line* (Figs. 2.2–2.3): a stiff electrical cable; the leader drives along a
  straight line, each trailing robot takes the leader's heading and sets its speed from the state
  of the cable segment ahead of it, measured by the ratio of the sides of the segment's bounding
  box (:func:`segment_box`, :func:`segment_state`);
- §2.2.2 *following a path* (Figs. 2.4–2.7): an almost weightless, almost inextensible cable;
  each robot runs a PID controller unaware of the cable, quantised to three speeds (zero, half,
  full; :class:`PathController`); the team runs unlinked, linked, with the rear robot slowed, and
  with the rear robot switched off (:func:`run_path_following`).

Robot model (our choice; the thesis gives none)
-----------------------------------------------
A robot is a point mass ``m`` carried by the cable at the rest arc length ``u_r`` (a *loaded
point* of the GEDS hose, not a position constraint): the robot is **not** position-controlled.
Its wheels push with a force-speed line ``F = c (v_cmd - v)`` (a DC motor) saturated at the
traction limit; a switched-off robot has ``v_cmd = 0`` and resists with a regularised Coulomb
force capped by its idle wheels' resistance. So a robot is slowed by what the cable pulls, is
dragged when the cable pulls harder than its traction, and a switched-off robot stays put until
the cable pulls harder than its resistance.

In the GEDS integrator (backward Euler, eq. 2.20) the servo is made implicit without touching
:mod:`hosekit.geds`: adding ``c h`` to the robot's mass and the explicit force ``c (v_cmd - v_n)``
gives exactly the implicit force ``c (v_cmd - v_{n+1})``
(``(m + c h)(v_{n+1} - v_n) / h = c (v_cmd - v_n) + cable``). The robot's mass enters the
hose's consistent mass matrix as ``m N(u_r) N(u_r)^T`` (eq. 2.18 with a point mass). Unlinked
robots use the same update without the cable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from hosekit import bspline, geometry, validate
from hosekit.geds import Hose, HoseParams, SimulationError, SolverParams

# ----------------------------------------------------------------------------- parameters
ELECTRICAL_CABLE = HoseParams(length=1.5, outer_radius=0.005, inner_radius=0.0, density=1500.0,
                              youngs_modulus=1.0e8, coulomb_friction=0.3, viscous_friction=0.2)
"""The cable of §2.2.1: 1 cm diameter (thesis §2.2.1); length 1.5 m, 0.12 kg/m, E = 100 MPa
(E I = 0.05 N m^2, E A = 7.9 kN), Coulomb 0.3 and viscous 0.2 N s/m per m on the floor: our
choices for a stiff PVC-sheathed power cable the thesis does not characterise."""

LIGHT_CABLE = HoseParams(length=1.1, outer_radius=0.001, inner_radius=0.0, density=1100.0,
                         youngs_modulus=2.0e9, coulomb_friction=0.3, viscous_friction=0.02)
"""The cable of §2.2.2, "almost weightless ... without strong inertial or elastic forces"
(thesis §2.2.2): a 2 mm nylon cord, 3.5 g/m, E I = 1.6e-3 N m^2 (30 times less than the
electrical cable), E A = 6.3 kN (almost inextensible); length and friction are our choices."""

CABLES = {"electrical": ELECTRICAL_CABLE, "light": LIGHT_CABLE}

POC_SOLVER = SolverParams(n_control=13, dt=0.05)
"""For the electrical cable: 13 control points (robots at u = 0, L/2, L fall on interpolation
samples) and 0.05 s steps (two per control period): our choice."""

LIGHT_SOLVER = SolverParams(n_control=13, dt=0.02)
"""For the light cable: 0.02 s steps. With 0.05 s, Newton's method failed in 6 of 15 runs
(the cord's mass per control point is too small against the geometric stiffness of a taut or
compressed cord); with 0.02 s none failed in 21."""


def cable_params(kind: str = "light", **changes) -> HoseParams:
    """The cable preset ``kind`` ('electrical' for §2.2.1, 'light' for §2.2.2), with
    ``changes`` applied to its fields (e.g. ``length=1.2``)."""
    if kind not in CABLES:
        raise ValueError(f"kind must be one of {tuple(CABLES)}, got {kind!r}")
    return CABLES[kind].replace(**changes) if changes else CABLES[kind]




@dataclass(frozen=True)
class RobotParams:
    """A holonomic mobile robot with velocity-servoed wheels (the SR1 robots of §2.2)."""

    mass: float = 0.5
    """Robot mass, kg (our choice: a small SR1-class robot; the thesis gives none)."""
    max_speed: float = 0.15
    """Full speed, m/s (our choice)."""
    drive_damping: float = 15.0
    """Slope of the wheels' force-speed line, N s/m: the drive pushes with
    ``c (v_cmd - v)``, like a DC motor's torque-speed curve (our choice: a stall force of
    2.25 N at full speed, so a 1 N pull slows the robot by 6.7 cm/s)."""
    traction: float = 1.5
    """Largest force the wheels exert before slipping, N (our choice: about 0.3 m g)."""
    off_resistance: float = 1.0
    """Resistance of a switched-off robot to being dragged, N (our choice: its unpowered
    geared wheels barely turn, so it half skids, about 0.2 m g)."""
    stiction_speed: float = 0.005
    """Speed below which that resistance is proportional to the speed (a regularised Coulomb
    law: ``min(1, |v| / stiction_speed) off_resistance``), m/s (our choice)."""

    def __post_init__(self):
        for f in fields(self):
            validate.positive(f.name, getattr(self, f.name))

    def replace(self, **changes) -> RobotParams:
        """A copy with some fields changed (validated again)."""
        return RobotParams(**{**{f.name: getattr(self, f.name) for f in fields(self)},
                              **changes})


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


CASES = ("unlinked", "linked", "slowed", "switched_off")
"""The four path-following experiments of §2.2.2.3 (Figs. 2.4, 2.5, 2.6, 2.7)."""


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


# ----------------------------------------------------------------------------- geometry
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
    a, b = poly @ along, poly @ across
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


def _arc_half_angle(ratio):
    """Half-angle alpha of a circular arc with arc length / chord = ``ratio`` (>= 1)."""
    if ratio - 1.0 < 1e-12:
        return 0.0
    low, high = 1e-9, math.pi - 1e-9  # alpha / sin(alpha) grows from 1 to inf on (0, pi)
    for _ in range(100):
        mid = 0.5 * (low + high)
        if mid / math.sin(mid) < ratio:
            low = mid
        else:
            high = mid
    return 0.5 * (low + high)


def bulged_centerline(anchors, segment_length: float, sides=None,
                      n_per_segment: int = 120) -> np.ndarray:
    """A centerline of circular arcs of length ``segment_length`` (m) through consecutive
    ``anchors`` ``(k, 2)`` (the robots), bulging to the left (+1) or right (-1) of each chord
    as ``sides`` says (default: all left). Returns a polyline ``(m, 2)``."""
    anchors = np.asarray(anchors, dtype=float)
    if anchors.ndim != 2 or anchors.shape[1] != 2 or anchors.shape[0] < 2:
        raise ValueError(f"anchors must have shape (k >= 2, 2), got {np.shape(anchors)}")
    validate.positive("segment_length", segment_length)
    sides = np.ones(anchors.shape[0] - 1) if sides is None else np.asarray(sides, dtype=float)
    if sides.shape != (anchors.shape[0] - 1,) or not np.all(np.abs(sides) == 1):
        raise ValueError("sides must hold +1 or -1 for each of the "
                         f"{anchors.shape[0] - 1} segments, got {sides!r}")
    pieces = [anchors[:1]]
    for start, end, side in zip(anchors[:-1], anchors[1:], sides, strict=True):
        chord_vec = end - start
        chord = float(np.hypot(*chord_vec))
        if not 0 < chord <= segment_length * (1 + 1e-9):
            raise ValueError(f"anchors {start.tolist()} and {end.tolist()} are {chord:.4g} m "
                             f"apart; they must be closer than segment_length "
                             f"{segment_length:.4g} m and distinct")
        alpha = _arc_half_angle(segment_length / chord)
        t = np.linspace(0.0, 1.0, n_per_segment + 1)[1:]
        direction = chord_vec / chord
        normal = side * np.array([-direction[1], direction[0]])
        if alpha == 0.0:
            local = np.column_stack([t * chord, np.zeros_like(t)])
        else:
            radius = chord / (2 * math.sin(alpha))
            angle = -alpha + 2 * alpha * t  # from the chord's start to its end
            local = np.column_stack([chord / 2 + radius * np.sin(angle),
                                     radius * (np.cos(angle) - math.cos(alpha))])
        pieces.append(start + local[:, :1] * direction + local[:, 1:] * normal)
    return np.vstack(pieces)


class Path:
    """A planar path ``H(s)`` by arc length, m: a dense polyline with interpolation."""

    def __init__(self, points):
        points = np.asarray(points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] < 2:
            raise ValueError(f"points must have shape (m >= 2, 2), got {np.shape(points)}")
        self.points = points
        self.s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
        self.length = float(self.s[-1])

    def point(self, s) -> np.ndarray:
        """``H(s)`` for arc lengths ``s`` (clipped to the path), m, ``(k, 2)``."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        return np.column_stack([np.interp(s, self.s, self.points[:, 0]),
                                np.interp(s, self.s, self.points[:, 1])])

    def heading(self, s) -> np.ndarray:
        """Direction of the path at ``s``, rad, ``(k,)``."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        k = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, self.points.shape[0] - 2)
        d = self.points[k + 1] - self.points[k]
        return np.arctan2(d[:, 1], d[:, 0])

    def distance(self, point) -> float:
        """Distance from ``point`` to the path, m."""
        return geometry.distance_to_polyline(point, self.points)

    @classmethod
    def s_curve(cls, start_straight: float = 1.0, radius: float = 0.6, middle: float = 0.4,
                end_straight: float = 0.6, n_arc: int = 90) -> Path:
        """Straight along +x, a left quarter turn, a straight, a right quarter turn, a
        straight (our choice of the 'predefined path' of §2.2.2, which the thesis does not
        give; fits a 3 x 2 m field)."""
        angle = np.linspace(0.0, math.pi / 2, n_arc)
        first = np.column_stack([np.linspace(0, start_straight, 20), np.zeros(20)])
        left = np.column_stack([start_straight + radius * np.sin(angle),
                                radius * (1 - np.cos(angle))])
        corner = np.array([start_straight + radius, radius + middle])
        right = np.column_stack([corner[0] + radius * (1 - np.cos(angle)),
                                 corner[1] + radius * np.sin(angle)])
        end = right[-1] + np.column_stack([np.linspace(0, end_straight, 20), np.zeros(20)])
        points = np.vstack([first, left[1:], corner, right, end[1:]])
        keep = np.concatenate([[True], np.hypot(*np.diff(points, axis=0).T) > 1e-12])
        return cls(points[keep])


# ----------------------------------------------------------------------------- robots
class Team:
    """Three (or more) holonomic robots, unlinked or carried by a free GEDS cable.

    Parameters
    ----------
    positions : array (n_robots, 2)
        Initial robot positions, m (unlinked team); ignored for a linked team.
    robot : RobotParams
        The robots' parameters (all alike).
    hose : Hose, optional
        A hose with a free source and **no** attached robots; the robots are loaded points of
        it at ``robot_knots``. Build linked teams with :meth:`linked`.
    robot_knots : sequence of float
        Rest arc lengths of the robots on the hose, m (linked team only).

    Notes
    -----
    :meth:`advance` integrates one control period with the velocity commands held; see the
    module docstring for the drive model and its implicit treatment in the GEDS step.
    """

    def __init__(self, positions, robot: RobotParams, hose: Hose | None = None,
                 robot_knots=()):
        if not isinstance(robot, RobotParams):
            raise ValueError(f"robot must be a RobotParams, got {type(robot).__name__}")
        self.robot = robot
        self.hose = hose
        if hose is None:
            self._positions = np.array(positions, dtype=float)
            if self._positions.ndim != 2 or self._positions.shape[1] != 2:
                raise ValueError(f"positions must have shape (n_robots, 2), got "
                                 f"{np.shape(positions)}")
            self._velocities = np.zeros_like(self._positions)
            n_robots = self._positions.shape[0]
        else:
            if hose.source != "free" or hose.n_robots:
                raise ValueError("hose must have source='free' and no attached robots (the "
                                 "team's robots are loaded points, not constraints)")
            if hose.solver.scheme != "backward_euler":
                raise ValueError("hose.solver.scheme must be 'backward_euler' (the implicit "
                                 f"drive relies on it), got {hose.solver.scheme!r}")
            knots = np.asarray(robot_knots, dtype=float)
            if knots.ndim != 1 or knots.size < 1 or knots.min() < 0 or \
                    knots.max() > hose.params.length:
                raise ValueError(f"robot_knots must lie in [0, {hose.params.length:g}], got "
                                 f"{robot_knots!r}")
            n_robots = knots.size
            self.robot_knots = knots
            self._basis = bspline.basis_matrix(hose.knots, knots)
            self._mass_xx = hose.mass[0::2, 0::2].copy()
            # A free hose without robots gets a 1-D empty constraint array from Hose, which
            # the numba kernels cannot index; give it the (0, 2n) shape they expect.
            hose.constraints = np.zeros((0, 2 * hose.n_control))
        self.switched_on = np.ones(n_robots, dtype=bool)
        self.max_speeds = np.full(n_robots, robot.max_speed)
        self.drive_forces = np.zeros((n_robots, 2))
        self.time = 0.0
        self.dt = POC_SOLVER.dt if hose is None else hose.solver.dt

    @classmethod
    def unlinked(cls, positions, robot: RobotParams | None = None, dt: float = 0.02) -> Team:
        """Robots moving on their own (Fig. 2.4), integrated with steps of ``dt`` seconds."""
        team = cls(positions, RobotParams() if robot is None else robot)
        validate.positive("dt", dt)
        team.dt = dt
        return team

    @classmethod
    def linked(cls, centerline, cable: HoseParams, robot_knots, robot: RobotParams | None = None,
               solver: SolverParams | None = None) -> Team:
        """Robots carried by a free cable laid along ``centerline`` ``(m, 2)``, at rest arc
        lengths ``robot_knots`` (m)."""
        solver = POC_SOLVER if solver is None else solver
        hose = Hose.from_centerline(centerline, cable, solver, robot_knots=(), source="free")
        return cls(None, RobotParams() if robot is None else robot, hose, robot_knots)

    @property
    def n_robots(self) -> int:
        """Number of robots."""
        return self.switched_on.size

    @property
    def positions(self) -> np.ndarray:
        """Robot positions, m, ``(n_robots, 2)``."""
        if self.hose is None:
            return self._positions.copy()
        return self._basis @ self.hose.control_points

    @property
    def velocities(self) -> np.ndarray:
        """Robot velocities, m/s, ``(n_robots, 2)``."""
        if self.hose is None:
            return self._velocities.copy()
        return self._basis @ self.hose.velocities

    def switch_off(self, robot: int) -> None:
        """Cut robot ``robot``'s commands: its wheels idle and it can only be dragged."""
        if not (isinstance(robot, (int, np.integer)) and 0 <= robot < self.n_robots):
            raise ValueError(f"robot must be an index in [0, {self.n_robots}), got {robot!r}")
        self.switched_on[robot] = False

    def _drive(self, commands, velocities, h):
        """Explicit drive forces (N) and the added masses (kg) that make the servo implicit."""
        r = self.robot
        limit = np.where(self.switched_on, r.traction, r.off_resistance)
        gain = np.where(self.switched_on, r.drive_damping, r.off_resistance / r.stiction_speed)
        wanted = gain[:, None] * (commands * self.switched_on[:, None] - velocities)
        size = np.hypot(wanted[:, 0], wanted[:, 1])
        slipping = size > limit
        forces = np.where(slipping[:, None], wanted * (limit / np.maximum(size, 1e-300))[:, None],
                          wanted)
        added = np.where(slipping, 0.0, gain * h)
        return forces, added

    def advance(self, commands, period: float) -> None:
        """Hold the velocity ``commands`` (m/s, ``(n_robots, 2)``; clipped to each robot's
        full speed, ignored for switched-off robots) for ``period`` seconds."""
        commands = np.array(commands, dtype=float)
        if commands.shape != (self.n_robots, 2) or not np.all(np.isfinite(commands)):
            raise ValueError(f"commands must be finite with shape ({self.n_robots}, 2), got "
                             f"{np.shape(commands)}")
        validate.positive("period", period)
        speed = np.hypot(commands[:, 0], commands[:, 1])
        over = speed > self.max_speeds
        commands[over] *= (self.max_speeds[over] / speed[over])[:, None]
        n_steps = max(1, round(period / self.dt))
        if self.hose is None:
            self._integrate(commands, n_steps, period / n_steps)
        else:  # a step GEDS cannot solve (a taut cable snapping) is retried with shorter ones
            start = self.hose.get_state(), self.drive_forces.copy()
            for attempt in range(3):
                try:
                    steps = n_steps * 2**attempt
                    self._integrate(commands, steps, period / steps)
                    break
                except SimulationError:
                    self.hose.set_state(start[0])
                    self.drive_forces = start[1]
                    if attempt == 2:
                        raise
        self.time += period

    def _integrate(self, commands, n_steps, h):
        m = self.robot.mass
        for _ in range(n_steps):
            forces, added = self._drive(commands, self.velocities, h)
            if self.hose is None:
                self._velocities += h * forces / (m + added)[:, None]
                self._positions += h * self._velocities
            else:
                hose = self.hose
                load = (self._basis.T * (m + added)) @ self._basis
                hose.mass[0::2, 0::2] = self._mass_xx + load  # eq. 2.18 plus point masses
                hose.mass[1::2, 1::2] = self._mass_xx + load
                hose.move_robots(np.zeros((0, 2)), h, n_steps=1,
                                 external_forces=self._basis.T @ forces)  # eq. 2.25
            self.drive_forces = forces


# ----------------------------------------------------------------------------- controllers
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


# ----------------------------------------------------------------------------- experiments
@dataclass
class LineFollowingRun:
    """A recorded line-following run (§2.2.1.3, Fig. 2.3). Robot 0 is the leader."""

    times: np.ndarray
    """Control instants, s, ``(k,)``."""
    positions: np.ndarray
    """Robot positions, m, ``(k, 3, 2)``; robot 0 leads, 1 is the middle, 2 the rear."""
    ratios: np.ndarray
    """Box ratio of the segment ahead of robots 1 and 2, ``(k, 2)``."""
    states: np.ndarray
    """States of robots 1 and 2 (strings of :data:`STATES`), ``(k, 2)``."""
    control_points: np.ndarray
    """Hose control points, m, ``(k, n, 2)``."""
    knots: np.ndarray
    """The hose's knot vector (to evaluate the snapshots)."""
    robot_knots: np.ndarray
    """Rest arc lengths of robots 0, 1, 2 on the hose, m."""
    heading: float
    """The line's (leader's) direction, rad."""
    params: LineFollowingParams
    """The heuristic's parameters."""

    def segment(self, k: int, follower: int, n_points: int = 60) -> np.ndarray:
        """Polyline of the segment ahead of ``follower`` (1 or 2) at snapshot ``k``."""
        u = np.linspace(self.robot_knots[follower], self.robot_knots[follower - 1], n_points)
        return bspline.evaluate(self.knots, self.control_points[k], np.sort(u))

    def state_sequence(self, follower: int) -> list[str]:
        """The successive distinct states of ``follower`` (1 or 2)."""
        seq = []
        for state in self.states[:, follower - 1]:
            if not seq or seq[-1] != state:
                seq.append(str(state))
        return seq


def line_following_team(params: LineFollowingParams, robot: RobotParams | None = None,
                        cable: HoseParams | None = None, solver: SolverParams | None = None):
    """The initial team of Fig. 2.3a: the robots on the line, both cable segments folded."""
    cable = ELECTRICAL_CABLE if cable is None else cable
    half = cable.length / 2
    x = np.array([2 * params.initial_chord, params.initial_chord, 0.0])
    anchors = np.column_stack([x[::-1], np.zeros(3)])  # from the rear robot (u = 0) forward
    centerline = bulged_centerline(anchors, half, sides=[1, -1])
    return Team.linked(centerline, cable, [2 * half, half, 0.0], robot, solver)


def run_line_following(params: LineFollowingParams | None = None,
                       robot: RobotParams | None = None, cable: HoseParams | None = None,
                       solver: SolverParams | None = None,
                       progress: bool = False) -> LineFollowingRun:
    """The line-following experiment of §2.2.1 (Fig. 2.3) on the electrical cable.

    The leader (robot 0) drives along +x at ``leader_speed``; each trailing robot drives along
    the leader's heading at the speed its segment's state gives (:func:`segment_state`).
    """
    params = LineFollowingParams() if params is None else params
    robot = RobotParams() if robot is None else robot
    if robot.max_speed < max(params.fast_speed, params.leader_speed):
        raise ValueError(f"robot.max_speed {robot.max_speed} m/s is below the heuristic's "
                         "fastest speed")
    team = line_following_team(params, robot, cable, solver)
    heading = 0.0
    along = np.array([math.cos(heading), math.sin(heading)])
    n_periods = int(round(params.duration / params.control_period))
    knots, robot_knots = team.hose.knots, team.robot_knots
    times, positions, ratios, states, snapshots = [], [], [], [], []
    for k in tqdm(range(n_periods + 1), desc="line following", disable=not progress):
        run_states, run_ratios = [], []
        for follower in (1, 2):
            u = np.sort(np.linspace(robot_knots[follower], robot_knots[follower - 1], 60))
            box = segment_box(bspline.evaluate(knots, team.hose.control_points, u), heading)
            run_ratios.append(box.ratio)
            run_states.append(segment_state(box.ratio, params))
        times.append(team.time)
        positions.append(team.positions)
        ratios.append(run_ratios)
        states.append(run_states)
        snapshots.append(team.hose.control_points.copy())
        if k == n_periods:
            break
        speeds = [params.leader_speed] + [follower_speed(s, params) for s in run_states]
        team.advance(np.outer(speeds, along), params.control_period)
    return LineFollowingRun(np.array(times), np.array(positions), np.array(ratios),
                            np.array(states), np.array(snapshots), knots, robot_knots, heading,
                            params)


@dataclass
class PathRun:
    """A recorded path-following run (§2.2.2.3, Figs. 2.4–2.7). Robot 0 leads."""

    case: str
    """One of :data:`CASES`."""
    times: np.ndarray
    """Control instants, s, ``(k,)``."""
    positions: np.ndarray
    """Robot positions, m, ``(k, 3, 2)``."""
    velocities: np.ndarray
    """Robot velocities, m/s, ``(k, 3, 2)``."""
    references: np.ndarray
    """Reference positions, m, ``(k, 3, 2)``."""
    reference_headings: np.ndarray
    """Path direction at the references, rad, ``(k, 3)``."""
    levels: np.ndarray
    """Commanded speed levels (0, 0.5, 1; NaN for a switched-off robot), ``(k, 3)``."""
    path: Path
    """The path followed."""
    control_points: np.ndarray | None = None
    """Hose control points, m, ``(k, n, 2)`` (linked cases)."""
    knots: np.ndarray | None = None
    """The hose's knot vector (linked cases)."""
    extra: dict = field(default_factory=dict)
    """Case details (e.g. which robot is slowed or switched off)."""

    @property
    def errors(self) -> np.ndarray:
        """Distance from each robot to its reference, m, ``(k, 3)``."""
        return np.linalg.norm(self.positions - self.references, axis=2)

    def travelled(self) -> np.ndarray:
        """Distance each robot travelled, m, ``(3,)``."""
        return np.linalg.norm(np.diff(self.positions, axis=0), axis=2).sum(axis=0)

    def path_deviation(self) -> np.ndarray:
        """Largest distance of each robot from the path, m, ``(3,)``."""
        return np.array([[self.path.distance(p) for p in self.positions[:, r]]
                         for r in range(self.positions.shape[1])]).max(axis=1)


def _heading_noise(params: PathFollowingParams, n_periods, n_robots, rng):
    """AR(1) heading errors, rad, ``(n_periods, n_robots)``, stationary std ``heading_noise``."""
    a = math.exp(-params.control_period / params.noise_time)
    noise = np.zeros((n_periods, n_robots))
    theta = params.heading_noise * rng.standard_normal(n_robots)
    for k in range(n_periods):
        noise[k] = theta
        theta = a * theta + params.heading_noise * math.sqrt(1 - a * a) * \
            rng.standard_normal(n_robots)
    noise[:, 0] *= params.leader_noise_scale
    return noise


def run_path_following(case: str, params: PathFollowingParams | None = None,
                       robot: RobotParams | None = None, cable: HoseParams | None = None,
                       solver: SolverParams | None = None, path: Path | None = None,
                       linked: bool | None = None, seed: int = 0,
                       progress: bool = False) -> PathRun:
    """One path-following experiment of §2.2.2.3.

    ``case`` is 'unlinked' (Fig. 2.4), 'linked' (Fig. 2.5), 'slowed' (Fig. 2.6: the rear
    robot's full speed is ``slow_factor`` of the others') or 'switched_off' (Fig. 2.7: the rear
    robot's commands are cut from the start). ``linked`` overrides whether the cable is there
    (default: all cases but 'unlinked'), e.g. to run the switched-off robot without cable.
    The heading noise comes from ``seed``; every case with the same seed sees the same noise.
    The cable's length is replaced by ``(1 + slack) * spacing`` per segment between robots.
    """
    if case not in CASES:
        raise ValueError(f"case must be one of {CASES}, got {case!r}")
    if not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    params = PathFollowingParams() if params is None else params
    robot = RobotParams() if robot is None else robot
    cable = LIGHT_CABLE if cable is None else cable
    path = Path.s_curve() if path is None else path
    linked = case != "unlinked" if linked is None else bool(linked)
    n_robots = 3
    offsets = params.spacing * np.arange(n_robots - 1, -1, -1.0)  # leader first
    start = path.point(offsets)
    if linked:
        cable = cable.replace(length=params.spacing * (1 + params.slack) * (n_robots - 1))
        centerline = bulged_centerline(start[::-1], cable.length / (n_robots - 1),
                                       sides=[1, -1])
        team = Team.linked(centerline, cable, np.linspace(cable.length, 0.0, n_robots), robot,
                           LIGHT_SOLVER if solver is None else solver)
    else:
        team = Team.unlinked(start, robot, (LIGHT_SOLVER if solver is None else solver).dt)
    if case == "slowed":
        team.max_speeds[-1] = params.slow_factor * robot.max_speed
    if case == "switched_off":
        team.switch_off(n_robots - 1)
    duration = params.duration or (path.length - offsets[0]) / params.reference_speed
    n_periods = int(round(duration / params.control_period))
    noise = _heading_noise(params, n_periods, n_robots, np.random.default_rng(seed))
    controller = PathController(params, n_robots)
    record = {k: [] for k in ("times", "positions", "velocities", "references", "headings",
                              "levels", "control_points")}
    for k in tqdm(range(n_periods + 1), desc=case, disable=not progress):
        s_ref = offsets + params.reference_speed * team.time
        references = path.point(s_ref)
        moving = (s_ref < path.length) * params.reference_speed
        headings = path.heading(s_ref)
        feedforward = moving[:, None] * np.column_stack([np.cos(headings), np.sin(headings)])
        commands, levels = controller.command(team.positions, references, team.max_speeds,
                                              params.control_period, feedforward)
        levels = np.where(team.switched_on, levels, np.nan)
        record["times"].append(team.time)
        record["positions"].append(team.positions)
        record["velocities"].append(team.velocities)
        record["references"].append(references)
        record["headings"].append(headings)
        record["levels"].append(levels)
        if linked:
            record["control_points"].append(team.hose.control_points.copy())
        if k == n_periods:
            break
        cos, sin = np.cos(noise[k]), np.sin(noise[k])
        turned = np.column_stack([cos * commands[:, 0] - sin * commands[:, 1],
                                  sin * commands[:, 0] + cos * commands[:, 1]])
        team.advance(turned, params.control_period)
    return PathRun(case, np.array(record["times"]), np.array(record["positions"]),
                   np.array(record["velocities"]), np.array(record["references"]),
                   np.array(record["headings"]), np.array(record["levels"]), path,
                   np.array(record["control_points"]) if linked else None,
                   team.hose.knots if linked else None,
                   {"linked": linked, "slowed_robot": 2 if case == "slowed" else None,
                    "switched_off_robot": 2 if case == "switched_off" else None})


def run_path_cases(params: PathFollowingParams | None = None, robot: RobotParams | None = None,
                   cable: HoseParams | None = None, solver: SolverParams | None = None,
                   seed: int = 0, progress: bool = False) -> dict[str, PathRun]:
    """The four experiments of §2.2.2.3 with the same noise, plus their unlinked
    counterfactuals 'slowed_unlinked' and 'switched_off_unlinked' (the thesis's "in an unlinked
    system the last robot would have remained stuck")."""
    runs = {case: run_path_following(case, params, robot, cable, solver, seed=seed,
                                     progress=progress) for case in CASES}
    for case in ("slowed", "switched_off"):
        run = run_path_following(case, params, robot, cable, solver, linked=False, seed=seed)
        run.case = f"{case}_unlinked"
        runs[run.case] = run
    return runs


ROBOT_NAMES = ("leader", "middle", "rear")


def tracking_table(runs: dict[str, PathRun]) -> pd.DataFrame:
    """Tracking errors per case and robot: mean, RMS, largest and final distance to the
    reference (m), largest distance from the path (m), distance travelled (m)."""
    rows = []
    for name, run in runs.items():
        errors, travelled, deviation = run.errors, run.travelled(), run.path_deviation()
        for r, robot_name in enumerate(ROBOT_NAMES):
            rows.append({"case": name, "robot": robot_name,
                         "mean_error_m": errors[:, r].mean(),
                         "rms_error_m": math.sqrt(np.mean(errors[:, r] ** 2)),
                         "max_error_m": errors[:, r].max(), "final_error_m": errors[-1, r],
                         "max_path_deviation_m": deviation[r], "travelled_m": travelled[r],
                         "duration_s": run.times[-1]})
    return pd.DataFrame(rows)


def run_seeds(params: PathFollowingParams | None = None, robot: RobotParams | None = None,
              cable: HoseParams | None = None, solver: SolverParams | None = None,
              seeds=(0,), progress: bool = False) -> list[dict[str, PathRun]]:
    """:func:`run_path_cases` for each seed in ``seeds`` (independent heading noises)."""
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    return [run_path_cases(params, robot, cable, solver, seed=int(s))
            for s in tqdm(seeds, desc="seeds", disable=not progress)]


def seed_table(runs_by_seed: list[dict[str, PathRun]]) -> pd.DataFrame:
    """:func:`tracking_table` of every seed averaged over the seeds, with the standard
    deviation across seeds of the mean error and the number of seeds."""
    tables = [tracking_table(runs).assign(seed=k) for k, runs in enumerate(runs_by_seed)]
    frame = pd.concat(tables, ignore_index=True)
    grouped = frame.groupby(["case", "robot"], sort=False)
    table = grouped.mean(numeric_only=True).drop(columns="seed")
    table["mean_error_sd_m"] = grouped["mean_error_m"].std(ddof=1).fillna(0.0)
    table["n_seeds"] = grouped.size()
    return table.reset_index()


def _interval(values):
    """Mean and a normal-approximation 95 % interval of ``values`` (NaN bounds for one)."""
    values = np.asarray(values, dtype=float)
    mean = float(values.mean())
    if values.size < 2:
        return mean, math.nan, math.nan
    half = 1.96 * float(values.std(ddof=1)) / math.sqrt(values.size)
    return mean, mean - half, mean + half


def claim_measures(runs_by_seed: list[dict[str, PathRun]]) -> dict[str, tuple]:
    """The §2.2.2.3 claims as measured quantities, each ``(mean, ci_low, ci_high)`` over the
    seeds: follower (middle and rear) mean error linked / unlinked; rear error slowed / linked;
    middle robot's largest distance from the path, slowed and linked; middle error
    switched-off / linked; the switched-off robot's travelled distance linked and unlinked."""
    def per_seed(function):
        return _interval([function(runs) for runs in runs_by_seed])

    def mean_error(runs, case, robots):
        return float(runs[case].errors[:, robots].mean())

    return {
        "unlinked_mean_error_m": per_seed(lambda r: mean_error(r, "unlinked", [0, 1, 2])),
        "follower_error_linked_over_unlinked": per_seed(
            lambda r: mean_error(r, "linked", [1, 2]) / mean_error(r, "unlinked", [1, 2])),
        "leader_error_linked_over_unlinked": per_seed(
            lambda r: mean_error(r, "linked", [0]) / mean_error(r, "unlinked", [0])),
        "rear_error_slowed_over_linked": per_seed(
            lambda r: mean_error(r, "slowed", [2]) / mean_error(r, "linked", [2])),
        "middle_path_deviation_slowed_m": per_seed(
            lambda r: float(r["slowed"].path_deviation()[1])),
        "middle_path_deviation_linked_m": per_seed(
            lambda r: float(r["linked"].path_deviation()[1])),
        "middle_error_switched_off_over_linked": per_seed(
            lambda r: mean_error(r, "switched_off", [1]) / mean_error(r, "linked", [1])),
        "switched_off_travel_linked_m": per_seed(
            lambda r: float(r["switched_off"].travelled()[2])),
        "switched_off_travel_unlinked_m": per_seed(
            lambda r: float(r["switched_off_unlinked"].travelled()[2])),
    }


THESIS_CLAIMS = {
    "unlinked_mean_error_m": ("fig_2_4", "unlinked robots follow the desired positions easily "
                              "and accurately"),
    "follower_error_linked_over_unlinked": ("fig_2_5", "linked: the leader's wanderings are "
                                            "propagated to the other robots, mispositioned "
                                            "toward the end (ratio > 1)"),
    "leader_error_linked_over_unlinked": ("fig_2_5", "linked: the rear robots' inertia "
                                          "impedes the leader's course corrections (ratio > 1)"),
    "rear_error_slowed_over_linked": ("fig_2_6", "slowed rear robot: the robots are unable to "
                                      "follow their references (ratio > 1)"),
    "middle_path_deviation_slowed_m": ("fig_2_6", "slowed rear robot: the middle robot is "
                                       "moved out of the path, taking a shortcut"),
    "middle_path_deviation_linked_m": ("fig_2_6", "(reference for the shortcut: linked team "
                                       "with all robots healthy)"),
    "middle_error_switched_off_over_linked": ("fig_2_7", "switched-off rear robot: the robots "
                                              "lag from their references since the beginning "
                                              "and never recover (ratio > 1)"),
    "switched_off_travel_linked_m": ("fig_2_7", "the switched-off robot has been moving, "
                                     "albeit far from its reference (> 0 m)"),
    "switched_off_travel_unlinked_m": ("fig_2_7", "in an unlinked system the switched-off "
                                       "robot would have remained at its initial position "
                                       "(0 m)"),
}
"""For each measure of :func:`claim_measures`: the figure and the thesis's statement."""


def _squeeze(sequence, longest: int = 8):
    """A long state sequence cut to its first ``longest`` states (a chattering tail)."""
    return sequence if len(sequence) <= longest else sequence[:longest] + ["..."]


def link_effect(params: PathFollowingParams | None = None, robot: RobotParams | None = None,
                seeds=(0,), cable: HoseParams | None = None,
                solver: SolverParams | None = None) -> dict[str, tuple]:
    """How the cable changes tracking (Fig. 2.5 against Fig. 2.4): for each seed, the mean
    error of the followers (middle, rear) and of the leader, linked over unlinked, as
    ``(mean, ci_low, ci_high)`` over ``seeds``; also the plain mean errors, m."""
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    measures = {"follower_ratio": [], "leader_ratio": [], "follower_linked_m": [],
                "follower_unlinked_m": [], "leader_linked_m": [], "leader_unlinked_m": []}
    for seed in seeds:
        pair = {case: run_path_following(case, params, robot, cable, solver, seed=int(seed))
                for case in ("unlinked", "linked")}
        follower = {case: float(run.errors[:, 1:].mean()) for case, run in pair.items()}
        leader = {case: float(run.errors[:, 0].mean()) for case, run in pair.items()}
        measures["follower_ratio"].append(follower["linked"] / follower["unlinked"])
        measures["leader_ratio"].append(leader["linked"] / leader["unlinked"])
        for case in pair:
            measures[f"follower_{case}_m"].append(follower[case])
            measures[f"leader_{case}_m"].append(leader[case])
    return {name: _interval(values) for name, values in measures.items()}


WEAK_ROBOT = RobotParams(drive_damping=2.0, traction=0.3, off_resistance=0.2)
"""Robots much weaker than the default (a 0.3 N stall force at full speed, our choice), against
which the light cable's pulls matter: the case in which Fig. 2.5's claim shows up."""
