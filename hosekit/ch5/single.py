"""The train/test protocol of thesis §5.3–5.7 on the hose-deployment task, as sweep jobs.

One training run is a :class:`DeployRun` (task fields, algorithm, episodes and protocol).
:func:`train_and_test` is the module-level job function that :func:`hosekit.sweeps.run_sweep`
calls as ``train_and_test(config, rng)``:

1. train with ε-greedy (ε = 0.2, γ = 0.9, α = 1: the deterministic-world setting of §5.3) on a
   training environment whose pool of initial states grows with the states met while learning
   (§5.6);
2. every ``test_every`` training episodes (thesis: 1000), ``n_curve_tests`` greedy test
   episodes (thesis: 100) on a separate test environment (no pool, Algorithm 5.1 configurations
   only) give one point of the learning curve (success, failure, inconclusive; Figs. 5.4, 5.10);
3. a final validation of ``n_validation`` greedy episodes (thesis: 1000, Table 5.3) from a third,
   independent seed stream;
4. for TRQ-learning, :meth:`HoseDeployEnv.transition_mismatch`: how often a cached transition
   T(s, a) differs from a fresh simulation of ``a`` from another physical configuration of ``s``
   (the determinism assumption of §4.6 measured).

The job returns a small picklable :class:`dict` (see :func:`train_and_test`). Seeds: the job's
generator is split once, visibly, into three independent ``SeedSequence`` children (training,
learning-curve tests, validation), so the test initial states never follow the training ones.

:func:`results_frame` turns a sweep into one row per job, :func:`summarise` into means with
confidence intervals over seeds (:func:`mean_ci`, Student t) or, for one seed, a Wilson interval
on the pooled test episodes (:func:`wilson_interval`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pandas as pd

from hosekit import sweeps, validate
from hosekit.agents import make_agent
from hosekit.deploy.env import HoseDeployEnv
from hosekit.deploy.rewards import DISTANCE_FREE
from hosekit.deploy.settings import ACTION_STEPS, ACTIONS, REWARD_CODES, TaskConfig
from hosekit.experiment import protocol
from hosekit.experiment.protocol import (  # noqa: F401 (re-exported for the notebooks)
    ALGORITHM_LABELS,
    OUTCOMES,
    LearningRun,
    check_common_parameters,
    greedy_outcomes,
    notebook_base,
    summarise,
    tag_rows,
    train_within,
)
from hosekit.stats import mean_ci, rate_ci, wilson_interval  # noqa: F401 (used by notebooks)


@dataclass(frozen=True)
class DeployRun(LearningRun):
    """One training run of chapter 5 (§5.3–5.7): the single-robot task, the hose, the
    algorithm, the training length and the test protocol."""

    task_class: ClassVar[type] = TaskConfig

    task: TaskConfig = None
    """The task (:class:`~hosekit.deploy.settings.TaskConfig`); None = its defaults."""
    test_every: int = 1000
    """Training episodes between two learning-curve points, episodes; thesis §5.3 (1000)."""
    n_curve_tests: int = 100
    """Greedy test episodes per learning-curve point, episodes; thesis §5.3 (100); 0 = no
    learning curve (a run whose curve nothing draws: validation only)."""
    mismatch_samples: int = 200
    """Cached (s, a) pairs re-simulated to measure TRQ's determinism, pairs; our choice."""

    def __post_init__(self):
        super().__post_init__()
        validate.integer("test_every", self.test_every, 1)
        validate.integer("n_curve_tests", self.n_curve_tests, 0)
        validate.integer("mismatch_samples", self.mismatch_samples, 0)

    @property
    def label(self) -> str:
        """Short text naming the run, e.g. ``X1 r10 0.5 m TRQ``."""
        return (f"{self.state_model} r{self.reward_code} {self.cell_size:g} m "
                f"{ALGORITHM_LABELS[self.algorithm].replace('-learning', '')}")


# --- greedy testing ---------------------------------------------------------------------------

def greedy_episode(env: HoseDeployEnv, policy: np.ndarray, seed: int) -> dict:
    """One greedy episode recorded for drawing (Figs. 5.2–5.3): :func:`protocol.greedy_episode`
    with the robot's positions as ``(steps + 1, 2)`` and the actions as names."""
    episode = protocol.greedy_episode(env, policy, seed)
    episode["robots"] = episode["robots"][:, 0]
    episode["actions"] = [name for _, name in episode["actions"]]
    return episode


