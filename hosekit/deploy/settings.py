"""Settings of the hose-deployment task (thesis §5.1–5.9): what one robot and a team share
(:class:`TaskSettings`), the single-robot task (:class:`TaskConfig`) and the team task
(:class:`TeamConfig`). Every field states its unit and where its value comes from."""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

from hosekit import validate
from hosekit.geds.params import FRICTION_LAWS, NEWTON_STOPS, TASK_SOLVER, HoseParams, SolverParams

STATE_MODELS = {
    "X0": ("Pr", "Pd", "i"),
    "Xc": ("Pr", "Pd", "i", "c"),
    "XP": ("Pr", "Pd", "i", "P1", "P2"),
    "X1": ("Pr", "Pd", "i", "V"),
    "X2": ("Pr", "Pd", "i", "c", "V"),
}
"""State models by name (thesis §5.3–5.6): X0 = X(0) of Table 5.3, X1 = X(1), X2 = X(2); Xc and
XP are the two other models of §5.4."""

STATE_MODEL_LABELS = {
    "X0": "X=(Pr,Pd,i)", "Xc": "X=(Pr,Pd,i,c)", "XP": "X=(Pr,Pd,i,P1,P2)",
    "X1": "X=(Pr,Pd,i,V)", "X2": "X=(Pr,Pd,i,c,V)",
}

REWARD_CODES = (10, 20, 30, 40, 50, 60, 70, 80, 90)
"""Reward systems of Table 5.1."""

ACTIONS = ("North", "South", "East", "West")
"""The robot's actions (§5.3): one cell in a compass direction."""

ACTION_STEPS = ((0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0))
"""Unit displacement of each action (x east, y north)."""

MAX_STATES = 20_000_000
"""Largest tabular state space accepted (a Q-table of 4 actions is then 640 MB)."""

TEAM_ACTIONS = ("North", "South", "East", "West", "None")
"""Actions of the robot whose turn it is (§5.8): one cell in a compass direction, or stay."""

TEAM_ACTION_STEPS = ((0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 0.0))
"""Unit displacement of each team action (x east, y north)."""

N_MOVES = 4
"""Team actions that move the robot (the V flags exist for these only: staying cannot collide)."""

TEAM_REWARD_CODES = (200, 210, 220)
"""The reward systems of Tables 5.4–5.5, which consider both robots."""

TEAM_REWARD_CODES_ALL = REWARD_CODES + TEAM_REWARD_CODES
"""Every reward system the team task accepts: Table 5.1 (lead robot only) and Tables 5.4–5.5."""

THESIS_STEP_LIMITS = {0.5: 30, 0.2: 100}
"""Episode step limits of the two-robot system by cell size, m -> steps (thesis §5.8)."""

MAX_ENCODED_STATES = 2**62
"""Largest dense state space whose codes fit a 64-bit observation (team task)."""

PHYSICAL_STRAIN_CAP = 0.2
"""Strain cap of the ``physical`` reading: a move that would stretch the hose by more than 20 %
is refused (our choice: beyond it a real hose is damaged and the Cosserat model leaves its
small-strain range)."""

THESIS_STRAIN_CAP = 0.9
"""Strain cap of the ``thesis`` reading: the solver's guard against a degenerate, collapsed or
torn-apart hose (the thesis states no stretch limit). Under the thesis reading a move that
would pass it is refused and the episode goes on (``strain_cap_fails=False``): it never ends an
episode."""

READINGS = {
    "thesis": {"robot_max_force": math.inf, "max_strain": THESIS_STRAIN_CAP,
               "strain_cap_fails": False, "self_crossing_fails": True},
    "physical": {"robot_max_force": 10.0, "max_strain": PHYSICAL_STRAIN_CAP,
                 "strain_cap_fails": True, "self_crossing_fails": True},
}
"""The two declared readings of the task's rules (the thesis's rules first, ours declared).

- ``thesis``: S_F exactly as §5.3 states it: the hose or the robot leaves the workspace, or the
  robot collides with the hose. No robot force limit (``inf``), and no failure on strain: a
  move the hose cannot follow within the solver's guard (:data:`THESIS_STRAIN_CAP`) is refused
  (the robots and the hose stay where they were, the step is spent) and the episode goes on.
  A hose crossing itself stays a failure: a planar hose cannot pass through itself (our reading
  of the thesis's "non-feasible position").
- ``physical``: our stricter task: a 10 N force limit per robot and a 20 % strain cap, both
  refusing the move (the hose stays as it was) and failing the episode.

Every other unstated value (hose length, stiffness, SmoothAngle, corner radius, clearances,
pool rate) is the same in both readings and declared once, in the fields below and in
:class:`hosekit.geds.HoseParams`."""

