"""Clamped cubic B-splines (thesis §2.3.1, eq. 2.1–2.3) and interpolation through sampled
centerline points (§2.3.6, Fig. 2.12).

The hose centerline is ``q(u) = sum_i N_i(u) p_i`` with ``u`` the rest arc length in metres,
``u in [0, L]``. Knots are clamped (the curve passes through the first and last control point)
and uniform inside, so ``q(0) = p_0`` (the source) and ``q(L) = p_n`` (the tip).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hosekit import linalg

DEGREE = 3


def clamped_knots(n_control: int, length: float, degree: int = DEGREE) -> np.ndarray:
    """Clamped uniform knot vector of ``n_control + degree + 1`` knots on ``[0, length]``.

    Raises ``ValueError`` if ``n_control <= degree`` or ``length <= 0``.
    """
    if int(n_control) != n_control or n_control < degree + 1:
        raise ValueError(f"n_control must be an integer >= {degree + 1}, got {n_control!r}")
    if not np.isfinite(length) or length <= 0:
        raise ValueError(f"length must be a positive finite number of metres, got {length!r}")
    n_interior = int(n_control) - degree - 1
    interior = np.linspace(0.0, length, n_interior + 2)[1:-1]
    return np.concatenate([np.zeros(degree + 1), interior, np.full(degree + 1, float(length))])


@njit(cache=True)
def find_span(knots, n_control, u):
    """Index k with knots[k] <= u < knots[k+1]; u at the right end maps to the last span."""
    if u >= knots[n_control]:
        return n_control - 1
    if u <= knots[DEGREE]:
        return DEGREE
    low, high = DEGREE, n_control
    mid = (low + high) // 2
    while u < knots[mid] or u >= knots[mid + 1]:
        if u < knots[mid]:
            high = mid
        else:
            low = mid
        mid = (low + high) // 2
    return mid


@njit(cache=True)
def basis_derivatives(knots, span, u, n_deriv, out):
    """Cox–de Boor basis functions and derivatives (Piegl & Tiller, algorithm A2.3).

    Writes ``out[k, a]`` = k-th derivative of ``N_{span-3+a}`` at ``u`` for k <= n_deriv.
    """
    p = DEGREE
    ndu = np.empty((p + 1, p + 1))
    left = np.empty(p + 1)
    right = np.empty(p + 1)
    ndu[0, 0] = 1.0
    for j in range(1, p + 1):
        left[j] = u - knots[span + 1 - j]
        right[j] = knots[span + j] - u
        saved = 0.0
        for r in range(j):
            ndu[j, r] = right[r + 1] + left[j - r]
            temp = ndu[r, j - 1] / ndu[j, r]
            ndu[r, j] = saved + right[r + 1] * temp
            saved = left[j - r] * temp
        ndu[j, j] = saved
    for j in range(p + 1):
        out[0, j] = ndu[j, p]
    a = np.empty((2, p + 1))
    for r in range(p + 1):
        s1, s2 = 0, 1
        a[0, 0] = 1.0
        for k in range(1, n_deriv + 1):
            d = 0.0
            rk = r - k
            pk = p - k
            if r >= k:
                a[s2, 0] = a[s1, 0] / ndu[pk + 1, rk]
                d = a[s2, 0] * ndu[rk, pk]
            j1 = 1 if rk >= -1 else -rk
            j2 = k - 1 if r - 1 <= pk else p - r
            for j in range(j1, j2 + 1):
                a[s2, j] = (a[s1, j] - a[s1, j - 1]) / ndu[pk + 1, rk + j]
                d += a[s2, j] * ndu[rk + j, pk]
            if r <= pk:
                a[s2, k] = -a[s1, k - 1] / ndu[pk + 1, r]
                d += a[s2, k] * ndu[r, pk]
            out[k, r] = d
            s1, s2 = s2, s1
    factor = p
    for k in range(1, n_deriv + 1):
        for j in range(p + 1):
            out[k, j] *= factor
        factor *= p - k


@njit(cache=True)
def _collocation(knots, n_control, u_values, deriv, out):
    """Dense matrix ``out[j, i] = d^deriv N_i / du^deriv (u_values[j])``."""
    values = np.empty((deriv + 1, DEGREE + 1))
    out[:, :] = 0.0
    for j in range(u_values.shape[0]):
        span = find_span(knots, n_control, u_values[j])
        basis_derivatives(knots, span, u_values[j], deriv, values)
        for a in range(DEGREE + 1):
            out[j, span - DEGREE + a] = values[deriv, a]


def _check_u(knots, u):
    u = np.atleast_1d(np.asarray(u, dtype=float))
    if not np.all(np.isfinite(u)) or u.min() < knots[0] or u.max() > knots[-1]:
        raise ValueError(f"u must lie in [0, {knots[-1]:g}] (the rest length), got {u}")
    return u


def basis_matrix(knots: np.ndarray, u, deriv: int = 0) -> np.ndarray:
    """Matrix ``B[j, i] = N_i^(deriv)(u_j)``: ``q^(deriv)(u_j) = B @ p`` (eq. 2.2, 2.24, 2.26)."""
    if deriv not in (0, 1, 2, 3):
        raise ValueError(f"deriv must be 0, 1, 2 or 3, got {deriv!r}")
    u = _check_u(knots, u)
    n_control = len(knots) - DEGREE - 1
    out = np.empty((u.size, n_control))
    _collocation(np.asarray(knots, dtype=float), n_control, u, deriv, out)
    return out


def evaluate(knots: np.ndarray, control_points: np.ndarray, u, deriv: int = 0) -> np.ndarray:
    """Points (or derivatives) of the spline at parameters ``u``: array of shape ``(len(u), 2)``."""
    control_points = np.asarray(control_points, dtype=float)
    return linalg.matmul(basis_matrix(knots, u, deriv), control_points)


def gauss_points(knots: np.ndarray, n_quad: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights, ``n_quad`` on each non-empty knot span."""
    if int(n_quad) != n_quad or n_quad < 1:
        raise ValueError(f"n_quad must be a positive integer, got {n_quad!r}")
    x, w = np.polynomial.legendre.leggauss(int(n_quad))
    distinct = np.unique(knots)
    nodes, weights = [], []
    for a, b in zip(distinct[:-1], distinct[1:], strict=True):
        nodes.append(0.5 * (b - a) * x + 0.5 * (a + b))
        weights.append(0.5 * (b - a) * w)
    return np.concatenate(nodes), np.concatenate(weights)


