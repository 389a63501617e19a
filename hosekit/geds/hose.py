"""The :class:`Hose` users hold: a planar GEDS hose on the floor, pinned (or clamped) at the
source, with robots attached at knots ``u_r`` (thesis §2.3, eq. 2.1–2.27)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hosekit import bspline, linalg
from hosekit.geds import dynamics
from hosekit.geds.dynamics import Numerics, Physics, allocate_work, move, solve_static
from hosekit.geds.energy import Quadrature, add_point_masses, mass_matrix, potential
from hosekit.geds.params import HoseParams, SolverParams
from hosekit.hose_model import HoseState

SOURCES = ("pinned", "clamped", "free")


class SimulationError(RuntimeError):
    """The simulator refused a move or an equilibrium; ``kind`` says why.

    Raised as one of its subclasses, each with its own ``kind`` (one of :data:`KINDS`):
    :class:`StrainLimitError` (``"strain_limit"``: the axial strain exceeded
    ``SolverParams.max_strain``, at every step split the integrator tried),
    :class:`NotConvergedError` (``"not_converged"``: Newton's method did not converge even at
    the finest split) and :class:`NotFiniteError` (``"not_finite"``: the state was NaN or
    infinite). A failed move leaves the hose as it was before it.

    Attributes
    ----------
    kind : str
        Machine-readable reason, one of :data:`KINDS`.
    time : float or None
        Hose time at the start of the step that failed, s (None for an equilibrium).
    strain : float or None
        For ``"strain_limit"``: the largest axial strain |eps_s| of the refused state.
    """

    kind = "simulation"

    def __init__(self, message: str, *, time: float | None = None,
                 strain: float | None = None):
        super().__init__(message)
        self.time = time
        self.strain = strain


class StrainLimitError(SimulationError):
    """The hose would stretch beyond ``SolverParams.max_strain`` (kind ``"strain_limit"``)."""

    kind = "strain_limit"


class NotConvergedError(SimulationError):
    """Newton's method did not converge even with the finest sub-steps (kind
    ``"not_converged"``)."""

    kind = "not_converged"


class NotFiniteError(SimulationError):
    """The hose's state was NaN or infinite (kind ``"not_finite"``)."""

    kind = "not_finite"


KINDS = ("strain_limit", "not_converged", "not_finite")
"""The ``kind`` of each :class:`SimulationError` subclass."""

_ERRORS = {dynamics.OVERSTRETCHED: StrainLimitError, dynamics.NEWTON_FAILED: NotConvergedError,
           dynamics.NOT_FINITE: NotFiniteError}


@dataclass
class MoveResult:
    """What :meth:`Hose.move_robots` returns."""

    times: np.ndarray
    """Times of the steps' ends, s, shape ``(n_steps,)`` (relative to the move's start)."""
    robot_forces: np.ndarray
    """Force each robot exerts on the hose at the end of each step, N, ``(n_steps, n_robots, 2)``
    (eq. 2.23, 2.27: the Lagrange multipliers of the attachment constraints)."""
    source_force: np.ndarray
    """Force of the source attachment on the hose, N, ``(n_steps, 2)``."""
    snapshots: np.ndarray | None
    """Control points at the start and after each step, ``(n_steps + 1, n, 2)``, if recorded."""
    newton_iterations: int
    """Newton iterations used by the whole move."""
    strain: np.ndarray
    """Largest axial strain |eps_s| along the hose at the end of each step (of its sub-steps,
    if it was split), dimensionless, ``(n_steps,)``."""


