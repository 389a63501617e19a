"""The single-robot hose-deployment task as a Gymnasium environment (thesis §5.1–5.6)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hosekit import bspline
from hosekit.deploy.config import ACTION_STEPS, ACTIONS, TaskConfig
from hosekit.deploy.initial import random_goal, random_polyline, rounded_centerline
from hosekit.deploy.rewards import reward
from hosekit.deploy.states import Perception
from hosekit.geds import Hose, HoseParams, SimulationError, SolverParams
from hosekit.geometry import _self_intersects

N_POLYLINE = 51
"""Points of the hose polyline used by perception and terminal tests (2 cm apart at 1 m)."""
BOUNDARY_TOLERANCE = 1e-9
"""A point this close outside the workspace's edge still counts as inside, m."""
SETTLE_TIME = 0.4
"""Seconds a new configuration is left to relax its interpolation pre-strain (our choice)."""


class HoseDeployEnv(gym.Env):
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

    ``info`` carries the decoded variables, the outcome and its reason.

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

    ``config`` (:class:`~hosekit.deploy.config.TaskConfig`) or its fields as keywords
    (``cell_size``, ``state_model``, ``reward_code``, ``max_steps``, ...), ``hose_params``
    (:class:`~hosekit.geds.HoseParams`), ``state_pool`` and ``render_mode="rgb_array"``.

    ## TRQ-learning

    The tabular state does not determine the hose's shape, so the task is not deterministic in
    its observation; TRQ assumes it is (``deterministic = True`` here, knowingly, as the thesis
    does). On a cache miss :meth:`restore_state` puts the simulator into the first physical
    configuration observed in that state (its representative); :meth:`transition_mismatch`
    measures how often a cached transition differs from a fresh simulation from another
    configuration of the same state.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}
    deterministic = True

    def __init__(self, config: TaskConfig | None = None, *, hose_params: HoseParams | None = None,
                 state_pool: bool = False, render_mode: str | None = None, **fields):
        super().__init__()
        if config is None:
            config = TaskConfig(**fields)
        elif fields:
            config = config.replace(**fields)
        if not isinstance(config, TaskConfig):
            raise ValueError(f"config must be a TaskConfig, got {type(config).__name__}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.config = config
        self.hose_params = HoseParams() if hose_params is None else hose_params
        self.state_pool = bool(state_pool)
        self.render_mode = render_mode
        self.observation_space = spaces.Discrete(config.n_states)
        self.action_space = spaces.Discrete(len(ACTIONS))
        solver = SolverParams(n_control=config.n_control, dt=config.dt)
        length = self.hose_params.length
        self.hose = Hose.straight(self.hose_params, solver, robot_knots=[length])
        self._polyline_basis = bspline.basis_matrix(self.hose.knots,
                                                    np.linspace(0.0, length, N_POLYLINE))
        self._greville = bspline.greville_abscissae(self.hose.knots)
        self._interpolation = np.linalg.inv(bspline.basis_matrix(self.hose.knots,
                                                                 self._greville))
        self.perception = Perception(config, N_POLYLINE, length)
        self._n_move_steps = max(1, math.ceil(config.move_duration / config.dt - 1e-9))
        self._steps_array = np.array(ACTION_STEPS)
        self.pool: list[dict] = []
        self.representatives: dict[int, dict] = {}
        self.sources: dict[tuple[int, int], np.ndarray] = {}
        """The hose configuration each (state, action) was first simulated from."""
        self.latest: dict[int, dict] = {}
        self.robot = np.zeros(2)
        self.goal = np.zeros(2)
        self.steps = 0
        self.variables: dict = {}
        self.state = 0
        self.trajectory: list[np.ndarray] = []

    # ------------------------------------------------------------------ configurations
    def polyline(self) -> np.ndarray:
        """The hose as ``N_POLYLINE`` points, m."""
        return self._polyline_basis @ self.hose.control_points

    def _lay(self, centerline) -> bool:
        """Lay the hose through a centerline and let it relax; False if the result is invalid."""
        samples = bspline.arc_length_samples(centerline, self._greville / self._greville[-1])
        self.hose.reset_shape(self._interpolation @ samples)
        try:
            self.hose.settle(SETTLE_TIME)
        except SimulationError:
            return False
        self.robot = self.hose.targets[-2:].copy()
        return self._valid(self.polyline())

    def _valid(self, poly) -> bool:
        half = 0.5 * self.config.workspace + BOUNDARY_TOLERANCE
        return bool(np.all(np.abs(poly) <= half) and not _self_intersects(poly))

    def new_configuration(self, rng: np.random.Generator) -> None:
        """Algorithm 5.1: a fresh hose, robot and goal (retrying until valid, non-terminal)."""
        cfg = self.config
        length = self.hose_params.length
        for _ in range(1000):
            polyline = random_polyline(rng, length, cfg.hose_corners, cfg.max_turn_deg)
            if not self._lay(rounded_centerline(polyline, cfg.corner_radius)):
                continue
            for _ in range(20):
                goal = random_goal(rng, length)
                if self.perception.cell(goal) != self.perception.cell(self.robot):
                    self.goal = goal
                    return
        raise RuntimeError("Algorithm 5.1 produced no valid configuration in 1000 tries")

    def set_configuration(self, centerline, goal) -> int:
        """Lay the hose through ``centerline`` (from the source; its length must be within 5 %
        of the hose's), put the robot at its end and the goal at ``goal``; return the state.

        Raises ``ValueError`` if the centerline does not start at the source, or if the laid
        hose leaves the workspace or crosses itself.
        """
        centerline = np.asarray(centerline, dtype=float)
        if centerline.ndim != 2 or centerline.shape[1] != 2 or \
                np.linalg.norm(centerline[0]) > 1e-9:
            raise ValueError("centerline must be an (m, 2) array starting at the source (0, 0)")
        length = bspline.polyline_length(centerline)
        if abs(length - self.hose_params.length) > 0.05 * self.hose_params.length:
            raise ValueError(f"centerline length {length:.3g} m must be within 5 % of the hose "
                             f"length {self.hose_params.length:g} m")
        if not self._lay(rounded_centerline(centerline, self.config.corner_radius)):
            raise ValueError("the hose laid through centerline leaves the workspace or crosses "
                             "itself")
        self.goal = np.asarray(goal, dtype=float).copy()
        self.steps = 0
        self.trajectory = [self.robot.copy()]
        return self._observe()

    def _snapshot(self) -> dict:
        return {"hose": self.hose.get_state(), "robot": self.robot.copy(),
                "goal": self.goal.copy()}

    def _load(self, snapshot: dict) -> None:
        self.hose.set_state(snapshot["hose"])
        self.robot = snapshot["robot"].copy()
        self.goal = snapshot["goal"].copy()

    def _observe(self, poly=None) -> int:
        if poly is None:
            poly = self.polyline()
        self.variables = self.perception.variables(poly, self.robot, self.goal)
        self.state = self.perception.encode(self.variables)
        if self.state not in self.representatives:
            self.representatives[self.state] = self._snapshot()
        return self.state

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        use_pool = self.state_pool and self.pool and rng.uniform() >= \
            self.config.new_configuration_rate
        if use_pool:
            self._load(self.pool[int(rng.integers(len(self.pool)))])
        else:
            self.new_configuration(rng)
        self.steps = 0
        self.trajectory = [self.robot.copy()]
        state = self._observe()
        return state, self._info("inconclusive", "reset")

    def step(self, action):
        # the agents pass plain ints: skip the (slower) general space check for them
        if not (type(action) is int and 0 <= action < len(ACTIONS)) and \
                not self.action_space.contains(action):
            raise ValueError(f"action must be an integer in [0, {len(ACTIONS)}) "
                             f"({', '.join(ACTIONS)}), got {action!r}")
        action = int(action)
        if (self.state, action) not in self.sources:
            self.sources[(self.state, action)] = self.hose.control_points.copy()
        cfg = self.config
        target = self.robot + cfg.cell_size * self._steps_array[action]
        half = 0.5 * cfg.workspace + BOUNDARY_TOLERANCE
        outcome, reason = "inconclusive", ""
        poly = None
        if self.variables["V"] >> action & 1:
            outcome, reason = "failure", "robot runs into the hose"
        elif abs(target[0]) > half or abs(target[1]) > half:
            outcome, reason = "failure", "tip leaves the workspace"
        else:
            before = self.hose.get_state()
            try:
                move = self.hose.move_robots(target[None, :], cfg.move_duration,
                                             self._n_move_steps)
                force = float(np.sqrt(np.max(np.sum(move.robot_forces**2, axis=-1))))
            except SimulationError:
                force = math.inf
            if force > cfg.robot_max_force:  # the robot stalls: the hose stays as it was
                self.hose.set_state(before)
                outcome, reason = "failure", "infeasible move (robot force above its limit)"
            else:
                self.robot = target
                poly = self.polyline()
                if np.any(np.abs(poly) > half):
                    outcome, reason = "failure", "hose leaves the workspace"
                elif _self_intersects(poly):
                    outcome, reason = "failure", "hose crosses itself"
                elif self.perception.cell(self.robot) == self.variables["Pd"]:  # goal fixed
                    outcome, reason = "goal", "tip in the goal cell"
        self.steps += 1
        self.trajectory.append(self.robot.copy())
        state = self._observe(poly)
        if outcome == "inconclusive":
            snapshot = self._snapshot()  # never mutated: _load copies what it reads
            self.latest[state] = snapshot
            if self.state_pool:
                self._add_to_pool(snapshot)
        distance = float(np.linalg.norm(self.robot - self.goal)) / cfg.distance_unit
        r = reward(cfg.reward_code, outcome, distance, self.variables["i"],
                   self.variables["c"])
        terminated = outcome != "inconclusive"
        truncated = not terminated and self.steps >= cfg.step_limit
        return state, r, terminated, truncated, self._info(outcome, reason)

    def _add_to_pool(self, snapshot: dict) -> None:
        if len(self.pool) < self.config.pool_size:
            self.pool.append(snapshot)
        else:
            self.pool[int(self.np_random.integers(len(self.pool)))] = snapshot

    def _info(self, outcome: str, reason: str) -> dict:
        return {"outcome": outcome, "reason": reason, "steps": self.steps,
                "variables": dict(self.variables)}

    # ------------------------------------------------------------------ TRQ support
    def restore_state(self, state: int) -> None:
        """Put the simulator into the representative configuration of ``state`` (the first one
        observed in it); raises ``KeyError`` for a state never observed."""
        self._load(self.representatives[int(state)])
        self._observe()

    def transition_mismatch(self, transitions, rng: np.random.Generator,
                            n_samples: int = 200) -> dict:
        """How often a cached transition ``T(s, a)`` differs from a fresh simulation of ``a``
        from another configuration observed in ``s``.

        ``transitions`` is an ``(n_states, n_actions)`` array of cached next states (negative
        where unknown). A pair is compared only if the latest configuration observed in ``s``
        differs from the one ``(s, a)`` was first simulated from (the one the cache holds);
        otherwise no mismatch could be seen. Returns the pairs compared, the pairs that had no
        such alternative, and the fraction of compared pairs whose next state differs. The
        environment's pool, representatives, trajectory and step count are left as they were.
        """
        known = [tuple(int(v) for v in k) for k in np.argwhere(np.asarray(transitions) >= 0)]
        candidates = [(s, a) for s, a in known if s in self.latest and (s, a) in self.sources
                      and not np.array_equal(self.latest[s]["hose"]["control_points"],
                                             self.sources[(s, a)])]
        without = len(known) - len(candidates)
        if not candidates:
            return {"compared": 0, "without_alternative": without,
                    "mismatch_fraction": math.nan}
        picks = rng.choice(len(candidates), size=min(n_samples, len(candidates)), replace=False)
        saved = (self._snapshot(), self.steps, dict(self.variables), self.state,
                 list(self.trajectory), dict(self.latest), list(self.pool),
                 dict(self.representatives), dict(self.sources))
        differ = 0
        for pick in picks:
            state, action = candidates[pick]
            self._load(self.latest[state])
            self._observe()
            next_state, *_ = self.step(action)
            differ += int(next_state != int(transitions[state, action]))
        self._load(saved[0])
        (self.steps, self.variables, self.state, self.trajectory, self.latest, self.pool,
         self.representatives, self.sources) = saved[1:]
        return {"compared": len(picks), "without_alternative": without,
                "mismatch_fraction": differ / len(picks)}

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode != "rgb_array":
            return None
        import matplotlib

        matplotlib.use("Agg", force=False)
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=(4, 4), dpi=80)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        self.draw(ax)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    def draw(self, ax, trajectory: bool = True) -> None:
        """Draw the workspace grid, hose, robot, goal cell and the robot's path on ``ax``."""
        half = 0.5 * self.config.workspace
        ticks = np.linspace(-half, half, self.config.cells_per_side + 1)
        for t in ticks:
            ax.axhline(t, color="0.85", lw=0.6)
            ax.axvline(t, color="0.85", lw=0.6)
        goal_cell = self.perception.cell_center(self.perception.cell(self.goal))
        size = self.config.cell_size
        ax.add_patch(_rectangle(goal_cell - size / 2, size, "#b2f2bb"))
        ax.plot(*self.polyline().T, color="#1f3b73", lw=2.5, label="hose")
        ax.plot(0, 0, "ks", ms=6, label="source")
        if trajectory and len(self.trajectory) > 1:
            ax.plot(*np.array(self.trajectory).T, ":o", color="#d9480f", ms=3, lw=1)
        ax.plot(*self.robot, "o", color="#d9480f", ms=9, label="robot (tip)")
        ax.plot(*self.goal, "*", color="#2b8a3e", ms=13, label="goal")
        ax.set_xlim(-half, half)
        ax.set_ylim(-half, half)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")


def _rectangle(corner, size, colour):
    from matplotlib.patches import Rectangle

    return Rectangle(tuple(corner), size, size, color=colour, alpha=0.8, zorder=0)
