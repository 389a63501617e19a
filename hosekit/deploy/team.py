"""A hose carried by a team of robots, one acting per step in round robin (thesis §5.8–5.9).

The thesis's two-robot system holds the hose at the tip (the lead robot, r1) and at the middle
(r2). Here the number of robots ``n_robots`` is a parameter: robot ``r`` (0-based, 0 the lead)
holds the hose at the rest arc length ``u = (n - r) L / n``, so two robots sit at ``L`` and
``L/2`` (the thesis) and ``n`` robots at ``j L / n``, ``j = 1..n`` (our choice for ``n > 2``).

Contents: :class:`TeamConfig` (settings), :func:`spacing_ratio` and :func:`team_reward` (reward
systems 200, 210, 220 of Tables 5.4–5.5 and Table 5.1 applied to the lead robot),
:class:`StateIndex` (tabular states numbered on first visit) and :class:`HoseTeamEnv`, the
Gymnasium environment, registered as ``hosekit/HoseDeployTeam-v0`` when this module is
imported.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numba import njit

from hosekit import bspline, validate
from hosekit.deploy.config import REWARD_CODES as SINGLE_ROBOT_CODES
from hosekit.deploy.initial import random_goal, random_polyline, rounded_centerline
from hosekit.deploy.rewards import reward as single_robot_reward
from hosekit.geds import Hose, HoseParams, SimulationError, SolverParams
from hosekit.geometry import _box_hits_polyline, _segment_hits_polyline, _self_intersects

TEAM_ACTIONS = ("North", "South", "East", "West", "None")
"""Actions of the robot whose turn it is (§5.8): one cell in a compass direction, or stay."""

TEAM_ACTION_STEPS = ((0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 0.0))
"""Unit displacement of each action (x east, y north)."""

N_MOVES = 4
"""Actions that move the robot (the V flags exist for these only: staying cannot collide)."""

TEAM_REWARD_CODES = (200, 210, 220)
"""The reward systems of Tables 5.4–5.5, which consider both robots."""

REWARD_CODES = SINGLE_ROBOT_CODES + TEAM_REWARD_CODES
"""Every reward system the team task accepts: Table 5.1 (lead robot only) and Tables 5.4–5.5."""

THESIS_STEP_LIMITS = {0.5: 30, 0.2: 100}
"""Episode step limits of the two-robot system by cell size, m -> steps (thesis §5.8)."""

N_POLYLINE = 51
"""Points of the hose polyline used by perception and terminal tests (2 cm apart at 1 m)."""
BOUNDARY_TOLERANCE = 1e-9
"""A point this close outside the workspace's edge still counts as inside, m."""
SETTLE_TIME = 0.4
"""Seconds a new configuration is left to relax its interpolation pre-strain (our choice, as
in the single-robot task)."""

ENV_ID = "hosekit/HoseDeployTeam-v0"


