"""What the single-robot and the team hose-deployment environments share (thesis §5.2–5.8).

:class:`HoseTaskEnv` holds the GEDS hose with its robots' attachments, laying and relaxing a
hose through Algorithm 5.1's polyline, reset with the pool of initial states (§5.6), the physics
of one step and its terminal checks, the TRQ support (representatives, restore, the determinism
measure) and rendering. A concrete task supplies only:

- ``_make_perception()``: its :class:`~hosekit.deploy.states.Perception`;
- ``_encode(poly)``: the state variables (``self.variables``) and their integer code;
- ``_targets(action)``: which robot acts and where every robot is sent;
- ``reward(outcome)``: the immediate reward;
- ``_label(robot)``: how failure reasons name the acting robot.

Every GEDS move a step or a reset makes is asked for by a *plan*: :meth:`HoseTaskEnv.
_step_plan` and :meth:`HoseTaskEnv._reset_plan` are generators that yield each drive of the
hose they need, ``(robot_positions, duration, n_steps)``, receive its robots' forces (or the
:class:`~hosekit.geds.SimulationError` it raised) and return what :meth:`step` or :meth:`reset`
returns. One environment runs its plans with its own hose (:meth:`HoseTaskEnv._run`); the
vector environment (:mod:`hosekit.deploy.vector`) runs the plans of a batch of environments
side by side and makes the drives of each round in one compiled call, so that both execute
the same code.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numba import njit

from hosekit import bspline, linalg, validate
from hosekit.chain import ChainHose
from hosekit.deploy.initial import (
    _arc_length_samples,
    _rounded_centerline,
    random_goal,
    random_polyline,
    rounded_centerline,
)
from hosekit.deploy.observations import OBSERVATIONS, hose_observation, hose_space, layout
from hosekit.deploy.rewards import terminal_rewards
from hosekit.deploy.settings import TaskSettings
from hosekit.deploy.states import Perception, _cell
from hosekit.geds import Hose, HoseParams, SimulationError
from hosekit.geometry import all_within, any_beyond, self_intersects_kernel
from hosekit.hose_model import HoseModel
from hosekit.linalg import matmul_into

N_POLYLINE = 51
"""Points of the hose polyline used by perception and terminal tests (2 cm apart at 1 m)."""
BOUNDARY_TOLERANCE = 1e-9
"""A point this close outside the workspace's edge still counts as inside, m."""
CENTERLINE_POINTS = 400
"""Points of the rounded centerline a new hose is laid through (``rounded_centerline``'s)."""
SETTLE_TIME = 0.4
"""Seconds a new configuration is left to relax its interpolation pre-strain (our choice)."""

ROBOT_COLOURS = ("#d9480f", "#7048e8", "#0c8599", "#e8590c")
"""Colours of robots 1 (lead), 2, 3, 4 in drawings."""

FORCE_LIMIT = "infeasible move (robot force above its limit)"
"""Failure reason: the move needs more force than ``robot_max_force`` (the robots stall)."""
STRAIN_CAP = "infeasible move (hose strain above the solver's cap)"
"""Failure reason: the move would stretch the hose beyond ``max_strain`` (refused)."""
OUT_OF_REACH = "infeasible move (target beyond the hose's reach)"
"""Failure reason of the simple model (``hose_model="simple"``): the robot's target lies
farther from the source than the chain reaches (the simple model's only refusal)."""
STRAIN_REFUSED = "move refused (hose strain above the solver's cap)"
"""Reason of an inconclusive step whose move was refused at the strain cap while
``strain_cap_fails`` is False (thesis reading): the robots and the hose stay where they were
and the episode goes on."""
REACH_REFUSED = "move refused (target beyond the hose's reach)"
"""The same for the simple model (``hose_model="simple"``): its target lay beyond the chain's
reach (:data:`OUT_OF_REACH` under ``strain_cap_fails``)."""
REFUSED = (STRAIN_REFUSED, REACH_REFUSED)
"""Reasons of a refused move after which the episode goes on."""
SIMULATOR_ERROR = "simulator error"
"""Failure reason prefix: the GEDS step failed for another reason (its kind follows)."""
SELF_CROSSING = "hose crosses itself"
HOSE_OUT = "hose leaves the workspace"
GOAL = "tip in the goal cell"


