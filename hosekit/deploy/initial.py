"""Initial hose configurations by Algorithm 5.1 (thesis §5.2)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hosekit.bspline import uniform_samples
from hosekit.geometry import segments_intersect_kernel

MAX_ATTEMPTS = 10_000


def random_polyline(rng: np.random.Generator, length: float, corners: int,
                    max_turn_deg: float) -> np.ndarray:
    """A random polyline from the source (0, 0), Algorithm 5.1 steps 1–2(d).

    ``corners`` segments of length ``length / corners``; each new segment's end is a random
    point on the circle of that radius around the previous point, accepted if it turns by at
    most ``max_turn_deg`` from the previous segment (SmoothAngle) and crosses none of the
    earlier segments (IsCross). Returns ``(corners + 1, 2)`` points.
    """
    if not length > 0:
        raise ValueError(f"length must be positive, got {length!r}")
    if int(corners) != corners or corners < 1:
        raise ValueError(f"corners must be a positive integer, got {corners!r}")
    radius = length / corners
    max_turn = math.radians(max_turn_deg)
    points = np.zeros((corners + 1, 2))
    two_pi = 2.0 * math.pi
    for _ in range(MAX_ATTEMPTS):
        count = 1  # points[0] is the source
        heading = None
        px = py = 0.0
        for _ in range(MAX_ATTEMPTS):
            if count == corners + 1:
                break
            angle = two_pi * rng.random()  # rng.uniform(0, 2 pi)'s draw: 0 + 2 pi x
            # the same arithmetic as points[-1] + radius * [cos, sin], in Python floats
            cx = px + radius * math.cos(angle)
            cy = py + radius * math.sin(angle)
            if heading is not None:
                turn = (angle - heading + math.pi) % two_pi - math.pi
                if abs(turn) > max_turn or _crosses_points(points, count, cx, cy):
                    continue
            points[count, 0] = px = cx
            points[count, 1] = py = cy
            count += 1
            heading = angle
        if count == corners + 1:
            return points
    raise RuntimeError("Algorithm 5.1 found no polyline: is max_turn_deg too small?")


@njit(cache=True)
def _crosses_points(points, count, cx, cy):
    """IsCross: the segment from ``points[count - 1]`` to the candidate (cx, cy) meets a
    non-adjacent earlier segment of the first ``count`` points."""
    ax = points[count - 1, 0]
    ay = points[count - 1, 1]
    for k in range(count - 2):
        if segments_intersect_kernel(ax, ay, cx, cy, points[k, 0], points[k, 1],
                                     points[k + 1, 0], points[k + 1, 1]):
            return True
    return False


def densify(polyline: np.ndarray, n_points: int = 200) -> np.ndarray:
    """``n_points`` points along the polyline, uniformly by arc length."""
    return uniform_samples(polyline, n_points)


def rounded_centerline(polyline: np.ndarray, corner_radius: float,
                       n_points: int = 400) -> np.ndarray:
    """The polyline with each corner replaced by a tangent circular arc (a fillet) of radius
    ``corner_radius`` (smaller where a segment is too short), and the last segment lengthened
    so that the total length is the polyline's. Returns ``n_points`` points.

    A real hose has no sharp corners, and a cubic spline through samples of one overshoots:
    with sharp 90 degree corners the interpolated hose starts stretched by tens of percent.

    Notes
    -----
    Compiled (:func:`_rounded_centerline`) with NumPy's own arithmetic kept step for step (its
    pairwise sum, ``linspace`` and ``interp``), so the points are the same bits as the NumPy
    version's; 12x faster for a 4-corner polyline.
    """
    polyline = np.ascontiguousarray(polyline, dtype=np.float64)
    if polyline.ndim != 2 or polyline.shape[1] != 2 or len(polyline) < 2:
        raise ValueError(f"polyline must have shape (m >= 2, 2), got {polyline.shape}")
    if not np.all(np.isfinite(polyline)):
        raise ValueError("polyline must be finite")
    if int(n_points) != n_points or n_points < 2:
        raise ValueError(f"n_points must be an integer >= 2, got {n_points!r}")
    out = np.empty((int(n_points), 2))
    if not _rounded_centerline(polyline, float(corner_radius), out):
        raise ValueError("polyline must span a positive length")
    return out


@njit(cache=True)
def _pairwise_block(values, start, n):
    """NumPy's pairwise sum of ``values[start:start + n]`` for ``n <= 128`` (8 lanes)."""
    if n < 8:
        total = 0.0
        for k in range(start, start + n):
            total += values[k]
        return total
    r0, r1, r2, r3 = values[start], values[start + 1], values[start + 2], values[start + 3]
    r4, r5, r6, r7 = values[start + 4], values[start + 5], values[start + 6], values[start + 7]
    k = 8
    while k < n - n % 8:
        r0 += values[start + k]
        r1 += values[start + k + 1]
        r2 += values[start + k + 2]
        r3 += values[start + k + 3]
        r4 += values[start + k + 4]
        r5 += values[start + k + 5]
        r6 += values[start + k + 6]
        r7 += values[start + k + 7]
        k += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while k < n:
        total += values[start + k]
        k += 1
    return total