@dataclass(frozen=True)
class TeamConfig:
    """One team hose-deployment task (thesis §5.8): team, workspace, cells, reward, limits."""

    n_robots: int = 2
    """Robots on the hose; thesis §5.8: 2 (tip and middle); 3 and 4 are beyond the thesis."""
    cell_size: float = 0.5
    """Side of a discretisation cell, m (thesis §5.8: 0.5 or 0.2); must tile the workspace."""
    workspace: float = 2.0
    """Side of the square workspace centred on the source, m (thesis §5.3: 2 x 2 m)."""
    reward_code: int = 210
    """Reward system: Table 5.1 (10..90, lead robot only) or Tables 5.4–5.5 (200, 210, 220)."""
    max_steps: int | None = None
    """Episode step limit; None picks thesis §5.8's 30 at 0.5 m and 100 at 0.2 m for two robots,
    scaled by n_robots / 2 for other team sizes (our choice: the same moves per robot)."""
    state_capacity: int = 200_000
    """Largest number of distinct tabular states (the Discrete observation size); states are
    numbered on first visit (our choice: the dense product is ~8 million at 0.5 m)."""
    robot_speed: float = 0.5
    """Speed of a one-cell move, m/s (our choice, as in the single-robot task)."""
    robot_max_force: float = 10.0
    """Largest force a robot can exert on the hose, N (our choice, as in the single-robot
    task); every robot's force is checked, the holding ones' too."""
    dt: float = 0.2
    """GEDS time step during a move, s (our choice, as in the single-robot task)."""
    n_control: int = 10
    """Control points of the GEDS hose (thesis §2.3.6 and §5.3: 10)."""
    hose_corners: int = 3
    """#HosePoints of Algorithm 5.1 (thesis: 3)."""
    max_turn_deg: float = 60.0
    """SmoothAngle of Algorithm 5.1, degrees (our choice, as in the single-robot task)."""
    corner_radius: float = 0.25
    """Radius of the fillets of Algorithm 5.1's polyline, m (our choice, as single-robot)."""
    attach_clearance: float = 0.06
    """Length of hose on each side of a robot's attachment ignored by that robot's crossing
    and collision tests, m (our choice: the robot holds the hose there, so it always touches
    it; the single-robot task's tip_clearance)."""
    distance_unit: float = 0.01
    """Unit of the distances d(., .) in the rewards, m (our reading, as in Table 5.1: cm)."""
    new_configuration_rate: float = 0.5
    """Probability that a training reset draws a fresh Algorithm 5.1 configuration rather than
    a pooled state met during learning (§5.6; the rate is our choice)."""
    pool_size: int = 5000
    """Largest number of configurations kept in the pool of initial states (our choice)."""

    def __post_init__(self):
        validate.integer("n_robots", self.n_robots, 1)
        validate.positive("cell_size", self.cell_size)
        validate.positive("workspace", self.workspace)
        cells = self.workspace / self.cell_size
        if abs(cells - round(cells)) > 1e-9 or round(cells) < 2:
            raise ValueError(f"cell_size must tile the workspace ({self.workspace:g} m) into at "
                             f"least 2 cells per side, got cell_size={self.cell_size!r}")
        if self.reward_code not in REWARD_CODES:
            raise ValueError(f"reward_code must be one of {REWARD_CODES} (Tables 5.1, 5.4, "
                             f"5.5), got {self.reward_code!r}")
        if self.max_steps is not None:
            validate.integer("max_steps", self.max_steps, 1)
        validate.integer("state_capacity", self.state_capacity, 1)
        validate.positive("robot_speed", self.robot_speed)
        validate.positive("robot_max_force", self.robot_max_force)
        validate.positive("dt", self.dt)
        validate.integer("n_control", self.n_control, 4)
        validate.integer("hose_corners", self.hose_corners, 1)
        if not 0 < self.max_turn_deg <= 180:
            raise ValueError(f"max_turn_deg must lie in (0, 180], got {self.max_turn_deg!r}")
        validate.positive("corner_radius", self.corner_radius)
        if not 0 <= self.attach_clearance < 0.5 / self.n_robots:
            raise ValueError(f"attach_clearance must lie in [0, {0.5 / self.n_robots:g}) m "
                             f"(half the spacing of the robots), got {self.attach_clearance!r}")
        validate.positive("distance_unit", self.distance_unit)
        if not 0 <= self.new_configuration_rate <= 1:
            raise ValueError(f"new_configuration_rate must lie in [0, 1], got "
                             f"{self.new_configuration_rate!r}")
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
    def step_limit(self) -> int:
        """The episode step limit in force."""
        if self.max_steps is not None:
            return int(self.max_steps)
        two_robot = THESIS_STEP_LIMITS.get(round(self.cell_size, 9),
                                           max(1, round(15.0 / self.cell_size)))
        return max(1, round(two_robot * self.n_robots / 2))

    @property
    def product_states(self) -> int:
        """Size of the dense product state space (turn, pr_k, V_k for every robot, i, c, pg),
        which is *not* allocated: 16 * 16 * 4 * 16 * 16 * 16 * 2 = 8.4 million for two robots
        at 0.5 m."""
        return self.n_robots * (self.n_cells * 2**N_MOVES) ** self.n_robots * 4 * self.n_cells

    @property
    def move_duration(self) -> float:
        """Duration of one action, s."""
        return self.cell_size / self.robot_speed

    def robot_knots(self, length: float) -> list[float]:
        """Attachment knots u of robots 0 (lead, tip) .. n-1 for a hose of rest ``length``."""
        n = self.n_robots
        return [length * (n - r) / n for r in range(n)]

    def replace(self, **changes) -> TeamConfig:
        """A copy with some fields changed (validated again)."""
        return TeamConfig(**{**asdict(self), **changes})


