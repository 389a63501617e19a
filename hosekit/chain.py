"""A cheap hose for learning fast: an inextensible chain of the GEDS control points (thesis
ch. 6, future work: "learn on a simple model, refine on the realistic one").

:class:`ChainHose` has the interface the hose-deployment task uses of a GEDS
:class:`~hosekit.geds.Hose` (``straight``, ``control_points``, ``targets``, ``knots``,
``reset_shape``, ``settle``, ``get_state`` / ``set_state``, ``move_robots`` raising
:class:`~hosekit.geds.SimulationError` subclasses with a ``kind``), so the task's perception,
rewards and terminal tests run unchanged on it: the hose drawn is the same clamped cubic
B-spline through the chain's points.

The model: the control points are joined by rigid links whose rest lengths are those of the
straight GEDS hose (their sum is the hose's length); the source end ``p_0`` is fixed where the
hose was laid, as GEDS pins it. A move drags the robot's point (the tip, ``p_{n-1}``) along the
straight line to its target in sub-steps; after each sub-step the chain is projected back onto
its link lengths by one sweep of FABRIK's two passes (tip to source following the leader, then
source to tip from the fixed source); at the move's end the sweeps are repeated until the tip
is within :data:`TOLERANCE` of where the robot holds it. No mass, no friction, no bending
stiffness and therefore no forces: the robot forces it reports are zeros.

Several robots (the team task, :class:`~hosekit.deploy.team.HoseTeamEnv`): each robot holds
the control point whose rest arc length (Greville abscissa) is nearest its GEDS knot (at 10
points, the middle robot of two at L/2 holds ``p_4``, at 3 L / 7; the tip's knot L is
``p_{n-1}``), so the task's states and actions, hence its Q-tables, are those of the GEDS team.
The anchors are the source and the robots in their order along the chain; a move drags the
robots' points in sub-steps and after each every sub-chain between consecutive anchors is
projected by FABRIK with both anchors held (a robot that does not move stays put); points
beyond the last robot, if it is not at the tip, follow it. A sub-chain lying straight on its
anchors' line is first bent into a slight arch (:data:`UNFOLD`), as FABRIK cannot buckle it.
The one-robot-at-the-tip chain keeps its own kernel, bit for bit.

A target farther from the source than the chain's reach is an infeasible move
(:class:`OutOfReachError`, kind ``"out_of_reach"``), refused like GEDS's failed moves: the
chain stays as it was. The reach is the hose's length times ``1 + max_stretch``; beyond its
rest length the chain is stretched uniformly (links scaled together), as a hose pulled taut.
With several robots the test is per sub-chain: its anchors may be at most its rest length
times ``1 + max_stretch`` apart (:attr:`ChainHose.reaches`)."""

from __future__ import annotations

import math

import numba
import numpy as np

from hosekit import bspline, linalg, validate
from hosekit.geds.hose import MoveResult, NotConvergedError, SimulationError
from hosekit.geds.params import HoseParams, SolverParams
from hosekit.hose_model import HoseState

SUBSTEP = 0.02
"""Longest sub-step of the dragged tip, m (our choice: 2 cm, a fifth of the links of a 1 m
hose of 10 control points; 25 sub-steps per 0.5 m move)."""
TOLERANCE = 1e-6
"""Distance from the robot at which a projected tip counts as attached, m (our choice)."""
MAX_ITERATIONS = 20_000
"""FABRIK iterations allowed per sub-step before the move counts as not converged (our
choice: a sub-step takes a handful, but FABRIK converges slowly when the chain is nearly
taut; a whole move just short of full extension took 2,913 iterations, about 30 µs)."""

UNFOLD = 1e-3
"""Height of the arch, a fraction of its rest length, into which a sub-chain between two
robots that lies straight on their line is bent before it is shortened (our choice: FABRIK
cannot buckle a straight chain; 1 mm on a 1 m hose)."""

_OK, _OUT_OF_REACH, _NOT_CONVERGED = 0, -1, -2


class OutOfReachError(SimulationError):
    """The robot's target lies beyond the chain's reach (kind ``"out_of_reach"``)."""

    kind = "out_of_reach"