@njit(cache=True)
def _pairwise_sum(values, start, n):
    """NumPy's pairwise summation of ``values[start:start + n]`` (``np.add.reduce`` on a
    contiguous float64 array: halves split at a multiple of 8 down to blocks of 128, each summed
    in 8 lanes), for the same bits. Its recursion is unrolled onto a stack (a recursive
    kernel crashed when loaded from numba's cache)."""
    starts = np.empty(64, dtype=np.int64)
    sizes = np.empty(64, dtype=np.int64)
    phases = np.empty(64, dtype=np.int64)
    sums = np.empty(64)
    depth, n_sums = 0, 0
    starts[0], sizes[0], phases[0] = start, n, 0
    while depth >= 0:
        size = sizes[depth]
        if size <= 128:
            sums[n_sums] = _pairwise_block(values, starts[depth], size)
            n_sums += 1
            depth -= 1
            continue
        half = size // 2
        half -= half % 8
        if phases[depth] == 0:
            phases[depth] = 1
            starts[depth + 1], sizes[depth + 1], phases[depth + 1] = starts[depth], half, 0
            depth += 1
        elif phases[depth] == 1:
            phases[depth] = 2
            starts[depth + 1] = starts[depth] + half
            sizes[depth + 1], phases[depth + 1] = size - half, 0
            depth += 1
        else:
            n_sums -= 1
            sums[n_sums - 1] = sums[n_sums - 1] + sums[n_sums]
            depth -= 1
    return sums[0]


@njit(cache=True)
def _polyline_length(points, n, segments):
    """``np.sum(np.hypot(*np.diff(points[:n], axis=0).T))``; ``segments`` is scratch."""
    for k in range(n - 1):
        segments[k] = math.hypot(points[k + 1, 0] - points[k, 0], points[k + 1, 1] - points[k, 1])
    return _pairwise_sum(segments, 0, n - 1)


@njit(cache=True)
def _interp(x, xp, fp):
    """``np.interp(x, xp, fp)`` for one ``x`` within ``[xp[0], xp[-1]]`` (its branches and
    formula: the last ``j`` with ``xp[j] <= x``, then ``slope * (x - xp[j]) + fp[j]``)."""
    last = xp.shape[0] - 1
    if x > xp[last]:
        return fp[last]
    if x < xp[0]:
        return fp[0]
    low, high = 0, last + 1
    while low < high:
        mid = low + ((high - low) >> 1)
        if x >= xp[mid]:
            low = mid + 1
        else:
            high = mid
    j = low - 1
    if j == last or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    value = slope * (x - xp[j]) + fp[j]
    if math.isnan(value):
        value = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(value) and fp[j] == fp[j + 1]:
            value = fp[j]
    return value


@njit(cache=True)
def _arc_length_samples(points, n, fractions, out):
    """:func:`hosekit.bspline.arc_length_samples` of ``points[:n]`` at ``fractions`` into
    ``out``; False if the points span no length."""
    cumulative = np.empty(n)
    xs = np.empty(n)
    ys = np.empty(n)
    cumulative[0] = 0.0
    for k in range(n - 1):
        cumulative[k + 1] = cumulative[k] + math.hypot(points[k + 1, 0] - points[k, 0],
                                                       points[k + 1, 1] - points[k, 1])
    for k in range(n):
        xs[k] = points[k, 0]
        ys[k] = points[k, 1]
    total = cumulative[n - 1]
    if not total > 0:
        return False
    for k in range(fractions.shape[0]):
        target = fractions[k] * total
        out[k, 0] = _interp(target, cumulative, xs)
        out[k, 1] = _interp(target, cumulative, ys)
    return True