def lattice_reachable(env: HoseDeployEnv) -> bool:
    """Whether the goal's cell holds a point the robot can reach by whole-cell moves from its
    current position without the tip going farther from the source than the hose's length (a
    necessary condition for success, ignoring collisions and forces)."""
    cell = env.config.cell_size
    n = env.config.cells_per_side
    half = 0.5 * env.config.workspace
    goal_cell = env.perception.cell(env.goal)
    offsets = np.arange(-n, n + 1) * cell
    points = env.robot + np.stack(np.meshgrid(offsets, offsets), axis=-1).reshape(-1, 2)
    points = points[np.all(np.abs(points) <= half, axis=1)
                    & (np.linalg.norm(points, axis=1) <= env.hose_params.length)]
    return any(env.perception.cell(p) == goal_cell for p in points)


def reference_outcomes(env: HoseDeployEnv, n_episodes: int, seed) -> dict:
    """A hand-written reference controller (our choice, not in the thesis), to gauge how hard
    the task is: each step takes the action that brings the robot closest to the goal among
    those whose V flag is clear (any action if all are flagged). Returns the counts of
    :func:`greedy_outcomes` plus ``reachable``, the episodes whose goal passes
    :func:`lattice_reachable` at the start."""
    steps = env.config.cell_size * np.array(ACTION_STEPS)
    seeds = np.random.default_rng(seed).integers(0, 2**63 - 1, size=n_episodes)
    counts = dict.fromkeys(OUTCOMES, 0)
    counts["reachable"] = 0
    reasons: dict[str, int] = {}
    for episode_seed in seeds:
        env.reset(seed=int(episode_seed))
        counts["reachable"] += lattice_reachable(env)
        for _ in range(env.config.step_limit):
            flags = np.array([env.variables["V"] >> a & 1 for a in range(len(ACTIONS))])
            distance = np.linalg.norm(env.robot + steps - env.goal, axis=1) + 100.0 * flags
            _, _, terminated, truncated, info = env.step(int(np.argmin(distance)))
            if terminated or truncated:
                break
        counts[info["outcome"]] += 1
        if info["outcome"] == "failure":
            reasons[info["reason"]] = reasons.get(info["reason"], 0) + 1
    counts["reasons"] = reasons
    return counts


# --- the job ----------------------------------------------------------------------------------

def sensitivity_configs(base: DeployRun, forces, moduli) -> list[DeployRun]:
    """``base`` with the robot's force limit and the hose's Young's modulus varied (our study
    of two values the thesis leaves unstated), one run per pair; no learning curve (the study
    reports validation only)."""
    return [base.replace(robot_max_force=float(force), youngs_modulus=float(modulus),
                         n_curve_tests=0)
            for force in forces for modulus in moduli]


SENSITIVITY_VALUES = {
    "smoke": ((10.0, 100.0), (5.0e6,)),
    "quick": ((10.0, 25.0, 100.0), (5.0e6, 1.0e6)),
    "full": ((10.0, 25.0, 100.0), (5.0e6, 1.0e6)),
}
"""Robot force limits (N) and Young's moduli (Pa) of the force and stiffness study per profile
(our choice; the physical reading only)."""


def job_streams(rng: np.random.Generator) -> list[np.random.SeedSequence]:
    """The four streams of a :func:`train_and_test` job drawn from its generator: training,
    learning-curve tests, validation and TRQ's determinism sample."""
    return sweeps.job_streams(rng, 4)


def train_blocks(config: DeployRun, agent, train_env, after_block=None) -> None:
    """Train ``agent`` on ``train_env`` for ``config.n_episodes`` episodes in blocks of
    ``config.test_every`` (stopping at ``config.call_budget`` simulator calls, if set:
    :func:`hosekit.experiment.train_within`), calling ``after_block()`` after each block (a
    learning-curve point)."""
    spent = False
    while agent.counters.episodes < config.n_episodes and not spent:
        block = min(config.test_every, config.n_episodes - agent.counters.episodes)
        spent = train_within(agent, train_env, block, config.call_budget, deterministic=True,
                             progress=False)
        if after_block is not None:
            after_block()


