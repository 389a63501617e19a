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
still fails, or that exceeds the strain cap, is split in halves (:func:`_move`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hosekit.geds.energy import _potential
from hosekit.linalg import _lu_solve

# status codes returned by the kernels
OK = 0
NEWTON_FAILED = -1
NOT_FINITE = -2
OVERSTRETCHED = -3


@njit(cache=True)
def _solve_dense(a, rhs, n):
    """Gaussian elimination with partial pivoting on ``a[:n, :n] x = rhs[:n]`` (in place)."""
    return _lu_solve(a[:n, :n], rhs[:n].reshape((n, 1)))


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
def _schur_back_substitute(factor, rhs, cons, n, nc, fixed, saved_r, general, n_general,
                           is_fixed, target, schur, mu):
    """The common end of :func:`_schur_solve` and :func:`_schur_resolve`: solve with the banded
    factor held in ``factor[:n]`` (columns ``factor[n + g]`` for the general constraints), the
    Schur complement of the general constraints, and the multipliers of the fixed ones."""
    _band_solve(factor, n, BAND, rhs[:n])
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
                        dot += cons[g, s] * factor[n + general[hi], s]
                schur[gi, hi] = dot
        if not _solve_dense(schur[:n_general, :n_general], mu[:n_general], n_general):
            return False
        for gi in range(n_general):
            g = general[gi]
            for s in range(n):
                rhs[s] -= factor[n + g, s] * mu[gi]
            rhs[n + g] = mu[gi]
    for k in range(nc):
        d = fixed[k]
        if d < 0:
            continue
        acc = saved_r[k]
        for s in range(n):
            acc -= factor[n + k, s] * rhs[s]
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
    arguments after ``nc`` are work arrays, allocated once per time step by :func:`_step`.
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
def _schur_resolve(factor, rhs, cons, n, nc, fixed, value, saved_r, general, is_fixed, target,
                   schur, mu):
    """Solve the KKT system again with the factorisation :func:`_schur_solve` left in
    ``factor`` (a copy of its ``kkt`` after the solve), for a new ``rhs = [-R; b - C p]``.

    The Newton matrix is the one factorised then (a chord, or modified, Newton step): the
    substituted coordinates take K's rows kept in ``factor[n + k]`` (K is symmetric up to
    rounding, so the result differs from a fresh solve of the same matrix in the last digits),
    the Schur complement is rebuilt from the stored ``K^-1 C^T`` rows. Returns False if the
    small Schur system is singular.
    """
    fixed[:] = -1
    _single_coordinate_constraints(cons, rhs, n, nc, fixed, value, saved_r)
    is_fixed[:] = False
    for k in range(nc):
        d = fixed[k]
        if d < 0:
            continue
        is_fixed[d] = True
        for r in range(max(0, d - BAND), min(n, d + BAND + 1)):
            rhs[r] -= factor[n + k, r] * value[k]
    for k in range(nc):
        if fixed[k] >= 0:
            rhs[fixed[k]] = value[k]
    n_general = 0
    for k in range(nc):
        if fixed[k] < 0:
            general[n_general] = k
            n_general += 1
    for gi in range(n_general):
        g = general[gi]
        acc = rhs[n + g]
        for s in range(n):
            if is_fixed[s]:
                acc -= cons[g, s] * rhs[s]
        target[gi] = acc
    return _schur_back_substitute(factor, rhs, cons, n, nc, fixed, saved_r, general, n_general,
                                  is_fixed, target, schur, mu)


@njit(cache=True)
def _assemble(p, v, p_new, v_new, mass, inertia, friction_force, friction_jac, cons, b, f_ext,
              theta, h, static, grad, hess, shift, kkt, rhs, dense):
    """Newton's matrix K and right-hand side ``[-R; b - C p]`` of the KKT system.

    ``K = M / (theta h^2) + theta d2U + dF_e/dp`` (eq. 2.20 linearised), plus ``shift`` on the
    diagonal when Newton's matrix has to be made positive definite. Only the band of K is written
    unless ``dense``, which also fills the rest of the dense KKT matrix (zeros outside the band
    and the constraint blocks) for the LU solve. ``inertia`` holds ``M / (theta h^2)`` on the
    band (:func:`_step` divides once per step, not once per Newton iteration: the same bits).
    """
    n = 2 * p.shape[0]
    nc = cons.shape[0]
    for r in range(n):
        i = r // 2
        c = r % 2
        low = max(0, r - BAND)
        high = min(n, r + BAND + 1)
        if dense:
            for s in range(n + nc):
                kkt[r, s] = 0.0
        if static:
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


@njit(cache=True)
def _evaluate(p, v, p_new, mass, lumped, damping, cons, b, f_ext, theta, h, static, first, d1,
              d2, weights, stretch_k, bend_k, kappa0, coulomb_g, viscous_per_mass, v_reg,
              implicit_friction, exact, grad, hess, p_theta, parts, friction_force,
              friction_jac, mode):
    """Everything Newton needs at the iterate ``p_new``: ``grad``, ``hess`` (band) and ``parts``
    of U at ``p_theta``, the friction terms, and the merit of the line search.

    ``mode`` 2 evaluates the Hessian too, 1 leaves ``hess`` zero (a reused Newton matrix needs
    only the residual: :func:`_step` with ``chord``).

    Returns ``(phi, violation)``: the incremental potential

        phi = |p_new - p - h v|_M^2 / (2 theta h^2) + U(p_theta) / theta + D(p_new) - f . p_new

    whose gradient is the residual R of eq. 2.20 (``D`` the dissipation potential of
    :func:`_friction_terms`; ``phi = U - f . p`` when static), and ``sum |C p_new - b|``.
    """
    n_ctrl = p.shape[0]
    n = 2 * n_ctrl
    for i in range(n_ctrl):
        for c in range(2):
            p_theta[i, c] = (1.0 - theta) * p[i, c] + theta * p_new[i, c]
    grad[:] = 0.0
    for r in range(n):
        for s in range(max(0, r - BAND), min(n, r + BAND + 1)):
            hess[r, s] = 0.0
    energy = _potential(p_theta, first, d1, d2, weights, stretch_k, bend_k, kappa0, mode, grad,
                        hess, parts, exact)
    phi = energy / theta
    if not static:
        dissipation = _friction_terms(p, p_new, h, lumped, damping, coulomb_g,
                                      viscous_per_mass, v_reg, implicit_friction,
                                      friction_force, friction_jac)
        # |d|_M^2 with d = p_new - p - h v: M couples a coordinate only with itself at the 3
        # neighbouring control points (eq. 2.18), and is symmetric
        inertia = 0.0
        for i in range(n_ctrl):
            for c in range(2):
                di = p_new[i, c] - p[i, c] - h * v[i, c]
                acc = 0.5 * mass[2 * i + c, 2 * i + c] * di
                for j in range(i + 1, min(n_ctrl, i + 4)):
                    acc += mass[2 * i + c, 2 * j + c] * (p_new[j, c] - p[j, c] - h * v[j, c])
                inertia += di * acc
        phi += inertia / (theta * h * h) + dissipation
    for r in range(n):
        phi -= f_ext[r] * p_new[r // 2, r % 2]
    violation = 0.0
    for k in range(cons.shape[0]):
        acc = -b[k]
        for s in range(n):
            acc += cons[k, s] * p_new[s // 2, s % 2]
        violation += abs(acc)
    return phi, violation


ARMIJO = 1e-4
"""Sufficient decrease asked of a Newton step, as a share of the merit's predicted decrease."""
MIN_STEP = 1.0 / 4096.0
"""Smallest fraction of a Newton step the line search tries before the step counts as failed."""
N_MODIFY = 8
"""Attempts at a descent direction per Newton iteration: the exact Hessian, the projected one,
then six diagonal shifts from 1e-5 to 1 times K's largest diagonal entry."""


@njit(cache=True)
def _finish_step(p, v, p_new, v_new, h, theta, static, first, d1, d2, weights, stretch_k, bend_k,
                 kappa0, grad, hess, parts, max_strain, iterations):
    """End of a converged Newton solve: the new velocities (eq. 2.20's theta scheme) and the
    strain check; returns ``iterations``, or ``OVERSTRETCHED``."""
    if not static:
        for i in range(p.shape[0]):
            for c in range(2):
                v_new[i, c] = ((p_new[i, c] - p[i, c]) / h - (1.0 - theta) * v[i, c]) / theta
    # the strain of the last evaluation stands for the converged state when it was evaluated
    # there (backward Euler, static); the midpoint scheme evaluated the midpoint, so check the
    # end state itself
    if theta != 1.0:
        _potential(p_new, first, d1, d2, weights, stretch_k, bend_k, kappa0, 0, grad, hess,
                   parts, True)
    if parts[2] > max_strain:
        return OVERSTRETCHED
    return iterations


@njit(cache=True)
def _step_scratch(n_ctrl, nc):
    """Work arrays of :func:`_step` for a hose of ``n_ctrl`` control points and ``nc``
    constraint rows, allocated once per move (:func:`_move`) rather than once per step:
    the Schur solve's index and value arrays, the friction force and Jacobian, the line
    search's base point, the residual, and ``M / (theta h^2)`` on the band with the
    ``theta h^2`` it was computed for (0: not yet)."""
    n = 2 * n_ctrl
    return (np.empty(nc, dtype=np.int64), np.empty(nc, dtype=np.int64), np.empty(nc),
            np.empty(nc), np.empty(nc), np.empty(nc), np.empty((nc, nc)),
            np.empty(n, dtype=np.bool_), np.zeros((n_ctrl, 2)), np.zeros((n_ctrl, 2, 2)),
            np.empty((n_ctrl, 2)), np.empty(n), np.zeros((n, n)), np.zeros(1))


@njit(cache=True)
def _step(p, v, p_new, v_new, lam, mass, lumped, damping, cons, b, f_ext, theta, h, static,
          first, d1, d2, weights, stretch_k, bend_k, kappa0, coulomb_g, viscous_per_mass, v_reg,
          implicit_friction, tol, max_iter, max_strain, banded, kkt, rhs, grad, hess, p_theta,
          parts, chord, chord_ratio, factor, factor_state, guess, use_guess, predicted_stop,
          scratch):
    """One implicit step from ``(p, v)`` to ``(p_new, v_new)`` with ``cons @ p_new = b``.

    ``lam`` receives the constraint forces on the hose, ``damping`` the lagged friction
    coefficients of the control points (N s/m). ``static=True`` solves the equilibrium
    ``P = F_e`` instead. Returns the number of Newton iterations, or a negative status code.
    ``scratch`` holds the work arrays of :func:`_step_scratch` (a move reuses them across its
    steps).

    Opt-in speed levers (all off: the default Newton bit for bit): ``use_guess`` starts Newton from
    ``guess`` instead of the predictor ``p + h v``; ``chord`` 1 reuses the factorised Newton
    matrix of the step's first iteration in the later ones (chord, or modified, Newton: a
    residual and a resolve instead of a Hessian and a factorisation), refreshing it whenever an
    update shrinks by less than ``chord_ratio`` or does not descend; ``chord`` 2 also keeps it
    from the previous step (``factor_state[0]`` 1: ``factor`` holds a usable factorisation).
    ``predicted_stop`` ends Newton one iteration earlier: when the update ``dp_k``, contracting
    at the rate ``r = |dp_k| / |dp_(k-1)|``, predicts a next update ``r |dp_k|`` below ``tol``,
    the full step is taken and checked with a gradient-only evaluation, without the Hessian,
    factorisation and solve that would only confirm it.

    Notes
    -----
    The step is the stationary point of the incremental potential ``phi`` of :func:`_evaluate`
    on ``C p = b``, and Newton's method is globalised on it: a Newton step is taken in full only
    if it decreases the merit ``phi + rho |C p - b|_1`` (``rho`` twice the largest constraint
    force, so that the KKT direction descends), and is halved until it does. A direction that
    does not descend (Newton's matrix not positive definite: the hose under compression or
    sharply bent) is recomputed with the projected geometric stiffness, then with a growing
    diagonal shift. Plain Newton from the explicit predictor could wander to a far, spuriously
    stretched root: the chapter-5 fold move of ``tests/test_geds_moves.py`` at dt = 0.2 s
    reached 76 % strain in its second step and was refused. Where the exact Newton matrix is
    positive definite and every full step decreases the merit, the iterates are those of plain
    Newton bit for bit (the merit comes from the evaluation the next iteration needs anyway):
    the dynamic validation cases of chapter 2 are unchanged to the last digit, the static ones
    moved by less than 1e-12.

    With ``banded`` the KKT system is solved by banded Cholesky of K, substitution of the
    single-coordinate constraints and a Schur complement on the others; without it, by dense LU
    of the whole KKT matrix (the reference). ``benchmarks/bench_geds.py`` measures both side by
    side: at 10 control points the banded solve makes a chapter-5 action 1.4x faster, at 50
    about 2.6x (201 us against 280 us per action at 10 control points and dt = 0.2 s; plain
    Newton without the line search took 186 us).

    Speed levers (``benchmarks/bench_geds.py --levers``; the measurements in
    ``docs/speed.md``): a Newton step costs about 5.5 us, 3.8 of them the Hessian; the chapter-5
    task's combination (implicit friction at dt = 0.5 s, tolerance 1e-4 m, ``n_quad`` 2, the
    predicted stop) measured 2.00x the earlier settings per action, at a median shape error of
    10.4 mm against a dt = 0.002 s reference; chord Newton measured slower (0.77x, 0.59x across
    steps) and the scaled predictor no faster (1.00x).
    """
    n_ctrl = p.shape[0]
    n = 2 * n_ctrl
    nc = cons.shape[0]
    size = n + nc
    (fixed, general, value, saved_r, target, mu, schur, is_fixed, friction_force, friction_jac,
     p_base, residual, inertia, inertia_of) = scratch
    friction_force[:, :] = 0.0
    friction_jac[:, :, :] = 0.0
    if not static:
        denominator = theta * h * h
        if inertia_of[0] != denominator:  # M / (theta h^2) again only when h has changed
            for r in range(n):
                for s in range(max(0, r - BAND), min(n, r + BAND + 1)):
                    inertia[r, s] = mass[r, s] / denominator
            inertia_of[0] = denominator
    for i in range(n_ctrl):
        for c in range(2):
            if not (np.isfinite(p[i, c]) and np.isfinite(v[i, c])):
                return NOT_FINITE
    if static:
        p_new[:, :] = p
    elif use_guess:
        p_new[:, :] = guess
    else:
        for i in range(n_ctrl):
            for c in range(2):
                p_new[i, c] = p[i, c] + h * v[i, c]
    if not static and not implicit_friction:
        _friction(v, lumped, coulomb_g, viscous_per_mass, v_reg, damping)
    if chord < 2:
        factor_state[0] = 0
    # with a reused matrix the evaluations need no Hessian, until the matrix is refreshed
    mode = 1 if chord > 0 else 2
    hessian_here = factor_state[0] != 1
    first_mode = 2 if hessian_here else 1
    phi, violation = _evaluate(p, v, p_new, mass, lumped, damping, cons, b, f_ext, theta, h,
                               static, first, d1, d2, weights, stretch_k, bend_k, kappa0,
                               coulomb_g, viscous_per_mass, v_reg, implicit_friction, True, grad,
                               hess, p_theta, parts, friction_force, friction_jac, first_mode)
    if not np.isfinite(phi):
        return NEWTON_FAILED
    rho = 0.0
    previous = np.inf
    for it in range(max_iter):
        if not static:
            for i in range(n_ctrl):
                for c in range(2):
                    v_new[i, c] = ((p_new[i, c] - p[i, c]) / h - (1.0 - theta) * v[i, c]) / theta
        # a descent direction: exact Newton, else projected geometric stiffness, else shifted
        shift = 0.0
        scale = 0.0
        slope = 0.0
        largest = 0.0
        found = False
        if chord > 0 and factor_state[0] == 1:  # the reused matrix, if it still contracts
            _assemble(p, v, p_new, v_new, mass, inertia, friction_force, friction_jac, cons, b,
                      f_ext, theta, h, static, grad, hess, 0.0, kkt, rhs, False)
            residual[:] = rhs[:n]
            if _schur_resolve(factor, rhs, cons, n, nc, fixed, value, saved_r, general,
                              is_fixed, target, schur, mu):
                largest = 0.0
                slope = 0.0
                for r in range(n):
                    slope -= residual[r] * rhs[r]
                    largest = max(largest, abs(rhs[r]))
                force = 0.0
                for k in range(nc):
                    force = max(force, abs(rhs[n + k]))
                weight = max(rho, 2.0 * force)
                slope -= weight * violation
                if np.isfinite(largest) and np.isfinite(force) and (
                        largest < tol or (slope < 0.0 and largest <= chord_ratio * previous)):
                    rho = weight
                    found = True
        if not found and not hessian_here:
            _evaluate(p, v, p_new, mass, lumped, damping, cons, b, f_ext, theta, h, static,
                      first, d1, d2, weights, stretch_k, bend_k, kappa0, coulomb_g,
                      viscous_per_mass, v_reg, implicit_friction, True, grad, hess, p_theta,
                      parts, friction_force, friction_jac, 2)
            hessian_here = True
        for attempt in range(N_MODIFY):
            if found:
                break
            if attempt == 1:
                _evaluate(p, v, p_new, mass, lumped, damping, cons, b, f_ext, theta, h, static,
                          first, d1, d2, weights, stretch_k, bend_k, kappa0, coulomb_g,
                          viscous_per_mass, v_reg, implicit_friction, False, grad, hess, p_theta,
                          parts, friction_force, friction_jac, 2)
            elif attempt > 1:
                shift = scale * 10.0 ** (attempt - N_MODIFY + 1)
            _assemble(p, v, p_new, v_new, mass, inertia, friction_force, friction_jac, cons, b,
                      f_ext, theta, h, static, grad, hess, shift, kkt, rhs, False)
            if attempt == 0:
                for r in range(n):
                    scale = max(scale, abs(kkt[r, r]))
            residual[:] = rhs[:n]
            if banded:
                solved = _schur_solve(kkt, rhs, cons, n, nc, fixed, value, saved_r, general,
                                      is_fixed, target, schur, mu)
            else:
                _assemble(p, v, p_new, v_new, mass, inertia, friction_force, friction_jac, cons, b,
                          f_ext, theta, h, static, grad, hess, shift, kkt, rhs, True)
                solved = _solve_dense(kkt, rhs, size)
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
                return NEWTON_FAILED
            weight = max(rho, 2.0 * force)
            slope -= weight * violation
            if largest < tol or slope < 0.0:
                rho = weight
                found = True
                if chord > 0:
                    factor[:, :] = kkt
                    factor_state[0] = 1
                break
        if not found:
            return NEWTON_FAILED
        finishing = predicted_stop and previous < np.inf and largest < previous \
            and largest * largest < tol * previous
        previous = largest
        for k in range(nc):
            lam[k] = -rhs[n + k]
        if largest < tol:
            for r in range(n):
                p_new[r // 2, r % 2] += rhs[r]
            return _finish_step(p, v, p_new, v_new, h, theta, static, first, d1, d2, weights,
                                stretch_k, bend_k, kappa0, grad, hess, parts, max_strain, it + 1)
        # backtracking line search along dp (rhs[:n]) on the merit phi + rho |C p - b|_1
        p_base[:, :] = p_new
        base = phi + rho * violation
        alpha = 1.0
        trial_mode = 1 if finishing else mode
        while True:
            for r in range(n):
                p_new[r // 2, r % 2] = p_base[r // 2, r % 2] + alpha * rhs[r]
            phi, violation = _evaluate(p, v, p_new, mass, lumped, damping, cons, b, f_ext, theta,
                                       h, static, first, d1, d2, weights, stretch_k, bend_k,
                                       kappa0, coulomb_g, viscous_per_mass, v_reg,
                                       implicit_friction, True, grad, hess, p_theta, parts,
                                       friction_force, friction_jac, trial_mode)
            hessian_here = trial_mode == 2
            merit = phi + rho * violation
            if np.isfinite(merit) and merit <= base + ARMIJO * alpha * slope \
                    + 1e-12 * (1.0 + abs(base)):
                break
            alpha *= 0.5
            if alpha < MIN_STEP:
                return NEWTON_FAILED
        if finishing and alpha == 1.0:  # the predicted last update, taken in full
            return _finish_step(p, v, p_new, v_new, h, theta, static, first, d1, d2, weights,
                                stretch_k, bend_k, kappa0, grad, hess, parts, max_strain, it + 1)
    return NEWTON_FAILED


@njit(cache=True)
def _move(p, v, lam, mass, lumped, cons, b_start, b_end, f_ext, theta, duration, n_steps, smooth,
          first, d1, d2, weights, stretch_k, bend_k, kappa0, coulomb_g, viscous_per_mass, v_reg,
          implicit_friction, tol, max_iter, max_strain, banded, max_split, forces_out,
          strains_out, snapshots, kkt, rhs, grad, hess, p_theta, parts, p_new, v_new, damping, b,
          p_save, v_save, chord, chord_ratio, factor, factor_state, scaled_predictor, guess,
          displacement, predicted_stop):
    """Move the constraint targets from ``b_start`` to ``b_end`` over ``duration`` seconds in
    ``n_steps`` steps (smoothstep profile if ``smooth``, else linear), updating ``p, v`` in place.

    ``forces_out[k]`` receives the constraint forces after step k, ``strains_out[k]`` the largest
    axial strain |eps_s| at the ends of its sub-steps; ``snapshots[k + 1]`` the control points if
    ``snapshots`` has ``n_steps + 1`` rows. A step that fails (Newton does not converge, or the
    strain cap is exceeded, perhaps only by the large step's transient) is retried split into
    2, 4, ... ``2**max_split`` sub-steps; the finest attempt's status is the verdict.
    Returns (status, total Newton iterations, index of the failed step or ``n_steps``).

    ``chord``, ``chord_ratio`` and ``predicted_stop`` are :func:`_step`'s (a matrix kept across
    steps is dropped at the move's start and whenever a step is split). With
    ``scaled_predictor`` each sub-step after the first starts Newton from the previous
    sub-step's displacement scaled by the ratio of the targets' increments,
    ``p + (ds_k / ds_(k-1)) (p - p_prev)``, instead of ``p + h v`` (the smoothstep profile
    decelerates the robots, and the velocity predictor overshoots a move's last step by the
    whole previous displacement; measured, it saves no Newton iteration: the error Newton
    spends its iterations on is the hose's nonlinear response, not the robots' schedule).
    ``guess`` and ``displacement`` are work arrays of the control points' shape.
    """
    nc = cons.shape[0]
    h = duration / n_steps
    scratch = _step_scratch(p.shape[0], nc)
    record = snapshots.shape[0] == n_steps + 1
    if record:
        snapshots[0] = p
    total_iter = 0
    factor_state[0] = 0
    last_ds = 0.0  # increment of the profile over the last sub-step (0: none yet)
    for k in range(n_steps):
        p_save[:, :] = p
        v_save[:, :] = v
        status = NEWTON_FAILED
        strain = 0.0
        for split in range(max_split + 1):
            n_sub = 2**split
            hs = h / n_sub
            p[:, :] = p_save
            v[:, :] = v_save
            strain = 0.0
            if split > 0:
                factor_state[0] = 0
                last_ds = 0.0
            for sub in range(n_sub):
                x = (k + (sub + 1.0) / n_sub) / n_steps
                s = x * x * (3.0 - 2.0 * x) if smooth else x
                x0 = (k + sub / n_sub) / n_steps
                ds = s - (x0 * x0 * (3.0 - 2.0 * x0) if smooth else x0)
                for m in range(nc):
                    b[m] = b_start[m] + (b_end[m] - b_start[m]) * s
                use_guess = scaled_predictor and last_ds > 0.0
                if use_guess:
                    for i in range(p.shape[0]):
                        for c in range(2):
                            guess[i, c] = p[i, c] + ds / last_ds * displacement[i, c]
                status = _step(p, v, p_new, v_new, lam, mass, lumped, damping, cons, b, f_ext,
                               theta, hs, False, first, d1, d2, weights, stretch_k, bend_k,
                               kappa0, coulomb_g, viscous_per_mass, v_reg, implicit_friction,
                               tol, max_iter, max_strain, banded, kkt, rhs, grad, hess, p_theta,
                               parts, chord, chord_ratio, factor, factor_state, guess,
                               use_guess, predicted_stop, scratch)
                if status < 0:
                    break
                total_iter += status
                strain = max(strain, parts[2])
                if scaled_predictor:
                    for i in range(p.shape[0]):
                        for c in range(2):
                            displacement[i, c] = p_new[i, c] - p[i, c]
                    last_ds = ds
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