ROBOT_POSITIONS = ("continuous", "cell_centres")
"""Readings of where a robot stands after a move (:attr:`TaskSettings.robot_positions`)."""

COLLISION_FLAGS = ("path", "lookahead")
"""Readings of the state variable V (:attr:`TaskSettings.collision_flags`)."""

HOSE_MODELS = ("geds", "simple")
"""Hose models the task can simulate: the GEDS hose of chapter 2 (:class:`hosekit.geds.Hose`)
or the simple inextensible chain of its control points (:class:`hosekit.chain.ChainHose`,
thesis ch. 6's future work)."""

REWARD_DISTANCES = ("unit", "cells", "cell_centres")
"""How the distances d(., .) of the reward formulas are measured (``TaskSettings.reward_distance``):
"unit": the continuous distance in ``distance_unit`` (centimetres by default, metres with 1.0);
"cells": the continuous distance divided by the cell size; "cell_centres": the distance between
the centres of the cells the two points are in, divided by the cell size (§5.6: "all spatial
variables are given in the corresponding discrete coordinates", thesis text lines 4765–4767)."""

REWARD_DISTANCE_READINGS = {
    "centimetres": {"reward_distance": "unit", "distance_unit": 0.01},
    "metres": {"reward_distance": "unit", "distance_unit": 1.0},
    "cells": {"reward_distance": "cells"},
    "cell_centres": {"reward_distance": "cell_centres"},
}
"""The declared readings of the reward formulas' distance unit, by name: the task fields each
sets. "centimetres" is the suite's default (our reading); "cells" and "cell_centres" are the two
ways to read §5.6's discrete coordinates."""

