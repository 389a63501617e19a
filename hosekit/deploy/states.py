"""State variables of the hose-deployment task and their integer encoding (thesis §5.3–5.8).

Per robot ``k`` (0 the lead robot, at the hose tip):

- ``Pr`` (``pr_k`` in the team task): the robot's cell; ``Pd`` (``pg``): the goal's cell;
- ``i``: the segment from the lead robot to the goal crosses the hose;
- ``c``: the axis-aligned box with corners at the lead robot and the goal meets the hose;
- ``P1``, ``P2``: the cells of the hose points at one and two thirds of its length;
- ``V`` (``Vr_k``): one flag per move (bit k for action k), set where that move's one-cell path
  would run the robot into the hose.

The geometric tests use continuous positions and ignore the hose within the task's clearance of
each robot's own attachment (the robot holds the hose there); only the encoding is in cell
coordinates. Every observation is a mixed-radix integer of the variables, so it is a function of
the configuration alone (any instance, any history, any process).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hosekit.deploy.settings import TaskSettings
from hosekit.geometry import box_hits_polyline_kernel, segment_hits_polyline_kernel


@njit(cache=True)
def _move_flags(poly, a, b, rx, ry, cell, steps, n_moves):
    """V: bit k set where robot (rx, ry)'s one-cell path of action k meets the hose segments
    [0, a) or [b, m) (the segments near its attachment excluded)."""
    m = poly.shape[0] - 1
    v = 0
    for k in range(n_moves):
        tx = rx + cell * steps[k, 0]
        ty = ry + cell * steps[k, 1]
        if segment_hits_polyline_kernel(rx, ry, tx, ty, poly, 0, a) or \
                segment_hits_polyline_kernel(rx, ry, tx, ty, poly, b, m):
            v |= 1 << k
    return v


@njit(cache=True)
def _goal_flags(poly, a, rx, ry, gx, gy):
    """(i, c) of the lead robot (rx, ry) and goal (gx, gy), hose segments [0, a) only."""
    if a <= 0:
        return 0, 0
    i = 1 if segment_hits_polyline_kernel(rx, ry, gx, gy, poly, 0, a) else 0
    c = 1 if box_hits_polyline_kernel(min(rx, gx), min(ry, gy), max(rx, gx), max(ry, gy), poly,
                                      0, a - 1) else 0
    return i, c


@njit(cache=True)
def _cell(x, y, half, size, n):
    """Cell index ``row * n + col`` of the point (x, y), clipped to the workspace."""
    col = min(n - 1, max(0, int(math.floor((x + half) / size))))
    row = min(n - 1, max(0, int(math.floor((y + half) / size))))
    return row * n + col


@njit(cache=True)
def _perceive(poly, robots, goal, ranges, half, size, n, steps, third, out):
    """Every state variable of a configuration, written into ``out``:
    ``[i, c, V of each robot, cell of each robot, cell of the goal, cell of P1, cell of P2]``.

    The same tests and the same arithmetic as :func:`_goal_flags`, :func:`_move_flags` and
    :func:`_cell` called one by one from Python, in one call."""
    n_robots = robots.shape[0]
    out[0], out[1] = _goal_flags(poly, ranges[0, 0], robots[0, 0], robots[0, 1], goal[0],
                                 goal[1])
    for r in range(n_robots):
        out[2 + r] = _move_flags(poly, ranges[r, 0], ranges[r, 1], robots[r, 0], robots[r, 1],
                                 size, steps, steps.shape[0])
        out[2 + n_robots + r] = _cell(robots[r, 0], robots[r, 1], half, size, n)
    base = 2 + 2 * n_robots
    out[base] = _cell(goal[0], goal[1], half, size, n)
    out[base + 1] = _cell(poly[third, 0], poly[third, 1], half, size, n)
    out[base + 2] = _cell(poly[2 * third, 0], poly[2 * third, 1], half, size, n)


class Perception:
    """The geometric state variables of one task's configurations, from a hose polyline.

    Parameters
    ----------
    config
        The task settings (cells, clearance).
    n_points
        Points of the hose polyline handed to :meth:`flags` (evenly spaced in arc length).
    knots
        Rest arc length of each robot's attachment, m, lead robot first.
    hose_length
        Rest length of the hose, m.
    steps
        ``(n_moves, 2)`` unit displacements of the moves that get a V flag.
    """

    def __init__(self, config: TaskSettings, n_points: int, knots, hose_length: float, steps):
        self.config = config
        self.half = 0.5 * config.workspace
        self.n = config.cells_per_side
        """Cells along each side of the workspace."""
        self.steps = np.ascontiguousarray(steps, dtype=np.float64)
        m = n_points - 1
        spacing = hose_length / m
        self.ranges = []
        """Per robot, the polyline segments ``[0, a)`` and ``[b, m)`` outside its attachment."""
        for u in knots:
            a = max(0, math.floor((u - config.clearances) / spacing + 1e-9))
            b = min(m, math.ceil((u + config.clearances) / spacing - 1e-9))
            self.ranges.append((a, b if b > a else m))
        self.third = m // 3
        self._ranges = np.array(self.ranges, dtype=np.int64)
        self._values = np.zeros(5 + 2 * len(self.ranges), dtype=np.int64)

    def perceive(self, polyline: np.ndarray, robots: np.ndarray, goal) -> np.ndarray:
        """Every state variable of a configuration in one compiled call (:func:`_perceive`):
        ``[i, c, V of each robot, cell of each robot, cell of the goal, cells of P1, P2]``, a
        buffer the next call overwrites.

        Notes
        -----
        One compiled call in place of one :meth:`flags` call and five :meth:`cell` calls per
        step: the X(0) encoding 1.8x faster at 0.5 m, same results.
        """
        cfg = self.config
        _perceive(polyline, robots, np.asarray(goal, dtype=np.float64), self._ranges,
                  self.half, cfg.cell_size, self.n, self.steps, self.third,
                  self._values)
        return self._values

    def cell(self, point) -> int:
        """Cell index ``row * n + col`` of a point (clipped to the workspace)."""
        n, size = self.n, self.config.cell_size
        col = min(n - 1, max(0, int(math.floor((point[0] + self.half) / size))))
        row = min(n - 1, max(0, int(math.floor((point[1] + self.half) / size))))
        return row * n + col

    def cell_center(self, index: int) -> np.ndarray:
        """Centre of cell ``index``, m."""
        row, col = divmod(int(index), self.config.cells_per_side)
        size = self.config.cell_size
        return np.array([(col + 0.5) * size - self.half, (row + 0.5) * size - self.half])

    def flags(self, polyline: np.ndarray, robots: np.ndarray, goal) -> tuple[int, int, list]:
        """``(i, c, [V of each robot])`` of a configuration (continuous geometry)."""
        lead = robots[0]
        i, c = _goal_flags(polyline, self.ranges[0][0], float(lead[0]), float(lead[1]),
                           float(goal[0]), float(goal[1]))
        flags = [_move_flags(polyline, a, b, float(r[0]), float(r[1]), self.config.cell_size,
                             self.steps, self.steps.shape[0])
                 for r, (a, b) in zip(robots, self.ranges, strict=True)]
        return int(i), int(c), flags


def encode(values, radices) -> int:
    """Mixed-radix integer of ``values`` (each in ``[0, radix)``), most significant first."""
    index = 0
    for value, radix in zip(values, radices, strict=True):
        index = index * radix + int(value)
    return index


def decode(index: int, radices) -> list[int]:
    """Inverse of :func:`encode`; ``ValueError`` outside ``[0, prod(radices))``."""
    total = math.prod(radices)
    if not 0 <= int(index) < total:
        raise ValueError(f"state index must lie in [0, {total}), got {index!r}")
    index = int(index)
    values = []
    for radix in reversed(radices):
        index, value = divmod(index, radix)
        values.append(value)
    return values[::-1]