class Hose(HoseState):
    """A planar GEDS hose: cubic B-spline control points with Cosserat stretching and bending.

    Parameters
    ----------
    control_points : array (n, 2)
        Initial control points, m. The rest length is ``params.length``; the curve parameter
        ``u in [0, L]`` is the rest arc length.
    params : HoseParams
        Material, geometry and friction.
    solver : SolverParams
        Integrator settings. ``solver.n_control`` is ignored here (the number of control points
        is that of ``control_points``).
    robot_knots : sequence of float
        Knots ``u_r in (0, L]`` where robots hold the hose (eq. 2.21); ``L`` is the tip.
    source : {'pinned', 'clamped', 'free'}
        The end ``u = 0`` is fixed at its initial position; 'clamped' also fixes the tangent
        direction there (along ``p_1 - p_0``); 'free' leaves it loose (a cable carried only by
        robots, as in §2.2).
    velocities : array (n, 2), optional
        Initial control-point velocities, m/s (default zero).
    point_masses : sequence of (float, float), optional
        ``(u, m)`` pairs: a mass ``m`` kg carried by the hose at rest arc length ``u in [0, L]``
        (a robot that rides on the hose instead of constraining it, as in §2.2). See
        :meth:`set_point_masses`.

    Notes
    -----
    Build hoses with :meth:`straight` or :meth:`from_centerline`. Robots are moved with
    :meth:`move_robots`, which integrates eq. 2.20 with the constraints of eq. 2.26 and returns
    the force each robot exerts (eq. 2.23, 2.27).

    ``mass`` is the consistent mass matrix of eq. 2.18 with the point masses added,
    ``hose_mass`` the hose's alone. The ground friction (eq. 2.25) is lumped from the hose's own
    mass: a point mass stands on its own wheels and brings no hose friction with it.
    """

    _move_cache = None
    """(key, (physics, numerics, work)) of :meth:`_move_arguments`; None until the first
    move."""

    def __init__(self, control_points, params: HoseParams | None = None,
                 solver: SolverParams | None = None, robot_knots=(), source: str = "pinned",
                 velocities=None, point_masses=()):
        self.params = HoseParams() if params is None else params
        self.solver = SolverParams() if solver is None else solver
        points = np.array(control_points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] < 4:
            raise ValueError("control_points must have shape (n >= 4, 2), got "
                             f"{np.shape(control_points)}")
        if not np.all(np.isfinite(points)):
            raise ValueError("control_points must be finite")
        if source not in SOURCES:
            raise ValueError(f"source must be one of {SOURCES}, got {source!r}")
        length = self.params.length
        knots_r = np.atleast_1d(np.asarray(robot_knots, dtype=float))
        lowest = 0.0 if source == "free" else 1e-12 * length
        if knots_r.size and (not np.all(np.isfinite(knots_r)) or knots_r.min() < lowest
                             or knots_r.max() > length * (1 + 1e-12)):
            raise ValueError(f"robot_knots must lie in (0, {length:g}] (0 is the source, "
                             f"{length:g} the tip; [0, {length:g}] with a free source), got "
                             f"{knots_r.tolist()}")
        if len(np.unique(knots_r)) != knots_r.size:
            raise ValueError(f"robot_knots must be distinct, got {knots_r.tolist()}")
        self.control_points = points
        self.velocities = self._checked_velocities(velocities, points.shape)
        self.robot_knots = np.minimum(knots_r, length)
        self.source = source
        self.knots = bspline.clamped_knots(points.shape[0], length)
        self.quadrature = Quadrature.build(self.knots, self.solver.n_quad)
        self.hose_mass = mass_matrix(self.knots, self.params.linear_density)
        self.lumped_mass = self.hose_mass[::2, ::2].sum(axis=1)
        self.mass = self.hose_mass.copy()
        self.point_knots = np.zeros(0)
        self.point_masses = np.zeros(0)
        self._point_basis = np.zeros((0, points.shape[0]))
        pairs = self._checked_pairs(point_masses)
        if pairs.size:
            self.set_point_masses(pairs[:, 0], pairs[:, 1])
        self.time = 0.0
        self._build_constraints()
        self._allocate()

    @staticmethod
    def _checked_pairs(point_masses) -> np.ndarray:
        try:
            pairs = np.asarray(point_masses, dtype=float)
        except (TypeError, ValueError):
            pairs = None
        if pairs is not None and pairs.size == 0:
            pairs = pairs.reshape(0, 2)
        if pairs is None or pairs.ndim != 2 or pairs.shape[1] != 2:
            raise ValueError(f"point_masses must be a sequence of (u, m) pairs, got "
                             f"{point_masses!r}")
        return pairs

    @staticmethod
    def _checked_velocities(velocities, shape) -> np.ndarray:
        if velocities is None:
            return np.zeros(shape)
        values = np.array(velocities, dtype=float)
        if values.shape != shape or not np.all(np.isfinite(values)):
            raise ValueError(f"velocities must be finite with shape {shape}, got "
                             f"{values.shape}")
        return values

    # ----------------------------------------------------------------- construction
    @classmethod
    def straight(cls, params: HoseParams | None = None, solver: SolverParams | None = None,
                 angle: float = 0.0, origin=(0.0, 0.0), **kwargs) -> Hose:
        """A straight hose at rest from ``origin`` in direction ``angle`` (rad)."""
        params = HoseParams() if params is None else params
        solver = SolverParams() if solver is None else solver
        direction = np.array([math.cos(angle), math.sin(angle)])
        u = np.linspace(0.0, params.length, solver.n_control)
        samples = np.asarray(origin, dtype=float) + u[:, None] * direction
        _, control = bspline.interpolate(samples, params.length)
        return cls(control, params, solver, **kwargs)

    @classmethod
    def from_centerline(cls, points, params: HoseParams | None = None,
                        solver: SolverParams | None = None, selection: str = "greville",
                        snap: bool = False, **kwargs) -> Hose:
        """A hose through a sampled centerline (§2.3.6, Fig. 2.12).

        The centerline is sampled at ``solver.n_control`` points by arc length and the cubic
        spline interpolating them is built. ``selection='uniform'`` is the thesis's selection:
        equal arc lengths, reached at uniform parameters. The default, 'greville', samples the
        centerline at the Greville abscissae of the knots and interpolates there: on 100
        rounded random hoses of chapter 5 the uniform selection leaves the hose pre-stretched
        by 11 % (median of the largest strain; 15 % at worst; the interpolant oscillates near
        the ends), Greville by 1.6 % (2.8 % at worst); see the ch2 notebook. The
        centerline's length must be within 5 % of ``params.length`` (the rest length).
        """
        params = HoseParams() if params is None else params
        solver = SolverParams() if solver is None else solver
        if selection not in ("greville", "uniform"):
            raise ValueError(f"selection must be 'greville' or 'uniform', got {selection!r}")
        length = bspline.polyline_length(points)
        if abs(length - params.length) > 0.05 * params.length:
            raise ValueError(f"centerline length {length:.4g} m differs from params.length "
                             f"{params.length:.4g} m by more than 5 %")
        knots = bspline.clamped_knots(solver.n_control, params.length)
        if selection == "uniform":
            u = np.linspace(0.0, params.length, solver.n_control)
        else:
            u = bspline.greville_abscissae(knots)
        samples = bspline.arc_length_samples(points, u / params.length, snap=snap)
        _, control = bspline.interpolate(samples, params.length, u)
        return cls(control, params, solver, **kwargs)

    def set_point_masses(self, knots, masses) -> None:
        """Carry masses ``masses`` (kg, each >= 0) at rest arc lengths ``knots`` (m, in
        ``[0, L]``), replacing those carried before: ``mass`` becomes ``hose_mass`` plus
        ``m N(u) N(u)^T`` for each (eq. 2.18 with point masses).

        Cheap to call every time step with the same knots and new masses (the basis is kept).
        """
        knots = np.atleast_1d(np.asarray(knots, dtype=float))
        masses = np.atleast_1d(np.asarray(masses, dtype=float))
        length = self.params.length
        if knots.ndim != 1 or not np.all(np.isfinite(knots)) or (
                knots.size and (knots.min() < 0.0 or knots.max() > length * (1 + 1e-12))):
            raise ValueError(f"knots must be rest arc lengths in [0, {length:g}] m, got "
                             f"{knots.tolist()}")
        if masses.shape != knots.shape or not np.all(np.isfinite(masses)) or np.any(masses < 0):
            raise ValueError(f"masses must hold one finite mass >= 0 kg per knot "
                             f"({knots.size}), got {masses.tolist()}")
        knots = np.minimum(knots, length)
        if not np.array_equal(knots, self.point_knots):
            self._point_basis = bspline.basis_matrix(self.knots, knots) if knots.size \
                else np.zeros((0, self.n_control))
            self.point_knots = knots
        self.point_masses = masses.copy()
        add_point_masses(self.mass, self.hose_mass, self._point_basis, self.point_masses)

    @property
    def total_mass(self) -> float:
        """Mass of the hose and the point masses it carries, kg."""
        return self.params.linear_density * self.params.length + float(self.point_masses.sum())

    def _constraint_layout(self):
        """The constraint rows that depend on the layout alone (the knots, ``robot_knots`` and
        the source's kind), built once: the source's rows, the clamp's row left zero (it
        follows the shape), the robots' rows; and the robots' basis rows."""
        key = (self.robot_knots.tobytes(), self.source)
        if getattr(self, "_layout_key", None) != key:
            n = self.control_points.shape[0]
            rows = []
            source_rows = bspline.basis_matrix(self.knots, [0.0])[0]
            for c in range(2 if self.source != "free" else 0):
                row = np.zeros(2 * n)
                row[c::2] = source_rows
                rows.append(row)
            if self.source == "clamped":
                rows.append(np.zeros(2 * n))
            n_source = len(rows)
            basis = bspline.basis_matrix(self.knots, self.robot_knots) if self.robot_knots.size \
                else np.zeros((0, n))
            for r in range(self.robot_knots.size):
                for c in range(2):
                    row = np.zeros(2 * n)
                    row[c::2] = basis[r]
                    rows.append(row)
            self._layout = (np.array(rows, dtype=float).reshape(-1, 2 * n), n_source, basis)
            self._layout_key = key
        return self._layout

    def _build_constraints(self):
        """The constraints ``C p = b`` of the current shape: the source held where it is (and
        clamped along its tangent), every robot's knot where it lies."""
        template, n_source, basis = self._constraint_layout()
        constraints = template.copy()
        targets = np.zeros(template.shape[0])
        if self.source != "free":
            targets[0] = self.control_points[0, 0]
            targets[1] = self.control_points[0, 1]
        if self.source == "clamped":
            tangent = self.control_points[1] - self.control_points[0]
            normal = np.array([-tangent[1], tangent[0]]) / linalg.norm(tangent)
            constraints[2, 0:2] = -normal
            constraints[2, 2:4] = normal
        self._n_source_rows = n_source
        targets[n_source:] = linalg.matmul(basis, self.control_points).ravel()  # robots' (x, y)
        self.constraints = constraints
        self.targets = targets

    def _allocate(self):
        n = self.control_points.shape[0]
        self._work = allocate_work(n, self.constraints.shape[0])
        self._no_force = np.zeros(2 * n)
        self._no_snapshots = np.zeros((0, n, 2))
        self._drive_buffers: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._drive_start = (np.zeros((n, 2)), np.zeros((n, 2)))
        self._drive_undo = None
        self._move_cache = None

    # ----------------------------------------------------------------- geometry
    @property
    def n_control(self) -> int:
        """Number of control points."""
        return self.control_points.shape[0]

    @property
    def n_robots(self) -> int:
        """Number of attached robots."""
        return self.robot_knots.size

    def points(self, n_points: int = 101) -> np.ndarray:
        """The centerline as a polyline of ``n_points`` points at uniform rest arc length."""
        u = np.linspace(0.0, self.params.length, int(n_points))
        return bspline.evaluate(self.knots, self.control_points, u)

    def evaluate(self, u, deriv: int = 0) -> np.ndarray:
        """``q(u)`` or its derivatives at rest arc lengths ``u`` (eq. 2.3)."""
        return bspline.evaluate(self.knots, self.control_points, u, deriv)

    def arc_length(self) -> float:
        """Current (stretched) length of the centerline, m."""
        return bspline.arc_length(self.knots, self.control_points)

    def robot_positions(self) -> np.ndarray:
        """Positions ``q(u_r)`` of the attachment points, m, shape ``(n_robots, 2)``."""
        if not self.n_robots:
            return np.zeros((0, 2))
        return self.evaluate(self.robot_knots)

    def tangents(self, u) -> np.ndarray:
        """Unit tangents ``t = q'/|q'|`` at ``u`` (the director e3 of Fig. 2.8/2.10)."""
        d = self.evaluate(u, 1)
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def point_load(self, u: float, force) -> np.ndarray:
        """Generalised forces ``f_i = f N_i(u)`` of a point force at ``u`` (eq. 2.25), (n, 2)."""
        basis = bspline.basis_matrix(self.knots, [u])[0]
        return basis[:, None] * np.asarray(force, dtype=float)[None, :]

    # ----------------------------------------------------------------- energies
    def _evaluate_potential(self, mode, exact=True, part="total"):
        if part not in ("total", "stretching", "bending"):
            raise ValueError(f"part must be 'total', 'stretching' or 'bending', got {part!r}")
        grad = np.zeros(2 * self.n_control)
        hess = np.zeros((2 * self.n_control, 2 * self.n_control)) if mode == 2 \
            else self._work.hess
        q = self.quadrature
        stretch = self.params.stretching_stiffness if part != "bending" else 0.0
        bend = self.params.bending_stiffness if part != "stretching" else 0.0
        energy = potential(self.control_points, q.first, q.d1, q.d2, q.weights, stretch, bend,
                           0.0, mode, grad, hess, self._work.parts, exact)
        return energy, grad, hess

    def potential_energy(self) -> float:
        """``U`` of eq. 2.11 (stretching + bending), J."""
        return self._evaluate_potential(0)[0]

    def energies(self) -> dict:
        """Stretching, bending, kinetic and total energy, J, and the largest axial strain."""
        total, _, _ = self._evaluate_potential(0)
        stretching, bending, strain = self._work.parts
        kinetic = self.kinetic_energy()
        return {"stretching": stretching, "bending": bending, "kinetic": kinetic,
                "total": total + kinetic, "max_strain": strain}

    def kinetic_energy(self) -> float:
        """``T = 1/2 v^T M v`` (eq. 2.15, 2.18), J."""
        v = self.velocities.ravel()
        return 0.5 * float(linalg.matmul(v, linalg.matmul(self.mass, v)))

    def energy_gradient(self, part: str = "total") -> np.ndarray:
        """``P = dU/dp`` (eq. 2.17), N, shape ``(n, 2)``; ``part`` 'stretching' or 'bending'
        gives the gradient of that energy alone (the forces of Fig. 2.11 are ``-P``)."""
        return self._evaluate_potential(1, part=part)[1].reshape(-1, 2)

    def energy_hessian(self, exact: bool = True) -> np.ndarray:
        """``d2U/dp2`` in the flattened layout ``[x0, y0, x1, ...]``, N/m."""
        return self._evaluate_potential(2, exact)[2]

    def stretching_force_density(self, u) -> np.ndarray:
        """Axial force ``N = E A eps_s`` along the hose at ``u`` (Fig. 2.11a), N."""
        d = np.linalg.norm(self.evaluate(u, 1), axis=1)
        return self.params.stretching_stiffness * (d - 1.0)

    def bending_moment(self, u) -> np.ndarray:
        """Bending moment ``M = E I eps_b`` along the hose at ``u`` (Fig. 2.11c), N m."""
        d1, d2 = self.evaluate(u, 1), self.evaluate(u, 2)
        kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.sum(d1 * d1, axis=1)
        return self.params.bending_stiffness * kappa

    # ----------------------------------------------------------------- constraints
    def constraint_residual(self) -> float:
        """Largest violation of the source and robot attachment constraints, m."""
        return float(np.max(np.abs(linalg.matmul(self.constraints, self.control_points.ravel())
                                   - self.targets)))

    def _robot_targets(self, robot_positions) -> np.ndarray:
        robot_positions = np.asarray(robot_positions, dtype=float)
        if robot_positions.shape != (self.n_robots, 2):
            raise ValueError(f"robot positions must have shape ({self.n_robots}, 2), got "
                             f"{robot_positions.shape}")
        if not np.all(np.isfinite(robot_positions)):
            raise ValueError("robot positions must be finite")
        targets = self.targets.copy()
        targets[self._n_source_rows:] = robot_positions.ravel()
        return targets

    # ----------------------------------------------------------------- dynamics
    def move_robots(self, robot_positions, duration: float, n_steps: int | None = None,
                    smooth: bool = True, record: bool = False, external_forces=None) -> MoveResult:
        """Move the robots from where they are to ``robot_positions`` in ``duration`` seconds.

        Each robot follows a straight line with a smoothstep speed profile (zero speed at both
        ends; ``smooth=False`` for constant speed) while the hose obeys eq. 2.20 with ground
        friction. ``n_steps`` defaults to ``ceil(duration / solver.dt)``.
        ``external_forces`` (n, 2) are extra generalised forces on the control points.

        A step that fails is retried split into up to ``2**solver.max_split`` sub-steps.
        Raises :class:`SimulationError` if it still fails; its ``kind`` says why: the hose
        stretches beyond ``solver.max_strain`` (``"strain_limit"``), Newton's method does not
        converge (``"not_converged"``) or the state is not finite (``"not_finite"``). The hose
        is then left as it was before the move.
        """
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
        if n_steps is None:
            n_steps = self.settle_steps(duration)
        if int(n_steps) != n_steps or n_steps < 1:
            raise ValueError(f"n_steps must be a positive integer, got {n_steps!r}")
        n_steps = int(n_steps)
        targets = self._robot_targets(robot_positions)
        f_ext = self._external_forces(external_forces)
        forces = np.zeros((n_steps, self.constraints.shape[0]))
        strains = np.zeros(n_steps)
        snapshots = (np.zeros((n_steps + 1, self.n_control, 2)) if record
                     else self._no_snapshots)
        start_points, start_velocities = self.control_points.copy(), self.velocities.copy()
        status, iterations, failed = self._run_move(self.targets.copy(), targets, f_ext,
                                                    duration, n_steps, smooth, forces, strains,
                                                    snapshots)
        if status != dynamics.OK:  # a failed move leaves the hose as it was before it
            self.control_points[:] = start_points
            self.velocities[:] = start_velocities
            self._raise(status, duration, self.time + failed * duration / n_steps)
        self.targets = targets
        self.time += duration
        k = self._n_source_rows
        return MoveResult(times=np.arange(1, n_steps + 1) * (duration / n_steps),
                          robot_forces=forces[:, k:].reshape(n_steps, self.n_robots, 2),
                          source_force=(forces[:, :2].copy() if self.source != "free"
                                        else np.zeros((n_steps, 2))),
                          snapshots=snapshots if record else None,
                          newton_iterations=iterations, strain=strains)

    def drive(self, robot_positions: np.ndarray, duration: float, n_steps: int) -> np.ndarray:
        """:meth:`move_robots` for a caller's inner loop (the deployment task's step): the same
        move, bit for bit, without the argument checks and the :class:`MoveResult`.

        ``robot_positions`` must be a finite float array of shape ``(n_robots, 2)`` and
        ``n_steps`` a positive int (the caller checks them once). Returns the robots' forces,
        N, ``(n_steps, n_robots, 2)`` as :attr:`MoveResult.robot_forces`, in a buffer the next
        drive overwrites. Raises :class:`SimulationError` as :meth:`move_robots`, leaving the
        hose as it was; :meth:`undo_drive` puts back the state before the last drive.
        """
        targets = self.targets.copy()
        targets[self._n_source_rows:] = robot_positions.ravel()
        buffers = self._drive_buffers.get(n_steps)
        if buffers is None:
            forces = np.zeros((n_steps, self.constraints.shape[0]))
            robot_forces = forces[:, self._n_source_rows:].reshape(n_steps, self.n_robots, 2)
            buffers = (forces, np.zeros(n_steps), robot_forces)
            self._drive_buffers[n_steps] = buffers
        forces, strains, robot_forces = buffers
        np.copyto(self._drive_start[0], self.control_points)
        np.copyto(self._drive_start[1], self.velocities)
        before = self.targets  # the kernel only reads its start targets: no copy
        status, _, failed = self._run_move(before, targets, self._no_force, duration,
                                           n_steps, True, forces, strains, self._no_snapshots)
        if status != dynamics.OK:
            self.control_points[:] = self._drive_start[0]
            self.velocities[:] = self._drive_start[1]
            self._raise(status, duration, self.time + failed * duration / n_steps)
        self._drive_undo = (before, self.time)
        self.targets = targets
        self.time += duration
        return robot_forces

    def undo_drive(self) -> None:
        """Put the hose back into its state before the last successful :meth:`drive`."""
        if self._drive_undo is None:
            raise RuntimeError("undo_drive needs a successful drive before it")
        self.control_points[:] = self._drive_start[0]
        self.velocities[:] = self._drive_start[1]
        self.targets, self.time = self._drive_undo

    def _external_forces(self, external_forces) -> np.ndarray:
        if external_forces is None:
            return self._no_force
        forces = np.asarray(external_forces, dtype=float)
        if forces.size != 2 * self.n_control or not np.all(np.isfinite(forces)):
            raise ValueError(f"external_forces must be finite generalised forces of shape "
                             f"({self.n_control}, 2), got shape {forces.shape}")
        return np.ascontiguousarray(forces.reshape(-1))

    def settle_steps(self, duration: float) -> int:
        """Time steps of a ``duration`` s move or settle left to the default:
        ``ceil(duration / solver.dt)``, at least 1 (a caller of :meth:`drive` passes it to
        repeat :meth:`settle` exactly)."""
        return max(1, math.ceil(duration / self.solver.dt - 1e-9))

    def settle(self, duration: float, **kwargs) -> MoveResult:
        """Let the hose evolve for ``duration`` seconds with the robots held still."""
        return self.move_robots(self.targets[self._n_source_rows:].reshape(-1, 2), duration,
                                **kwargs)

    def _run_move(self, b_start, b_end, f_ext, duration, n_steps, smooth, forces, strains,
                  snapshots):
        physics, numerics, work = self._move_arguments()
        return move(self.control_points, self.velocities, self.constraints, b_start, b_end,
                    f_ext, float(duration), n_steps, smooth, forces, strains, snapshots, physics,
                    numerics, work)

    def _move_arguments(self):
        """The :class:`~hosekit.geds.dynamics.Physics`, :class:`~hosekit.geds.dynamics.Numerics`
        and :class:`~hosekit.geds.dynamics.Work` of :func:`dynamics.move`, as the plain tuples it
        takes; built once, and again only when the parameters, the solver, the quadrature or the
        mass matrix they come from has been replaced."""
        cache = self._move_cache
        if cache is not None:
            key = cache[0]
            if key[0] is self.params and key[1] is self.solver and key[2] is self.quadrature \
                    and key[3] is self.mass and key[4] is self.lumped_mass:
                return cache[1]
        s, p, q = self.solver, self.params, self.quadrature
        physics = Physics(self.mass, self.lumped_mass, q.first, q.d1, q.d2, q.weights,
                          p.stretching_stiffness, p.bending_stiffness, 0.0,
                          p.coulomb_friction * p.gravity, p.viscous_friction / p.linear_density,
                          p.friction_regularisation)
        numerics = Numerics(1.0 if s.scheme == "backward_euler" else 0.5, s.friction == "implicit",
                            s.newton_tol, s.max_newton, s.max_strain, s.linear_solver == "banded",
                            s.max_split, s.newton_stop == "predicted", False)
        key = (self.params, self.solver, self.quadrature, self.mass, self.lumped_mass)
        self._move_cache = (key, (tuple(physics), tuple(numerics), tuple(self._work)))
        return self._move_cache[1]

    def _raise(self, status, duration, time):
        strain = float(self._work.parts[2]) if status == dynamics.OVERSTRETCHED else None
        reason = {dynamics.NEWTON_FAILED: "Newton's method did not converge even with "
                                          f"{2**self.solver.max_split} sub-steps",
                  dynamics.NOT_FINITE: "the state became non-finite (NaN or inf)",
                  dynamics.OVERSTRETCHED: f"the axial strain |eps_s| reached {strain:.3g}, "
                                          f"above max_strain={self.solver.max_strain:g}, even "
                                          f"with {2**self.solver.max_split} sub-steps (robots "
                                          "pulled the hose beyond its length, or pulled a loop "
                                          "of it tight?)" if strain is not None else ""}[status]
        raise _ERRORS[status](f"GEDS step failed at t={time:.4g} s during a {duration:g} s "
                              f"move: {reason}", time=time, strain=strain)

    def equilibrium(self, external_forces=None, robot_positions=None) -> np.ndarray:
        """Static equilibrium ``P = F_e`` (eq. 2.20 with ``A = 0``) under ``external_forces``
        (generalised, (n, 2), e.g. from :meth:`point_load`) with the robots at
        ``robot_positions`` (default: where they are). Updates the hose; returns the constraint
        forces (source rows first, then 2 per robot), N.

        Needs a well-posed problem: a clamped source, or enough robots to fix rigid motions.
        Raises :class:`SimulationError` (with its ``kind``, as :meth:`move_robots`) if Newton's
        method does not converge or the solution is overstretched.
        """
        targets = self.targets if robot_positions is None else self._robot_targets(
            robot_positions)
        f_ext = self._external_forces(external_forces)
        s = self.solver
        physics, _, work = self._move_arguments()
        numerics = Numerics(1.0, False, s.newton_tol, 200, s.max_strain,
                            s.linear_solver == "banded", s.max_split, False, True)
        status = solve_static(self.control_points.copy(), self.velocities, self.constraints,
                              targets, f_ext, physics, tuple(numerics), work)
        if status < 0:
            strain = float(self._work.parts[2]) if status == dynamics.OVERSTRETCHED else None
            reason = {dynamics.NEWTON_FAILED: "Newton's method did not converge; is the "
                                              "problem well posed?",
                      dynamics.NOT_FINITE: "the state is non-finite (NaN or inf)",
                      dynamics.OVERSTRETCHED: f"the axial strain |eps_s| reached {strain:.3g}, "
                                              f"above max_strain={s.max_strain:g}"
                                              if strain is not None else ""}[status]
            raise _ERRORS[status](f"static equilibrium: {reason}", strain=strain)
        self.control_points[:] = self._work.p_new
        self.velocities[:] = 0.0
        self.targets = np.array(targets, dtype=float)
        return self._work.lam.copy()

    # ----------------------------------------------------------------- state
    def reset_shape(self, control_points, velocities=None) -> None:
        """Lay the hose in a new shape with the same layout; the source and the robots take
        the positions of their knots on it (the attachments move with the hose)."""
        points = np.asarray(control_points, dtype=float)
        if points.shape != self.control_points.shape or not np.all(np.isfinite(points)):
            raise ValueError(f"control_points must be finite with shape "
                             f"{self.control_points.shape}, got {points.shape}")
        self.control_points[:] = points
        self.velocities[:] = self._checked_velocities(velocities, points.shape)
        self._build_constraints()
        self.time = 0.0

    def copy(self) -> Hose:
        """An independent hose with the same parameters and state."""
        other = Hose(self.control_points, self.params, self.solver, self.robot_knots,
                     self.source, self.velocities,
                     np.column_stack([self.point_knots, self.point_masses]))
        other.constraints = self.constraints.copy()
        other.targets = self.targets.copy()
        other.time = self.time
        return other
