"""Settings of the single-robot hose-deployment task (thesis §5.1–5.6)."""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass

from hosekit import validate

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


@dataclass(frozen=True)
class TaskConfig:
    """One hose-deployment task: workspace, discretisation, state model, reward, episode limit."""

    cell_size: float = 0.5
    """Side of a discretisation cell, m (thesis §5.3–5.4: 0.5 or 0.2); must tile the workspace."""
    workspace: float = 2.0
    """Side of the square workspace centred on the source, m (thesis §5.3: 2 x 2 m)."""
    state_model: str = "X0"
    """State variables, a key of STATE_MODELS (thesis §5.3–5.6)."""
    reward_code: int = 10
    """Reward system of Table 5.1 (10, 20, ..., 90)."""
    max_steps: int | None = None
    """Episode step limit; None picks 10 at 0.5 m (thesis §5.6) and 25 at 0.2 m (our choice:
    the same distance in cells, 10 x 0.5 / 0.2)."""
    robot_speed: float = 0.5
    """Speed of the robot's one-cell move, m/s (our choice; the thesis gives none)."""
    robot_max_force: float = 10.0
    """Largest force the robot can exert on the hose, N; a move needing more is infeasible and
    fails (our choice: a small mobile robot; dragging the whole 1 m hose takes about 1 N)."""
    dt: float = 0.2
    """GEDS time step during a move, s (our choice: benchmarks/bench_geds.py shows shape
    errors near 2 mm against a 0.002 s reference)."""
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
    tip_clearance: float = 0.06
    """Length of hose next to the robot ignored by the crossing and collision tests, m (our
    choice: the robot holds the tip, so the hose always touches it there)."""
    distance_unit: float = 0.01
    """Unit of the distance d(pr, pg) in the reward functions of Table 5.1, m (our reading:
    centimetres, so that the terms 100 - d/2 and d/10 matter in a 2 m workspace)."""
    new_configuration_rate: float = 0.5
    """Probability that a training reset draws a fresh Algorithm 5.1 configuration rather than
    one from the pool of states found during learning (§5.6; the rate is our choice)."""
    pool_size: int = 5000
    """Largest number of configurations kept in the pool of initial states (our choice)."""

    def __post_init__(self):
        validate.positive("cell_size", self.cell_size)
        validate.positive("workspace", self.workspace)
        cells = self.workspace / self.cell_size
        if abs(cells - round(cells)) > 1e-9 or round(cells) < 2:
            raise ValueError(f"cell_size must tile the workspace ({self.workspace:g} m) into at "
                             f"least 2 cells per side, got cell_size={self.cell_size!r}")
        if self.state_model not in STATE_MODELS:
            raise ValueError(f"state_model must be one of {sorted(STATE_MODELS)}, got "
                             f"{self.state_model!r}")
        if self.reward_code not in REWARD_CODES:
            raise ValueError(f"reward_code must be one of {REWARD_CODES} (Table 5.1), got "
                             f"{self.reward_code!r}")
        if self.max_steps is not None and (int(self.max_steps) != self.max_steps
                                           or self.max_steps < 1):
            raise ValueError(f"max_steps must be a positive integer or None, got "
                             f"{self.max_steps!r}")
        validate.positive("robot_speed", self.robot_speed)
        validate.positive("robot_max_force", self.robot_max_force)
        validate.positive("dt", self.dt)
        if int(self.n_control) != self.n_control or self.n_control < 4:
            raise ValueError(f"n_control must be an integer >= 4, got {self.n_control!r}")
        if int(self.hose_corners) != self.hose_corners or self.hose_corners < 1:
            raise ValueError(f"hose_corners must be a positive integer, got "
                             f"{self.hose_corners!r}")
        if not 0 < self.max_turn_deg <= 180:
            raise ValueError(f"max_turn_deg must lie in (0, 180], got {self.max_turn_deg!r}")
        validate.positive("corner_radius", self.corner_radius)
        if not 0 <= self.tip_clearance < 0.5:
            raise ValueError(f"tip_clearance must lie in [0, 0.5) m, got {self.tip_clearance!r}")
        validate.positive("distance_unit", self.distance_unit)
        if not 0 <= self.new_configuration_rate <= 1:
            raise ValueError(f"new_configuration_rate must lie in [0, 1], got "
                             f"{self.new_configuration_rate!r}")
        if int(self.pool_size) != self.pool_size or self.pool_size < 1:
            raise ValueError(f"pool_size must be a positive integer, got {self.pool_size!r}")
        if self.n_states > MAX_STATES:
            raise ValueError(f"state_model {self.state_model!r} at cell_size {self.cell_size:g} m "
                             f"has {self.n_states:,} states, more than {MAX_STATES:,}: use a "
                             "coarser cell_size or a smaller state model")

    @property
    def cells_per_side(self) -> int:
        """Cells along each side of the workspace."""
        return int(round(self.workspace / self.cell_size))

    @property
    def n_cells(self) -> int:
        """Cells in the workspace."""
        return self.cells_per_side**2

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
        """The episode step limit in force."""
        if self.max_steps is not None:
            return int(self.max_steps)
        return max(1, int(round(10 * 0.5 / self.cell_size)))

    @property
    def move_duration(self) -> float:
        """Duration of one action, s."""
        return self.cell_size / self.robot_speed

    def replace(self, **changes) -> TaskConfig:
        """A copy with some fields changed (validated again)."""
        return TaskConfig(**{**asdict(self), **changes})