def train_and_test(config: DeployRun, rng: np.random.Generator) -> dict:
    """Train one agent by the protocol of §5.3/§5.6 and test it; the job of a sweep.

    Returns a dict of plain values: ``episodes``; validation ``success``, ``failure``,
    ``inconclusive`` (rates in [0, 1], summing to 1) and ``n_validation``; ``curve`` (a dict of
    lists: ``episodes``, ``success``, ``failure``, ``inconclusive``, ``env_steps``,
    ``wall_time_s`` after each block of ``test_every`` episodes, starting at 0); the training
    counters ``env_steps`` (simulator calls), ``env_resets``, ``cache_hits``, ``restores``,
    ``cache_fraction``, ``agent_steps``; ``train_time_s`` (training wall time) and
    ``job_time_s`` (everything, tests included); ``states_visited`` (states the training
    simulator observed); ``unseen_decision_fraction`` (validation steps taken from states
    training never observed, where the greedy action is a default); ``mismatch_fraction`` and
    ``mismatch_compared`` (TRQ only, else NaN and 0); ``policy`` (the greedy policy, int8);
    ``validation_starts`` (the initial states of the first 16 validation episodes: they depend
    on the job's seed only, not on training); ``failure_reasons`` (fraction of the validation
    episodes failing for each reason); ``refused_moves`` (moves refused at the strain cap per
    validation episode, the episode going on: thesis reading) and ``refused_episodes`` (the
    share of validation episodes with one).
    """
    if not isinstance(config, DeployRun):
        raise ValueError(f"config must be a DeployRun, got {type(config).__name__}")
    tic = time.perf_counter()
    train_seed, curve_seed, validation_seed, mismatch_seed = job_streams(rng)
    task = config.task
    train_env = HoseDeployEnv(task, hose_params=config.hose, state_pool=True)
    test_env = HoseDeployEnv(task, hose_params=config.hose, state_pool=False)
    agent = make_agent(config.algorithm, train_env, config.settings(),
                       rng=np.random.default_rng(train_seed))
    curve_rng = np.random.default_rng(curve_seed)

    curve = {name: [] for name in ("episodes", "success", "failure", "inconclusive",
                                   "env_steps", "agent_steps", "wall_time_s")}

    def curve_point():
        if config.n_curve_tests == 0:
            return
        counts = greedy_outcomes(test_env, agent.greedy_policy(), config.n_curve_tests,
                                 curve_rng.integers(0, 2**63 - 1))
        curve["episodes"].append(agent.counters.episodes)
        for outcome, key in zip(OUTCOMES, ("success", "failure", "inconclusive"), strict=True):
            curve[key].append(counts[outcome] / config.n_curve_tests)
        curve["env_steps"].append(agent.counters.env_steps)
        curve["agent_steps"].append(agent.counters.agent_steps)
        curve["wall_time_s"].append(agent.counters.wall_time_s)

    curve_point()
    train_blocks(config, agent, train_env, curve_point)

    policy = agent.greedy_policy()
    known = np.zeros(task.n_states, dtype=bool)
    known[list(train_env.representatives)] = True
    counts = greedy_outcomes(test_env, policy, config.n_validation, validation_seed, known)
    mismatch = {"compared": 0, "without_alternative": 0, "mismatch_fraction": math.nan}
    if config.algorithm == "trq" and config.mismatch_samples > 0:
        mismatch = train_env.transition_mismatch(agent.next_state,
                                                 np.random.default_rng(mismatch_seed),
                                                 config.mismatch_samples)
    counters = agent.counters
    return {
        "episodes": counters.episodes,
        "success": counts["goal"] / config.n_validation,
        "failure": counts["failure"] / config.n_validation,
        "inconclusive": counts["inconclusive"] / config.n_validation,
        "n_validation": config.n_validation,
        "curve": curve,
        "env_steps": counters.env_steps,
        "env_resets": counters.env_resets,
        "cache_hits": counters.cache_hits,
        "restores": counters.restores,
        "agent_steps": counters.agent_steps,
        "cache_fraction": counters.cache_fraction,
        "train_time_s": counters.wall_time_s,
        "job_time_s": time.perf_counter() - tic,
        "states_visited": int(known.sum()),
        "unseen_decision_fraction": counts["unseen_decisions"] / max(counts["steps"], 1),
        "pool_size": len(train_env.pool),
        "mismatch_fraction": float(mismatch["mismatch_fraction"]),
        "mismatch_compared": int(mismatch["compared"]),
        "mismatch_without_alternative": int(mismatch.get("without_alternative", 0)),
        "policy": policy.astype(np.int8),
        "validation_starts": tuple(counts["initial_states"][:16]),
        "failure_reasons": {reason: k / config.n_validation
                            for reason, k in sorted(counts["reasons"].items())},
        "refused_moves": counts["refused"] / config.n_validation,
        "refused_episodes": counts["refused_episodes"] / config.n_validation,
    }