@dataclass(frozen=True)
class TaskSettings:
    """What every hose-deployment task shares (thesis §5.2–5.3, §5.8): workspace, cells, the
    robots' moves, the GEDS hose's discretisation, Algorithm 5.1 and the pool of initial states.
    """

    cell_size: float = 0.5
    """Side of a discretisation cell, m (thesis §5.3–5.4, §5.8: 0.5 or 0.2); must tile the
    workspace."""
    workspace: float = 2.0
    """Side of the square workspace centred on the source, m (thesis §5.3: 2 x 2 m)."""
    reward_code: int = 10
    """Reward system: Table 5.1 (10, 20, ..., 90); the team task also 200, 210, 220."""
    max_steps: int | None = None
    """Episode step limit; None picks the task's default (:attr:`step_limit`)."""
    robot_speed: float = 0.5
    """Speed of a robot's one-cell move, m/s (our choice; the thesis gives none)."""
    robot_max_force: float = 10.0
    """Largest force a robot can exert on the hose, N; a move needing more is refused and fails
    (physical reading, our choice: a small mobile robot; dragging the whole 1 m hose takes
    about 1 N). ``math.inf``: no limit (thesis reading). Every robot's force is checked, the
    holding ones' too."""
    max_strain: float = PHYSICAL_STRAIN_CAP
    """Largest axial strain of the hose the GEDS solver accepts during a move; a move that
    would exceed it is refused, and fails the episode if ``strain_cap_fails``
    (``SolverParams.max_strain``; physical reading 0.2, thesis reading
    :data:`THESIS_STRAIN_CAP`; ``math.inf``: no cap)."""
    strain_cap_fails: bool = True
    """What a move refused at the strain cap (``max_strain``; on the simple model, a target
    beyond the chain's reach) does: True, it fails the episode (physical reading); False, the
    robots and the hose stay where they were, the step is spent and the episode goes on (thesis
    reading: §5.3's S_F holds no strain failure). A refused move's step carries the reason
    ``hosekit.deploy.base.STRAIN_REFUSED`` (or ``REACH_REFUSED``) in ``info``."""
    self_crossing_fails: bool = True
    """A hose that crosses itself ends the episode in S_F (our reading of §5.3's "non-feasible
    position", in both readings); False makes it a sensitivity row."""
    hose_model: str = "geds"
    """The hose simulated, one of :data:`HOSE_MODELS`: "geds" (chapter 2, the thesis's) or
    "simple" (our choice for chapter 6: the chain of :mod:`hosekit.chain`, for one robot and
    for the team, each robot holding the control point nearest its knot, the same state space
    and actions as on GEDS; it has no forces, so ``robot_max_force`` never refuses a move on
    it, see :attr:`chain_max_stretch`)."""
    dt: float = TASK_SOLVER["dt"]
    """GEDS time step during a move, s (``SolverParams.dt``; :data:`TASK_SOLVER`)."""
    friction: str = TASK_SOLVER["friction"]
    """GEDS ground friction law (``SolverParams.friction``; :data:`TASK_SOLVER`)."""
    newton_tol: float = TASK_SOLVER["newton_tol"]
    """GEDS Newton tolerance, m (``SolverParams.newton_tol``; :data:`TASK_SOLVER`)."""
    n_quad: int = TASK_SOLVER["n_quad"]
    """GEDS Gauss points per knot span (``SolverParams.n_quad``; :data:`TASK_SOLVER`)."""
    newton_stop: str = TASK_SOLVER["newton_stop"]
    """When Newton ends a GEDS step (``SolverParams.newton_stop``; :data:`TASK_SOLVER`)."""
    n_control: int = 10
    """Control points of the GEDS hose (thesis §2.3.6 and §5.3: 10)."""
    hose_corners: int = 3
    """#HosePoints of Algorithm 5.1: segments of the random initial polyline (thesis: 3)."""
    max_turn_deg: float = 60.0
    """SmoothAngle of Algorithm 5.1: largest turn between consecutive segments, degrees (our
    choice: the thesis gives no interval)."""
    corner_radius: float = 0.25
    """Radius of the arcs that round the corners of Algorithm 5.1's polyline before the GEDS
    hose is laid through it, m (our choice: a hose bends, it does not kink)."""
    distance_unit: float = 0.01
    """Unit of the distances d(., .) in the reward functions of Tables 5.1, 5.4–5.5 when
    ``reward_distance`` is "unit", m (our reading: centimetres, so that the terms 100 - d/2 and
    d/10 matter in a 2 m workspace)."""
    reward_distance: str = "unit"
    """How the reward formulas measure d(., .), one of :data:`REWARD_DISTANCES` (named readings:
    :data:`REWARD_DISTANCE_READINGS`); "unit" (in ``distance_unit``) is our default reading,
    "cells" and "cell_centres" read §5.6's "discrete coordinates"."""
    collision_sign: float = 1.0
    """Sign of the term o(Vr1, Vr2) = 5 Σ Vr1,i + 5 Σ Vr2,i of reward systems 210 and 220
    (Tables 5.4–5.5): +1 as printed (thesis text lines 5218, 5247: a predicted collision raises
    the reward), -1 the penalty reading (a predicted collision lowers it)."""
    robot_positions: str = "continuous"
    """Where a robot stands after a move, one of :data:`ROBOT_POSITIONS`: "continuous" (one
    cell from where it was, anywhere inside its cell: our reading) or "cell_centres" (the
    centre of the cell it moves into: §5.6's "all spatial variables are given in the
    corresponding discrete coordinates", thesis lines 4765-4767, read as the robots'
    positions; a one-change run of the Markov-gap study)."""
    collision_flags: str = "path"
    """What the state variable V says, one of :data:`COLLISION_FLAGS`: "path" (the robot's
    one-cell path meets the hose outside the clearances: our reading) or "lookahead" (the hose
    would cross itself after the move, simulated and undone: thesis lines 4993-4997 read
    literally; GEDS only). A robot running into the hose fails by the path test in both."""
    new_configuration_rate: float = 0.5
    """Probability that a training reset draws a fresh Algorithm 5.1 configuration rather than
    one from the pool of states found during learning (§5.6; the rate is our choice)."""
    pool_size: int = 5000
    """Largest number of configurations kept in the pool of initial states (our choice)."""

    reward_codes = REWARD_CODES
    """Reward systems this task accepts (a class constant, not a field)."""

    def __post_init__(self):
        validate.positive("cell_size", self.cell_size, "m")
        validate.positive("workspace", self.workspace, "m")
        cells = self.workspace / self.cell_size
        if abs(cells - round(cells)) > 1e-9 or round(cells) < 2:
            raise ValueError(f"cell_size must tile the workspace ({self.workspace:g} m) into at "
                             f"least 2 cells per side, got cell_size={self.cell_size!r}")
        if self.reward_code not in self.reward_codes:
            raise ValueError(f"reward_code must be one of {self.reward_codes} (Tables 5.1, 5.4, "
                             f"5.5), got {self.reward_code!r}")
        if self.max_steps is not None:
            validate.integer("max_steps", self.max_steps, 1)
        validate.positive("robot_speed", self.robot_speed, "m/s")
        validate.positive("robot_max_force", self.robot_max_force, "N", allow_inf=True)
        validate.positive("max_strain", self.max_strain, allow_inf=True)
        if not isinstance(self.strain_cap_fails, bool):
            raise ValueError(f"strain_cap_fails must be True or False, got "
                             f"{self.strain_cap_fails!r}")
        if not isinstance(self.self_crossing_fails, bool):
            raise ValueError(f"self_crossing_fails must be True or False, got "
                             f"{self.self_crossing_fails!r}")
        validate.choice("hose_model", self.hose_model, HOSE_MODELS)
        validate.positive("dt", self.dt, "s")
        validate.choice("friction", self.friction, FRICTION_LAWS)
        validate.positive("newton_tol", self.newton_tol, "m")
        validate.integer("n_quad", self.n_quad, 1, 10)
        validate.choice("newton_stop", self.newton_stop, NEWTON_STOPS)
        validate.integer("n_control", self.n_control, 4)
        validate.integer("hose_corners", self.hose_corners, 1)
        validate.number("max_turn_deg", self.max_turn_deg, 0, 180, low_open=True, unit="degrees")
        validate.positive("corner_radius", self.corner_radius, "m")
        validate.positive("distance_unit", self.distance_unit, "m")
        validate.choice("reward_distance", self.reward_distance, REWARD_DISTANCES)
        if self.collision_sign not in (1.0, -1.0) or isinstance(self.collision_sign, bool):
            raise ValueError(f"collision_sign must be 1.0 (as printed) or -1.0 (a penalty), "
                             f"got {self.collision_sign!r}")
        validate.choice("robot_positions", self.robot_positions, ROBOT_POSITIONS)
        validate.choice("collision_flags", self.collision_flags, COLLISION_FLAGS)
        if self.collision_flags == "lookahead" and self.hose_model != "geds":
            raise ValueError("collision_flags='lookahead' simulates each move on the GEDS hose: "
                             f"it needs hose_model='geds', got {self.hose_model!r}")
        validate.number("new_configuration_rate", self.new_configuration_rate, 0, 1)
        validate.integer("pool_size", self.pool_size, 1)

    @property
    def cells_per_side(self) -> int:
        """Cells along each side of the workspace."""
        return int(round(self.workspace / self.cell_size))

    @property
    def n_cells(self) -> int:
        """Cells in the workspace."""
        return self.cells_per_side**2

    @property
    def move_duration(self) -> float:
        """Duration of one action, s."""
        return self.cell_size / self.robot_speed

    @property
    def chain_max_stretch(self) -> float:
        """How far the simple model's chain stretches when the robot pulls it beyond its
        length (our mapping of the readings onto a model without forces): ``max_strain`` when
        no force limit holds the robot back (the thesis reading: the GEDS hose stretches up to
        the solver's cap), else 0 (a finite limit such as the physical reading's 10 N stretches
        a hose of stretching stiffness E A = 1,005 N by 1 %: the chain is inextensible and a
        target beyond its length is an infeasible move)."""
        return self.max_strain if self.robot_max_force == math.inf else 0.0

    @property
    def solver_label(self) -> str:
        """The GEDS solver fields in words (results tables say which solver made them)."""
        return (f"dt {self.dt:g} s, {self.friction} friction, Newton tol {self.newton_tol:g} m, "
                f"{self.n_quad} Gauss points, {self.newton_stop} stop")

    def solver_params(self) -> SolverParams:
        """The GEDS solver of the task's moves: its control points, time step, strain cap,
        friction law and Newton settings."""
        return SolverParams(n_control=self.n_control, dt=self.dt, max_strain=self.max_strain,
                            friction=self.friction, newton_tol=self.newton_tol,
                            n_quad=self.n_quad, newton_stop=self.newton_stop)

    def replace(self, **changes):
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @property
    def distance_reading(self) -> str:
        """The name of the reward distance reading in force (a key of
        :data:`REWARD_DISTANCE_READINGS`), or ``"unit <distance_unit> m"`` for another unit."""
        for name, fields in REWARD_DISTANCE_READINGS.items():
            if all(getattr(self, k) == v for k, v in fields.items()):
                return name
        return f"unit {self.distance_unit:g} m"

    @classmethod
    def for_reading(cls, reading: str, **fields):
        """The settings of ``reading`` (a key of :data:`READINGS`), other fields as given."""
        validate.choice("reading", reading, tuple(READINGS))
        return cls(**{**READINGS[reading], **fields})

    @property
    def reading(self) -> str:
        """The reading whose rules these settings follow, or ``"custom"``."""
        for name, rules in READINGS.items():
            if all(getattr(self, k) == v for k, v in rules.items()):
                return name
        return "custom"


