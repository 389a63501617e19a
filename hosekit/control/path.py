"""The path ``H(s)`` the robots follow, shared by chapters 2 and 3 (thesis §2.2.2, §3.2.1).

- :class:`Path` is ``H(s)``, parameterised by the distance ``s`` travelled along it (§3.2.1),
  built from straight pieces and circular arcs so that ``s`` is the exact arc length. The thesis
  does not give the equation of its paths (Figs. 2.4, 3.5); :meth:`Path.s_curve` is **our
  choice**. Beyond its ends the path is continued along its end tangents, so ``H`` is defined for
  every ``s``.
- :meth:`Path.heading` is the direction of ``H'(s)``; :meth:`Path.distance` the distance of a
  point to the path itself (``s in [0, length]``, not its continuations).
- :meth:`Path.lookahead` is ``phi_H(s, L)``, the closest ``s' > s`` with ``|H(s) - H(s')| = L``;
  :meth:`Path.formation` gives ``psi_H(s, L, i)`` (eq. 3.1) for ``i = 0 .. n-1``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Columns of the piece table: start arc length, start point, start heading, curvature, length.
_S0, _X0, _Y0, _HEADING, _CURVATURE, _LENGTH = range(6)


@njit(cache=True)
def _piece_index(pieces, s):
    """Index of the last piece whose start is <= s (0 for s before the start)."""
    k = 0
    for j in range(1, pieces.shape[0]):
        if pieces[j, _S0] <= s:
            k = j
        else:
            break
    return k


@njit(cache=True)
def path_point(pieces, s):
    """``H(s)`` and the unit tangent ``H'(s)`` as a 4-tuple ``(x, y, tx, ty)``."""
    k = _piece_index(pieces, s)
    ds = s - pieces[k, _S0]
    heading = pieces[k, _HEADING]
    curvature = pieces[k, _CURVATURE]
    if k == pieces.shape[0] - 1 or (k == 0 and ds < 0.0):
        # tangent continuation after the end (the sentinel last piece) and before the start
        curvature = 0.0
    if curvature == 0.0:
        c, sn = math.cos(heading), math.sin(heading)
        return pieces[k, _X0] + ds * c, pieces[k, _Y0] + ds * sn, c, sn
    angle = heading + curvature * ds
    x = pieces[k, _X0] + (math.sin(angle) - math.sin(heading)) / curvature
    y = pieces[k, _Y0] - (math.cos(angle) - math.cos(heading)) / curvature
    return x, y, math.cos(angle), math.sin(angle)


@njit(cache=True)
def _chord_residual(pieces, x0, y0, s_ahead, spacing):
    """``|H(s_ahead) - (x0, y0)| - L`` and its derivative in ``s_ahead``."""
    x, y, tx, ty = path_point(pieces, s_ahead)
    dx, dy = x - x0, y - y0
    chord = math.sqrt(dx * dx + dy * dy)
    if chord > 0.0:
        return chord - spacing, (dx * tx + dy * ty) / chord
    return -spacing, 1.0


@njit(cache=True)
def _lookahead(pieces, s, spacing):
    """``phi_H(s, L)``: the first ``s' > s`` with ``|H(s) - H(s')| = L``.

    Since a chord is never longer than its arc, the root lies at or beyond ``s + L``; we march
    from there in steps of ``L / 4`` to bracket the first sign change, then refine with Newton
    steps safeguarded by bisection (tolerance 1e-13 m).
    """
    x0, y0, _, _ = path_point(pieces, s)
    low = s + spacing
    f_low, _ = _chord_residual(pieces, x0, y0, low, spacing)
    if f_low >= -1e-13:
        return low
    step = 0.25 * spacing
    high = low + step
    f_high, _ = _chord_residual(pieces, x0, y0, high, spacing)
    for _ in range(100000):
        if f_high >= 0.0:
            break
        low, f_low = high, f_high
        high = low + step
        f_high, _ = _chord_residual(pieces, x0, y0, high, spacing)
    guess = low - f_low * (high - low) / (f_high - f_low)
    for _ in range(100):
        f, slope = _chord_residual(pieces, x0, y0, guess, spacing)
        if abs(f) < 1e-13:
            return guess
        if f < 0.0:
            low = guess
        else:
            high = guess
        nxt = guess - f / slope if slope > 0.0 else 0.5 * (low + high)
        if not (low < nxt < high):
            nxt = 0.5 * (low + high)
        if high - low < 1e-14:
            return nxt
        guess = nxt
    return guess


@njit(cache=True)
def formation_position(pieces, s, spacing, index):
    """Eq. 3.1: ``psi_H(s, L, i)``, ``i`` applications of ``phi_H`` to ``s``."""
    for _ in range(index):
        s = _lookahead(pieces, s, spacing)
    return s