# --- tables from sweeps -----------------------------------------------------------------------

CONFIG_COLUMNS = ("cell_size", "state_model", "reward_code", "algorithm", "n_episodes")
SCALAR_COLUMNS = ("episodes", "success", "failure", "inconclusive", "n_validation", "env_steps",
                  "env_resets", "cache_hits", "restores", "agent_steps", "cache_fraction",
                  "train_time_s", "job_time_s", "states_visited", "unseen_decision_fraction",
                  "pool_size",
                  "mismatch_fraction", "mismatch_compared", "refused_moves",
                  "refused_episodes")


def results_frame(sweep) -> pd.DataFrame:
    """One row per finished job of a sweep of :func:`train_and_test`: configuration fields,
    replicate and the scalar results."""
    return protocol.results_frame(sweep, CONFIG_COLUMNS, SCALAR_COLUMNS)


def curves_frame(sweep) -> pd.DataFrame:
    """Learning curves of a sweep in long form: one row per job and curve point."""
    frames = []
    for job, result in sweep.done():
        frame = pd.DataFrame(result["curve"])
        for name in CONFIG_COLUMNS:
            frame[name] = getattr(job.config, name)
        frame["replicate"] = job.replicate
        frames.append(frame)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def reward_ranks(frame: pd.DataFrame, within=("cell_size", "state_model", "algorithm")
                 ) -> pd.DataFrame:
    """Rank of each reward system by validation success (1 = best of the systems run, ties
    averaged) within every combination ``within`` and replicate; one row per reward, replicate
    and combination. The thesis's findings on reward systems (§5.7) are statements about
    these ranks."""
    keys = [*within, "replicate"]
    frame = frame.copy()
    frame["rank"] = frame.groupby(keys)["success"].rank(ascending=False, method="average")
    frame["n_rewards"] = frame.groupby(keys)["success"].transform("size")
    return frame[[*keys, "reward_code", "success", "rank", "n_rewards"]]


def mean_rank_by_seed(ranks: pd.DataFrame, reward_code: int) -> np.ndarray:
    """Per replicate, the mean rank of ``reward_code`` over all combinations (for a CI over
    seeds)."""
    chosen = ranks[ranks["reward_code"] == reward_code]
    return chosen.groupby("replicate")["rank"].mean().to_numpy()


def paired_difference(frame: pd.DataFrame, column: str, axis: str, value, baseline,
                      match=("cell_size", "reward_code", "algorithm", "replicate")
                      ) -> np.ndarray:
    """Per replicate, the mean over matched combinations of ``column`` at ``axis == value``
    minus at ``axis == baseline`` (for example the success of X1 minus that of X0 for the same
    reward, cell size, algorithm and seed)."""
    match = list(match)
    left = frame[frame[axis] == value].set_index(match)[column]
    right = frame[frame[axis] == baseline].set_index(match)[column]
    difference = (left - right).dropna()
    if difference.empty:
        return np.zeros(0)
    return difference.groupby(level="replicate").mean().to_numpy()


def design_tree(configs) -> dict:
    """The experimental design of Figs. 5.5–5.6 read from a sweep's own configurations: a
    nested dict state model (with the algorithm, and α where it is not 1) → cell size → sorted
    reward codes."""
    tree: dict = {}
    for config in configs:
        step = "" if config.alpha == 1 else f", α = {config.alpha:g}"
        name = f"{config.state_model} ({ALGORITHM_LABELS[config.algorithm]}{step})"
        branch = tree.setdefault(name, {})
        rewards = branch.setdefault(f"{config.cell_size:g} m", [])
        if config.reward_code not in rewards:
            rewards.append(config.reward_code)
    for branch in tree.values():
        for rewards in branch.values():
            rewards.sort()
    return tree