# --- rewards (Tables 5.4–5.5) ---------------------------------------------------------------

def spacing_ratio(lead, middle, source=(0.0, 0.0)) -> float:
    """g(pr1, pr2) = max(|r1|, |r2|) of Tables 5.4–5.5, with
    r1 = d(pr1, pr2) / d(pr2, (0, 0)) (∞ if d(pr2, (0, 0)) = 0) and
    r2 = d(pr2, (0, 0)) / d(pr1, pr2) (∞ if d(pr1, pr2) = 0).

    g >= 1, and g = 1 when the middle robot is as far from the source as from the lead robot.
    """
    lead, middle, source = (np.asarray(p, dtype=float) for p in (lead, middle, source))
    outer = float(np.linalg.norm(lead - middle))
    inner = float(np.linalg.norm(middle - source))
    r1 = outer / inner if inner != 0 else math.inf
    r2 = inner / outer if outer != 0 else math.inf
    return max(abs(r1), abs(r2))


def team_spacing_ratio(robots, source=(0.0, 0.0)) -> float:
    """g for a team: the largest :func:`spacing_ratio` over consecutive triples of the chain
    lead, robot 2, ..., robot n, source. For two robots it is exactly the thesis's g(pr1, pr2);
    for more robots this extension is our choice."""
    chain = [np.asarray(p, dtype=float) for p in robots] + [np.asarray(source, dtype=float)]
    if len(chain) < 3:
        raise ValueError("team_spacing_ratio needs at least two robots")
    return max(spacing_ratio(chain[k], chain[k + 1], chain[k + 2])
               for k in range(len(chain) - 2))


TEAM_REWARD_TERMS = {200: (20.0, False), 210: (20.0, True), 220: (70.0, True)}
"""(numerator of the spacing term, whether o(Vr1, Vr2) is added) of systems 200, 210, 220."""


def team_reward(code: int, outcome: str, distance: float, i: int = 0, c: int = 0,
                spacing: float = 1.0, collision_flags: int = 0) -> float:
    """Immediate reward of reaching a state of class ``outcome`` (``"goal"``, ``"failure"``,
    ``"inconclusive"``) under system ``code``.

    Parameters
    ----------
    code
        10..90: Table 5.1 applied to the lead robot (``spacing`` and ``collision_flags`` are
        ignored); 200, 210, 220: Tables 5.4–5.5.
    distance
        d(pr1, pg) in the task's distance unit (cm by default).
    i, c
        The lead robot's binary state variables.
    spacing
        g(pr1, pr2) (:func:`spacing_ratio`), >= 1 or ``math.inf``; the term k/g is 0 at ∞.
    collision_flags
        Σ_i Vr1,i + Σ_i Vr2,i, the number of set V flags over the team.

    Notes
    -----
    Tables 5.4–5.5 as written: +100 on S_G, -100 on S_F, and on S_I
    f = -(d/10 + 10 i + 10 c) + k / g  (+ o(V) for 210 and 220), k = 20 (200, 210) or 70 (220),
    o(Vr1, Vr2) = 5 Σ Vr1,i + 5 Σ Vr2,i. The tables add o with a plus sign, so a predicted
    collision *raises* the reward; we implement the sign as written.
    """
    if code in SINGLE_ROBOT_CODES:
        return single_robot_reward(code, outcome, distance, i, c)
    if code not in TEAM_REWARD_TERMS:
        raise ValueError(f"reward code must be one of {REWARD_CODES}, got {code!r}")
    if outcome == "goal":
        return 100.0
    if outcome == "failure":
        return -100.0
    if outcome != "inconclusive":
        raise ValueError(f"outcome must be 'goal', 'failure' or 'inconclusive', got {outcome!r}")
    numerator, with_flags = TEAM_REWARD_TERMS[code]
    if not spacing >= 1 and not math.isinf(spacing):
        raise ValueError(f"spacing must be >= 1 or inf (g is a max of x and 1/x), got "
                         f"{spacing!r}")
    value = -(distance / 10.0 + 10.0 * int(i) + 10.0 * int(c))
    value += 0.0 if math.isinf(spacing) else numerator / spacing
    if with_flags:
        value += 5.0 * int(collision_flags)
    return float(value)


# --- states --------------------------------------------------------------------------------

