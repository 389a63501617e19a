"""The single-robot hose-deployment task as a Gymnasium environment (thesis §5.1–5.6)."""

from __future__ import annotations

import numpy as np

from hosekit.deploy.base import HoseTaskEnv
from hosekit.deploy.rewards import DISTANCE_FREE, reward
from hosekit.deploy.settings import ACTION_STEPS, ACTIONS, TaskConfig
from hosekit.deploy.states import decode

_PERCEIVED = ("i", "c", "V", "Pr", "Pd", "P1", "P2")
"""The variables of :meth:`Perception.perceive`'s values for one robot, in their order."""


class HoseDeployEnv(HoseTaskEnv):
    """## Description

    One robot holds the tip of a hose whose other end (the source) is fixed in the middle of a
    2 x 2 m workspace; it must bring the tip to the goal's cell without running into the hose
    and without any part of the hose leaving the workspace (thesis §5.3). The hose is the GEDS
    model of chapter 2, simulated during every move.

    ## Action Space

    ``Discrete(4)``: 0 North, 1 South, 2 East, 3 West; the robot moves one cell
    (``cell_size`` metres) in ``cell_size / robot_speed`` seconds (§5.3).

    ## Observation Space

    ``Discrete(n)``: the mixed-radix code of the state model's variables (§5.3–5.6):

    | model | variables | size at 0.5 m |
    |---|---|---|
    | X0 | Pr, Pd, i | 512 |
    | Xc | Pr, Pd, i, c | 1,024 |
    | XP | Pr, Pd, i, P1, P2 | 131,072 |
    | X1 | Pr, Pd, i, V | 8,192 |
    | X2 | Pr, Pd, i, c, V | 16,384 |

    ``info`` carries the decoded variables, the outcome and its reason. With
    ``observation="hose"`` the observation is instead a ``Box`` that shows the hose: the
    robot's and the goal's positions, the hose's control points and the flags i, c and V,
    scaled to the workspace (field by field in :mod:`hosekit.deploy.observations`); the
    dynamics, rewards and seeds are the same, the tabular state stays in ``self.state``.

    ## Rewards

    Table 5.1, by ``reward_code`` (:mod:`hosekit.deploy.rewards`).

    ## Starting State

    A fresh configuration of Algorithm 5.1: a random smooth non-crossing polyline from the
    source (corners rounded), the GEDS hose through it, the robot at its end and a goal in the
    disc of radius L. With ``state_pool=True`` (for training, §5.6) inconclusive states met
    during learning join a pool, and a reset draws from the pool with probability
    ``1 - new_configuration_rate``; a pooled environment is therefore not reproducible from its
    reset seed alone (its history matters). Test environments keep the default, ``False``.

    ## Episode End

    Terminated on reaching the goal's cell (S_G) or on failure (S_F): the robot's path crosses
    the hose, the hose crosses itself, any part of it leaves the workspace, or the move is
    infeasible (it needs more than ``robot_max_force``: the hose is pulled taut). Truncated
    after ``max_steps`` steps (10 at 0.5 m, §5.6).

    ## Arguments

    ``config`` (:class:`~hosekit.deploy.settings.TaskConfig`) or its fields as keywords
    (``cell_size``, ``state_model``, ``reward_code``, ``max_steps``, ...), ``hose_params``
    (:class:`~hosekit.geds.HoseParams`), ``state_pool``, ``render_mode="rgb_array"`` and
    ``observation`` (``"tabular"``, the default, or ``"hose"``).

    ## TRQ-learning

    The tabular state does not determine the hose's shape, so the task is not deterministic in
    its observation; TRQ assumes it is (``deterministic = True`` here, knowingly, as the thesis
    does). On a cache miss :meth:`restore_state` puts the simulator into the first physical
    configuration observed in that state (its representative); :meth:`transition_mismatch`
    measures how often a cached transition differs from a fresh simulation from another
    configuration of the same state.
    """

    settings_class = TaskConfig
    _code: tuple[tuple[int, int], ...] | None = None
    actions = ACTIONS
    action_steps = ACTION_STEPS

    @property
    def robot(self) -> np.ndarray:
        """Position of the robot (the hose tip), m."""
        return self.robots[0]

    def _encode(self, poly: np.ndarray) -> int:
        values = self.perception.perceive(poly, self.robots, self.goal).tolist()
        i, c, v, robot, goal, p1, p2 = values
        self._flags = (v,)  # the path test: a robot running into the hose fails
        if self.config.collision_flags == "lookahead":
            v = values[2] = self._lookahead_flags()[0]
        self.variables = {"Pr": robot, "Pd": goal, "i": i, "c": c, "P1": p1, "P2": p2, "V": v}
        code = self._code
        if code is None:  # the model's variables as (position in values, radix), once
            code = self._code = tuple(
                (_PERCEIVED.index(name), radix)
                for name, radix in zip(self.config.variables, self.config.radices, strict=True))
        index = 0  # encode() of the model's variables, mixed radix, most significant first
        for position, radix in code:
            index = index * radix + values[position]
        return index

    def decode(self, state: int) -> dict:
        """The state model's variables of an observation (inverse of the encoding)."""
        return dict(zip(self.config.variables, decode(state, self.config.radices), strict=True))

    def _targets(self, action: int):
        return 0, self.robots + self._offsets[action]

    def _label(self, robot: int) -> tuple[str, str]:
        return "robot", "tip"

    def reward(self, outcome: str) -> float:
        """Table 5.1's reward (``reward_code``) for reaching the current configuration."""
        cfg = self.config
        if outcome != "inconclusive" or cfg.reward_code in DISTANCE_FREE:
            distance = 0.0  # unused: terminal rewards and systems 10, 20, 50 are constants
        else:
            distance = self.reward_distance(self.robots[0], self.goal)
        return reward(cfg.reward_code, outcome, distance, self.variables["i"],
                      self.variables["c"])
