"""The robots of thesis §2.2 and the cables they carry: holonomic mobile robots (the SR1 robots,
attached through bearings, so the cable exerts a force but no torque on them), alone or linked
by a free GEDS cable.

Robot model (our choice; the thesis gives none)
-----------------------------------------------
A robot is a point mass ``m`` carried by the cable at the rest arc length ``u_r`` (a *point
mass* of the GEDS hose, :meth:`hosekit.geds.Hose.set_point_masses`, not a position constraint):
the robot is **not** position-controlled. Its wheels push with a force-speed line
``F = c (v_cmd - v)`` (a DC motor) saturated at the traction limit; a switched-off robot has
``v_cmd = 0`` and resists with a regularised Coulomb force capped by its idle wheels'
resistance. So a robot is slowed by what the cable pulls, is dragged when the cable pulls
harder than its traction, and a switched-off robot stays put until the cable pulls harder than
its resistance.

In the GEDS integrator (backward Euler, eq. 2.20) the servo is made implicit through the point
masses alone: adding ``c h`` to the robot's mass and the explicit force ``c (v_cmd - v_n)``
gives exactly the implicit force ``c (v_cmd - v_{n+1})``
(``(m + c h)(v_{n+1} - v_n) / h = c (v_cmd - v_n) + cable``). The robot's mass enters the
hose's consistent mass matrix as ``m N(u_r) N(u_r)^T`` (eq. 2.18 with a point mass). Unlinked
robots use the same update without the cable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from hosekit import bspline, linalg, validate
from hosekit.geds import Hose, HoseParams, SimulationError, SolverParams

# ----------------------------------------------------------------------------- cables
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
    validate.choice("kind", kind, tuple(CABLES))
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


WEAK_ROBOT = RobotParams(drive_damping=2.0, traction=0.3, off_resistance=0.2)
"""Robots much weaker than the default (a 0.3 N stall force at full speed, our choice), against
which the light cable's pulls matter: the case in which Fig. 2.5's claim shows up."""


# ----------------------------------------------------------------------------- laying a cable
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


# ----------------------------------------------------------------------------- the team
class Team:
    """Three (or more) holonomic robots, unlinked or carried by a free GEDS cable.

    Parameters
    ----------
    positions : array (n_robots, 2)
        Initial robot positions, m (unlinked team); ignored for a linked team.
    robot : RobotParams
        The robots' parameters (all alike).
    hose : Hose, optional
        A hose with a free source and **no** attached robots; the robots are point masses it
        carries at ``robot_knots`` (:meth:`hosekit.geds.Hose.set_point_masses`). Build linked
        teams with :meth:`linked`.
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
                                 "team's robots are point masses, not constraints)")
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
            hose.set_point_masses(knots, np.full(n_robots, robot.mass))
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
        return linalg.matmul(self._basis, self.hose.control_points)

    @property
    def velocities(self) -> np.ndarray:
        """Robot velocities, m/s, ``(n_robots, 2)``."""
        if self.hose is None:
            return self._velocities.copy()
        return linalg.matmul(self._basis, self.hose.velocities)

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
        """Backward Euler steps of ``h`` seconds; a linked robot's mass is raised by the drive's
        ``c h`` while its wheels grip (the implicit servo of the module docstring)."""
        m = self.robot.mass
        for _ in range(n_steps):
            forces, added = self._drive(commands, self.velocities, h)
            if self.hose is None:
                self._velocities += h * forces / (m + added)[:, None]
                self._positions += h * self._velocities
            else:
                hose = self.hose
                hose.set_point_masses(self.robot_knots, m + added)  # eq. 2.18 plus point masses
                hose.move_robots(np.zeros((0, 2)), h, n_steps=1,
                                 external_forces=linalg.matmul(self._basis.T, forces))  # eq. 2.25
            self.drive_forces = forces

