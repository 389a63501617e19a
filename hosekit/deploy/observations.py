"""What the hose-deployment environments return as their observation (``observation=``).

- ``"tabular"`` (the default): the thesis's state X, a ``Discrete`` code of the state model's
  variables (§5.3–5.8), what the thesis's agents see;
- ``"hose"``: a ``Box`` that shows the hose itself, for agents that are not tabular (a neural
  network, say). It holds, in this order and scaled by half the workspace's side (so that the
  workspace is [-1, 1] in both axes):

  ========================  ======================  =============================================
  field                     length                  value
  ========================  ======================  =============================================
  ``robots``                2 x n_robots            each robot's (x, y), the lead robot (the tip)
                                                    first, scaled
  ``goal``                  2                       the goal's (x, y), scaled
  ``hose``                  2 x n_control           the hose's B-spline control points (GEDS) or
                                                    the chain's points (simple model), source
                                                    first, scaled
  ``i``, ``c``              2                       the thesis's flags of the lead robot and the
                                                    goal (§5.3, §5.6), 0 or 1
  ``V``                     n_moves x n_robots      each robot's move flags (§5.5, §5.8), bit k
                                                    of V as 0 or 1, North, South, East, West
  ``turn``                  n_robots (team only)    whose turn it is, one-hot
  ========================  ======================  =============================================

  Control points of a spline may lie outside the curve's workspace; every value is clipped to
  [-:data:`BOUND`, :data:`BOUND`] (a configuration that far out has already failed: the hose
  left the workspace).

The dynamics, rewards, readings and seeds are the same for both observations; the tabular state
is kept in ``env.unwrapped.state`` and ``info["variables"]`` either way.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

OBSERVATIONS = ("tabular", "hose")
"""The observations a hose-deployment environment returns (``observation=``)."""

BOUND = 4.0
"""Largest absolute value of the ``"hose"`` observation, in half-workspaces (4: two workspace
sides from the centre)."""


def layout(n_robots: int, n_control: int, n_moves: int, team: bool) -> dict[str, slice]:
    """Where each field of the ``"hose"`` observation lies: ``{name: slice}`` in the order of
    the module's table; ``turn`` only for the team task."""
    sizes = {"robots": 2 * n_robots, "goal": 2, "hose": 2 * n_control, "i": 1, "c": 1,
             "V": n_moves * n_robots}
    if team:
        sizes["turn"] = n_robots
    fields, start = {}, 0
    for name, size in sizes.items():
        fields[name] = slice(start, start + size)
        start += size
    return fields


def hose_space(fields: dict[str, slice]) -> spaces.Box:
    """The ``Box`` of a ``"hose"`` observation with the given :func:`layout`."""
    size = max(part.stop for part in fields.values())
    return spaces.Box(-BOUND, BOUND, shape=(size,), dtype=np.float32)


def hose_observation(fields: dict[str, slice], robots: np.ndarray, goal: np.ndarray,
                     control_points: np.ndarray, half: float, i: int, c: int, flags,
                     n_moves: int, turn: int | None = None, out: np.ndarray | None = None
                     ) -> np.ndarray:
    """The ``"hose"`` observation of one configuration (float32, see the module's table):
    ``robots`` ``(n, 2)`` and ``goal`` ``(2,)`` in m, ``control_points`` ``(m, 2)`` in m,
    ``half`` half the workspace's side (m), the flags ``i``, ``c`` and each robot's move flags
    ``flags`` (bit k for move k of ``n_moves``), ``turn`` the acting robot (team only)."""
    if out is None:
        out = np.empty(max(part.stop for part in fields.values()), dtype=np.float32)
    out[fields["robots"]] = np.asarray(robots, dtype=float).ravel() / half
    out[fields["goal"]] = np.asarray(goal, dtype=float) / half
    out[fields["hose"]] = np.asarray(control_points, dtype=float).ravel() / half
    out[fields["i"]] = i
    out[fields["c"]] = c
    bits = [(int(v) >> k) & 1 for v in flags for k in range(n_moves)]
    out[fields["V"]] = bits
    if "turn" in fields:
        one_hot = np.zeros(fields["turn"].stop - fields["turn"].start)
        one_hot[turn] = 1.0
        out[fields["turn"]] = one_hot
    np.clip(out, -BOUND, BOUND, out=out)
    return out


__all__ = ["BOUND", "OBSERVATIONS", "hose_observation", "hose_space", "layout"]