@dataclass(frozen=True)
class TaskConfig(TaskSettings):
    """The single-robot task (thesis §5.3–5.6): one robot at the hose tip, a state model."""

    state_model: str = "X0"
    """State variables, a key of STATE_MODELS (thesis §5.3–5.6)."""
    tip_clearance: float = 0.06
    """Length of hose next to the robot ignored by the crossing and collision tests, m (our
    choice: the robot holds the tip, so the hose always touches it there)."""

    def __post_init__(self):
        super().__post_init__()
        validate.choice("state_model", self.state_model, sorted(STATE_MODELS))
        validate.number("tip_clearance", self.tip_clearance, 0, 0.5, high_open=True, unit="m")
        if self.n_states > MAX_STATES:
            raise ValueError(f"state_model {self.state_model!r} at cell_size {self.cell_size:g} m "
                             f"has {self.n_states:,} states, more than {MAX_STATES:,}: use a "
                             "coarser cell_size or a smaller state model")

    @property
    def n_robots(self) -> int:
        """One robot, at the tip."""
        return 1

    @property
    def clearances(self) -> float:
        """Hose length ignored on each side of a robot's attachment, m."""
        return self.tip_clearance

    def robot_knots(self, length: float) -> list[float]:
        """Attachment knot of the robot: the tip, u = ``length``."""
        return [length]

    @property
    def variables(self) -> tuple[str, ...]:
        """The state variables of the model."""
        return STATE_MODELS[self.state_model]

    @functools.cached_property
    def radices(self) -> tuple[int, ...]:
        """Number of values of each state variable, in model order."""
        sizes = {"Pr": self.n_cells, "Pd": self.n_cells, "i": 2, "c": 2, "P1": self.n_cells,
                 "P2": self.n_cells, "V": 2 ** len(ACTIONS)}
        return tuple(sizes[v] for v in self.variables)

    @property
    def n_states(self) -> int:
        """Size of the tabular state space."""
        return math.prod(self.radices)

    @property
    def step_limit(self) -> int:
        """The episode step limit in force: ``max_steps``, else 10 at 0.5 m (thesis §5.6) and
        the same distance in cells at other sizes (our choice: 25 at 0.2 m)."""
        if self.max_steps is not None:
            return int(self.max_steps)
        return max(1, int(round(10 * 0.5 / self.cell_size)))