# --- the thesis's numbers and the study plan --------------------------------------------------

THESIS_TABLE_5_2 = {  # thousands of training episodes; None where the thesis ran nothing
    ("X0", 0.5): (6410, 6410, 6070, 4530, 7330, 22650, 23290, 34490, 37970),
    ("X0", 0.2): (1740, 460, 1900, 780, 2260, 1010, 1090, 2350, 2810),
    ("Xc", 0.5): (5920, 6490, 6700, 4440, 7540, 20470, 20450, 31270, 36430),
    ("Xc", 0.2): (1410, 370, 1510, 650, 1660, 750, 620, 1940, 1980),
    ("XP", 0.5): (9830, 10260, 12360, 12480, 22620, None, None, None, None),
}
"""Table 5.2: training episodes (thousands) per state model, cell size (m) and reward system
10, 20, ..., 90 (the thesis writes 6.410 for 6,410 thousand)."""

THESIS_TABLE_5_3 = {
    "X0": {"algorithm": "q_learning", "episodes_k": 76_000, "time_ks": 623, "success": 0.73,
           "failure": 0.263, "inconclusive": 0.007},
    "X1": {"algorithm": "trq", "episodes_k": 17_390, "time_ks": 21, "success": 0.79,
           "failure": 0.19, "inconclusive": 0.02},
    "X2": {"algorithm": "trq", "episodes_k": 14_260, "time_ks": 18, "success": 0.92,
           "failure": 0.08, "inconclusive": 0.0},
}
"""Table 5.3 (reward system 10, 0.5 m, 10 steps): training episodes (thousands), compute time
(thousands of seconds) and validation rates."""


@dataclass(frozen=True)
class StudySize:
    """How much of chapter 5 a profile runs (every field is our choice unless it says thesis)."""

    table_episodes: int
    """Training episodes of each Table 5.3 run; 0 = the thesis's own counts (Table 5.3)."""
    sweep_episodes: int
    """Training episodes of each reward-sweep run; 0 = the thesis's counts (Table 5.2; 10^7
    where it gives none)."""
    test_every: int
    """Training episodes between learning-curve points (thesis: 1000)."""
    n_curve_tests: int
    """Greedy test episodes per learning-curve point of the Table 5.3 runs (thesis: 100)."""
    sweep_curve_tests: int
    """Greedy test episodes per learning-curve point of the sweep runs (thesis: 100; 0: no
    curve, as no figure draws one)."""
    n_validation: int
    """Validation episodes of each Table 5.3 run (thesis: 1000)."""
    sweep_validation: int
    """Validation episodes of each sweep run (thesis Figs. 5.8–5.9: 100)."""
    n_seeds: int
    """Independent runs (seeds) of every sweep configuration (the thesis: one)."""
    table_seeds: int
    """Independent runs (seeds) of every Table 5.3 configuration (the thesis: one)."""
    models_coarse: tuple[str, ...]
    """State models swept over the 9 rewards at 0.5 m (thesis Fig. 5.13: four)."""
    models_fine: tuple[str, ...]
    """State models swept at 0.2 m (thesis Figs. 5.11–5.12: X0, Xc)."""
    rewards_fine: tuple[int, ...]
    """Reward systems run at 0.2 m (thesis: all nine)."""
    trq_episodes: int = 0
    """Training episodes of the TRQ runs of Table 5.3 when they differ from ``table_episodes``
    (0: the same): long enough for the test curve to level off."""
    trq_test_every: int = 0
    """Training episodes between learning-curve points of the TRQ runs of Table 5.3 (0:
    ``test_every``)."""
    diagnostic_models: tuple[str, ...] = ("X0", "X1")
    """State models of the α = 0.1 diagnostic runs (our choice)."""
    diagnostic_seeds: int = 0
    """Independent runs (seeds) of every diagnostic configuration (0: ``table_seeds``)."""
    sensitivity_seeds: int = 3
    """Independent runs (seeds) of every force-and-stiffness configuration (our choice)."""
    n_ceiling: int = 400
    """Fresh configurations searched by the ceiling planner per reading and cell size."""
    tabular_samples: int = 10_000
    """Random episodes the empirical MDP (its policy: an estimate, not a bound) is counted
    from, per state model (:mod:`hosekit.experiment.tabular_ceiling`; our choice: within about
    3 points of 40,000)."""

    @property
    def n_diagnostic_seeds(self) -> int:
        """Seeds of every diagnostic configuration."""
        return self.diagnostic_seeds or self.table_seeds

    def with_seeds(self, n_seeds: int) -> StudySize:
        """This size with ``n_seeds`` seeds for every configuration (the notebooks'
        ``n_seeds`` parameter; 0 keeps the profile's own)."""
        if n_seeds <= 0:
            return self
        return dataclasses.replace(self, n_seeds=n_seeds, table_seeds=n_seeds,
                                   diagnostic_seeds=n_seeds, sensitivity_seeds=n_seeds)


