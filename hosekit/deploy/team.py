"""A hose carried by a team of robots, one acting per step in round robin (thesis §5.8–5.9).

The thesis's two-robot system holds the hose at the tip (the lead robot, r1) and at the middle
(r2). Here the number of robots ``n_robots`` is a parameter (see
:class:`~hosekit.deploy.settings.TeamConfig`). Contents: :class:`HoseTeamEnv`, the Gymnasium
environment (registered as ``hosekit/HoseDeployTeam-v0`` on ``import hosekit``), and
:class:`StateIndex` with :class:`TabularIndex`, which number the observed state codes into the
rows of a Q-table.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hosekit import validate
from hosekit.deploy.base import HoseTaskEnv
from hosekit.deploy.rewards import team_reward, team_spacing_ratio
from hosekit.deploy.settings import N_MOVES, TEAM_ACTION_STEPS, TEAM_ACTIONS, TeamConfig
from hosekit.deploy.states import decode, encode


class StateCapacityError(RuntimeError):
    """More distinct states were met than the declared capacity."""


class StateIndex:
    """Numbers state codes 0, 1, 2, ... in the order they are first met: the rows of a
    Q-table of ``capacity`` rows, so that only states that occur take memory."""

    def __init__(self, capacity: int):
        self.capacity = validate.integer("capacity", capacity, 1)
        self._index: dict[int, int] = {}
        self._codes: list[int] = []

    def __len__(self) -> int:
        return len(self._codes)

    def __contains__(self, code: int) -> bool:
        return int(code) in self._index

    def index(self, code: int) -> int:
        """The row of ``code``, numbering it now if it is new; raises
        :class:`StateCapacityError` when a new code would exceed the capacity."""
        code = int(code)
        found = self._index.get(code)
        if found is not None:
            return found
        if len(self._codes) >= self.capacity:
            raise StateCapacityError(
                f"more than capacity={self.capacity:,} distinct states visited; raise the "
                "state capacity (the Q-table has one row per state)")
        self._index[code] = len(self._codes)
        self._codes.append(code)
        return self._index[code]

    def code(self, row: int) -> int:
        """The state code numbered ``row``."""
        if not 0 <= int(row) < len(self._codes):
            raise ValueError(f"state row must lie in [0, {len(self._codes)}), got {row!r}")
        return self._codes[int(row)]


class TabularIndex(gym.ObservationWrapper):
    """Observations of a large ``Discrete`` environment as rows of a :class:`StateIndex`.

    ``observation_space`` is ``Discrete(capacity)``; :meth:`restore_state` takes a row (for
    TRQ-learning, which calls it with the agent's state). Give the training and the test
    wrapper the same ``index``.
    """

    def __init__(self, env: gym.Env, index: StateIndex):
        super().__init__(env)
        if not isinstance(index, StateIndex):
            raise ValueError(f"index must be a StateIndex, got {type(index).__name__}")
        if env.unwrapped.observation_kind != "tabular":
            raise ValueError("TabularIndex numbers tabular states: its environment needs "
                             f"observation='tabular', got {env.unwrapped.observation_kind!r}")
        self.index = index
        self.observation_space = spaces.Discrete(index.capacity)

    def observation(self, observation) -> int:
        return self.index.index(observation)

    def restore_state(self, row: int) -> None:
        """Put the simulator into the representative configuration of state ``row``."""
        self.env.unwrapped.restore_state(self.index.code(row))


def restore_row(env: TabularIndex, row: int) -> None:
    """``restore_state=`` for an agent trained on a :class:`TabularIndex`."""
    env.restore_state(row)


class HoseTeamEnv(HoseTaskEnv):
    """## Description

    A hose whose source is fixed in the middle of a 2 x 2 m workspace is carried by
    ``n_robots`` robots (thesis §5.8: two, at the tip and at the middle; robot r holds the
    hose at u = (n - r) L / n). The team must bring the tip (held by the lead robot, r1) to
    the goal's cell. The hose is the GEDS model of chapter 2, simulated during every move
    with every robot an attachment constraint, or with ``hose_model="simple"`` the chain of
    :mod:`hosekit.chain`, each robot on a control point (same states and actions).

    ## Action Space

    ``Discrete(5)``: 0 North, 1 South, 2 East, 3 West, 4 None, applied by the robot whose
    turn it is; the turns go round robin (§5.8): robot ``k`` acts at steps ``t ≡ k mod n``
    (``info["robot"]``). A move is one cell in ``cell_size / robot_speed`` seconds while the
    other robots hold their positions; None holds every robot still for as long (the hose
    keeps relaxing).

    ## Observation Space

    ``Discrete(n_states)``: the mixed-radix code of the state tuple, a function of the
    configuration alone (the same in every instance, history and process). The tuple is §5.8's
    X = (pr1, i, c, Vr1, pr2, Vr2, pg), extended to n robots, **preceded by the turn**:

    | variable | meaning | values at 0.5 m |
    |---|---|---|
    | turn | index of the robot that acts next (our addition) | n |
    | pr1 | cell of the lead robot (the tip) | 16 |
    | i | segment pr1–pg crosses the hose | 2 |
    | c | box with corners pr1, pg meets the hose | 2 |
    | Vr1 | per move, robot 1's one-cell path meets the hose | 16 |
    | pr_k, Vr_k | the same for robot k = 2..n | 16, 16 |
    | pg | cell of the goal | 16 |

    The thesis's X has no turn indicator, but under round robin the same X is followed by a
    different transition depending on which robot acts; without the turn the state is not
    Markov, the single Q-table would mix the values of the robots' actions, and TRQ's cached
    T(s, a) would be wrong half the time. ``info["variables"]`` carries the decoded tuple.
    Geometric tests use continuous positions and ignore ``attach_clearance`` metres of hose on
    each side of a robot's own attachment. §5.8 words Vr_k as "collision of the hose with
    itself after robot r_k performs the action"; as in the single-robot task (§5.5: the mobile
    extreme of the hose colliding with the hose) we read it as robot k's one-cell path meeting
    the hose, which is also the failure it predicts. With ``observation="hose"`` the
    observation is a ``Box`` that shows the hose instead (see Arguments).

    ## Rewards

    :func:`~hosekit.deploy.rewards.team_reward`: Tables 5.4–5.5 (200, 210, 220) or Table 5.1
    applied to the lead robot
    only (§5.9). One learning agent controls the team: every robot's action comes from one
    Q-table over the joint state, and the reward is the team's. The robots without a reward
    of their own ("the other robot has no reward system", §5.9) learn through that shared
    value: the reward of the state reached after a middle robot's move is credited to that
    move, and the discounted values of the lead robot's later rewards back up through it, so
    the middle robot learns to put the hose where the lead robot can succeed.

    ## Starting State

    Algorithm 5.1's hose (as in the single-robot task), every robot at its attachment on it,
    a goal in the disc of radius L whose cell is not the tip's, turn 0 (the lead robot).
    ``state_pool=True`` (training, §5.6) adds inconclusive states met while learning to a pool
    that resets draw from with probability ``1 - new_configuration_rate``.

    ## Episode End

    Terminated on reaching the goal's cell with the tip (S_G) or on failure (S_F): the acting
    robot's path crosses the hose, a robot would leave the workspace, the hose crosses itself or
    leaves the workspace, or some robot would need more than ``robot_max_force`` (the move is
    then not executed). Truncated after ``max_steps`` steps (§5.8: 30 at 0.5 m, 100 at 0.2 m).

    ## Arguments

    ``config`` (:class:`~hosekit.deploy.settings.TeamConfig`) or its fields as keywords
    (``n_robots``, ``cell_size``, ``reward_code``, ...), ``hose_params``, ``state_pool``,
    ``render_mode`` and ``observation`` (``"tabular"``, the default, or ``"hose"``: a ``Box``
    of the robots', the goal's and the hose's positions, the flags and whose turn it is, field
    by field in :mod:`hosekit.deploy.observations`; :class:`TabularIndex` needs
    ``"tabular"``).

    ## Tabular learning

    The dense state space (8.4 million codes for two robots at 0.5 m, 10^11 at 0.2 m) is never
    allocated: :class:`TabularIndex` wraps the environment and numbers the codes met into the
    rows of a Q-table of ``capacity`` rows; share one :class:`StateIndex` between a training
    and a test wrapper so that a state has one row in both.

    ## TRQ-learning

    ``deterministic = True`` (knowingly: the tabular state does not fix the hose's shape), and
    :meth:`restore_state` loads the first physical configuration observed in a state (its
    representative), turn included.
    """

    settings_class = TeamConfig
    actions = TEAM_ACTIONS
    action_steps = TEAM_ACTION_STEPS
    turn_observed = True

    def _move_steps(self) -> np.ndarray:
        return np.array(TEAM_ACTION_STEPS[:N_MOVES])

    def _encode(self, poly: np.ndarray) -> int:
        values = self.perception.perceive(poly, self.robots, self.goal).tolist()
        n = self.n_robots
        flags = values[2:2 + n]
        self._flags = tuple(flags)  # the path test: a robot running into the hose fails
        if self.config.collision_flags == "lookahead":
            flags = self._lookahead_flags()
        self.variables = {"turn": self.turn, "pr": values[2 + n:2 + 2 * n],
                          "i": values[0], "c": values[1], "V": flags, "pg": values[2 + 2 * n]}
        return encode(self.state_tuple(self.variables), self.config.radices)

    @staticmethod
    def state_tuple(variables: dict) -> tuple:
        """(turn, pr1, i, c, Vr1, pr2, Vr2, ..., prn, Vrn, pg): §5.8's X with the turn first."""
        robots = [variables["pr"][0], variables["i"], variables["c"], variables["V"][0]]
        for cell, flags in zip(variables["pr"][1:], variables["V"][1:], strict=True):
            robots += [cell, flags]
        return (variables["turn"], *robots, variables["pg"])

    def decode(self, state: int) -> tuple:
        """The state tuple (:meth:`state_tuple`) of an observation."""
        return tuple(decode(state, self.config.radices))

    def _targets(self, action: int):
        targets = self.robots.copy()
        targets[self.turn] += self._offsets[action]
        return self.turn, targets

    def _label(self, robot: int) -> tuple[str, str]:
        return f"robot {robot + 1}", f"robot {robot + 1}"

    def reward(self, outcome: str) -> float:
        """The team's reward for reaching the current configuration with ``outcome``."""
        cfg = self.config
        distance = self.reward_distance(self.robots[0], self.goal)
        if self.n_robots < 2:
            spacing = math.inf
        elif cfg.reward_distance == "cell_centres":  # g between the robots' cells
            spacing = team_spacing_ratio([self.cell_center(self.cell(p)) for p in self.robots])
        else:
            spacing = team_spacing_ratio(self.robots)
        flags = sum(bin(v).count("1") for v in self.variables["V"])
        return team_reward(cfg.reward_code, outcome, distance, self.variables["i"],
                           self.variables["c"], spacing, flags, cfg.collision_sign)


__all__ = ["HoseTeamEnv", "StateCapacityError", "StateIndex", "TabularIndex", "restore_row"]