@njit(cache=True)
def _largest_force(forces):
    """Largest robot force of a move, N: ``sqrt(max |f|^2)`` over its steps and robots (the
    arithmetic of ``np.sqrt(np.max(np.sum(f**2, axis=-1)))``)."""
    largest = 0.0
    for k in range(forces.shape[0]):
        for r in range(forces.shape[1]):
            value = forces[k, r, 0] * forces[k, r, 0] + forces[k, r, 1] * forces[k, r, 1]
            if value > largest:
                largest = value
    return np.sqrt(largest)


@njit(cache=True)
def _after_move(poly, half, crossing_fails, robot, goal, grid_half, size, n):
    """The terminal tests of a move the hose made, in their order, as one compiled call: 1 if
    the hose leaves the workspace (``half``, tolerance included), 2 if it crosses itself
    (when ``crossing_fails``), 3 if the lead robot is in the goal's cell, else 0."""
    if any_beyond(poly, half):
        return 1
    if crossing_fails and self_intersects_kernel(poly):
        return 2
    if _cell(robot[0], robot[1], grid_half, size, n) == _cell(goal[0], goal[1], grid_half, size,
                                                              n):
        return 3
    return 0


_VERDICTS = (("inconclusive", ""), ("failure", HOSE_OUT), ("failure", SELF_CROSSING),
             ("goal", GOAL))
"""(outcome, reason) of each code of :func:`_after_move`."""