@dataclass(frozen=True)
class TeamConfig(TaskSettings):
    """The team task (thesis §5.8): ``n_robots`` robots on the hose, one acting per step.

    Robot ``r`` (0-based, 0 the lead) holds the hose at the rest arc length
    ``u = (n - r) L / n``: two robots sit at ``L`` and ``L/2`` (the thesis), ``n`` robots at
    ``j L / n`` (our choice for ``n > 2``). With ``hose_model="simple"`` robot ``r`` holds
    the chain's control point nearest ``u`` (:class:`hosekit.chain.ChainHose`; at 10 control
    points the middle robot holds p_4, rest arc length 3 L / 7), a Q-table of the same states.
    """

    reward_code: int = 210
    """Reward system: Table 5.1 (10..90, lead robot only) or Tables 5.4–5.5 (200, 210, 220)."""
    n_robots: int = 2
    """Robots on the hose; thesis §5.8: 2 (tip and middle); 3 and 4 are beyond the thesis."""
    attach_clearance: float = 0.06
    """Length of hose on each side of a robot's attachment ignored by that robot's crossing
    and collision tests, m (our choice: the robot holds the hose there, so it always touches
    it; the single-robot task's tip_clearance)."""

    reward_codes = TEAM_REWARD_CODES_ALL

    def __post_init__(self):
        validate.integer("n_robots", self.n_robots, 1)
        super().__post_init__()
        limit = 0.5 / self.n_robots
        if not 0 <= self.attach_clearance < limit:
            raise ValueError(f"attach_clearance must lie in [0, {limit:g}) m (half the spacing "
                             f"of the robots), got {self.attach_clearance!r}")
        if self.n_states > MAX_ENCODED_STATES:
            raise ValueError(f"n_robots={self.n_robots} at cell_size {self.cell_size:g} m has "
                             f"{self.n_states:.3g} encoded states, more than 2**62: use fewer "
                             "robots or a coarser cell_size")

    @property
    def clearances(self) -> float:
        """Hose length ignored on each side of a robot's attachment, m."""
        return self.attach_clearance

    def robot_knots(self, length: float) -> list[float]:
        """Attachment knots u of robots 0 (lead, tip) .. n-1 for a hose of rest ``length``."""
        n = self.n_robots
        return [length * (n - r) / n for r in range(n)]

    @functools.cached_property
    def radices(self) -> tuple[int, ...]:
        """Values of each variable of :meth:`state_tuple`'s order: turn, pr1, i, c, Vr1,
        pr2, Vr2, ..., prn, Vrn, pg."""
        per_robot = (self.n_cells, 2**N_MOVES)
        rest = per_robot * (self.n_robots - 1)
        return (self.n_robots, self.n_cells, 2, 2, 2**N_MOVES, *rest, self.n_cells)

    @property
    def n_states(self) -> int:
        """Size of the dense state space (the observation space; never allocated): 8.4 million
        for two robots at 0.5 m."""
        return math.prod(self.radices)


    @property
    def step_limit(self) -> int:
        """The episode step limit in force: ``max_steps``, else thesis §5.8's 30 at 0.5 m and
        100 at 0.2 m for two robots, scaled by n_robots / 2 (our choice: the same moves per
        robot)."""
        if self.max_steps is not None:
            return int(self.max_steps)
        two_robot = THESIS_STEP_LIMITS.get(round(self.cell_size, 9),
                                           max(1, round(15.0 / self.cell_size)))
        return max(1, round(two_robot * self.n_robots / 2))