@njit(cache=True)
def _points(pieces, arc_lengths, out):
    for k in range(arc_lengths.shape[0]):
        x, y, _, _ = path_point(pieces, arc_lengths[k])
        out[k, 0] = x
        out[k, 1] = y


@njit(cache=True)
def _headings(pieces, arc_lengths, out):
    for k in range(arc_lengths.shape[0]):
        _, _, tx, ty = path_point(pieces, arc_lengths[k])
        out[k] = math.atan2(ty, tx)


@njit(cache=True)
def _segment_distance(px, py, x0, y0, x1, y1):
    """Distance from ``(px, py)`` to the segment from ``(x0, y0)`` to ``(x1, y1)``."""
    dx, dy = x1 - x0, y1 - y0
    size2 = dx * dx + dy * dy
    t = 0.0 if size2 == 0.0 else ((px - x0) * dx + (py - y0) * dy) / size2
    t = min(1.0, max(0.0, t))
    return math.hypot(px - x0 - t * dx, py - y0 - t * dy)


@njit(cache=True)
def _distance(pieces, px, py):
    """Distance from ``(px, py)`` to ``H(s)``, ``s in [0, length]``: the closest point of each
    straight (a clamped projection) or arc (the radial projection when it falls inside the
    arc's span, else an end of the arc)."""
    best = math.inf
    for k in range(pieces.shape[0] - 1):  # the last row is the end sentinel
        x0, y0 = pieces[k, _X0], pieces[k, _Y0]
        x1, y1 = pieces[k + 1, _X0], pieces[k + 1, _Y0]
        curvature = pieces[k, _CURVATURE]
        if curvature == 0.0:
            d = _segment_distance(px, py, x0, y0, x1, y1)
        else:
            heading = pieces[k, _HEADING]
            radius = 1.0 / abs(curvature)
            cx = x0 - math.sin(heading) / curvature
            cy = y0 + math.cos(heading) / curvature
            wx, wy = px - cx, py - cy
            d = min(math.hypot(px - x0, py - y0), math.hypot(px - x1, py - y1))
            r = math.hypot(wx, wy)
            if r == 0.0:
                d = radius
            else:
                # the arc point at ds has H - centre = (sin a, -cos a) / curvature with
                # a = heading + curvature ds; solve for the a that points along w
                if curvature > 0.0:
                    a = math.atan2(wx, -wy)
                else:
                    a = math.atan2(-wx, wy)
                turn = (a - heading) * (1.0 if curvature > 0.0 else -1.0)
                turn = turn % (2.0 * math.pi)
                if turn * radius <= pieces[k, _LENGTH]:
                    d = min(d, abs(r - radius))
        if d < best:
            best = d
    return best


@njit(cache=True)
def _distances(pieces, points, out):
    for k in range(points.shape[0]):
        out[k] = _distance(pieces, points[k, 0], points[k, 1])


@njit(cache=True)
def _formation(pieces, s, spacing, out):
    out[0] = s
    for i in range(1, out.shape[0]):
        out[i] = _lookahead(pieces, out[i - 1], spacing)