@numba.njit(cache=True)
def _project(points, lengths, source, tip, tol, max_iterations):
    """FABRIK: move ``points`` in place so consecutive points are ``lengths`` apart, the first
    at ``source`` and the last within ``tol`` of ``tip``; the iterations used, or -1."""
    n = points.shape[0]
    for iteration in range(max_iterations):
        points[n - 1, 0] = tip[0]
        points[n - 1, 1] = tip[1]
        for i in range(n - 2, -1, -1):  # follow the leader, from the tip
            dx = points[i, 0] - points[i + 1, 0]
            dy = points[i, 1] - points[i + 1, 1]
            d = math.sqrt(dx * dx + dy * dy)
            if d < 1e-15:
                dx, dy, d = 1.0, 0.0, 1.0
            points[i, 0] = points[i + 1, 0] + lengths[i] * dx / d
            points[i, 1] = points[i + 1, 1] + lengths[i] * dy / d
        points[0, 0] = source[0]
        points[0, 1] = source[1]
        for i in range(n - 1):  # and back from the fixed source
            dx = points[i + 1, 0] - points[i, 0]
            dy = points[i + 1, 1] - points[i, 1]
            d = math.sqrt(dx * dx + dy * dy)
            if d < 1e-15:
                dx, dy, d = 1.0, 0.0, 1.0
            points[i + 1, 0] = points[i, 0] + lengths[i] * dx / d
            points[i + 1, 1] = points[i, 1] + lengths[i] * dy / d
        ex = points[n - 1, 0] - tip[0]
        ey = points[n - 1, 1] - tip[1]
        if math.sqrt(ex * ex + ey * ey) <= tol:
            return iteration + 1
    return -1


@numba.njit(cache=True)
def _drag(points, rest, lengths, source, start, end, n_sub, max_stretch, tol, max_iterations,
          strains):
    """Drag the tip from ``start`` to ``end`` in ``n_sub`` equal sub-steps: one FABRIK sweep
    after each sub-step on the way, the full projection at the end (``lengths`` is scratch,
    ``strains[k]`` the uniform stretch of sub-step k); returns the total sweeps, or a negative
    status (the points are then partly moved)."""
    total_rest = 0.0
    for i in range(rest.shape[0]):
        total_rest += rest[i]
    iterations = 0
    tip = np.empty(2)
    for k in range(1, n_sub + 1):
        f = k / n_sub
        tip[0] = start[0] + f * (end[0] - start[0])
        tip[1] = start[1] + f * (end[1] - start[1])
        strains[k - 1] = 0.0
        used = _segment_step(points, rest, lengths, total_rest, source, tip, k == n_sub,
                             max_stretch, tol, max_iterations, strains[k - 1:k], False)
        if used < 0:
            return used
        iterations += used
    return iterations


@numba.njit(cache=True)
def _segment_step(points, rest, lengths, total_rest, source, tip, final, max_stretch, tol,
                  max_iterations, strain, unfold):
    """One sub-step on one sub-chain (views of the arrays): its first point held at
    ``source``, its last at ``tip``; the FABRIK sweeps used (one sweep on the way, the full
    projection when ``final``), or a negative status; ``strain[0]`` becomes the larger of
    itself and the sub-chain's uniform stretch. A taut sub-chain is laid straight. With
    ``unfold`` a sub-chain lying on its anchors' line is first bent (:func:`_unfold`): the
    team's sub-chains between robots; the one-robot chain of :func:`_drag` does without, as
    it always has (its episodes are pinned bit for bit by ``tests/data``)."""
    dx = tip[0] - source[0]
    dy = tip[1] - source[1]
    distance = math.sqrt(dx * dx + dy * dy)
    if distance > total_rest * (1.0 + max_stretch) + tol:
        return _OUT_OF_REACH
    scale = max(1.0, distance / total_rest)
    strain[0] = max(strain[0], scale - 1.0)
    for i in range(rest.shape[0]):
        lengths[i] = rest[i] * scale
    if distance >= total_rest * scale * (1.0 - 1e-12):
        position = 0.0
        for i in range(rest.shape[0]):
            position += lengths[i]
            points[i + 1, 0] = source[0] + dx * position / distance
            points[i + 1, 1] = source[1] + dy * position / distance
        points[0, 0] = source[0]
        points[0, 1] = source[1]
        return 0
    if unfold:
        _unfold(points, rest, total_rest, source, dx, dy, distance)
    if not final:
        return _project(points, lengths, source, tip, 0.0, 1) + 1
    used = _project(points, lengths, source, tip, tol, max_iterations)
    if used < 0:
        return _NOT_CONVERGED
    return used