class StateCapacityError(RuntimeError):
    """More distinct states were met than the declared ``state_capacity``."""


class StateIndex:
    """Numbers tabular state tuples 0, 1, 2, ... in the order they are first met.

    The agent's Q-table has ``capacity`` rows (the environment's ``Discrete(capacity)``), so only
    states that actually occur take memory; the dense product of §5.8's variables (8.4 million
    for two robots at 0.5 m, 10^11 at 0.2 m) is never allocated. Indices depend on the order of
    visits, so a training and a test environment must share one index (``state_index=``).
    """

    def __init__(self, capacity: int):
        validate.integer("capacity", capacity, 1)
        self.capacity = int(capacity)
        self._index: dict[tuple, int] = {}
        self._tuples: list[tuple] = []

    def __len__(self) -> int:
        return len(self._tuples)

    def __contains__(self, state: tuple) -> bool:
        return state in self._index

    def index(self, state: tuple) -> int:
        """The index of ``state``, numbering it now if it is new; raises
        :class:`StateCapacityError` when a new state would exceed the capacity."""
        found = self._index.get(state)
        if found is not None:
            return found
        if len(self._tuples) >= self.capacity:
            raise StateCapacityError(
                f"more than state_capacity={self.capacity:,} distinct states visited; raise "
                "TeamConfig.state_capacity (the Q-table has one row per state)")
        self._index[state] = len(self._tuples)
        self._tuples.append(state)
        return self._index[state]

    def state(self, index: int) -> tuple:
        """The state tuple numbered ``index``."""
        if not 0 <= int(index) < len(self._tuples):
            raise ValueError(f"state index must lie in [0, {len(self._tuples)}), got {index!r}")
        return self._tuples[int(index)]


@njit(cache=True)
def _robot_flags(poly, a, b, rx, ry, cell, steps, n_moves):
    """V: bit k set where robot (rx, ry)'s one-cell path of action k meets the hose segments
    [0, a) or [b, m) (the segments near its attachment excluded)."""
    m = poly.shape[0] - 1
    v = 0
    for k in range(n_moves):
        tx = rx + cell * steps[k, 0]
        ty = ry + cell * steps[k, 1]
        if _segment_hits_polyline(rx, ry, tx, ty, poly, 0, a) or \
                _segment_hits_polyline(rx, ry, tx, ty, poly, b, m):
            v |= 1 << k
    return v


@njit(cache=True)
def _lead_flags(poly, a, rx, ry, gx, gy):
    """(i, c) of the lead robot (at the tip: hose segments [0, a) only)."""
    if a <= 0:
        return 0, 0
    i = 1 if _segment_hits_polyline(rx, ry, gx, gy, poly, 0, a) else 0
    c = 1 if _box_hits_polyline(min(rx, gx), min(ry, gy), max(rx, gx), max(ry, gy), poly, 0,
                                a - 1) else 0
    return i, c