class HoseTaskEnv(gym.Env):
    """Base of the hose-deployment environments; see :class:`~hosekit.deploy.env.HoseDeployEnv`
    and :class:`~hosekit.deploy.team.HoseTeamEnv` for the tasks themselves."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}
    deterministic = True
    settings_class: type[TaskSettings] = TaskSettings
    actions: tuple[str, ...] = ()
    action_steps: tuple[tuple[float, float], ...] = ()
    turn_observed: bool = False
    """Whether the ``"hose"`` observation says whose turn it is (the team task)."""

    def __init__(self, config: TaskSettings | None = None, *,
                 hose_params: HoseParams | None = None, state_pool: bool = False,
                 render_mode: str | None = None, observation: str = "tabular", **fields):
        super().__init__()
        kind = self.settings_class
        if config is None:
            config = kind(**fields)
        elif not isinstance(config, kind):
            raise ValueError(f"config must be a {kind.__name__}, got {type(config).__name__}")
        elif fields:
            config = config.replace(**fields)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation must be one of {OBSERVATIONS}, got {observation!r}")
        if hose_params is not None and not isinstance(hose_params, HoseParams):
            raise ValueError(f"hose_params must be a HoseParams, got {type(hose_params).__name__}")
        self.config = config
        self.n_robots = config.n_robots
        self.hose_params = HoseParams() if hose_params is None else hose_params
        self.state_pool = bool(state_pool)
        self.render_mode = render_mode
        self.observation_space = spaces.Discrete(config.n_states)
        self.action_space = spaces.Discrete(len(self.actions))
        solver = config.solver_params()
        length = self.hose_params.length
        self.robot_knots = np.array(config.robot_knots(length))
        self.hose: HoseModel  # the GEDS hose or the simple chain, one interface
        if config.hose_model == "simple":
            self.hose = ChainHose.straight(self.hose_params, solver, robot_knots=self.robot_knots,
                                           max_stretch=config.chain_max_stretch)
            # the chain's robots hold control points: their clearances centre on those
            self.robot_knots = self.hose.attachment_knots.copy()
        else:
            self.hose = Hose.straight(self.hose_params, solver, robot_knots=self.robot_knots)
        self._n_source_rows = self.hose.targets.size - 2 * self.n_robots
        self._polyline_basis = bspline.basis_matrix(self.hose.knots,
                                                    np.linspace(0.0, length, N_POLYLINE))
        self._greville = bspline.greville_abscissae(self.hose.knots)
        self._interpolation = linalg.inv(bspline.basis_matrix(self.hose.knots, self._greville))
        self._lay_fractions = self._greville / self._greville[-1]
        self.perception = self._make_perception()
        self.observation_kind = observation
        """``"tabular"`` (the state X, ``Discrete``) or ``"hose"`` (a ``Box`` that shows the
        hose: :mod:`hosekit.deploy.observations`); the tabular state is ``self.state`` in
        both."""
        if observation == "hose":
            self.observation_fields = layout(self.n_robots, self.hose.control_points.shape[0],
                                             len(self.perception.steps), self.turn_observed)
            self.observation_space = hose_space(self.observation_fields)
        self._n_move_steps = max(1, math.ceil(config.move_duration / config.dt - 1e-9))
        # a laid hose relaxes in one drive with the steps of its settle(SETTLE_TIME)
        self._n_settle_steps = self.hose.settle_steps(SETTLE_TIME)
        self._steps_array = np.array(self.action_steps)
        self._offsets = config.cell_size * self._steps_array
        """Each action's displacement of the robot it moves, m (one cell)."""
        self._centerline = np.empty((CENTERLINE_POINTS, 2))
        self.pool: list[dict] = []
        self.representatives: dict[int, dict] = {}
        """The first configuration observed in each state (TRQ's restore point)."""
        self.sources: dict[tuple[int, int], np.ndarray] = {}
        """The hose configuration each (state, action) was first simulated from."""
        self.latest: dict[int, dict] = {}
        """The latest inconclusive configuration observed in each state."""
        self.robots = np.zeros((self.n_robots, 2))
        self.goal = np.zeros(2)
        self.turn = 0
        self.steps = 0
        self.variables: dict = {}
        self._flags: tuple[int, ...] = (0,) * self.n_robots
        self.state = 0
        self.trajectory: list[np.ndarray] = []

    # ------------------------------------------------------------------ task hooks
    def _make_perception(self) -> Perception:
        return Perception(self.config, N_POLYLINE, self.robot_knots, self.hose_params.length,
                          self._move_steps())

    def _move_steps(self) -> np.ndarray:
        """Unit displacements of the actions that move a robot (they get V flags)."""
        return np.array(self.action_steps)

    def _encode(self, poly: np.ndarray) -> int:
        raise NotImplementedError

    def _targets(self, action: int) -> tuple[int, np.ndarray]:
        raise NotImplementedError

    def reward(self, outcome: str) -> float:
        """The immediate reward for reaching the current configuration with ``outcome``."""
        raise NotImplementedError

    def terminal_outcome(self, reward: float) -> str:
        """``"goal"`` or ``"failure"``: the outcome of a terminal step that paid ``reward``
        (every reward system pays different constants on S_G and S_F); for a test that reads
        a learned model instead of the simulator."""
        goal, failure = terminal_rewards(self.config.reward_code)
        if reward == goal:
            return "goal"
        if reward == failure:
            return "failure"
        raise ValueError(f"reward {reward!r} is neither the goal's ({goal}) nor the failure's "
                         f"({failure}) of reward system {self.config.reward_code}")

    def _label(self, robot: int) -> tuple[str, str]:
        """How a failure reason names robot ``robot``: (as the one that collides, as the one
        that leaves the workspace)."""
        raise NotImplementedError

    # ------------------------------------------------------------------ configurations
    def polyline(self) -> np.ndarray:
        """The hose as ``N_POLYLINE`` points, m."""
        poly = np.empty((N_POLYLINE, 2))
        matmul_into(self._polyline_basis, self.hose.control_points, poly)  # not BLAS: linalg
        return poly

    def reward_distance(self, a, b) -> float:
        """d(a, b) of the reward formulas, as ``reward_distance`` reads it: the continuous
        distance in ``distance_unit``, in cells, or between the two cells' centres in cells."""
        cfg = self.config
        if cfg.reward_distance == "unit":
            return linalg.norm(a - b) / cfg.distance_unit
        if cfg.reward_distance == "cells":
            return linalg.norm(a - b) / cfg.cell_size
        return linalg.norm(self.cell_center(self.cell(a)) - self.cell_center(self.cell(b))) \
            / cfg.cell_size

    def cell(self, point) -> int:
        """Cell index ``row * n + col`` of a point (clipped to the workspace)."""
        return self.perception.cell(point)

    def cell_center(self, index: int) -> np.ndarray:
        """Centre of cell ``index``, m."""
        return self.perception.cell_center(index)

    def _run(self, plan):
        """Run a plan (a generator that yields drive requests, see the module's docstring)
        with this environment's own hose, and return what it returns."""
        try:
            request = next(plan)
            while True:
                try:
                    result = self.hose.drive(*request)
                except SimulationError as error:  # the hose is left as it was
                    result = error
                request = plan.send(result)
        except StopIteration as stop:
            return stop.value

    def _lay(self, centerline):
        """Lay the hose through a centerline and let it relax (a plan): False if the result
        is invalid."""
        # bspline.arc_length_samples at the Greville fractions, compiled (same bits)
        samples = np.empty((self._greville.shape[0], 2))
        if not _arc_length_samples(centerline, centerline.shape[0], self._lay_fractions,
                                   samples):
            return False
        control = np.empty_like(samples)
        matmul_into(self._interpolation, samples, control)
        self.hose.reset_shape(control)
        held = self.hose.targets[self._n_source_rows:].reshape(self.n_robots, 2)
        # hose.settle(SETTLE_TIME), the same move without its checks and result
        if isinstance((yield held, SETTLE_TIME, self._n_settle_steps), SimulationError):
            return False
        self.robots = self.hose.targets[self._n_source_rows:].reshape(self.n_robots, 2).copy()
        poly = self.polyline()
        half = 0.5 * self.config.workspace + BOUNDARY_TOLERANCE
        return bool(all_within(poly, half) and not self_intersects_kernel(poly))

    def new_configuration(self, rng: np.random.Generator) -> None:
        """Algorithm 5.1: a fresh hose, robots on it and a goal whose cell is not the tip's
        (retrying until valid)."""
        self._run(self._new_configuration_plan(rng))

    def _new_configuration_plan(self, rng: np.random.Generator):
        """:meth:`new_configuration` as a plan."""
        cfg = self.config
        length = self.hose_params.length
        for _ in range(1000):
            polyline = random_polyline(rng, length, cfg.hose_corners, cfg.max_turn_deg)
            # rounded_centerline(polyline, cfg.corner_radius) without its checks (the polyline
            # is Algorithm 5.1's own), into a buffer
            if not _rounded_centerline(polyline, float(cfg.corner_radius), self._centerline):
                raise ValueError("polyline must span a positive length")
            if not (yield from self._lay(self._centerline)):
                continue
            for _ in range(20):
                goal = random_goal(rng, length)
                if self.cell(goal) != self.cell(self.robots[0]):
                    self.goal = goal
                    self.turn = 0
                    return
        raise RuntimeError("Algorithm 5.1 produced no valid configuration in 1000 tries")

    def set_configuration(self, centerline, goal) -> int:
        """Lay the hose through ``centerline`` (from the source; its length within 5 % of the
        hose's), put every robot at its attachment and the goal at ``goal``, turn 0; return the
        state. Raises ``ValueError`` if the centerline does not start at the source, or if the
        laid hose leaves the workspace or crosses itself."""
        centerline = np.asarray(centerline, dtype=float)
        if centerline.ndim != 2 or centerline.shape[1] != 2 or \
                linalg.norm(centerline[0]) > 1e-9:
            raise ValueError("centerline must be an (m, 2) array starting at the source (0, 0)")
        length = bspline.polyline_length(centerline)
        if abs(length - self.hose_params.length) > 0.05 * self.hose_params.length:
            raise ValueError(f"centerline length {length:.3g} m must be within 5 % of the hose "
                             f"length {self.hose_params.length:g} m")
        if not self._run(self._lay(rounded_centerline(centerline, self.config.corner_radius))):
            raise ValueError("the hose laid through centerline leaves the workspace or crosses "
                             "itself")
        self.goal = np.asarray(goal, dtype=float).copy()
        self.turn = 0
        self.steps = 0
        self.trajectory = [self.robots.copy()]
        return self.observe()

    def snapshot(self) -> dict:
        """The task's physical configuration: the hose's state, the robots, the goal and whose
        turn it is (for :meth:`load_snapshot`; the hose's arrays are its own copies)."""
        return {"hose": self.hose.get_state(), "robots": self.robots.copy(),
                "goal": self.goal.copy(), "turn": self.turn}

    def load_snapshot(self, snapshot: dict) -> None:
        """Put the task in the configuration of a :meth:`snapshot` (copied: the snapshot is
        never changed); call :meth:`observe` after it to recompute the state."""
        self.hose.set_state(snapshot["hose"])
        self.robots = snapshot["robots"].copy()
        self.goal = snapshot["goal"].copy()
        self.turn = int(snapshot["turn"])

    def observe(self, poly=None) -> int:
        """Encode the current configuration (its hose polyline ``poly``, default the hose's)
        as the tabular state, store it as ``self.state`` and return it; a state met for the
        first time keeps this configuration as its representative."""
        if poly is None:
            poly = self.polyline()
        self.state = self._encode(poly)
        if self.state not in self.representatives:
            self.representatives[self.state] = self.snapshot()
        return self.state

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        return self._run(self._reset_plan(seed, options))

    def _reset_plan(self, seed: int | None = None, options: dict | None = None):
        """:meth:`reset` as a plan."""
        super().reset(seed=seed)
        rng = self.np_random
        # rng.random() is rng.uniform()'s draw (0 + 1 x: the same double), without its
        # argument handling
        use_pool = self.state_pool and self.pool and rng.random() >= \
            self.config.new_configuration_rate
        if use_pool:
            self.load_snapshot(self.pool[int(rng.integers(len(self.pool)))])
        else:
            yield from self._new_configuration_plan(rng)
        self.steps = 0
        self.trajectory = [self.robots.copy()]
        state = self.observe()
        return self._output(state), self._info("inconclusive", "reset", self.turn)

    def step(self, action):
        return self._run(self._step_plan(action))

    def _step_plan(self, action):
        """:meth:`step` as a plan."""
        # the agents pass plain ints: skip the (slower) general space check for them
        n_actions = len(self.actions)
        if not (type(action) is int and 0 <= action < n_actions) and \
                not self.action_space.contains(action):
            raise ValueError(f"action must be an integer in [0, {n_actions}) "
                             f"({', '.join(self.actions)}), got {action!r}")
        action = int(action)
        if (self.state, action) not in self.sources:
            self.sources[(self.state, action)] = self.hose.control_points.copy()
        robot, targets = self._targets(action)
        if self.config.robot_positions == "cell_centres":
            targets = self._snapped(robot, targets)
        outcome, reason, poly = yield from self._move(robot, action, targets)
        self.steps += 1
        self.turn = (self.turn + 1) % self.n_robots
        self.trajectory.append(self.robots.copy())
        state = self.observe(poly)
        if outcome == "inconclusive":
            snapshot = self.snapshot()  # never mutated: load_snapshot copies what it reads
            self.latest[state] = snapshot
            if self.state_pool:
                self._add_to_pool(snapshot)
        r = self.reward(outcome)
        terminated = outcome != "inconclusive"
        truncated = not terminated and self.steps >= self.config.step_limit
        return self._output(state), r, terminated, truncated, self._info(outcome, reason, robot)

    def _output(self, state: int):
        """What reset and step return as the observation: the tabular ``state``, or the
        ``"hose"`` observation of the current configuration."""
        if self.observation_kind == "tabular":
            return state
        flags = self.variables["V"]
        return hose_observation(self.observation_fields, self.robots, self.goal,
                                self.hose.control_points, 0.5 * self.config.workspace,
                                self.variables["i"], self.variables["c"],
                                flags if isinstance(flags, list) else [flags],
                                len(self.perception.steps),
                                self.turn if self.turn_observed else None)

    def _move(self, robot: int, action: int, targets: np.ndarray):
        """Execute one action (§5.3, §5.8), a plan: ``(outcome, reason, polyline or None)``."""
        if action < len(self.perception.steps) and self._flags[robot] >> action & 1:
            return "failure", f"{self._label(robot)[0]} runs into the hose", None
        return (yield from self._send(robot, targets))

    def try_move(self, targets, robot: int = 0) -> tuple[str, str]:
        """Send the robots to ``targets`` (``(n_robots, 2)``, m; any positions, not only a
        cell away) in one move of ``config.move_duration``, judged by the rules of
        :meth:`step` after its V-flag check (§5.3, §5.8): ``(outcome, reason)``.

        ``robot`` names the robot that moves (the workspace check and the failure reasons
        are its). A refused move leaves the robots where they were (``self.robots``
        unchanged); an executed one leaves them at ``targets``. The step counter, the turn and
        the state are not touched: call :meth:`observe` to recompute the state."""
        targets = np.array(targets, dtype=float)
        if targets.shape != (self.n_robots, 2) or not np.all(np.isfinite(targets)):
            raise ValueError(f"targets must be finite, of shape ({self.n_robots}, 2), got "
                             f"shape {targets.shape}")
        robot = validate.integer("robot", robot, 0, self.n_robots - 1)
        outcome, reason, _ = self._run(self._send(robot, targets))
        return outcome, reason

    def _send(self, robot: int, targets: np.ndarray):
        """The physics and terminal checks of one move (everything of :meth:`_move` after the
        V-flag check), a plan: ``(outcome, reason, polyline or None)``."""
        cfg = self.config
        half = 0.5 * cfg.workspace + BOUNDARY_TOLERANCE
        if any_beyond(targets[robot], half):
            return "failure", f"{self._label(robot)[1]} leaves the workspace", None
        forces = yield targets, cfg.move_duration, self._n_move_steps
        if isinstance(forces, SimulationError):  # the hose is left as it was
            error = forces
            if error.kind in ("strain_limit", "out_of_reach"):
                strain = error.kind == "strain_limit"
                if not cfg.strain_cap_fails:  # refused, the episode goes on (thesis reading)
                    return "inconclusive", STRAIN_REFUSED if strain else REACH_REFUSED, None
                return "failure", STRAIN_CAP if error.kind == "strain_limit" else \
                    OUT_OF_REACH, None
            return "failure", f"{SIMULATOR_ERROR} ({error.kind})", None
        if cfg.robot_max_force < math.inf:
            if _largest_force(forces) > cfg.robot_max_force:  # the robots stall: the hose
                self.hose.undo_drive()                          # stays as it was
                return "failure", FORCE_LIMIT, None
        self.robots = targets
        poly = self.polyline()
        verdict = _after_move(poly, half, cfg.self_crossing_fails, self.robots[0], self.goal,
                              self.perception.half, cfg.cell_size, self.perception.n)
        return _VERDICTS[verdict] + (poly,)

    def _snapped(self, robot: int, targets: np.ndarray) -> np.ndarray:
        """``targets`` with robot ``robot``'s at the centre of the cell it moves into
        (``robot_positions="cell_centres"``); a target outside the workspace stays where it
        is, so that the move fails as it would."""
        if any_beyond(targets[robot], 0.5 * self.config.workspace):
            return targets
        targets = targets.copy()
        targets[robot] = self.cell_center(self.cell(targets[robot]))
        return targets

    def _lookahead_flags(self) -> list[int]:
        """V read as "the hose would cross itself after the move" (``collision_flags=
        "lookahead"``): per robot, bit k set where its move k, simulated from the current
        configuration and undone, leaves the hose crossing itself (a refused or failed
        simulation sets no bit)."""
        half = 0.5 * self.config.workspace
        saved = self.hose.get_state()
        flags = []
        for robot in range(self.n_robots):
            bits = 0
            for k in range(len(self.perception.steps)):
                targets = self.robots.copy()
                targets[robot] += self._offsets[k]
                if self.config.robot_positions == "cell_centres":
                    targets = self._snapped(robot, targets)
                if any_beyond(targets[robot], half):
                    continue
                try:
                    self.hose.drive(targets, self.config.move_duration, self._n_move_steps)
                    bits |= int(self_intersects_kernel(self.polyline())) << k
                except SimulationError:
                    pass
                self.hose.set_state(saved)
            flags.append(bits)
        return flags

    def _add_to_pool(self, snapshot: dict) -> None:
        if len(self.pool) < self.config.pool_size:
            self.pool.append(snapshot)
        else:
            self.pool[int(self.np_random.integers(len(self.pool)))] = snapshot

    def _info(self, outcome: str, reason: str, robot: int) -> dict:
        return {"outcome": outcome, "reason": reason, "steps": self.steps, "robot": robot,
                "variables": {k: list(v) if isinstance(v, list) else v
                              for k, v in self.variables.items()}}

    # ------------------------------------------------------------------ TRQ support
    def restore_state(self, state: int) -> None:
        """Put the simulator into the representative configuration of ``state`` (the first one
        observed in it); raises ``KeyError`` for a state never observed."""
        self.load_snapshot(self.representatives[int(state)])
        self.observe()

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
        saved = (self.snapshot(), self.steps, dict(self.variables), self.state,
                 list(self.trajectory), dict(self.latest), list(self.pool),
                 dict(self.representatives), dict(self.sources))
        differ = 0
        for pick in picks:
            state, action = candidates[pick]
            self.load_snapshot(self.latest[state])
            self.observe()
            next_state, *_ = self.step(action)
            differ += int(next_state != int(transitions[state, action]))
        self.load_snapshot(saved[0])
        (self.steps, self.variables, self.state, self.trajectory, self.latest, self.pool,
         self.representatives, self.sources) = saved[1:]
        return {"compared": len(picks), "without_alternative": without,
                "mismatch_fraction": differ / len(picks)}

    # ------------------------------------------------------------------ rendering
    def render(self):
        """An RGB array of :meth:`draw` (``render_mode="rgb_array"``); drawn on its own
        Agg canvas, so it never touches the session's matplotlib backend."""
        if self.render_mode != "rgb_array":
            return None
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=(4, 4), dpi=80)
        canvas = FigureCanvasAgg(fig)
        self.draw(fig.add_subplot())
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    def draw(self, ax, trajectory: bool = True) -> None:
        """Draw the grid, goal cell, hose, source, robots (lead in orange) and their paths."""
        from matplotlib.patches import Rectangle

        half, size = 0.5 * self.config.workspace, self.config.cell_size
        for t in np.linspace(-half, half, self.config.cells_per_side + 1):
            ax.axhline(t, color="0.85", lw=0.6)
            ax.axvline(t, color="0.85", lw=0.6)
        corner = self.cell_center(self.cell(self.goal)) - size / 2
        ax.add_patch(Rectangle(tuple(corner), size, size, color="#b2f2bb", alpha=0.8, zorder=0))
        ax.plot(*self.polyline().T, color="#1f3b73", lw=2.5, label="hose")
        ax.plot(0, 0, "ks", ms=6, label="source")
        path = np.array(self.trajectory)
        for r in range(self.n_robots):
            colour = ROBOT_COLOURS[r % len(ROBOT_COLOURS)]
            if trajectory and len(path) > 1:
                ax.plot(*path[:, r].T, ":o" if self.n_robots == 1 else ":", color=colour,
                        ms=3, lw=1)
            label = "robot (tip)" if r == 0 else f"robot {r + 1}"
            ax.plot(*self.robots[r], "o", color=colour, ms=9 if r == 0 else 7, label=label)
        ax.plot(*self.goal, "*", color="#2b8a3e", ms=13, label="goal")
        ax.set_xlim(-half, half)
        ax.set_ylim(-half, half)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