STUDY_SIZES = {
    "smoke": StudySize(table_episodes=40, sweep_episodes=20, test_every=20, n_curve_tests=5,
                       sweep_curve_tests=2, n_validation=10, sweep_validation=5, n_seeds=2,
                       table_seeds=2,
                       models_coarse=("X0", "X1"), models_fine=("X0",), rewards_fine=(10,),
                       sensitivity_seeds=2, n_ceiling=3, tabular_samples=30),
    "quick": StudySize(table_episodes=8000, sweep_episodes=600, test_every=1000,
                       n_curve_tests=100, sweep_curve_tests=0, n_validation=1000,
                       sweep_validation=100, n_seeds=3, table_seeds=5,
                       models_coarse=("X0", "Xc", "X1"),
                       models_fine=("X0", "Xc"), rewards_fine=(10, 50, 90),
                       trq_episodes=20_000, trq_test_every=2000, diagnostic_models=("X0",),
                       diagnostic_seeds=3, n_ceiling=400),
    "full": StudySize(table_episodes=0, sweep_episodes=0, test_every=1000, n_curve_tests=100,
                      sweep_curve_tests=100, n_validation=1000, sweep_validation=100, n_seeds=5,
                      table_seeds=5, models_coarse=("X0", "Xc", "XP", "X1", "X2"),
                      models_fine=("X0", "Xc"),
                      rewards_fine=REWARD_CODES, n_ceiling=1000, tabular_samples=40_000),
}
"""Run sizes of the chapter 5 notebook per profile (``full`` is the thesis's scale)."""


def table_5_3_configs(size: StudySize, base: DeployRun | None = None) -> list[DeployRun]:
    """The three runs of Table 5.3 (reward 10, 0.5 m): X0 with Q-learning, X1 and X2 with
    TRQ-learning; plus X0 with TRQ-learning, the paired comparison of the two algorithms.
    ``base`` carries the reading and the physical values (default: :class:`DeployRun`'s)."""
    base = DeployRun() if base is None else base
    configs = []
    for model, algorithm in (("X0", "q_learning"), ("X1", "trq"), ("X2", "trq"),
                             ("X0", "trq")):
        episodes = size.table_episodes or 1000 * THESIS_TABLE_5_3[model]["episodes_k"]
        test_every = size.test_every
        if algorithm == "trq":
            episodes = size.trq_episodes or episodes
            test_every = size.trq_test_every or test_every
        configs.append(base.replace(state_model=model, algorithm=algorithm, reward_code=10,
                                    n_episodes=episodes, test_every=test_every,
                                    n_curve_tests=size.n_curve_tests,
                                    n_validation=size.n_validation))
    return configs