@numba.njit(cache=True)
def _unfold(points, rest, total_rest, source, dx, dy, distance):
    """Bend a sub-chain lying on the line of its anchors, which FABRIK cannot shorten (its
    passes keep the points on the line): an arch of :data:`UNFOLD` of its rest length
    towards the left of ``source`` -> tip (the way it then buckles is our choice)."""
    if distance < 1e-15 or points.shape[0] < 3:
        return
    ux, uy = dx / distance, dy / distance
    for i in range(1, points.shape[0] - 1):
        offset = (points[i, 0] - source[0]) * uy - (points[i, 1] - source[1]) * ux
        if abs(offset) > 1e-9 * total_rest:
            return
    position = 0.0
    for i in range(1, points.shape[0] - 1):
        position += rest[i - 1]
        bump = UNFOLD * total_rest * math.sin(math.pi * position / total_rest)
        points[i, 0] -= bump * uy
        points[i, 1] += bump * ux


@numba.njit(cache=True)
def _follow(points, rest, first):
    """Follow the leader: the points after ``first`` (a free end) take their rest lengths
    along the directions they had."""
    for i in range(first, points.shape[0] - 1):
        dx = points[i + 1, 0] - points[i, 0]
        dy = points[i + 1, 1] - points[i, 1]
        d = math.sqrt(dx * dx + dy * dy)
        if d < 1e-15:
            dx, dy, d = 1.0, 0.0, 1.0
        points[i + 1, 0] = points[i, 0] + rest[i] * dx / d
        points[i + 1, 1] = points[i, 1] + rest[i] * dy / d


@numba.njit(cache=True)
def _drag_anchors(points, rest, lengths, anchors, totals, start, end, n_sub, max_stretch, tol,
                  max_iterations, anchor, strain, failed):
    """Drag the anchors (indices ``anchors``, ascending, ``anchors[0] = 0`` the source) from
    ``start`` to ``end`` (rows per anchor) in ``n_sub`` equal sub-steps; after each, every
    sub-chain between consecutive anchors is projected with both ends held (one sweep on the
    way, the full projection at the end, as :func:`_drag`) and the points beyond the last
    anchor follow it. ``totals`` are the sub-chains' rest lengths, ``lengths`` and ``anchor``
    scratch; ``strain[0]`` the largest stretch, ``failed[0]`` the sub-chain that failed.
    Returns the total sweeps, or a negative status (the points are then partly moved)."""
    m = anchors.shape[0]
    iterations = 0
    for k in range(1, n_sub + 1):
        f = k / n_sub
        for j in range(m):
            anchor[j, 0] = start[j, 0] + f * (end[j, 0] - start[j, 0])
            anchor[j, 1] = start[j, 1] + f * (end[j, 1] - start[j, 1])
        for j in range(m - 1):  # refuse the sub-step before moving anything
            dx = anchor[j + 1, 0] - anchor[j, 0]
            dy = anchor[j + 1, 1] - anchor[j, 1]
            if math.sqrt(dx * dx + dy * dy) > totals[j] * (1.0 + max_stretch) + tol:
                failed[0] = j
                return _OUT_OF_REACH
        for j in range(m - 1):
            a, b = anchors[j], anchors[j + 1]
            used = _segment_step(points[a:b + 1], rest[a:b], lengths[a:b], totals[j],
                                 anchor[j], anchor[j + 1], k == n_sub, max_stretch, tol,
                                 max_iterations, strain, True)
            if used < 0:
                failed[0] = j
                return used
            iterations += used
        last = anchors[m - 1]
        if last < points.shape[0] - 1:  # a free end beyond the last robot
            points[last, 0] = anchor[m - 1, 0]
            points[last, 1] = anchor[m - 1, 1]
            _follow(points, rest, last)
    return iterations