@njit(cache=True)
def _linspace(start, stop, num, out):
    """``np.linspace(start, stop, num)`` into ``out[:num]`` (``i * step + start``, the last
    point exactly ``stop``)."""
    div = num - 1
    delta = stop - start
    step = delta / div if div > 0 else math.nan
    for i in range(num):
        if div > 0 and step == 0:
            out[i] = (i / div) * delta + start
        else:
            out[i] = i * step + start
    if num > 1:
        out[num - 1] = stop


@njit(cache=True)
def _rounded_centerline(polyline, corner_radius, out):
    """:func:`rounded_centerline` into ``out`` (its row count is the number of points), the
    NumPy version's operations in its order; False if the rounded polyline spans no length."""
    m = polyline.shape[0]
    segments = np.empty(max(m, 1))
    length = _polyline_length(polyline, m, segments)
    # |turn| <= pi, so a fillet has at most int(20 pi) = 62 points
    points = np.empty((2 + max(m - 2, 0) * 62, 2))
    arc = np.empty(62)
    points[0, 0], points[0, 1] = polyline[0, 0], polyline[0, 1]
    count = 1
    for k in range(1, m - 1):
        bx, by = polyline[k, 0] - polyline[k - 1, 0], polyline[k, 1] - polyline[k - 1, 1]
        ax, ay = polyline[k + 1, 0] - polyline[k, 0], polyline[k + 1, 1] - polyline[k, 1]
        la = math.sqrt(bx * bx + by * by)
        lb = math.sqrt(ax * ax + ay * ay)
        dax, day = bx / la, by / la
        dbx, dby = ax / lb, ay / lb
        turn = math.atan2(dax * dby - day * dbx, dax * dbx + day * dby)
        if abs(turn) < 1e-9:
            continue
        radius = min(corner_radius, 0.5 * min(la, lb) / math.tan(abs(turn) / 2))
        offset = radius * math.tan(abs(turn) / 2)
        sx, sy = polyline[k, 0] - offset * dax, polyline[k, 1] - offset * day
        sign = math.copysign(1.0, turn)
        cx, cy = sx + radius * (-day * sign), sy + radius * (dax * sign)
        phi0 = math.atan2(sy - cy, sx - cx)
        n_arc = max(3, int(abs(turn) * 20))
        _linspace(0.0, turn, n_arc, arc)
        for j in range(n_arc):
            points[count, 0] = cx + radius * math.cos(phi0 + arc[j])
            points[count, 1] = cy + radius * math.sin(phi0 + arc[j])
            count += 1
    points[count, 0], points[count, 1] = polyline[m - 1, 0], polyline[m - 1, 1]
    count += 1
    segments = np.empty(count)
    missing = length - _polyline_length(points, count, segments)
    dx = points[count - 1, 0] - points[count - 2, 0]
    dy = points[count - 1, 1] - points[count - 2, 1]
    norm = math.sqrt(dx * dx + dy * dy)
    points[count - 1, 0] = points[count - 1, 0] + missing * dx / norm
    points[count - 1, 1] = points[count - 1, 1] + missing * dy / norm
    fractions = np.empty(out.shape[0])
    _linspace(0.0, 1.0, out.shape[0], fractions)
    return _arc_length_samples(points, count, fractions, out)


def random_goal(rng: np.random.Generator, radius: float) -> np.ndarray:
    """A goal uniformly distributed in the disc of ``radius`` around the source (step 2(e)i)."""
    # rng.uniform(low, high) draws low + (high - low) x: with low = 0 these are its doubles,
    # without its argument handling (2.5 -> 0.7 us a draw)
    r = radius * math.sqrt(rng.random())
    angle = 2.0 * math.pi * rng.random()
    return np.array([r * math.cos(angle), r * math.sin(angle)])