class HoseTeamEnv(gym.Env):
    """## Description

    A hose whose source is fixed in the middle of a 2 x 2 m workspace is carried by
    ``n_robots`` robots (thesis §5.8: two, at the tip and at the middle; robot r holds the
    hose at u = (n - r) L / n). The team must bring the tip (held by the lead robot, r1) to
    the goal's cell. The hose is the GEDS model of chapter 2, simulated during every move
    with every robot an attachment constraint.

    ## Action Space

    ``Discrete(5)``: 0 North, 1 South, 2 East, 3 West, 4 None, applied by the robot whose
    turn it is; the turns go round robin (§5.8): robot ``k`` acts at steps ``t ≡ k mod n``
    (``info["robot"]``). A move is one cell in ``cell_size / robot_speed`` seconds while the
    other robots hold their positions; None holds every robot still for as long (the hose
    keeps relaxing).

    ## Observation Space

    ``Discrete(state_capacity)``: the index of the state tuple, numbered on first visit
    (:class:`StateIndex`). The tuple is §5.8's X = (pr1, i, c, Vr1, pr2, Vr2, pg), extended to
    n robots, **preceded by the turn**:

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
    the hose, which is also the failure it predicts.

    ## Rewards

    :func:`team_reward`: Tables 5.4–5.5 (200, 210, 220) or Table 5.1 applied to the lead robot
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

    ``config`` (:class:`TeamConfig`) or its fields as keywords (``n_robots``, ``cell_size``,
    ``reward_code``, ...), ``hose_params``, ``state_pool``, ``state_index`` (share one
    :class:`StateIndex` between training and test environments) and ``render_mode``.

    ## TRQ-learning

    ``deterministic = True`` (knowingly: the tabular state does not fix the hose's shape), and
    :meth:`restore_state` loads the first physical configuration observed in a state (its
    representative), turn included.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}
    deterministic = True

    def __init__(self, config: TeamConfig | None = None, *, hose_params: HoseParams | None = None,
                 state_pool: bool = False, state_index: StateIndex | None = None,
                 render_mode: str | None = None, **fields):
        super().__init__()
        if config is None:
            config = TeamConfig(**fields)
        elif fields:
            if not isinstance(config, TeamConfig):
                raise ValueError(f"config must be a TeamConfig, got {type(config).__name__}")
            config = config.replace(**fields)
        if not isinstance(config, TeamConfig):
            raise ValueError(f"config must be a TeamConfig, got {type(config).__name__}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if state_index is None:
            state_index = StateIndex(config.state_capacity)
        elif not isinstance(state_index, StateIndex) or \
                state_index.capacity != config.state_capacity:
            raise ValueError("state_index must be a StateIndex with capacity "
                             f"state_capacity={config.state_capacity}")
        self.config = config
        self.n_robots = config.n_robots
        self.hose_params = HoseParams() if hose_params is None else hose_params
        self.state_pool = bool(state_pool)
        self.state_index = state_index
        self.render_mode = render_mode
        self.observation_space = spaces.Discrete(config.state_capacity)
        self.action_space = spaces.Discrete(len(TEAM_ACTIONS))
        solver = SolverParams(n_control=config.n_control, dt=config.dt)
        length = self.hose_params.length
        self.robot_knots = np.array(config.robot_knots(length))
        self.hose = Hose.straight(self.hose_params, solver, robot_knots=self.robot_knots)
        self._n_source_rows = self.hose.targets.size - 2 * self.n_robots
        self._polyline_basis = bspline.basis_matrix(self.hose.knots,
                                                    np.linspace(0.0, length, N_POLYLINE))
        self._greville = bspline.greville_abscissae(self.hose.knots)
        self._interpolation = np.linalg.inv(bspline.basis_matrix(self.hose.knots,
                                                                 self._greville))
        self._ranges = self._perception_ranges(length)
        self._n_move_steps = max(1, math.ceil(config.move_duration / config.dt - 1e-9))
        self._steps_array = np.array(TEAM_ACTION_STEPS)
        self.pool: list[dict] = []
        self.representatives: dict[int, dict] = {}
        self.robots = np.zeros((self.n_robots, 2))
        self.goal = np.zeros(2)
        self.turn = 0
        self.steps = 0
        self.variables: dict = {}
        self.state = 0
        self.trajectory: list[np.ndarray] = []

    def _perception_ranges(self, length) -> list[tuple[int, int]]:
        """Per robot, the polyline segments [0, a) and [b, m) outside its attachment zone."""
        m = N_POLYLINE - 1
        spacing = length / m
        ranges = []
        for u in self.robot_knots:
            a = max(0, math.floor((u - self.config.attach_clearance) / spacing + 1e-9))
            b = min(m, math.ceil((u + self.config.attach_clearance) / spacing - 1e-9))
            ranges.append((a, b if b > a else m))
        return ranges

    # ------------------------------------------------------------------ configurations
    def polyline(self) -> np.ndarray:
        """The hose as ``N_POLYLINE`` points, m."""
        return self._polyline_basis @ self.hose.control_points

    def cell(self, point) -> int:
        """Cell index ``row * n + col`` of a point (clipped to the workspace)."""
        n, half = self.config.cells_per_side, 0.5 * self.config.workspace
        col = min(n - 1, max(0, int(math.floor((point[0] + half) / self.config.cell_size))))
        row = min(n - 1, max(0, int(math.floor((point[1] + half) / self.config.cell_size))))
        return row * n + col

    def cell_center(self, index: int) -> np.ndarray:
        """Centre of cell ``index``, m."""
        row, col = divmod(int(index), self.config.cells_per_side)
        size, half = self.config.cell_size, 0.5 * self.config.workspace
        return np.array([(col + 0.5) * size - half, (row + 0.5) * size - half])

    def _robots_from_hose(self) -> np.ndarray:
        return self.hose.targets[self._n_source_rows:].reshape(self.n_robots, 2).copy()

    def _lay(self, centerline) -> bool:
        """Lay the hose through a centerline and let it relax; False if the result is invalid."""
        samples = bspline.arc_length_samples(centerline, self._greville / self._greville[-1])
        self.hose.reset_shape(self._interpolation @ samples)
        try:
            self.hose.settle(SETTLE_TIME)
        except SimulationError:
            return False
        self.robots = self._robots_from_hose()
        poly = self.polyline()
        half = 0.5 * self.config.workspace + BOUNDARY_TOLERANCE
        return bool(np.all(np.abs(poly) <= half) and not _self_intersects(poly))

    def new_configuration(self, rng: np.random.Generator) -> None:
        """Algorithm 5.1: a fresh hose, robots on it and a goal (retrying until valid)."""
        cfg = self.config
        length = self.hose_params.length
        for _ in range(1000):
            polyline = random_polyline(rng, length, cfg.hose_corners, cfg.max_turn_deg)
            if not self._lay(rounded_centerline(polyline, cfg.corner_radius)):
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
        self.turn = 0
        self.steps = 0
        self.trajectory = [self.robots.copy()]
        return self._observe()

    def _snapshot(self) -> dict:
        return {"hose": self.hose.get_state(), "robots": self.robots.copy(),
                "goal": self.goal.copy(), "turn": self.turn}

    def _load(self, snapshot: dict) -> None:
        self.hose.set_state(snapshot["hose"])
        self.robots = snapshot["robots"].copy()
        self.goal = snapshot["goal"].copy()
        self.turn = int(snapshot["turn"])

    def perceive(self) -> dict:
        """The state variables of the current configuration (continuous geometry)."""
        poly = self.polyline()
        lead = self.robots[0]
        i, c = _lead_flags(poly, self._ranges[0][0], lead[0], lead[1], self.goal[0],
                           self.goal[1])
        flags = [_robot_flags(poly, a, b, robot[0], robot[1], self.config.cell_size,
                              self._steps_array, N_MOVES)
                 for robot, (a, b) in zip(self.robots, self._ranges, strict=True)]
        return {"turn": self.turn, "pr": [self.cell(r) for r in self.robots], "i": int(i),
                "c": int(c), "V": flags, "pg": self.cell(self.goal)}

    @staticmethod
    def state_tuple(variables: dict) -> tuple:
        """(turn, pr1, i, c, Vr1, pr2, Vr2, ..., prn, Vrn, pg): §5.8's X with the turn first."""
        robots = [variables["pr"][0], variables["i"], variables["c"], variables["V"][0]]
        for cell, flags in zip(variables["pr"][1:], variables["V"][1:], strict=True):
            robots += [cell, flags]
        return (variables["turn"], *robots, variables["pg"])

    def _observe(self) -> int:
        self.variables = self.perceive()
        self.state = self.state_index.index(self.state_tuple(self.variables))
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
        self.trajectory = [self.robots.copy()]
        state = self._observe()
        return state, self._info("inconclusive", "reset", self.turn)

    def step(self, action):
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an integer in [0, {len(TEAM_ACTIONS)}) "
                             f"({', '.join(TEAM_ACTIONS)}), got {action!r}")
        action = int(action)
        cfg = self.config
        robot = self.turn
        targets = self.robots.copy()
        targets[robot] += cfg.cell_size * self._steps_array[action]
        half = 0.5 * cfg.workspace + BOUNDARY_TOLERANCE
        outcome, reason = "inconclusive", ""
        if action < N_MOVES and self.variables["V"][robot] >> action & 1:
            outcome, reason = "failure", f"robot {robot + 1} runs into the hose"
        elif np.any(np.abs(targets[robot]) > half):
            outcome, reason = "failure", f"robot {robot + 1} leaves the workspace"
        else:
            before = self.hose.get_state()
            try:
                move = self.hose.move_robots(targets, cfg.move_duration, self._n_move_steps)
                force = float(np.sqrt(np.max(np.sum(move.robot_forces**2, axis=-1))))
            except SimulationError:
                force = math.inf
            if force > cfg.robot_max_force:  # the team stalls: the hose stays as it was
                self.hose.set_state(before)
                outcome, reason = "failure", "infeasible move (robot force above its limit)"
            else:
                self.robots = targets
                poly = self.polyline()
                if np.any(np.abs(poly) > half):
                    outcome, reason = "failure", "hose leaves the workspace"
                elif _self_intersects(poly):
                    outcome, reason = "failure", "hose crosses itself"
                elif self.cell(self.robots[0]) == self.cell(self.goal):
                    outcome, reason = "goal", "tip in the goal cell"
        self.steps += 1
        self.turn = (self.turn + 1) % self.n_robots
        self.trajectory.append(self.robots.copy())
        state = self._observe()
        if outcome == "inconclusive" and self.state_pool:
            self._add_to_pool()
        r = self.reward(outcome)
        terminated = outcome != "inconclusive"
        truncated = not terminated and self.steps >= cfg.step_limit
        return state, r, terminated, truncated, self._info(outcome, reason, robot)

    def reward(self, outcome: str) -> float:
        """The team's reward for reaching the current configuration with ``outcome``."""
        cfg = self.config
        distance = float(np.linalg.norm(self.robots[0] - self.goal)) / cfg.distance_unit
        spacing = team_spacing_ratio(self.robots) if self.n_robots >= 2 else math.inf
        flags = sum(bin(v).count("1") for v in self.variables["V"])
        return team_reward(cfg.reward_code, outcome, distance, self.variables["i"],
                           self.variables["c"], spacing, flags)

    def _add_to_pool(self) -> None:
        if len(self.pool) < self.config.pool_size:
            self.pool.append(self._snapshot())
        else:
            self.pool[int(self.np_random.integers(len(self.pool)))] = self._snapshot()

    def _info(self, outcome: str, reason: str, robot: int) -> dict:
        return {"outcome": outcome, "reason": reason, "steps": self.steps, "robot": robot,
                "variables": {**self.variables, "pr": list(self.variables["pr"]),
                              "V": list(self.variables["V"])}}

    # ------------------------------------------------------------------ TRQ support
    def restore_state(self, state: int) -> None:
        """Put the simulator into the representative configuration of ``state`` (the first one
        observed in it, turn included); raises ``KeyError`` for a state never observed."""
        self._load(self.representatives[int(state)])
        self._observe()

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
        self.draw(fig.add_subplot())
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    def draw(self, ax, trajectory: bool = True) -> None:
        """Draw the grid, goal cell, hose, robots (lead in orange) and their paths on ``ax``."""
        from matplotlib.patches import Rectangle

        half, size = 0.5 * self.config.workspace, self.config.cell_size
        for t in np.linspace(-half, half, self.config.cells_per_side + 1):
            ax.axhline(t, color="0.85", lw=0.6)
            ax.axvline(t, color="0.85", lw=0.6)
        corner = self.cell_center(self.cell(self.goal)) - size / 2
        ax.add_patch(Rectangle(tuple(corner), size, size, color="#b2f2bb", alpha=0.8, zorder=0))
        ax.plot(*self.polyline().T, color="#1f3b73", lw=2.5)
        ax.plot(0, 0, "ks", ms=6)
        path = np.array(self.trajectory)
        for r in range(self.n_robots):
            colour = ROBOT_COLOURS[r % len(ROBOT_COLOURS)]
            if trajectory and len(path) > 1:
                ax.plot(*path[:, r].T, ":", color=colour, lw=1)
            ax.plot(*self.robots[r], "o", color=colour, ms=9 if r == 0 else 7)
        ax.plot(*self.goal, "*", color="#2b8a3e", ms=13)
        ax.set_xlim(-half, half)
        ax.set_ylim(-half, half)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")


ROBOT_COLOURS = ("#d9480f", "#7048e8", "#0c8599", "#e8590c")
"""Colours of robots 1 (lead), 2, 3, 4 in drawings."""


def register() -> None:
    """Register ``hosekit/HoseDeployTeam-v0`` with Gymnasium (idempotent)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="hosekit.deploy.team:HoseTeamEnv")


register()

__all__ = ["ENV_ID", "REWARD_CODES", "TEAM_ACTIONS", "TEAM_REWARD_CODES", "HoseTeamEnv",
           "StateCapacityError", "StateIndex", "TeamConfig", "spacing_ratio",
           "team_reward", "team_spacing_ratio"]
