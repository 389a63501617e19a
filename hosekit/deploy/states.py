"""State variables of the hose-deployment task and their integer encoding (thesis §5.3–5.6).

- ``Pr``, ``Pd``: the cells of the robot (the hose tip) and of the goal;
- ``i``: the segment Pr–Pd crosses the hose;
- ``c``: the axis-aligned box with corners Pr, Pd meets the hose;
- ``P1``, ``P2``: the cells of the hose points at one and two thirds of its length;
- ``V``: one flag per action (bit k for action k), set where that action's one-cell path
  would run the robot into the hose.

The geometric tests use the continuous positions and ignore the hose's last
``tip_clearance`` metres, which the robot holds; only the encoding is in cell coordinates.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hosekit.deploy.config import ACTION_STEPS, TaskConfig
from hosekit.geometry import _box_hits_polyline, _segment_hits_polyline

_STEPS = np.array(ACTION_STEPS)


@njit(cache=True)
def _perceive(poly, stop, rx, ry, gx, gy, cell, steps):
    """(i, c, V) for robot (rx, ry), goal (gx, gy) and hose segments [0, stop)."""
    i = 1 if stop > 0 and _segment_hits_polyline(rx, ry, gx, gy, poly, 0, stop) else 0
    c = 0
    if stop > 0:
        x0, x1 = min(rx, gx), max(rx, gx)
        y0, y1 = min(ry, gy), max(ry, gy)
        c = 1 if _box_hits_polyline(x0, y0, x1, y1, poly, 0, stop - 1) else 0
    v = 0
    for k in range(steps.shape[0]):
        tx = rx + cell * steps[k, 0]
        ty = ry + cell * steps[k, 1]
        if stop > 0 and _segment_hits_polyline(rx, ry, tx, ty, poly, 0, stop):
            v |= 1 << k
    return i, c, v


class Perception:
    """Computes the state variables of one task configuration from a hose polyline."""

    def __init__(self, config: TaskConfig, n_points: int, hose_length: float):
        self.config = config
        self.half = 0.5 * config.workspace
        spacing = hose_length / (n_points - 1)
        skip = math.ceil(config.tip_clearance / spacing - 1e-9)
        self.stop = max(0, (n_points - 1) - skip)
        self.third = (n_points - 1) // 3

    def cell(self, point) -> int:
        """Cell index ``row * n + col`` of a point (clipped to the workspace)."""
        n = self.config.cells_per_side
        col = min(n - 1, max(0, int(math.floor((point[0] + self.half) / self.config.cell_size))))
        row = min(n - 1, max(0, int(math.floor((point[1] + self.half) / self.config.cell_size))))
        return row * n + col

    def cell_center(self, index: int) -> np.ndarray:
        """Centre of cell ``index``, m."""
        n = self.config.cells_per_side
        row, col = divmod(int(index), n)
        size = self.config.cell_size
        return np.array([(col + 0.5) * size - self.half, (row + 0.5) * size - self.half])

    def variables(self, polyline: np.ndarray, robot, goal) -> dict:
        """All state variables (whatever the model) of a configuration."""
        i, c, v = _perceive(polyline, self.stop, float(robot[0]), float(robot[1]),
                            float(goal[0]), float(goal[1]), self.config.cell_size, _STEPS)
        return {"Pr": self.cell(robot), "Pd": self.cell(goal), "i": i, "c": c,
                "P1": self.cell(polyline[self.third]),
                "P2": self.cell(polyline[2 * self.third]), "V": v}

    def encode(self, variables: dict) -> int:
        """Mixed-radix integer of the model's variables (the agent's Discrete observation)."""
        index = 0
        for name, radix in zip(self.config.variables, self.config.radices, strict=True):
            index = index * radix + int(variables[name])
        return index

    def decode(self, index: int) -> dict:
        """Inverse of :meth:`encode`."""
        if not 0 <= index < self.config.n_states:
            raise ValueError(f"state index must lie in [0, {self.config.n_states}), got {index}")
        values = {}
        for name, radix in zip(reversed(self.config.variables), reversed(self.config.radices),
                               strict=True):
            index, values[name] = divmod(index, radix)
        return dict(reversed(list(values.items())))
