"""Lagrange dynamics of the GEDS hose with robot attachment constraints (thesis §2.3.5–2.3.6).

Equation of motion (eq. 2.20, 2.22): ``M A = F + P`` with ``F = F_p + F_e``, where ``F_e`` is the
ground friction and ``F_p = J_pr F_r`` (eq. 2.27) the robots' forces. A robot at knot ``u_r``
imposes ``q(u_r) = sum_i N_i(u_r) p_i = r(t)`` (eq. 2.21, 2.26): the constraints are linear in
the control points, ``C p = b(t)`` with ``C`` built from the rows of ``J_pr^T``. The robot forces
``F_r`` are their Lagrange multipliers, so the force each robot must exert (eq. 2.23) comes out of
the same solve.

Time stepping is an implicit one-step theta scheme, solved by Newton's method on the KKT system

    [ K  C^T ] [ dp ]   [ -R ]
    [ C   0  ] [ -F_r ] = [ b - C p ]

- theta = 1: backward Euler, L-stable (high-frequency axial waves are damped);
- theta = 1/2: implicit midpoint, symplectic (energy is conserved without friction).

Friction is lumped on the control points (eq. 2.25 with lumped weights). By default its
coefficient is lagged by one step (taken at the start velocity), which keeps it linear, implicit
and dissipative; ``SolverParams(friction="implicit")`` takes the regularised Coulomb law at the
step's own velocity instead (the gradient of a convex dissipation potential).

Each step is the stationary point of an incremental potential (inertia, U, dissipation, external
work) on the constraints, and Newton's method is globalised on it (:func:`_step`): a line search
on a merit function, and a positive definite Newton matrix where the exact one is not. A step that
still fails, or that exceeds the strain cap, is split in halves (:func:`move`).

The kernels take three structures besides the state and the constraints, built once per hose by
:class:`hosekit.geds.Hose`: :class:`Physics` (mass, quadrature, stiffnesses, friction law),
:class:`Numerics` (the scheme and Newton's settings of :class:`~hosekit.geds.SolverParams`) and
:class:`Work` (every work array, from :func:`allocate_work`). The entry points :func:`move` and
:func:`solve_static` receive them as plain tuples (``tuple(physics)``), which numba's dispatcher
types in compiled code, and rebuild the named tuples inside.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from hosekit.geds.energy import potential
from hosekit.linalg import lu_solve

# status codes returned by the kernels
OK = 0
NEWTON_FAILED = -1
NOT_FINITE = -2
OVERSTRETCHED = -3

STAT_FIELDS = ("step", "split", "h", "status", "iterations", "projected", "shifted", "halvings",
               "short_steps", "hessian_evaluations", "gradient_evaluations", "predicted_stop")
"""Columns of :attr:`Work.stats`, one row per :func:`_step` call of :func:`move`: the move's
step index and split level (the step in ``2**split`` sub-steps), the (sub-)step length h (s),
its status (Newton iterations, or a negative status code), the Newton iterations it made (also
when it failed), how many of their directions came from the projected geometric stiffness
and from a shifted matrix (the descent-direction fallbacks), the line search's halvings and
the iterations whose step was shortened, the evaluations of U with the Hessian and with the
gradient alone, and whether the predicted stop ended the step (1) or not (0)."""
(STAT_STEP, STAT_SPLIT, STAT_H, STAT_STATUS, STAT_ITERATIONS, STAT_PROJECTED, STAT_SHIFTED,
 STAT_HALVINGS, STAT_SHORT, STAT_HESSIAN, STAT_GRADIENT, STAT_PREDICTED) = range(len(STAT_FIELDS))


class Physics(NamedTuple):
    """What the equations of motion take from the hose (eq. 2.11, 2.18, 2.25)."""

    mass: np.ndarray
    """Consistent mass matrix M with the point masses, kg, ``(2n, 2n)`` (eq. 2.18)."""
    lumped: np.ndarray
    """Lumped mass of each control point (the hose's own, no point masses), kg, ``(n,)``."""
    first: np.ndarray
    """First control point of each Gauss point's span (:class:`~hosekit.geds.energy.Quadrature`)."""
    d1: np.ndarray
    """First basis derivatives at the Gauss points, ``(n_gauss, 4)``."""
    d2: np.ndarray
    """Second basis derivatives at the Gauss points, ``(n_gauss, 4)``."""
    weights: np.ndarray
    """Gauss weights, m, ``(n_gauss,)``."""
    stretch_k: float
    """Stretching stiffness Es = E A, N (eq. 2.9)."""
    bend_k: float
    """Bending stiffness Eb = E I, N m^2 (eq. 2.9)."""
    kappa0: float
    """Rest curvature, 1/m (0: a straight hose at rest)."""
    coulomb_g: float
    """Coulomb coefficient times gravity, mu_c g, m/s^2 (eq. 2.25)."""
    viscous_per_mass: float
    """Viscous ground drag per unit mass, 1/s (eq. 2.25)."""
    v_reg: float
    """Speed below which Coulomb friction is regularised, m/s."""


class Numerics(NamedTuple):
    """The scheme and Newton's settings of a move or an equilibrium (from ``SolverParams``)."""

    theta: float
    """1 backward Euler, 1/2 implicit midpoint (1 for an equilibrium)."""
    implicit_friction: bool
    """Friction at the step's own velocity (``friction="implicit"``), else lagged."""
    tol: float
    """Newton tolerance on the control-point update, m."""
    max_iter: int
    """Newton iterations allowed per step."""
    max_strain: float
    """Largest axial strain accepted (``math.inf``: no cap)."""
    banded: bool
    """Banded Cholesky and Schur complement (``linear_solver="banded"``), else dense LU."""
    max_split: int
    """A failing step is split into up to ``2**max_split`` sub-steps."""
    predicted_stop: bool
    """End Newton once the contraction predicts convergence (``newton_stop="predicted"``)."""
    static: bool
    """Solve the static equilibrium ``P = F_e`` (eq. 2.20 with ``A = 0``), not a time step."""


class Work(NamedTuple):
    """The work arrays of :func:`move` and :func:`solve_static` for ``n`` control points and
    ``nc`` constraint rows (:func:`allocate_work`); their contents between calls mean nothing,
    but ``lam`` (the last step's constraint forces), ``parts`` (the last evaluation's energies
    and strain) and ``stats`` (Newton's statistics, where recorded)."""

    kkt: np.ndarray
    """KKT matrix, ``(2n + nc, 2n + nc)``."""
    rhs: np.ndarray
    """KKT right-hand side ``[-R; b - C p]``, then the solution, ``(2n + nc,)``."""
    grad: np.ndarray
    """Gradient of U, ``(2n,)``."""
    hess: np.ndarray
    """Hessian of U (band), ``(2n, 2n)``."""
    p_theta: np.ndarray
    """Control points where U is evaluated, ``(n, 2)``."""
    parts: np.ndarray
    """Stretching energy, bending energy, largest |eps_s| of the last evaluation, ``(3,)``."""
    p_new: np.ndarray
    """The step's control points, ``(n, 2)``."""
    v_new: np.ndarray
    """The step's control-point velocities, ``(n, 2)``."""
    lam: np.ndarray
    """Constraint forces on the hose after the last step, N, ``(nc,)``."""
    damping: np.ndarray
    """Lagged friction coefficients of the control points, N s/m, ``(n,)``."""
    b: np.ndarray
    """The constraint targets of the current sub-step, ``(nc,)``."""
    p_save: np.ndarray
    """Control points at the start of a step (restored to split it), ``(n, 2)``."""
    v_save: np.ndarray
    """Velocities at the start of a step, ``(n, 2)``."""
    fixed: np.ndarray
    """Coordinate fixed by each single-coordinate constraint, else -1, int, ``(nc,)``."""
    general: np.ndarray
    """Indices of the other (general) constraints, int, ``(nc,)``."""
    value: np.ndarray
    """Value each single-coordinate constraint fixes its coordinate to, ``(nc,)``."""
    saved_r: np.ndarray
    """Residual rows the fixed coordinates' equations replace, ``(nc,)``."""
    target: np.ndarray
    """Right-hand side of the Schur complement system, ``(nc,)``."""
    mu: np.ndarray
    """Multipliers of the general constraints, ``(nc,)``."""
    schur: np.ndarray
    """Schur complement ``C K^-1 C^T`` of the general constraints, ``(nc, nc)``."""
    is_fixed: np.ndarray
    """Whether each coordinate is fixed by a constraint, bool, ``(2n,)``."""
    friction_force: np.ndarray
    """Friction force on each control point, N, ``(n, 2)``."""
    friction_jac: np.ndarray
    """Its Jacobian in the step's control points, ``(n, 2, 2)``."""
    p_base: np.ndarray
    """The line search's base point, ``(n, 2)``."""
    residual: np.ndarray
    """-R before the solve, ``(2n,)``."""
    inertia: np.ndarray
    """``M / (theta h^2)`` on the band, ``(2n, 2n)``."""
    inertia_of: np.ndarray
    """The ``theta h^2`` ``inertia`` was computed for (0: not yet), ``(1,)``."""
    stats: np.ndarray
    """Newton's statistics of each step of :func:`move` (columns :data:`STAT_FIELDS`), for
    ``benchmarks/bench_geds.py --iterations``: row 0 counts the rows filled since it was last
    zeroed, the steps fill rows 1, 2, ... while there are rows left; ``(1, len(STAT_FIELDS))``
    records nothing, ``(rows + 1, len(STAT_FIELDS))`` up to ``rows`` steps."""


def allocate_work(n_ctrl: int, nc: int, stats_rows: int = 0) -> Work:
    """The :class:`Work` arrays for a hose of ``n_ctrl`` control points and ``nc`` constraint
    rows, allocated once per hose; ``stats_rows`` steps' Newton statistics (:attr:`Work.stats`,
    none by default)."""
    n = 2 * n_ctrl
    size = n + nc
    return Work(kkt=np.zeros((size, size)), rhs=np.zeros(size), grad=np.zeros(n),
                hess=np.zeros((n, n)), p_theta=np.zeros((n_ctrl, 2)), parts=np.zeros(3),
                p_new=np.zeros((n_ctrl, 2)), v_new=np.zeros((n_ctrl, 2)), lam=np.zeros(nc),
                damping=np.zeros(n_ctrl), b=np.zeros(nc), p_save=np.zeros((n_ctrl, 2)),
                v_save=np.zeros((n_ctrl, 2)), fixed=np.empty(nc, dtype=np.int64),
                general=np.empty(nc, dtype=np.int64), value=np.empty(nc),
                saved_r=np.empty(nc), target=np.empty(nc), mu=np.empty(nc),
                schur=np.empty((nc, nc)), is_fixed=np.empty(n, dtype=np.bool_),
                friction_force=np.zeros((n_ctrl, 2)), friction_jac=np.zeros((n_ctrl, 2, 2)),
                p_base=np.empty((n_ctrl, 2)), residual=np.empty(n), inertia=np.zeros((n, n)),
                inertia_of=np.zeros(1), stats=np.zeros((stats_rows + 1, len(STAT_FIELDS))))


@njit(cache=True)
def _solve_dense(a, rhs, n):
    """Gaussian elimination with partial pivoting on ``a[:n, :n] x = rhs[:n]`` (in place)."""
    return lu_solve(a[:n, :n], rhs[:n].reshape((n, 1)))


BAND = 7
"""Half-bandwidth of K in the flattened layout: cubic bases overlap within 3 control points."""


@njit(cache=True)
def _band_cholesky(a, n, bw):
    """In-place Cholesky of the symmetric band matrix ``a[:n, :n]`` (lower triangle).

    Returns False if a pivot is not positive (the matrix is not positive definite).
    """
    for j in range(n):
        acc = a[j, j]
        for k in range(max(0, j - bw), j):
            acc -= a[j, k] * a[j, k]
        if acc <= 0.0:
            return False
        a[j, j] = np.sqrt(acc)
        for i in range(j + 1, min(n, j + bw + 1)):
            acc = a[i, j]
            for k in range(max(0, i - bw), j):
                acc -= a[i, k] * a[j, k]
            a[i, j] = acc / a[j, j]
    return True


@njit(cache=True)
def _band_solve(a, n, bw, x):
    """Solve ``L L^T y = x`` in place with the factor left by :func:`_band_cholesky`."""
    for i in range(n):
        acc = x[i]
        for k in range(max(0, i - bw), i):
            acc -= a[i, k] * x[k]
        x[i] = acc / a[i, i]
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for k in range(i + 1, min(n, i + bw + 1)):
            acc -= a[k, i] * x[k]
        x[i] = acc / a[i, i]


@njit(cache=True)
def _single_coordinate_constraints(cons, rhs, n, nc, fixed, value, saved_r):
    """Mark the constraints on a single coordinate (``fixed[k]`` its index, else left as it
    is), with the value they fix it to and the residual row they replace."""
    for k in range(nc):
        count = 0
        dof = -1
        for s in range(n):
            if cons[k, s] != 0.0:
                count += 1
                dof = s
        if count == 1:
            fixed[k] = dof
            value[k] = rhs[n + k] / cons[k, dof]
            saved_r[k] = rhs[dof]


@njit(cache=True)
def _schur_back_substitute(kkt, rhs, cons, n, nc, fixed, saved_r, general, n_general, is_fixed,
                           target, schur, mu):
    """The end of :func:`_schur_solve`: solve with the banded factor held in ``kkt[:n]`` (rows
    ``kkt[n + g]`` for the general constraints), the Schur complement of the general
    constraints, and the multipliers of the fixed ones."""
    _band_solve(kkt, n, BAND, rhs[:n])
    if n_general > 0:
        for gi in range(n_general):
            g = general[gi]
            acc = -target[gi]
            for s in range(n):
                if not is_fixed[s]:
                    acc += cons[g, s] * rhs[s]
            mu[gi] = acc
            for hi in range(n_general):
                dot = 0.0
                for s in range(n):
                    if not is_fixed[s]:
                        dot += cons[g, s] * kkt[n + general[hi], s]
                schur[gi, hi] = dot
        if not _solve_dense(schur[:n_general, :n_general], mu[:n_general], n_general):
            return False
        for gi in range(n_general):
            g = general[gi]
            for s in range(n):
                rhs[s] -= kkt[n + g, s] * mu[gi]
            rhs[n + g] = mu[gi]
    for k in range(nc):
        d = fixed[k]
        if d < 0:
            continue
        acc = saved_r[k]
        for s in range(n):
            acc -= kkt[n + k, s] * rhs[s]
        for gi in range(n_general):
            acc -= cons[general[gi], d] * rhs[n + general[gi]]
        rhs[n + k] = acc / cons[k, d]
    return True


@njit(cache=True)
def _schur_solve(kkt, rhs, cons, n, nc, fixed, value, saved_r, general, is_fixed, target,
                 schur, mu):
    """Solve the KKT system with banded Cholesky of K (same unknowns as the dense solve).

    Constraints on a single coordinate (the pinned source ``p_0`` and a tip robot ``p_n`` of the
    clamped spline) are eliminated by substitution; the others (robots at interior knots, the
    clamp) by the small Schur complement ``C K^-1 C^T``. ``kkt[:n, :n]`` must hold the band of K,
    ``rhs`` the vector ``[-R; b - C p]``. Returns False if K is not positive definite. The
    arguments after ``nc`` are work arrays of :class:`Work`.
    """
    fixed[:] = -1
    value[:] = 0.0
    saved_r[:] = 0.0
    _single_coordinate_constraints(cons, rhs, n, nc, fixed, value, saved_r)
    for k in range(nc):  # keep K's rows of the fixed coordinates for their multipliers
        d = fixed[k]
        if d >= 0:
            for s in range(n):
                kkt[n + k, s] = 0.0
            for s in range(max(0, d - BAND), min(n, d + BAND + 1)):
                kkt[n + k, s] = kkt[d, s]
    for k in range(nc):
        d = fixed[k]
        if d < 0:
            continue
        for r in range(max(0, d - BAND), min(n, d + BAND + 1)):
            rhs[r] -= kkt[r, d] * value[k]
            kkt[r, d] = 0.0
            kkt[d, r] = 0.0
        kkt[d, d] = 1.0
    for k in range(nc):
        if fixed[k] >= 0:
            rhs[fixed[k]] = value[k]
    if not _band_cholesky(kkt, n, BAND):
        return False
    n_general = 0
    for k in range(nc):
        if fixed[k] < 0:
            general[n_general] = k
            n_general += 1
    is_fixed[:] = False
    for k in range(nc):
        if fixed[k] >= 0:
            is_fixed[fixed[k]] = True
    for gi in range(n_general):
        g = general[gi]
        acc = rhs[n + g]
        for s in range(n):
            if is_fixed[s]:
                acc -= cons[g, s] * rhs[s]
                kkt[n + g, s] = 0.0
            else:
                kkt[n + g, s] = cons[g, s]
        target[gi] = acc
        _band_solve(kkt, n, BAND, kkt[n + g, :n])
    return _schur_back_substitute(kkt, rhs, cons, n, nc, fixed, saved_r, general, n_general,
                                  is_fixed, target, schur, mu)


@njit(cache=True)
def _friction(v, lumped, coulomb_g, viscous_per_mass, v_reg, damping):
    """Lagged lumped friction coefficients ``d_i`` (N s/m): Coulomb ``mu_c m_i g / |v|_reg``
    plus viscous drag, projected on control point i by its lumped mass (eq. 2.25)."""
    for i in range(v.shape[0]):
        speed2 = v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
        damping[i] = lumped[i] * (coulomb_g / np.sqrt(speed2 + v_reg * v_reg) + viscous_per_mass)


@njit(cache=True)
def _friction_terms(p, p_new, h, lumped, damping, coulomb_g, viscous_per_mass, v_reg, implicit,
                    force, jac):
    """Ground friction on the control points at the step's mean velocity ``w = (p_new - p)/h``
    (eq. 2.25, lumped), its Jacobian in ``p_new``, and the dissipation potential it is the
    gradient of (returned, J; the line search's share of friction).

    Lagged (``implicit=False``): ``F_i = d_i w_i`` with ``d_i`` from the start velocity
    (:func:`_friction`). Implicit: the regularised Coulomb law at ``w`` itself,
    ``F_i = m_i (mu_c g w / sqrt(|w|^2 + v_reg^2) + c_v w)``, the gradient of the convex
    ``h m_i (mu_c g sqrt(|w|^2 + v_reg^2) + c_v |w|^2 / 2)``.
    """
    total = 0.0
    for i in range(p.shape[0]):
        wx = (p_new[i, 0] - p[i, 0]) / h
        wy = (p_new[i, 1] - p[i, 1]) / h
        if implicit:
            speed = np.sqrt(wx * wx + wy * wy + v_reg * v_reg)
            coulomb = lumped[i] * coulomb_g
            viscous = lumped[i] * viscous_per_mass
            coef = coulomb / speed + viscous
            curv = coulomb / (speed * speed * speed)
            force[i, 0] = coef * wx
            force[i, 1] = coef * wy
            jac[i, 0, 0] = (coef - curv * wx * wx) / h
            jac[i, 0, 1] = -curv * wx * wy / h
            jac[i, 1, 0] = -curv * wx * wy / h
            jac[i, 1, 1] = (coef - curv * wy * wy) / h
            total += h * (coulomb * speed + 0.5 * viscous * (wx * wx + wy * wy))
        else:
            d = damping[i]
            force[i, 0] = d * (p_new[i, 0] - p[i, 0]) / h
            force[i, 1] = d * (p_new[i, 1] - p[i, 1]) / h
            jac[i, 0, 0] = d / h
            jac[i, 0, 1] = 0.0
            jac[i, 1, 0] = 0.0
            jac[i, 1, 1] = d / h
            total += 0.5 * h * d * (wx * wx + wy * wy)
    return total


ARMIJO = 1e-4
"""Sufficient decrease asked of a Newton step, as a share of the merit's predicted decrease."""
MIN_STEP = 1.0 / 4096.0
"""Smallest fraction of a Newton step the line search tries before the step counts as failed."""
N_MODIFY = 8
"""Attempts at a descent direction per Newton iteration: the exact Hessian, the projected one,
then six diagonal shifts from 1e-5 to 1 times K's largest diagonal entry."""


# The named steps of :func:`_step` below run without numba's reference counting
# (``_nrt=False``): a call updates the reference count of every array argument on entry and
# exit, and a Newton iteration makes several calls with a dozen arrays each. Inlining them
# (``inline="always"``) does not avoid it: each argument becomes a variable of the caller whose
# count is updated just the same (the kernel took 14 % longer per chapter-5 action, 24 % when
# handed the whole Physics and Work tuples). Without the runtime the steps cannot allocate: they
# write into the arrays of :class:`Work`.


@njit(cache=True, _nrt=False)
def _theta_velocities(p, v, p_new, h, theta, v_new):
    """The velocities of the theta scheme at the iterate ``p_new`` (eq. 2.20 discretised):
    ``v_new = ((p_new - p) / h - (1 - theta) v) / theta``."""
    for i in range(p.shape[0]):
        for c in range(2):
            v_new[i, c] = ((p_new[i, c] - p[i, c]) / h - (1.0 - theta) * v[i, c]) / theta


@njit(cache=True, _nrt=False)
def _start_step(p, v, h, physics, numerics, p_new, damping, inertia, inertia_of, friction_force,
                friction_jac):
    """Start a step: ``M / (theta h^2)`` into ``inertia`` when ``h`` has changed (divided once
    per step, not once per Newton iteration: the same bits), the explicit predictor ``p + h v``
    (``p`` when static) into ``p_new`` and, with the lagged law, the friction coefficients of
    the start velocity into ``damping``. Returns ``OK``, or ``NOT_FINITE`` for a state that is
    not finite."""
    n_ctrl = p.shape[0]
    n = 2 * n_ctrl
    static = numerics.static
    for i in range(n_ctrl):
        for c in range(2):
            friction_force[i, c] = 0.0
            for d in range(2):
                friction_jac[i, c, d] = 0.0
    if not static:
        denominator = numerics.theta * h * h
        if inertia_of[0] != denominator:
            for r in range(n):
                for s in range(max(0, r - BAND), min(n, r + BAND + 1)):
                    inertia[r, s] = physics.mass[r, s] / denominator
            inertia_of[0] = denominator
    for i in range(n_ctrl):
        for c in range(2):
            if not (np.isfinite(p[i, c]) and np.isfinite(v[i, c])):
                return NOT_FINITE
    for i in range(n_ctrl):
        for c in range(2):
            p_new[i, c] = p[i, c] if static else p[i, c] + h * v[i, c]
    if not static and not numerics.implicit_friction:
        _friction(v, physics.lumped, physics.coulomb_g, physics.viscous_per_mass, physics.v_reg,
                  damping)
    return OK


@njit(cache=True, _nrt=False)
def _kinetic(p, v, p_new, h, mass):
    """``|d|_M^2 / 2`` with ``d = p_new - p - h v``: M couples a coordinate only with itself at
    the 3 neighbouring control points (eq. 2.18), and is symmetric."""
    n_ctrl = p.shape[0]
    kinetic = 0.0
    for i in range(n_ctrl):
        for c in range(2):
            di = p_new[i, c] - p[i, c] - h * v[i, c]
            acc = 0.5 * mass[2 * i + c, 2 * i + c] * di
            for j in range(i + 1, min(n_ctrl, i + 4)):
                acc += mass[2 * i + c, 2 * j + c] * (p_new[j, c] - p[j, c] - h * v[j, c])
            kinetic += di * acc
    return kinetic


@njit(cache=True, _nrt=False)
def _violation(cons, b, p_new):
    """``sum |C p_new - b|``, the constraint violation in the line search's merit."""
    n = 2 * p_new.shape[0]
    violation = 0.0
    for k in range(cons.shape[0]):
        acc = -b[k]
        for s in range(n):
            acc += cons[k, s] * p_new[s // 2, s % 2]
        violation += abs(acc)
    return violation


@njit(cache=True, _nrt=False)
def _evaluate(p, v, p_new, h, f_ext, cons, b, physics, numerics, p_theta, grad, hess, parts,
              damping, friction_force, friction_jac, exact, mode):
    """Everything Newton needs at the iterate ``p_new``: ``grad``, ``hess`` (band) and ``parts``
    of U at ``p_theta`` (``mode`` 2 with the Hessian, 1 without; ``exact`` as in
    :func:`hosekit.geds.energy.potential`), the friction terms, and the merit of the line
    search: ``(phi, violation)``, the incremental potential

        phi = |p_new - p - h v|_M^2 / (2 theta h^2) + U(p_theta) / theta + D(p_new)
              - f . p_new

    whose gradient is the residual R of eq. 2.20 (``D`` the dissipation potential of
    :func:`_friction_terms`; ``phi = U - f . p`` when static), and ``sum |C p_new - b|``."""
    n_ctrl = p.shape[0]
    n = 2 * n_ctrl
    theta = numerics.theta
    for i in range(n_ctrl):
        for c in range(2):
            p_theta[i, c] = (1.0 - theta) * p[i, c] + theta * p_new[i, c]
    for r in range(n):
        grad[r] = 0.0
        for s in range(max(0, r - BAND), min(n, r + BAND + 1)):
            hess[r, s] = 0.0
    energy = potential(p_theta, physics.first, physics.d1, physics.d2, physics.weights,
                       physics.stretch_k, physics.bend_k, physics.kappa0, mode, grad, hess, parts,
                       exact)
    phi = energy / theta
    if not numerics.static:
        dissipation = _friction_terms(p, p_new, h, physics.lumped, damping, physics.coulomb_g,
                                      physics.viscous_per_mass, physics.v_reg,
                                      numerics.implicit_friction, friction_force, friction_jac)
        phi += _kinetic(p, v, p_new, h, physics.mass) / (theta * h * h) + dissipation
    for r in range(n):
        phi -= f_ext[r] * p_new[r // 2, r % 2]
    return phi, _violation(cons, b, p_new)


@njit(cache=True, _nrt=False)
def _assemble(v, v_new, p_new, h, f_ext, cons, b, mass, numerics, inertia, grad, hess,
              friction_force, friction_jac, kkt, rhs, shift, dense):
    """Newton's matrix K and right-hand side ``[-R; b - C p]`` of the KKT system into ``kkt``
    and ``rhs``: ``K = M / (theta h^2) + theta d2U + dF_e/dp`` (eq. 2.20 linearised), plus
    ``shift`` on the diagonal when Newton's matrix has to be made positive definite. Only the
    band of K is written unless ``dense``, which also fills the rest of the dense KKT matrix
    (zeros outside the band and the constraint blocks) for the LU solve. ``inertia`` holds
    ``M / (theta h^2)`` on the band (:func:`_start_step`)."""
    n = 2 * p_new.shape[0]
    nc = cons.shape[0]
    theta = numerics.theta
    for r in range(n):
        i = r // 2
        c = r % 2
        low = max(0, r - BAND)
        high = min(n, r + BAND + 1)
        if dense:
            for s in range(n + nc):
                kkt[r, s] = 0.0
        if numerics.static:
            res = grad[r] - f_ext[r]
            for s in range(low, high):
                kkt[r, s] = hess[r, s]
        else:
            res = grad[r] - f_ext[r] + friction_force[i, c]
            for s in range(low, high):
                res += mass[r, s] * (v_new[s // 2, s % 2] - v[s // 2, s % 2]) / h
                kkt[r, s] = inertia[r, s] + theta * hess[r, s]
            kkt[r, 2 * i] += friction_jac[i, c, 0]
            kkt[r, 2 * i + 1] += friction_jac[i, c, 1]
        if shift > 0.0:
            kkt[r, r] += shift
        rhs[r] = -res
        if dense:
            for k in range(nc):
                kkt[r, n + k] = cons[k, r]
    for k in range(nc):
        acc = b[k]
        for s in range(n):
            acc -= cons[k, s] * p_new[s // 2, s % 2]
            if dense:
                kkt[n + k, s] = cons[k, s]
        rhs[n + k] = acc
        if dense:
            for s in range(nc):
                kkt[n + k, n + s] = 0.0


@njit(cache=True, _nrt=False)
def _descent_direction(p, v, p_new, v_new, h, f_ext, cons, b, physics, numerics, p_theta, grad,
                       hess, parts, damping, friction_force, friction_jac, inertia, kkt, rhs,
                       residual, schur_work, violation, rho):
    """Newton's direction ``dp`` into ``rhs[:n]`` (the constraint forces after it, negated) at
    the iterate ``p_new``, made a descent direction of the merit ``phi + rho |C p - b|_1``.

    The exact Newton matrix first; where it is not positive definite (the hose under compression
    or sharply bent) or its direction does not descend, the projected geometric stiffness
    (``exact=False`` of :func:`~hosekit.geds.energy.potential`), then a diagonal shift growing
    from 1e-5 to 1 times K's largest diagonal entry: :data:`N_MODIFY` attempts in all. ``rho``
    grows to twice the largest constraint force, so that the KKT direction descends. The
    arguments before ``violation`` are those of :func:`_evaluate`, :func:`_assemble` and
    :func:`_schur_solve` (``schur_work`` its last eight); ``violation`` is ``sum |C p_new - b|``
    at the iterate. Returns ``(attempt, rho, largest, slope)``: the attempt that found a descent
    direction (0 the exact matrix, 1 the projected one, 2 and more a shift; -1 if none did, or
    the solve was not finite), the merit's weight it was found for, the largest ``|dp|`` and the
    merit's slope along ``dp``."""
    n = 2 * p.shape[0]
    nc = cons.shape[0]
    shift = 0.0
    scale = 0.0
    slope = 0.0
    largest = 0.0
    for attempt in range(N_MODIFY):
        if attempt == 1:
            _evaluate(p, v, p_new, h, f_ext, cons, b, physics, numerics, p_theta, grad, hess,
                      parts, damping, friction_force, friction_jac, False, 2)
        elif attempt > 1:
            shift = scale * 10.0 ** (attempt - N_MODIFY + 1)
        _assemble(v, v_new, p_new, h, f_ext, cons, b, physics.mass, numerics, inertia, grad,
                  hess, friction_force, friction_jac, kkt, rhs, shift, False)
        if attempt == 0:
            for r in range(n):
                scale = max(scale, abs(kkt[r, r]))
        for r in range(n):
            residual[r] = rhs[r]
        if numerics.banded:
            solved = _schur_solve(kkt, rhs, cons, n, nc, *schur_work)
        else:
            _assemble(v, v_new, p_new, h, f_ext, cons, b, physics.mass, numerics, inertia, grad,
                      hess, friction_force, friction_jac, kkt, rhs, shift, True)
            solved = _solve_dense(kkt, rhs, n + nc)
        if not solved:
            continue
        largest = 0.0
        slope = 0.0
        for r in range(n):
            slope -= residual[r] * rhs[r]  # R . dp, with rhs holding -R before the solve
            largest = max(largest, abs(rhs[r]))
        force = 0.0
        for k in range(nc):
            force = max(force, abs(rhs[n + k]))
        if not (np.isfinite(largest) and np.isfinite(force)):
            return -1, rho, largest, slope
        weight = max(rho, 2.0 * force)
        slope -= weight * violation
        if largest < numerics.tol or slope < 0.0:
            return attempt, weight, largest, slope
    return -1, rho, largest, slope


@njit(cache=True, _nrt=False)
def _line_search(p, v, p_new, h, f_ext, cons, b, physics, numerics, p_theta, grad, hess, parts,
                 damping, friction_force, friction_jac, p_base, direction, base, rho, slope,
                 mode):
    """Backtracking along ``dp = direction[:n]`` from ``p_new`` on the merit
    ``phi + rho |C p - b|_1``, whose value there is ``base`` and slope along ``dp`` ``slope``:
    the step is halved until it decreases the merit by :data:`ARMIJO` of the prediction, each
    trial evaluated by :func:`_evaluate` in ``mode`` (2 with the Hessian, 1 without; the
    arguments before ``p_base`` are its own). Returns ``(accepted, phi, violation, alpha)`` at
    the accepted point, left in ``p_new`` (``accepted`` False below :data:`MIN_STEP`)."""
    n = 2 * p.shape[0]
    for i in range(p.shape[0]):
        for c in range(2):
            p_base[i, c] = p_new[i, c]
    alpha = 1.0
    while True:
        for r in range(n):
            p_new[r // 2, r % 2] = p_base[r // 2, r % 2] + alpha * direction[r]
        phi, violation = _evaluate(p, v, p_new, h, f_ext, cons, b, physics, numerics, p_theta,
                                   grad, hess, parts, damping, friction_force, friction_jac, True,
                                   mode)
        merit = phi + rho * violation
        if np.isfinite(merit) and merit <= base + ARMIJO * alpha * slope \
                + 1e-12 * (1.0 + abs(base)):
            return True, phi, violation, alpha
        alpha *= 0.5
        if alpha < MIN_STEP:
            return False, phi, violation, alpha


@njit(cache=True, _nrt=False)
def _finish(p, v, h, physics, numerics, p_new, v_new, grad, hess, parts, iterations):
    """End of a converged Newton solve: the new velocities (eq. 2.20's theta scheme) and the
    strain check; ``iterations``, or ``OVERSTRETCHED``."""
    if not numerics.static:
        _theta_velocities(p, v, p_new, h, numerics.theta, v_new)
    # the strain of the last evaluation stands for the converged state when it was evaluated
    # there (backward Euler, static); the midpoint scheme evaluated the midpoint, so check the
    # end state itself
    if numerics.theta != 1.0:
        potential(p_new, physics.first, physics.d1, physics.d2, physics.weights,
                  physics.stretch_k, physics.bend_k, physics.kappa0, 0, grad, hess, parts, True)
    if parts[2] > numerics.max_strain:
        return OVERSTRETCHED
    return iterations


@njit(cache=True, _nrt=False)
def _tally_direction(stats, row, attempt, refreshed):
    """One Newton iteration in ``stats[row]`` (:data:`STAT_FIELDS`): the fallback its direction
    came from (``attempt`` of :func:`_descent_direction`) and its evaluations with the Hessian
    (the projected matrix's, and one ``refreshed`` after a predicted stop's trial)."""
    stats[row, STAT_ITERATIONS] += 1.0
    if attempt == 1:
        stats[row, STAT_PROJECTED] += 1.0
    elif attempt > 1:
        stats[row, STAT_SHIFTED] += 1.0
    stats[row, STAT_HESSIAN] += (1.0 if refreshed else 0.0) + (1.0 if attempt != 0 else 0.0)


@njit(cache=True, _nrt=False)
def _tally_line_search(stats, row, accepted, alpha, mode):
    """The line search of one Newton iteration in ``stats[row]``: its halvings (``alpha`` the
    last step tried, a power of 1/2) and its evaluations, with the Hessian if ``mode`` is 2."""
    halvings = -np.log2(alpha)
    stats[row, STAT_HALVINGS] += halvings
    if halvings > 0.0:
        stats[row, STAT_SHORT] += 1.0
    stats[row, STAT_HESSIAN if mode == 2 else STAT_GRADIENT] += halvings + (1.0 if accepted
                                                                             else 0.0)


@njit(cache=True, _nrt=False)
def _close_stats_row(stats, k, split, h, status):
    """Complete the row of ``stats`` that :func:`_step` has just tallied (step ``k`` of the
    move at split level ``split``, length ``h``, its ``status``); the next step tallies the
    next row, while rows are left."""
    row = int(stats[0, 0]) + 1
    if row < stats.shape[0]:
        stats[row, STAT_STEP] = k
        stats[row, STAT_SPLIT] = split
        stats[row, STAT_H] = h
        stats[row, STAT_STATUS] = status
        stats[0, 0] = row


@njit(cache=True)
def _step(p, v, cons, b, f_ext, h, physics, numerics, work):
    """One implicit step from ``(p, v)`` to ``(work.p_new, work.v_new)`` with
    ``cons @ p_new = b``; with ``numerics.static``, the static equilibrium ``P = F_e`` instead.

    ``work.lam`` receives the constraint forces on the hose, ``work.damping`` the lagged
    friction coefficients of the control points (N s/m), and ``work.stats`` its Newton
    statistics, if it has rows for them (a time step only). Returns the number of Newton
    iterations, or a negative status code. With ``numerics.predicted_stop`` Newton ends one
    iteration earlier: when the update ``dp_k``, contracting at the rate
    ``r = |dp_k| / |dp_(k-1)|``, predicts a next update ``r |dp_k|`` below ``tol``, the full
    step is taken and checked with a gradient-only evaluation, without the Hessian,
    factorisation and solve that would only confirm it.

    Notes
    -----
    The step is the stationary point of the incremental potential ``phi`` of :func:`_evaluate`
    on ``C p = b``, and Newton's method is globalised on it: each iteration's direction descends
    on the merit ``phi + rho |C p - b|_1`` (:func:`_descent_direction`), and is taken in full
    only if it decreases the merit, else halved until it does (:func:`_line_search`). Plain
    Newton from the explicit predictor could wander to a far, spuriously stretched root: the
    chapter-5 fold move of ``tests/test_geds_moves.py`` at dt = 0.2 s reached 76 % strain in its
    second step and was refused. Where the exact Newton matrix is positive definite and every
    full step decreases the merit, the iterates are those of plain Newton bit for bit (the merit
    comes from the evaluation the next iteration needs anyway).

    With ``numerics.banded`` the KKT system is solved by banded Cholesky of K, substitution of
    the single-coordinate constraints and a Schur complement on the others; without it, by
    dense LU of the whole KKT matrix (the reference). ``benchmarks/bench_geds.py`` measures
    both side by side. The named steps take the arrays of ``work`` they use, not the whole
    tuple, and run without reference counts: a chapter-5 action takes as long as with the
    step written as one function (ratio 0.98-1.01).
    """
    n = 2 * p.shape[0]
    kkt, rhs, residual, p_base = work.kkt, work.rhs, work.residual, work.p_base
    p_new, v_new, lam, inertia = work.p_new, work.v_new, work.lam, work.inertia
    p_theta, grad, hess, parts = work.p_theta, work.grad, work.hess, work.parts
    damping, friction_force, friction_jac = work.damping, work.friction_force, work.friction_jac
    schur_work = (work.fixed, work.value, work.saved_r, work.general, work.is_fixed, work.target,
                  work.schur, work.mu)
    stats = work.stats
    row = int(stats[0, 0]) + 1
    record = row < stats.shape[0] and not numerics.static
    if _start_step(p, v, h, physics, numerics, p_new, damping, inertia, work.inertia_of,
                   friction_force, friction_jac) != OK:
        return NOT_FINITE
    phi, violation = _evaluate(p, v, p_new, h, f_ext, cons, b, physics, numerics, p_theta, grad,
                               hess, parts, damping, friction_force, friction_jac, True, 2)
    if record:
        stats[row, STAT_HESSIAN] += 1.0
    if not np.isfinite(phi):
        return NEWTON_FAILED
    hessian_here = True
    rho = 0.0
    previous = np.inf
    for it in range(numerics.max_iter):
        if not numerics.static:
            _theta_velocities(p, v, p_new, h, numerics.theta, v_new)
        refreshed = not hessian_here
        if refreshed:  # the last trial of a predicted stop evaluated no Hessian
            _evaluate(p, v, p_new, h, f_ext, cons, b, physics, numerics, p_theta, grad, hess,
                      parts, damping, friction_force, friction_jac, True, 2)
            hessian_here = True
        attempt, rho, largest, slope = _descent_direction(
            p, v, p_new, v_new, h, f_ext, cons, b, physics, numerics, p_theta, grad, hess, parts,
            damping, friction_force, friction_jac, inertia, kkt, rhs, residual, schur_work,
            violation, rho)
        if record:
            _tally_direction(stats, row, attempt, refreshed)
        if attempt < 0:
            return NEWTON_FAILED
        finishing = numerics.predicted_stop and previous < np.inf and largest < previous \
            and largest * largest < numerics.tol * previous
        previous = largest
        for k in range(cons.shape[0]):
            lam[k] = -rhs[n + k]
        if largest < numerics.tol:
            for r in range(n):
                p_new[r // 2, r % 2] += rhs[r]
            return _finish(p, v, h, physics, numerics, p_new, v_new, grad, hess, parts, it + 1)
        trial_mode = 1 if finishing else 2
        accepted, phi, violation, alpha = _line_search(
            p, v, p_new, h, f_ext, cons, b, physics, numerics, p_theta, grad, hess, parts,
            damping, friction_force, friction_jac, p_base, rhs, phi + rho * violation, rho, slope,
            trial_mode)
        if record:
            _tally_line_search(stats, row, accepted, alpha, trial_mode)
        if not accepted:
            return NEWTON_FAILED
        hessian_here = trial_mode == 2
        if finishing and alpha == 1.0:  # the predicted last update, taken in full
            if record:
                stats[row, STAT_PREDICTED] = 1.0
            return _finish(p, v, h, physics, numerics, p_new, v_new, grad, hess, parts, it + 1)
    return NEWTON_FAILED


@njit(cache=True)
def move(p, v, cons, b_start, b_end, f_ext, duration, n_steps, smooth, forces_out, strains_out,
         snapshots, physics_fields, numerics_fields, work_fields):
    """Move the constraint targets from ``b_start`` to ``b_end`` over ``duration`` seconds in
    ``n_steps`` steps (smoothstep profile if ``smooth``, else linear), updating ``p, v`` in place
    under the constraints ``cons`` and the generalised forces ``f_ext``.

    ``physics_fields``, ``numerics_fields`` and ``work_fields`` are a :class:`Physics`, a
    :class:`Numerics` (``static`` False) and a :class:`Work` as plain tuples. ``forces_out[k]``
    receives the constraint forces after step k, ``strains_out[k]`` the largest axial strain
    |eps_s| at the ends of its sub-steps; ``snapshots[k + 1]`` the control points if
    ``snapshots`` has ``n_steps + 1`` rows. A step that fails (Newton does not converge, or the
    strain cap is exceeded, perhaps only by the large step's transient) is retried split into
    2, 4, ... ``2**max_split`` sub-steps; the finest attempt's status is the verdict.
    Returns (status, total Newton iterations, index of the failed step or ``n_steps``).
    """
    physics = Physics(*physics_fields)
    numerics = Numerics(*numerics_fields)
    work = Work(*work_fields)
    nc = cons.shape[0]
    h = duration / n_steps
    p_new = work.p_new
    v_new = work.v_new
    p_save = work.p_save
    v_save = work.v_save
    b = work.b
    lam = work.lam
    parts = work.parts
    record = snapshots.shape[0] == n_steps + 1
    if record:
        snapshots[0] = p
    total_iter = 0
    work.inertia_of[0] = 0.0  # M / (theta h^2) computed afresh: the mass may have changed
    for k in range(n_steps):
        p_save[:, :] = p
        v_save[:, :] = v
        status = NEWTON_FAILED
        strain = 0.0
        for split in range(numerics.max_split + 1):
            n_sub = 2**split
            hs = h / n_sub
            p[:, :] = p_save
            v[:, :] = v_save
            strain = 0.0
            for sub in range(n_sub):
                x = (k + (sub + 1.0) / n_sub) / n_steps
                s = x * x * (3.0 - 2.0 * x) if smooth else x
                for m in range(nc):
                    b[m] = b_start[m] + (b_end[m] - b_start[m]) * s
                status = _step(p, v, cons, b, f_ext, hs, physics, numerics, work)
                _close_stats_row(work.stats, k, split, hs, status)
                if status < 0:
                    break
                total_iter += status
                strain = max(strain, parts[2])
                p[:, :] = p_new
                v[:, :] = v_new
            if status >= 0 or status == NOT_FINITE:
                break
        if status < 0:
            p[:, :] = p_save
            v[:, :] = v_save
            return status, total_iter, k
        for m in range(nc):
            forces_out[k, m] = lam[m]
        strains_out[k] = strain
        if record:
            snapshots[k + 1] = p
    return OK, total_iter, n_steps


@njit(cache=True)
def solve_static(p, v, cons, b, f_ext, physics_fields, numerics_fields, work_fields):
    """The static equilibrium ``P = F_e`` (eq. 2.20 with ``A = 0``) on ``cons @ p = b`` under
    the generalised forces ``f_ext``, from the start ``p`` (``v`` must be finite, and is not
    used otherwise): into ``work.p_new``, the constraint forces into ``work.lam``. The
    arguments after ``f_ext`` as in :func:`move`, with ``numerics.static`` True and
    ``numerics.theta`` 1. Returns the Newton iterations, or a negative status code."""
    return _step(p, v, cons, b, f_ext, 1.0, Physics(*physics_fields), Numerics(*numerics_fields),
                 Work(*work_fields))
