"""Initial hose configurations by Algorithm 5.1 (thesis §5.2)."""

from __future__ import annotations

import math

import numpy as np

from hosekit.bspline import uniform_samples
from hosekit.geometry import _segments_intersect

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
    for _ in range(MAX_ATTEMPTS):
        points = [np.zeros(2)]
        heading = None
        for _ in range(MAX_ATTEMPTS):
            if len(points) == corners + 1:
                break
            angle = rng.uniform(0.0, 2.0 * math.pi)
            candidate = points[-1] + radius * np.array([math.cos(angle), math.sin(angle)])
            if heading is not None:
                turn = (angle - heading + math.pi) % (2.0 * math.pi) - math.pi
                if abs(turn) > max_turn or _crosses(points, candidate):
                    continue
            points.append(candidate)
            heading = angle
        if len(points) == corners + 1:
            return np.array(points)
    raise RuntimeError("Algorithm 5.1 found no polyline: is max_turn_deg too small?")


def _crosses(points, candidate) -> bool:
    """IsCross: the new segment meets a non-adjacent earlier segment."""
    a = points[-1]
    for k in range(len(points) - 2):
        p, q = points[k], points[k + 1]
        if _segments_intersect(a[0], a[1], candidate[0], candidate[1], p[0], p[1], q[0], q[1]):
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
    """
    polyline = np.asarray(polyline, dtype=float)
    length = float(np.sum(np.hypot(*np.diff(polyline, axis=0).T)))
    points = [polyline[0]]
    for k in range(1, len(polyline) - 1):
        before, after = polyline[k] - polyline[k - 1], polyline[k + 1] - polyline[k]
        la, lb = np.linalg.norm(before), np.linalg.norm(after)
        da, db = before / la, after / lb
        turn = math.atan2(da[0] * db[1] - da[1] * db[0], float(da @ db))
        if abs(turn) < 1e-9:
            continue
        radius = min(corner_radius, 0.5 * min(la, lb) / math.tan(abs(turn) / 2))
        offset = radius * math.tan(abs(turn) / 2)
        start = polyline[k] - offset * da
        normal = np.array([-da[1], da[0]]) * math.copysign(1.0, turn)
        centre = start + radius * normal
        phi0 = math.atan2(*(start - centre)[::-1])
        arc = np.linspace(0.0, turn, max(3, int(abs(turn) * 20)))
        points.extend(centre + radius * np.column_stack([np.cos(phi0 + arc),
                                                         np.sin(phi0 + arc)]))
    points.append(polyline[-1])
    rounded = np.array(points)
    missing = length - float(np.sum(np.hypot(*np.diff(rounded, axis=0).T)))
    direction = rounded[-1] - rounded[-2]
    rounded[-1] = rounded[-1] + missing * direction / np.linalg.norm(direction)
    return uniform_samples(rounded, n_points)


def random_goal(rng: np.random.Generator, radius: float) -> np.ndarray:
    """A goal uniformly distributed in the disc of ``radius`` around the source (step 2(e)i)."""
    r = radius * math.sqrt(rng.uniform())
    angle = rng.uniform(0.0, 2.0 * math.pi)
    return np.array([r * math.cos(angle), r * math.sin(angle)])
