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

Friction is lumped on the control points (eq. 2.25 with lumped weights) and its coefficient is
lagged by one step (taken at the start velocity), which keeps it linear, implicit and dissipative.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hosekit.geds.energy import _potential

# status codes returned by the kernels
OK = 0
NEWTON_FAILED = -1
NOT_FINITE = -2
OVERSTRETCHED = -3


@njit(cache=True)
def _solve_dense(a, rhs, n):
    """Gaussian elimination with partial pivoting on ``a[:n, :n] x = rhs[:n]`` (in place)."""
    for k in range(n):
        piv = k
        best = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > best:
                best = abs(a[i, k])
                piv = i
        if best == 0.0:
            return False
        if piv != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[piv, j]
                a[piv, j] = tmp
            tmp = rhs[k]
            rhs[k] = rhs[piv]
            rhs[piv] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            factor = a[i, k] * inv
            if factor != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= factor * a[k, j]
                rhs[i] -= factor * rhs[k]
    for k in range(n - 1, -1, -1):
        acc = rhs[k]
        for j in range(k + 1, n):
            acc -= a[k, j] * rhs[j]
        rhs[k] = acc / a[k, k]
    return True


@njit(cache=True)
def _step(p, v, p_new, v_new, lam, mass, damping, cons, b, f_ext, theta, h, static,
          first, d1, d2, weights, stretch_k, bend_k, kappa0, tol, max_iter, max_strain,
          kkt, rhs, grad, hess, p_theta, parts):
    """One implicit step from ``(p, v)`` to ``(p_new, v_new)`` with ``cons @ p_new = b``.

    ``damping`` holds the lumped friction coefficient of each control point (N s/m), ``lam`` the
    constraint forces on the hose. ``static=True`` solves the equilibrium ``P = F_e`` instead.
    Returns the number of Newton iterations, or a negative status code.
    """
    n_ctrl = p.shape[0]
    n = 2 * n_ctrl
    nc = cons.shape[0]
    size = n + nc
    if static:
        p_new[:, :] = p
    else:
        for i in range(n_ctrl):
            for c in range(2):
                p_new[i, c] = p[i, c] + h * v[i, c]
    for it in range(max_iter):
        for i in range(n_ctrl):
            for c in range(2):
                p_theta[i, c] = (1.0 - theta) * p[i, c] + theta * p_new[i, c]
        grad[:] = 0.0
        hess[:, :] = 0.0
        _potential(p_theta, first, d1, d2, weights, stretch_k, bend_k, kappa0, 2, grad, hess,
                   parts, True)
        if not np.isfinite(parts[0] + parts[1]):
            return NEWTON_FAILED
        if not static:
            for i in range(n_ctrl):
                for c in range(2):
                    v_new[i, c] = ((p_new[i, c] - p[i, c]) / h - (1.0 - theta) * v[i, c]) / theta
        for r in range(n):
            i = r // 2
            c = r % 2
            if static:
                res = grad[r] - f_ext[r]
                for s in range(n):
                    kkt[r, s] = hess[r, s]
            else:
                res = grad[r] - f_ext[r] + damping[i] * (p_new[i, c] - p[i, c]) / h
                for s in range(n):
                    res += mass[r, s] * (v_new[s // 2, s % 2] - v[s // 2, s % 2]) / h
                    kkt[r, s] = mass[r, s] / (theta * h * h) + theta * hess[r, s]
                kkt[r, r] += damping[i] / h
            rhs[r] = -res
            for k in range(nc):
                kkt[r, n + k] = cons[k, r]
        for k in range(nc):
            acc = b[k]
            for s in range(n):
                kkt[n + k, s] = cons[k, s]
                acc -= cons[k, s] * p_new[s // 2, s % 2]
            rhs[n + k] = acc
            for s in range(nc):
                kkt[n + k, n + s] = 0.0
        if not _solve_dense(kkt, rhs, size):
            return NEWTON_FAILED
        largest = 0.0
        for r in range(n):
            p_new[r // 2, r % 2] += rhs[r]
            if abs(rhs[r]) > largest:
                largest = abs(rhs[r])
        for k in range(nc):
            lam[k] = -rhs[n + k]
        if not np.isfinite(largest):
            return NEWTON_FAILED
        if largest < tol:
            if not static:
                for i in range(n_ctrl):
                    for c in range(2):
                        v_new[i, c] = ((p_new[i, c] - p[i, c]) / h
                                       - (1.0 - theta) * v[i, c]) / theta
            _potential(p_new, first, d1, d2, weights, stretch_k, bend_k, kappa0, 0, grad, hess,
                       parts, False)
            if not np.isfinite(parts[0] + parts[1]):
                return NOT_FINITE
            if parts[2] > max_strain:
                return OVERSTRETCHED
            return it + 1
    return NEWTON_FAILED


@njit(cache=True)
def _friction(v, lumped, coulomb_g, viscous_per_mass, v_reg, damping):
    """Lagged lumped friction coefficients ``d_i`` (N s/m): Coulomb ``mu_c m_i g / |v|_reg``
    plus viscous drag, projected on control point i by its lumped mass (eq. 2.25)."""
    for i in range(v.shape[0]):
        speed2 = v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
        damping[i] = lumped[i] * (coulomb_g / np.sqrt(speed2 + v_reg * v_reg) + viscous_per_mass)


@njit(cache=True)
def _move(p, v, lam, mass, lumped, cons, b_start, b_end, f_ext, theta, duration, n_steps, smooth,
          first, d1, d2, weights, stretch_k, bend_k, kappa0, coulomb_g, viscous_per_mass, v_reg,
          tol, max_iter, max_strain, max_split, forces_out, snapshots,
          kkt, rhs, grad, hess, p_theta, parts, p_new, v_new, damping, b, p_save, v_save):
    """Move the constraint targets from ``b_start`` to ``b_end`` over ``duration`` seconds in
    ``n_steps`` steps (smoothstep profile if ``smooth``, else linear), updating ``p, v`` in place.

    ``forces_out[k]`` receives the constraint forces after step k; ``snapshots[k + 1]`` the
    control points if ``snapshots`` has ``n_steps + 1`` rows. A step whose Newton iteration
    fails is retried split into 2, 4, ... ``2**max_split`` sub-steps.
    Returns (status, total Newton iterations).
    """
    nc = cons.shape[0]
    h = duration / n_steps
    record = snapshots.shape[0] == n_steps + 1
    if record:
        snapshots[0] = p
    total_iter = 0
    for k in range(n_steps):
        p_save[:, :] = p
        v_save[:, :] = v
        status = NEWTON_FAILED
        for split in range(max_split + 1):
            n_sub = 2**split
            hs = h / n_sub
            p[:, :] = p_save
            v[:, :] = v_save
            for sub in range(n_sub):
                x = (k + (sub + 1.0) / n_sub) / n_steps
                s = x * x * (3.0 - 2.0 * x) if smooth else x
                for m in range(nc):
                    b[m] = b_start[m] + (b_end[m] - b_start[m]) * s
                _friction(v, lumped, coulomb_g, viscous_per_mass, v_reg, damping)
                status = _step(p, v, p_new, v_new, lam, mass, damping, cons, b, f_ext, theta,
                               hs, False, first, d1, d2, weights, stretch_k, bend_k, kappa0,
                               tol, max_iter, max_strain, kkt, rhs, grad, hess, p_theta, parts)
                if status < 0:
                    break
                total_iter += status
                p[:, :] = p_new
                v[:, :] = v_new
            if status >= 0 or status == OVERSTRETCHED or status == NOT_FINITE:
                break
        if status < 0:
            p[:, :] = p_save
            v[:, :] = v_save
            return status, total_iter
        for m in range(nc):
            forces_out[k, m] = lam[m]
        if record:
            snapshots[k + 1] = p
    return OK, total_iter