class Path:
    """A planar path ``H(s)`` parameterised by arc length (thesis §3.2.1).

    Built from a start point and heading and a list of pieces ``(length, curvature)``: a piece
    with curvature 0 is straight, otherwise a circular arc of radius ``1/|curvature|`` (positive
    turns left). Beyond ``[0, length]`` the path continues along its end tangents.

    Parameters
    ----------
    pieces : sequence of (float, float)
        ``(length in m > 0, curvature in 1/m)`` for each piece, in order.
    start : (float, float)
        ``H(0)`` in m.
    heading : float
        Direction of ``H'(0)`` in rad from the x axis.
    """

    def __init__(self, pieces, start=(0.0, 0.0), heading=0.0):
        pieces = [tuple(map(float, p)) for p in pieces]
        if not pieces:
            raise ValueError("pieces must hold at least one (length, curvature) pair")
        for length, curvature in pieces:
            if not math.isfinite(length) or length <= 0:
                raise ValueError(f"each piece length must be a finite number > 0 m, got {length}")
            if not math.isfinite(curvature):
                raise ValueError(f"each piece curvature must be finite (1/m), got {curvature}")
        table = np.zeros((len(pieces) + 1, 6))
        s0, (x, y), angle = 0.0, map(float, start), float(heading)
        for k, (length, curvature) in enumerate(pieces):
            table[k] = (s0, x, y, angle, curvature, length)
            end = angle + curvature * length
            if curvature == 0.0:
                x, y = x + length * math.cos(angle), y + length * math.sin(angle)
            else:
                x = x + (math.sin(end) - math.sin(angle)) / curvature
                y = y - (math.cos(end) - math.cos(angle)) / curvature
            angle = end
            s0 += length
        table[-1] = (s0, x, y, angle, 0.0, math.inf)
        self._pieces = table
        self.length = s0
        """Total arc length in m (the goal is ``H(length)``)."""
        self.min_radius = min((1.0 / abs(c) for _, c in pieces if c != 0.0), default=math.inf)
        """Smallest radius of curvature in m."""

    @classmethod
    def straight(cls, length: float, heading: float = 0.0, start=(0.0, 0.0)) -> Path:
        """A straight path of ``length`` m along ``heading`` rad."""
        return cls([(length, 0.0)], start=start, heading=heading)

    @classmethod
    def s_curve(cls, straight: float = 1.0, radius: float = 1.0, middle: float = 0.5,
                turn: float = math.pi / 2) -> Path:
        """Our choice of curved path (the thesis's Fig. 3.5 gives none): straight, left arc,
        straight, right arc, straight; lengths in m, ``turn`` in rad per arc.

        The default runs ``2 straight + middle + 2 radius turn`` = 5.64 m from the origin
        heading east, ending heading east again at (4.0, 2.5) m.
        """
        for name, value in (("straight", straight), ("radius", radius), ("middle", middle),
                            ("turn", turn)):
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        return cls([(straight, 0.0), (radius * turn, 1.0 / radius), (middle, 0.0),
                    (radius * turn, -1.0 / radius), (straight, 0.0)])

    def point(self, s) -> np.ndarray:
        """``H(s)`` in m: shape ``(2,)`` for a scalar ``s``, ``(k, 2)`` for ``k`` values."""
        arc = np.asarray(s, dtype=np.float64)
        if not np.all(np.isfinite(arc)):
            raise ValueError("s must be finite")
        flat = np.ascontiguousarray(arc.reshape(-1))
        out = np.empty((flat.shape[0], 2))
        _points(self._pieces, flat, out)
        return out[0] if arc.ndim == 0 else out.reshape(arc.shape + (2,))

    def heading(self, s):
        """Direction of ``H'(s)`` in rad from the x axis (``atan2``, in ``(-pi, pi]``): a
        ``float`` for a scalar ``s``, an array of the shape of ``s`` otherwise. Beyond the ends
        it is the end tangent's."""
        arc = np.asarray(s, dtype=np.float64)
        if not np.all(np.isfinite(arc)):
            raise ValueError("s must be finite")
        flat = np.ascontiguousarray(arc.reshape(-1))
        out = np.empty(flat.shape[0])
        _headings(self._pieces, flat, out)
        return float(out[0]) if arc.ndim == 0 else out.reshape(arc.shape)

    def distance(self, point):
        """Distance in m from ``point`` to the path ``H(s)``, ``s in [0, length]`` (the tangent
        continuations beyond the ends excluded), computed exactly on each straight and arc: a
        ``float`` for one point ``(2,)``, an array ``(k,)`` for points ``(k, 2)``."""
        points = np.asarray(point, dtype=np.float64)
        if points.ndim not in (1, 2) or points.shape[-1] != 2:
            raise ValueError(f"point must have shape (2,) or (k, 2), got {np.shape(point)}")
        if not np.all(np.isfinite(points)):
            raise ValueError("point must be finite")
        flat = np.ascontiguousarray(points.reshape(-1, 2))
        out = np.empty(flat.shape[0])
        _distances(self._pieces, flat, out)
        return float(out[0]) if points.ndim == 1 else out

    def lookahead(self, s: float, spacing: float) -> float:
        """``phi_H(s, L)`` (§3.2.1): the closest ``s' > s`` with ``|H(s) - H(s')| = L``."""
        s, spacing = self._check(s, spacing)
        return float(_lookahead(self._pieces, s, spacing))

    def formation(self, s: float, spacing: float, n_robots: int) -> np.ndarray:
        """``psi_H(s, L, i)`` for ``i = 0 .. n_robots - 1`` (eq. 3.1): arc lengths, rear first."""
        s, spacing = self._check(s, spacing)
        if int(n_robots) != n_robots or n_robots < 1:
            raise ValueError(f"n_robots must be an integer >= 1, got {n_robots!r}")
        out = np.empty(int(n_robots))
        _formation(self._pieces, s, spacing, out)
        return out

    def _check(self, s, spacing):
        if not math.isfinite(s):
            raise ValueError(f"s must be a finite arc length in m, got {s!r}")
        if not math.isfinite(spacing) or spacing <= 0:
            raise ValueError(f"spacing must be a finite number > 0 m, got {spacing!r}")
        if spacing > self.min_radius:
            # §3.2.1: phi_H is continuous and increasing only without folds tighter than L
            raise ValueError(f"spacing must be <= the path's smallest radius "
                             f"{self.min_radius:.3g} m, got {spacing!r}")
        return float(s), float(spacing)

    @property
    def pieces(self) -> np.ndarray:
        """The piece table handed to the kernels (read-only view)."""
        view = self._pieces.view()
        view.flags.writeable = False
        return view
