"""Small GEDS scenarios the chapter 2 notebook and the benchmarks run (thesis §2.3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tqdm.auto import tqdm

from hosekit import bspline, linalg
from hosekit.geds.hose import Hose
from hosekit.geds.params import HoseParams, SolverParams


def arc_centerline(length: float, turn: float, n_points: int = 200) -> np.ndarray:
    """A circular arc of ``length`` from the origin, starting along +x and turning ``turn`` rad
    to the left (a straight line if ``turn == 0``)."""
    s = np.linspace(0.0, length, n_points)
    if abs(turn) < 1e-12:
        return np.column_stack([s, np.zeros_like(s)])
    radius = length / turn
    return np.column_stack([radius * np.sin(s / radius), radius * (1 - np.cos(s / radius))])


def wavy_centerline(length: float = 1.0, n_points: int = 600) -> np.ndarray:
    """A densely sampled wavy centerline of ``length`` m (the hose drawn in Fig. 2.12 is ours:
    ``y = 0.15 sin(2 pi x) + 0.1 x^2`` on ``x in [0, 1]``, rescaled)."""
    s = np.linspace(0, 1, n_points)
    wavy = np.column_stack([s, 0.15 * np.sin(2 * np.pi * s) + 0.1 * s**2])
    return wavy * (length / np.sum(np.hypot(*np.diff(wavy, axis=0).T)))


@dataclass
class DragRun:
    """A recorded GEDS run: hose snapshots and the robots' forces over time."""

    times: np.ndarray
    """Time of each snapshot, s, ``(k,)``."""
    control_points: np.ndarray
    """Control points at each snapshot, m, ``(k, n, 2)``."""
    robot_forces: np.ndarray
    """Force each robot exerts on the hose after each step, N, ``(k - 1, n_robots, 2)``."""
    robot_path: np.ndarray
    """Robot positions at each snapshot, m, ``(k, n_robots, 2)``."""
    hose: Hose
    """The hose at the end of the run."""


def drag_tip(params: HoseParams | None = None, solver: SolverParams | None = None,
             waypoints=((0.3, 0.8), (-0.4, 0.7), (-0.8, 0.1)), speed: float = 0.25,
             progress: bool = False) -> DragRun:
    """A robot holding the tip drags the hose across the floor through ``waypoints`` (m) at
    ``speed`` (m/s), starting from a hose lying in a quarter arc from the source at the origin.
    """
    params = HoseParams() if params is None else params
    solver = SolverParams() if solver is None else solver
    hose = Hose.from_centerline(arc_centerline(params.length, np.pi / 2), params, solver,
                                robot_knots=[params.length])
    return drive(hose, [np.array([w]) for w in waypoints], speed, progress)


def drive(hose: Hose, targets, speed: float, progress: bool = False) -> DragRun:
    """Move the hose's robots through successive ``targets`` (each ``(n_robots, 2)``), each leg
    a straight smoothstep move (robots stop at every target) whose farthest-moving robot
    averages ``speed`` m/s; record everything."""
    if not speed > 0:
        raise ValueError(f"speed must be positive (m/s), got {speed!r}")
    basis = bspline.basis_matrix(hose.knots, hose.robot_knots)
    times, points, forces = [0.0], [hose.control_points.copy()], []
    path = [hose.robot_positions()]
    for target in tqdm(targets, desc="legs", disable=not progress):
        target = np.asarray(target, dtype=float)
        distance = np.linalg.norm(target - hose.robot_positions(), axis=1).max()
        duration = max(distance / speed, hose.solver.dt)
        result = hose.move_robots(target, duration, smooth=True, record=True)
        start = times[-1]
        times.extend(start + result.times)
        points.extend(result.snapshots[1:])
        forces.extend(result.robot_forces)
        path.extend(linalg.matmul(basis, snap) for snap in result.snapshots[1:])
    return DragRun(np.array(times), np.array(points), np.array(forces), np.array(path), hose)
