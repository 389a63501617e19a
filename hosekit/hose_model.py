"""The interface the hose-deployment task is written against (thesis §5.2–5.3, ch. 6): what a
hose model offers, satisfied by the GEDS hose of chapter 2 (:class:`hosekit.geds.Hose`) and by
the simple chain of chapter 6's future work (:class:`hosekit.chain.ChainHose`), and the state
code they share."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class HoseModel(Protocol):
    """A hose whose source is held fixed and whose robots move it (the task's view of a hose).

    A move either happens (the robots reach their targets, the hose follows) or raises a
    :class:`hosekit.geds.SimulationError` and leaves the hose as it was."""

    control_points: np.ndarray
    """Control points of the hose, ``(n, 2)``, m."""
    targets: np.ndarray
    """Positions the constraints hold (the source's and the robots'), flat, m."""
    knots: np.ndarray
    """Knot vector of the hose's B-spline (its polyline and the task's perception use it)."""
    time: float
    """Simulated time since the shape was laid, s."""

    @property
    def n_control(self) -> int:
        """Number of control points."""

    @property
    def n_robots(self) -> int:
        """Number of robots holding the hose."""

    def robot_positions(self) -> np.ndarray:
        """Where the robots hold the hose, ``(n_robots, 2)``, m."""

    def reset_shape(self, control_points, velocities=None) -> None:
        """Lay the hose in a new shape (the attachments move with it)."""

    def get_state(self) -> dict:
        """A copy of the mutable state."""

    def set_state(self, state: dict) -> None:
        """Restore a state of :meth:`get_state`."""

    def settle_steps(self, duration: float) -> int:
        """Steps a relaxation of ``duration`` seconds takes."""

    def drive(self, robot_positions: np.ndarray, duration: float, n_steps: int) -> np.ndarray:
        """Move the robots to ``robot_positions`` in ``duration`` seconds; the robots' forces."""

    def undo_drive(self) -> None:
        """Put the hose back where the last :meth:`drive` found it."""


class HoseState:
    """The state code both hose models share: :meth:`get_state` and :meth:`set_state` over
    ``control_points``, ``velocities``, ``targets`` and ``time`` (mixed into the models)."""

    control_points: np.ndarray
    velocities: np.ndarray
    targets: np.ndarray
    time: float

    def get_state(self) -> dict:
        """A copy of the mutable state (control points, velocities, targets, time)."""
        return {"control_points": self.control_points.copy(),
                "velocities": self.velocities.copy(), "targets": self.targets.copy(),
                "time": self.time}

    def set_state(self, state: dict) -> None:
        """Restore a state returned by :meth:`get_state` (of a hose with the same layout, of
        either model)."""
        if np.shape(state["control_points"]) != self.control_points.shape:
            raise ValueError("state has a different number of control points")
        self.control_points[:] = state["control_points"]
        self.velocities[:] = state["velocities"]
        self.targets = np.array(state["targets"], dtype=float)
        self.time = float(state["time"])


__all__ = ["HoseModel", "HoseState"]