class ChainHose(HoseState):
    """An inextensible chain of control points with the task's interface of a GEDS hose.

    Parameters
    ----------
    control_points : array (n, 2)
        Initial points, m; ``p_0`` is the source (fixed), ``p_{n-1}`` the tip.
    params : HoseParams
        The hose; only its ``length`` is used (the chain has no material).
    solver : SolverParams
        Only ``n_control`` (through :meth:`straight`) is used.
    robot_knots : sequence of float
        Where robots hold the hose, the GEDS knots in (0, L] (robot order, as in
        ``Hose``): each robot holds the control point whose Greville abscissa (its rest arc
        length on the straight chain) is nearest its knot, ties going to the source's side;
        the tip's knot ``L`` is the last point. Two robots may not share a point, nor hold the
        source.
    rest_lengths : array (n - 1,), optional
        Link lengths, m; default the distances between ``control_points``.
    max_stretch : float
        Largest uniform strain the chain takes when pulled beyond its length (0: inextensible);
        a target beyond ``L (1 + max_stretch)`` from the source is out of reach.

    Notes
    -----
    Build it with :meth:`straight`, which takes the rest lengths from the straight GEDS hose
    of the same parameters (``Hose.straight``): its control points are collinear, so the links
    add up to the hose's length. A bent B-spline is a little shorter than its control polygon,
    so the drawn hose of a bent chain is shorter than ``L`` (by 0.3 % for a quarter circle of
    10 control points).
    """

    def __init__(self, control_points, params: HoseParams | None = None,
                 solver: SolverParams | None = None, robot_knots=(), rest_lengths=None,
                 max_stretch: float = 0.0):
        self.params = HoseParams() if params is None else params
        self.solver = SolverParams() if solver is None else solver
        points = np.array(control_points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] < 4:
            raise ValueError("control_points must have shape (n >= 4, 2), got "
                             f"{np.shape(control_points)}")
        if not np.all(np.isfinite(points)):
            raise ValueError("control_points must be finite")
        length = self.params.length
        knots_r = np.atleast_1d(np.asarray(robot_knots, dtype=float))
        if knots_r.ndim != 1 or not np.all((knots_r > 0) & (knots_r <= length * (1 + 1e-12))):
            raise ValueError(f"robot_knots must lie in (0, {length:g}], got {knots_r.tolist()}")
        if rest_lengths is None:
            rest_lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
        rest = np.array(rest_lengths, dtype=float)
        if rest.shape != (points.shape[0] - 1,) or not np.all(rest > 0):
            raise ValueError(f"rest_lengths must hold {points.shape[0] - 1} positive lengths, "
                             f"got {rest.tolist()}")
        validate.non_negative("max_stretch", max_stretch)
        self.control_points = points
        self.velocities = np.zeros_like(points)
        self.rest_lengths = rest
        self.max_stretch = float(max_stretch)
        self.robot_knots = np.minimum(knots_r, length)
        self.knots = bspline.clamped_knots(points.shape[0], length)
        n = points.shape[0]
        greville = bspline.greville_abscissae(self.knots)
        indices = []
        for u in self.robot_knots:
            if abs(u - length) <= 1e-12 * length:
                indices.append(n - 1)
                continue
            distance = np.abs(greville - u)
            indices.append(int(np.flatnonzero(distance <= distance.min() + 1e-9 * length)[0]))
        self.robot_indices = np.array(indices, dtype=np.int64)
        """The control point each robot holds (robot order)."""
        if np.any(self.robot_indices == 0) or \
                np.unique(self.robot_indices).size != self.robot_indices.size:
            raise ValueError(f"robot_knots {self.robot_knots.tolist()} put robots on the control "
                             f"points {self.robot_indices.tolist()}: each robot needs a point of "
                             "its own, not the source's (0)")
        self.attachment_knots = np.where(self.robot_indices == n - 1, length,
                                         greville[self.robot_indices])
        """Rest arc length of each robot's control point (``L`` at the tip), m."""
        self._single = self.robot_indices.tolist() == [n - 1]
        order = np.argsort(self.robot_indices, kind="stable")
        self._order = order
        self._anchors = np.concatenate([[0], self.robot_indices[order]]).astype(np.int64)
        self._totals = np.array([rest[a:b].sum() for a, b in
                                 zip(self._anchors[:-1], self._anchors[1:], strict=True)])
        self._anchor = np.zeros((self._anchors.size, 2))
        self.time = 0.0
        self._lengths = np.zeros_like(rest)
        self._attach()

    @classmethod
    def straight(cls, params: HoseParams | None = None, solver: SolverParams | None = None,
                 angle: float = 0.0, origin=(0.0, 0.0), **kwargs) -> ChainHose:
        """A straight chain from ``origin`` in direction ``angle`` (rad), its links those of
        the straight GEDS hose (:meth:`hosekit.geds.Hose.straight`)."""
        params = HoseParams() if params is None else params
        solver = SolverParams() if solver is None else solver
        direction = np.array([math.cos(angle), math.sin(angle)])
        u = np.linspace(0.0, params.length, solver.n_control)
        samples = np.asarray(origin, dtype=float) + u[:, None] * direction
        _, control = bspline.interpolate(samples, params.length)
        return cls(control, params, solver, **kwargs)

    def _attach(self) -> None:
        """Targets as GEDS lays them out: the source's two rows, then two per robot."""
        rows = [self.control_points[0]]
        rows += [self.control_points[i] for i in self.robot_indices]
        self.targets = np.concatenate(rows).astype(float)

    @property
    def n_control(self) -> int:
        """Number of control points."""
        return self.control_points.shape[0]

    @property
    def n_robots(self) -> int:
        """Robots attached."""
        return int(self.robot_knots.size)

    @property
    def reach(self) -> float:
        """Farthest the tip can be from the source, m."""
        return float(self.rest_lengths.sum()) * (1.0 + self.max_stretch)

    @property
    def reaches(self) -> np.ndarray:
        """Farthest apart the two anchors of each sub-chain can be, m: source to the nearest
        robot, then between robots consecutive along the chain."""
        return self._totals * (1.0 + self.max_stretch)

    def robot_positions(self) -> np.ndarray:
        """Positions of the robots' control points, m, shape ``(n_robots, 2)``."""
        return self.control_points[self.robot_indices].copy()

    # ----------------------------------------------------------------- state
    def reset_shape(self, control_points, velocities=None) -> None:
        """Lay the chain in a new shape (links not yet projected: :meth:`settle` does it); the
        source and the robot take the positions of the first and last points."""
        points = np.asarray(control_points, dtype=float)
        if points.shape != self.control_points.shape or not np.all(np.isfinite(points)):
            raise ValueError(f"control_points must be finite with shape "
                             f"{self.control_points.shape}, got {points.shape}")
        self.control_points[:] = points
        self._attach()
        self.time = 0.0

    # ----------------------------------------------------------------- moves
    def settle_steps(self, duration: float) -> int:
        """``Hose.settle_steps``' interface: a settle is one projection, whatever
        ``duration``."""
        return 1

    def settle(self, duration: float, **kwargs) -> MoveResult:
        """Project the chain onto its link lengths with the source and the robot held still
        (GEDS relaxes the laying pre-strain here); ``duration`` only advances the clock."""
        if not self.n_robots:
            return self._result(1, duration, 0)
        held = self.targets[2:].reshape(self.n_robots, 2)
        return self.move_robots(held, duration, self.settle_steps(duration))

    def move_robots(self, robot_positions, duration: float, n_steps: int | None = None,
                    **kwargs) -> MoveResult:
        """Drag the robots in straight lines to ``robot_positions`` (shape (n_robots, 2)).

        Sub-steps: at least ``n_steps`` and at most :data:`SUBSTEP` long (for the robot that
        moves farthest). One robot at the tip: the whole chain is projected from the source.
        Otherwise each sub-chain between consecutive anchors (the source, then the robots in
        their order along the chain) is projected with both anchors held where they are at
        that sub-step (a robot that does not move stays put), and the points beyond the last
        robot, if it is not at the tip, follow it. Raises
        :class:`OutOfReachError` if a sub-step's tip lies beyond :attr:`reach` (a sub-chain's
        anchors farther apart than its entry of :attr:`reaches`), or
        :class:`~hosekit.geds.NotConvergedError` if the projection does not converge; the chain
        is then left as it was. ``duration`` only advances the clock; ``kwargs`` of GEDS's
        ``move_robots`` (``smooth``, ``record``, ...) are accepted and ignored.
        """
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
        if n_steps is None:
            n_steps = 1
        if int(n_steps) != n_steps or n_steps < 1:
            raise ValueError(f"n_steps must be a positive integer, got {n_steps!r}")
        positions = np.asarray(robot_positions, dtype=float)
        if positions.shape != (self.n_robots, 2) or not np.all(np.isfinite(positions)):
            raise ValueError(f"robot positions must be finite with shape ({self.n_robots}, 2), "
                             f"got {positions.shape}")
        if not self.n_robots:
            raise ValueError("a chain without a robot has nothing to move")
        if not self._single:
            return self._move_anchors(positions, duration, int(n_steps))
        start, end = self.targets[2:4].copy(), positions[0]
        n_sub = max(int(n_steps), math.ceil(linalg.norm(end - start) / SUBSTEP))
        strains = np.zeros(n_sub)
        before = self.control_points.copy()
        status = _drag(self.control_points, self.rest_lengths, self._lengths, self.targets[:2],
                       start, end, n_sub, self.max_stretch, TOLERANCE, MAX_ITERATIONS, strains)
        if status < 0:
            self.control_points[:] = before
            if status == _OUT_OF_REACH:
                raise OutOfReachError(f"the target {end.tolist()} lies beyond the chain's reach "
                                      f"({self.reach:.4g} m from the source)", time=self.time)
            raise NotConvergedError(f"the chain's projection did not converge in "
                                    f"{MAX_ITERATIONS} iterations", time=self.time)
        self.targets[2:4] = end
        self.time += duration
        return self._result(n_steps, duration, status, float(strains.max()))

    def drive(self, robot_positions: np.ndarray, duration: float, n_steps: int) -> np.ndarray:
        """``Hose.drive``'s interface: :meth:`move_robots`, returning the robots' forces (zero:
        the chain has none); :meth:`undo_drive` restores the state before it."""
        before = self.get_state()
        forces = self.move_robots(robot_positions, duration, n_steps).robot_forces
        self._drive_undo = before
        return forces

    def undo_drive(self) -> None:
        """Put the chain back into its state before the last successful :meth:`drive`."""
        before = getattr(self, "_drive_undo", None)
        if before is None:
            raise RuntimeError("undo_drive needs a successful drive before it")
        self.set_state(before)

    def _move_anchors(self, positions: np.ndarray, duration: float, n_steps: int) -> MoveResult:
        """:meth:`move_robots` for robots elsewhere than (only) at the tip."""
        held = self.targets[2:].reshape(self.n_robots, 2)
        source = self.targets[:2].reshape(1, 2)
        start = np.concatenate([source, held[self._order]])
        end = np.concatenate([source, positions[self._order]])
        farthest = float(np.linalg.norm(end - start, axis=1).max())
        n_sub = max(n_steps, math.ceil(farthest / SUBSTEP))
        strain = np.zeros(1)
        failed = np.zeros(1, dtype=np.int64)
        before = self.control_points.copy()
        status = _drag_anchors(self.control_points, self.rest_lengths, self._lengths,
                               self._anchors, self._totals, start, end, n_sub, self.max_stretch,
                               TOLERANCE, MAX_ITERATIONS, self._anchor, strain, failed)
        if status < 0:
            self.control_points[:] = before
            a, b = self._anchors[failed[0]], self._anchors[failed[0] + 1]
            if status == _OUT_OF_REACH:
                raise OutOfReachError(f"the targets {positions.tolist()} pull the sub-chain of "
                                      f"points {a}..{b} beyond its reach "
                                      f"({self.reaches[failed[0]]:.4g} m)", time=self.time)
            raise NotConvergedError(f"the projection of the sub-chain of points {a}..{b} did "
                                    f"not converge in {MAX_ITERATIONS} iterations",
                                    time=self.time)
        self.targets[2:] = positions.ravel()
        self.time += duration
        return self._result(n_steps, duration, status, float(strain[0]))

    def _result(self, n_steps: int, duration: float, iterations: int,
                strain: float = 0.0) -> MoveResult:
        return MoveResult(times=np.arange(1, n_steps + 1) * (duration / n_steps),
                          robot_forces=np.zeros((n_steps, self.n_robots, 2)),
                          source_force=np.zeros((n_steps, 2)), snapshots=None,
                          newton_iterations=int(iterations), strain=np.full(n_steps, strain))