def sweep_configs(size: StudySize, base: DeployRun | None = None) -> list[DeployRun]:
    """The reward sweep of §5.4–5.5 and §5.7 with Q-learning: every reward system for each of
    ``models_coarse`` at 0.5 m, and ``rewards_fine`` for each of ``models_fine`` at 0.2 m."""
    base = DeployRun() if base is None else base
    cases = [(model, 0.5, code) for model in size.models_coarse for code in REWARD_CODES]
    cases += [(model, 0.2, code) for model in size.models_fine for code in size.rewards_fine]
    configs = []
    for model, cell, code in cases:
        episodes = size.sweep_episodes
        if not episodes:
            thesis = THESIS_TABLE_5_2.get((model, cell))
            k = thesis[REWARD_CODES.index(code)] if thesis else None
            episodes = 1000 * k if k else 10_000_000
        configs.append(base.replace(cell_size=cell, state_model=model, reward_code=code,
                                    algorithm="q_learning", n_episodes=episodes,
                                    test_every=max(size.test_every, episodes // 20),
                                    n_curve_tests=size.sweep_curve_tests,
                                    n_validation=size.sweep_validation, mismatch_samples=0))
    return configs


def cell_reading_configs(size: StudySize, base: DeployRun | None = None) -> list[DeployRun]:
    """The reward sweep's runs whose reward depends on the distance (all but 10, 20 and 50)
    with d read in cells (``reward_distance="cells"``, §5.6's discrete coordinates). The
    distance-free systems pay the same under every reading: their runs are the sweep's own."""
    return [config.replace(reward_distance="cells") for config in sweep_configs(size, base)
            if config.reward_code not in DISTANCE_FREE]


def reading_ranks(sweep_runs: pd.DataFrame, cell_runs: pd.DataFrame) -> pd.DataFrame:
    """The reward sweep's findings under the centimetres reading (``sweep_runs``) and the
    cells reading (``cell_runs`` with the distance-free systems of ``sweep_runs``): per reward
    system, the mean validation success and the mean rank (1 = best of the systems in each
    state model, cell size and seed; :func:`reward_ranks`) with intervals over seeds."""
    cells = pd.concat([sweep_runs[sweep_runs["reward_code"].isin(DISTANCE_FREE)], cell_runs],
                      ignore_index=True)
    rows = []
    for reading, frame in (("centimetres", sweep_runs), ("cells", cells)):
        ranks = reward_ranks(frame)
        for code in sorted(frame["reward_code"].unique()):
            success = frame[frame["reward_code"] == code].groupby("replicate")["success"].mean()
            mean, low, high = mean_ci(success.to_numpy())
            low, high = max(0.0, low), min(1.0, high)  # a rate's interval, clipped
            rank, rank_low, rank_high = mean_ci(mean_rank_by_seed(ranks, code))
            rows.append({"distance_reading": reading, "reward_code": int(code),
                         "success": mean, "success_low": low, "success_high": high,
                         "mean_rank": rank, "mean_rank_low": rank_low,
                         "mean_rank_high": rank_high})
    return pd.DataFrame(rows)


DIAGNOSTIC_ALPHA = 0.1
"""Step size of our diagnostic Q-learning runs (our choice; the thesis uses α = 1 throughout,
assuming a deterministic environment, §5.3)."""


def diagnostic_configs(size: StudySize, base: DeployRun | None = None) -> list[DeployRun]:
    """Our diagnostic runs (not in the thesis): Q-learning with α = ``DIAGNOSTIC_ALPHA`` on X0
    and X1, reward 10, 0.5 m, as long as the Table 5.3 runs (10^7 episodes in ``full``). They
    test whether α = 1 on a state that does not determine the hose is what holds Q-learning
    back, and whether V helps once the values are averaged. They draw no learning curve
    (validation only)."""
    base = DeployRun() if base is None else base
    episodes = size.table_episodes or 10_000_000
    return [base.replace(state_model=model, algorithm="q_learning", reward_code=10,
                         alpha=DIAGNOSTIC_ALPHA, n_episodes=episodes, test_every=size.test_every,
                         n_curve_tests=0, n_validation=size.n_validation)
            for model in size.diagnostic_models]


def warmup_jobs() -> list:
    """The tiny jobs that compile this notebook's kernels ahead of a batch
    (:mod:`hosekit.warmup`; named in ``ch5_single_robot``'s metadata): Q-learning and
    TRQ-learning on the single-robot task and the ceiling planner."""
    from hosekit.experiment.planner import CeilingRun, ceiling_job

    base = DeployRun.for_reading("thesis")
    jobs = [(f"{run.state_model} {run.algorithm}", train_and_test,
             run.replace(n_episodes=3, test_every=3, n_curve_tests=1, n_validation=2))
            for run in table_5_3_configs(STUDY_SIZES["smoke"], base)[:3]]
    jobs.append(("ceiling", ceiling_job,
                 CeilingRun(task=base.task, hose=base.hose, n_configurations=1, max_nodes=30)))
    return jobs
