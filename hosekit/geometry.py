"""Planar geometry on hose polylines (what chapter 5's states and terminal tests need, §5.2–5.3).

A hose is handled as a polyline ``(m, 2)`` (see :meth:`hosekit.geds.Hose.points`). All kernels
are numba functions; the public wrappers validate their arguments once. Numba code elsewhere
(the task's perception and terminal tests) calls the kernels themselves: ``*_kernel`` for those
behind a wrapper of the same name, :func:`all_within` and :func:`any_beyond`.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _orientation(ax, ay, bx, by, cx, cy):
    """Sign of the cross product (b - a) x (c - a): 1 left turn, -1 right turn, 0 collinear."""
    value = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    if value > 1e-15:
        return 1
    if value < -1e-15:
        return -1
    return 0


@njit(cache=True)
def _on_segment(ax, ay, bx, by, cx, cy):
    """For collinear a, b, c: is c within the bounding box of segment ab."""
    return min(ax, bx) - 1e-15 <= cx <= max(ax, bx) + 1e-15 and \
        min(ay, by) - 1e-15 <= cy <= max(ay, by) + 1e-15


@njit(cache=True)
def segments_intersect_kernel(ax, ay, bx, by, cx, cy, dx, dy):
    """Do the closed segments ab and cd share a point."""
    o1 = _orientation(ax, ay, bx, by, cx, cy)
    o2 = _orientation(ax, ay, bx, by, dx, dy)
    o3 = _orientation(cx, cy, dx, dy, ax, ay)
    o4 = _orientation(cx, cy, dx, dy, bx, by)
    if o1 != o2 and o3 != o4:
        return True
    if o1 == 0 and _on_segment(ax, ay, bx, by, cx, cy):
        return True
    if o2 == 0 and _on_segment(ax, ay, bx, by, dx, dy):
        return True
    if o3 == 0 and _on_segment(cx, cy, dx, dy, ax, ay):
        return True
    if o4 == 0 and _on_segment(cx, cy, dx, dy, bx, by):
        return True
    return False


@njit(cache=True)
def segment_hits_polyline_kernel(ax, ay, bx, by, poly, start, stop):
    """Does segment ab meet any polyline segment ``poly[k], poly[k+1]`` with start <= k < stop."""
    for k in range(start, stop):
        if segments_intersect_kernel(ax, ay, bx, by, poly[k, 0], poly[k, 1], poly[k + 1, 0],
                                     poly[k + 1, 1]):
            return True
    return False


@njit(cache=True)
def box_hits_polyline_kernel(x0, y0, x1, y1, poly, start, stop):
    """Does the axis-aligned box [x0, x1] x [y0, y1] meet polyline segments start..stop-1."""
    for k in range(start, stop + 1):
        if x0 <= poly[k, 0] <= x1 and y0 <= poly[k, 1] <= y1:
            return True
    corners = ((x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0))
    for edge in corners:
        if segment_hits_polyline_kernel(edge[0], edge[1], edge[2], edge[3], poly, start, stop):
            return True
    return False


@njit(cache=True)
def self_intersects_kernel(poly):
    """Do two non-adjacent segments of the polyline meet."""
    m = poly.shape[0] - 1
    for i in range(m):
        for j in range(i + 2, m):
            if segments_intersect_kernel(poly[i, 0], poly[i, 1], poly[i + 1, 0], poly[i + 1, 1],
                                         poly[j, 0], poly[j, 1], poly[j + 1, 0], poly[j + 1, 1]):
                return True
    return False


@njit(cache=True)
def all_within(points, half):
    """Is every coordinate of ``points`` within ``[-half, half]`` (``abs(x) <= half``: a NaN
    counts as outside), the workspace test of a laid hose."""
    flat = points.ravel()
    for k in range(flat.shape[0]):
        if not abs(flat[k]) <= half:
            return False
    return True


@njit(cache=True)
def any_beyond(points, half):
    """Is some coordinate of ``points`` beyond ``half`` in magnitude (``abs(x) > half``: a NaN
    counts as inside), the workspace test of a move."""
    flat = points.ravel()
    for k in range(flat.shape[0]):
        if abs(flat[k]) > half:
            return True
    return False


@njit(cache=True)
def _distance_to_polyline(px, py, poly, start, stop):
    """Smallest distance from point p to polyline segments start..stop-1."""
    best = np.inf
    for k in range(start, stop):
        ax, ay = poly[k, 0], poly[k, 1]
        dx, dy = poly[k + 1, 0] - ax, poly[k + 1, 1] - ay
        length2 = dx * dx + dy * dy
        t = 0.0 if length2 == 0.0 else ((px - ax) * dx + (py - ay) * dy) / length2
        t = min(1.0, max(0.0, t))
        ex, ey = ax + t * dx - px, ay + t * dy - py
        d = np.sqrt(ex * ex + ey * ey)
        if d < best:
            best = d
    return best



def _as_polyline(polyline) -> np.ndarray:
    poly = np.ascontiguousarray(polyline, dtype=float)
    if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 2:
        raise ValueError(f"polyline must have shape (m >= 2, 2), got {np.shape(polyline)}")
    return poly


def _segment_range(poly, skip_first, skip_last):
    n_segments = poly.shape[0] - 1
    if skip_first < 0 or skip_last < 0 or skip_first + skip_last > n_segments:
        raise ValueError(f"skip_first and skip_last must be >= 0 and leave segments of the "
                         f"{n_segments}, got {skip_first}, {skip_last}")
    return skip_first, n_segments - skip_last


def segments_intersect(a, b, c, d) -> bool:
    """Do the closed segments ``ab`` and ``cd`` share a point (touching counts)."""
    return bool(segments_intersect_kernel(*map(float, (*a, *b, *c, *d))))


def segment_hits_polyline(a, b, polyline, skip_first: int = 0, skip_last: int = 0) -> bool:
    """Does segment ``ab`` meet the polyline, ignoring its first/last ``skip_*`` segments."""
    poly = _as_polyline(polyline)
    start, stop = _segment_range(poly, skip_first, skip_last)
    return bool(segment_hits_polyline_kernel(float(a[0]), float(a[1]), float(b[0]),
                                             float(b[1]), poly, start, stop))


def box_hits_polyline(corner_a, corner_b, polyline, skip_first: int = 0,
                      skip_last: int = 0) -> bool:
    """Does the axis-aligned box with opposite corners ``corner_a``, ``corner_b`` meet the
    polyline (a vertex inside, or a segment crossing an edge)."""
    poly = _as_polyline(polyline)
    start, stop = _segment_range(poly, skip_first, skip_last)
    x0, x1 = sorted((float(corner_a[0]), float(corner_b[0])))
    y0, y1 = sorted((float(corner_a[1]), float(corner_b[1])))
    return bool(box_hits_polyline_kernel(x0, y0, x1, y1, poly, start, stop))


def self_intersects(polyline) -> bool:
    """Does the polyline cross itself (non-adjacent segments meet)."""
    return bool(self_intersects_kernel(_as_polyline(polyline)))


def distance_to_polyline(point, polyline, skip_first: int = 0, skip_last: int = 0) -> float:
    """Distance from ``point`` to the polyline, m."""
    poly = _as_polyline(polyline)
    start, stop = _segment_range(poly, skip_first, skip_last)
    return float(_distance_to_polyline(float(point[0]), float(point[1]), poly, start, stop))


def inside_box(polyline, lower, upper) -> bool:
    """Are all polyline points inside the closed box ``[lower, upper]`` (the workspace)."""
    poly = _as_polyline(polyline)
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if lower.shape != (2,) or upper.shape != (2,) or np.any(upper <= lower):
        raise ValueError(f"workspace corners must satisfy lower < upper, got {lower}, {upper}")
    return bool(np.all(poly >= lower) and np.all(poly <= upper))