def arc_length(knots: np.ndarray, control_points: np.ndarray, n_quad: int = 8) -> float:
    """Length of the curve, ``int |q'(u)| du`` by Gauss–Legendre quadrature on each span."""
    nodes, weights = gauss_points(knots, n_quad)
    tangent = evaluate(knots, control_points, nodes, deriv=1)
    return float(np.sum(weights * np.hypot(tangent[:, 0], tangent[:, 1])))


def polyline_length(points: np.ndarray) -> float:
    """Total length of the polyline through ``points`` (shape ``(m, 2)``)."""
    points = np.asarray(points, dtype=float)
    return float(np.sum(np.hypot(*np.diff(points, axis=0).T)))


def greville_abscissae(knots: np.ndarray) -> np.ndarray:
    """Greville abscissae ``(t_{i+1} + t_{i+2} + t_{i+3}) / 3``: one parameter per control
    point, where interpolation is best conditioned and reproduces straight lines exactly."""
    knots = np.asarray(knots, dtype=float)
    n_control = len(knots) - DEGREE - 1
    return np.array([knots[i + 1:i + DEGREE + 1].mean() for i in range(n_control)])


def arc_length_samples(points: np.ndarray, fractions, snap: bool = False) -> np.ndarray:
    """Points of a sampled centerline at the given fractions of its arc length (0 to 1).

    With ``snap=True`` each is replaced by the closest of the given samples, as the thesis
    describes for Fig. 2.12; otherwise it is interpolated on the polyline.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2:
        raise ValueError(f"points must have shape (m >= 2, 2), got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("points must be finite")
    cumulative = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    if cumulative[-1] <= 0:
        raise ValueError("points must span a positive length")
    targets = np.asarray(fractions, dtype=float) * cumulative[-1]
    if snap:
        index = np.abs(cumulative[None, :] - targets[:, None]).argmin(axis=1)
        return points[index].copy()
    return np.column_stack([np.interp(targets, cumulative, points[:, k]) for k in range(2)])


def uniform_samples(points: np.ndarray, n_samples: int, snap: bool = False) -> np.ndarray:
    """``n_samples`` points spread uniformly by arc length along a sampled centerline.

    The division points split the centerline into ``n_samples - 1`` equal lengths (§2.3.6,
    Fig. 2.12); see :func:`arc_length_samples` for ``snap``.
    """
    if int(n_samples) != n_samples or n_samples < 2:
        raise ValueError(f"n_samples must be an integer >= 2, got {n_samples!r}")
    return arc_length_samples(points, np.linspace(0.0, 1.0, int(n_samples)), snap)


def interpolate(samples: np.ndarray, length: float | None = None,
                parameters: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Control points of the clamped cubic spline through ``samples``.

    ``samples[j]`` is reached at ``u_j = parameters[j]``, by default uniform,
    ``u_j = j * length / (len(samples) - 1)`` (the thesis's selection, §2.3.6); there are as
    many control points as samples. ``length`` defaults to the samples' polyline length.

    Returns
    -------
    knots, control_points
    """
    samples = np.asarray(samples, dtype=float)
    n_control = len(samples)
    if n_control < DEGREE + 1:
        raise ValueError(f"need at least {DEGREE + 1} samples (control points), got {n_control}")
    length = polyline_length(samples) if length is None else float(length)
    knots = clamped_knots(n_control, length)
    u = np.linspace(0.0, length, n_control) if parameters is None else np.asarray(parameters)
    if u.shape != (n_control,):
        raise ValueError(f"parameters must have one value per sample ({n_control}), got "
                         f"shape {u.shape}")
    control_points = linalg.solve(basis_matrix(knots, u), samples)
    return knots, control_points