class ComposedRun:
    """Routing for run settings that hold a task's settings (``task``) and the hose
    (``hose``) as fields: their fields read through the run (``run.cell_size``) and change with
    :meth:`replace` (``run.replace(cell_size=0.2, youngs_modulus=1e6)``), so every default lives
    once. Mixed into frozen dataclasses with ``task`` and ``hose`` fields."""

    def __getattr__(self, name):
        # only called for names the run itself does not have
        if name.startswith("_") or name in ("task", "hose"):
            raise AttributeError(name)
        for part in (self.task, self.hose):
            if hasattr(part, name):
                return getattr(part, name)
        raise AttributeError(f"{type(self).__name__} has no field {name!r}")

    def _check_task_and_hose(self) -> None:
        """For a run of either task (a ``task`` and a ``hose`` field): ``task`` None becomes
        ``TaskConfig()``; ``ValueError`` unless ``task`` is a :class:`TaskConfig` or a
        :class:`TeamConfig` and ``hose`` a :class:`~hosekit.geds.HoseParams`."""
        if self.task is None:
            object.__setattr__(self, "task", TaskConfig())
        if not isinstance(self.task, TaskConfig | TeamConfig):
            raise ValueError(f"task must be a TaskConfig or a TeamConfig, got "
                             f"{type(self.task).__name__}")
        if not isinstance(self.hose, HoseParams):
            raise ValueError(f"hose must be a HoseParams, got {type(self.hose).__name__}")

    def replace(self, **changes):
        """A copy with some fields changed, the task's and the hose's among them (validated
        again); ``ValueError`` for a name that is none of them."""
        own = {f.name for f in dataclasses.fields(self)}
        task_fields = {f.name for f in dataclasses.fields(self.task)}
        hose_fields = {f.name for f in dataclasses.fields(self.hose)}
        unknown = sorted(set(changes) - own - task_fields - hose_fields)
        if unknown:
            raise ValueError(f"{type(self).__name__} has no field(s) {unknown} (its own, "
                             f"{type(self.task).__name__}'s or HoseParams')")
        mine = {k: v for k, v in changes.items() if k in own}
        task = {k: v for k, v in changes.items() if k in task_fields and k not in own}
        hose = {k: v for k, v in changes.items() if k in hose_fields and k not in own}
        if task:
            mine["task"] = mine.get("task", self.task).replace(**task)
        if hose:
            mine["hose"] = mine.get("hose", self.hose).replace(**hose)
        return dataclasses.replace(self, **mine)
