"""The measured comparison of thesis §4.7: Q-learning, Dyna-Q and TRQ-learning side by side.

:func:`run_comparison` trains every algorithm of a :class:`ComparisonConfig` on a Gymnasium task
for several seeds and, every ``eval_every`` episodes, runs greedy test episodes from initial
states drawn from a stream independent of training (thesis §5.3). It returns per-episode
records (simulator calls, cache hits, planning updates, wall time) and the test curves.

Seeding: ``SeedSequence(seed).spawn(2)`` gives a training root and a test root; seed ``i`` of
the study uses child ``i`` of each. Every algorithm of seed ``i`` gets the same training stream
and the same test initial states (common random numbers), so differences between algorithms
are not differences of luck. On a deterministic task this makes TRQ-learning reproduce
Q-learning's Q-table exactly: it only replaces simulator calls by table reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from hosekit.agents import ALGORITHMS, AgentSettings, QLearning, make_agent, optimal_q_values
from hosekit.agents import kernels as agent_kernels
from hosekit.stats import mean_ci
from hosekit.sweeps import job_streams

LABELS = {"q_learning": "Q-learning", "dyna_q": "Dyna-Q", "trq": "TRQ-learning"}
"""Display names of the algorithms."""


@dataclass(frozen=True)
class ComparisonConfig:
    """One comparison study: a task, the algorithms, their settings and the protocol."""

    env_id: str = "Taxi-v4"
    """Gymnasium id of a deterministic task with Discrete spaces; our choice (Taxi: a 5x5 grid,
    random initial states, 500 states x 6 actions)."""
    env_kwargs: dict = field(default_factory=dict)
    """Keyword arguments for ``gymnasium.make``; our choice."""
    algorithms: tuple[str, ...] = ("q_learning", "dyna_q", "trq")
    """Algorithms compared; thesis §4.7."""
    settings: AgentSettings = AgentSettings()
    """Learning parameters shared by all algorithms (see :class:`AgentSettings`)."""
    n_episodes: int = 2000
    """Training episodes per run; our choice."""
    eval_every: int = 50
    """Training episodes between greedy test evaluations; our choice."""
    n_test_episodes: int = 50
    """Greedy test episodes per evaluation, from independent initial states; our choice."""
    n_seeds: int = 5
    """Independent runs per algorithm; our choice."""
    optimal_tolerance: float = 0.5
    """A greedy policy counts as optimal when its mean test return is within this many reward
    units of the optimal policy's on the same test states; our choice (0.5: less than one
    extra step on average in Taxi and CliffWalking)."""

    def __post_init__(self):
        unknown = [a for a in self.algorithms if a not in ALGORITHMS]
        if unknown or not self.algorithms:
            raise ValueError(f"algorithms must be a non-empty subset of {sorted(ALGORITHMS)}, "
                             f"got {self.algorithms!r}")
        for name in ("n_episodes", "eval_every", "n_test_episodes", "n_seeds"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if self.n_episodes % self.eval_every:
            raise ValueError(f"n_episodes ({self.n_episodes}) must be a multiple of eval_every "
                             f"({self.eval_every})")


@dataclass
class ComparisonResult:
    """What :func:`run_comparison` returns."""

    config: ComparisonConfig
    episodes: pd.DataFrame
    """One row per training episode: algorithm, seed, episode, return, length, env_steps,
    cache_hits, planning_updates, restores, wall_time_s, cum_env_steps, cum_wall_time_s."""
    curves: pd.DataFrame
    """One row per evaluation: algorithm, seed, episode, test_return, test_terminated,
    cum_env_steps, cum_wall_time_s, optimal_test_return."""
    q_tables: dict = field(default_factory=dict)
    """Final Q-table of each (algorithm, seed)."""
    optimal_q: np.ndarray | None = None
    """Q* by value iteration (for the same γ), if the task exposes its table."""


def make_env(config: ComparisonConfig):
    import gymnasium as gym

    return gym.make(config.env_id, **config.env_kwargs)


def run_comparison(config: ComparisonConfig, seed: int = 0, progress: bool = True
                   ) -> ComparisonResult:
    """Train and test every algorithm of ``config`` for ``config.n_seeds`` seeds."""
    agent_kernels.warm_up()  # compile outside the timed episodes
    train_root, test_root = job_streams(seed, 2)
    train_seeds = train_root.spawn(config.n_seeds)
    test_seeds = test_root.spawn(config.n_seeds)
    train_env, test_env = make_env(config), make_env(config)
    optimal = optimal_q_values(train_env, config.settings.gamma)
    oracle = QLearning.for_env(test_env, config.settings, rng=0)
    oracle.q[:] = optimal
    episode_frames, curve_rows, q_tables = [], [], {}
    runs = [(i, a) for i in range(config.n_seeds) for a in config.algorithms]
    for i, algorithm in tqdm(runs, desc="runs", disable=not progress):
        optimal_return = oracle.evaluate(test_env, config.n_test_episodes,
                                         seed=_copy(test_seeds[i])).mean_return
        agent = make_agent(algorithm, train_env, config.settings, rng=_copy(train_seeds[i]))
        for chunk in range(config.n_episodes // config.eval_every + 1):
            if chunk:
                agent.train(train_env, config.eval_every, progress=False)
            test = agent.evaluate(test_env, config.n_test_episodes, seed=_copy(test_seeds[i]))
            curve_rows.append({
                "algorithm": algorithm, "seed": i, "episode": agent.counters.episodes,
                "test_return": test.mean_return, "test_terminated": test.terminated_rate,
                "cum_env_steps": agent.counters.env_steps,
                "cum_wall_time_s": agent.counters.wall_time_s,
                "cum_planning_updates": agent.counters.planning_updates,
                "optimal_test_return": optimal_return})
        history = agent.history()
        history.insert(0, "seed", i)
        history.insert(0, "algorithm", algorithm)
        episode_frames.append(history)
        q_tables[(algorithm, i)] = agent.q.copy()
    return ComparisonResult(config, pd.concat(episode_frames, ignore_index=True),
                            pd.DataFrame(curve_rows), q_tables, optimal)


def _copy(sequence: np.random.SeedSequence) -> np.random.SeedSequence:
    """A fresh SeedSequence with the same entropy and spawn key (so each use starts over)."""
    return np.random.SeedSequence(sequence.entropy, spawn_key=sequence.spawn_key)


def cost_to_optimal(result: ComparisonResult) -> pd.DataFrame:
    """Per (algorithm, seed): the first evaluation at which the greedy policy's test return
    is within ``optimal_tolerance`` of the optimal policy's on the same test states, and the
    training episodes, simulator steps, Dyna-Q planning updates and wall time spent until then
    (NaN if never reached)."""
    tol = result.config.optimal_tolerance
    rows = []
    for (algorithm, seed), curve in result.curves.groupby(["algorithm", "seed"], sort=False):
        reached = curve[curve["test_return"] >= curve["optimal_test_return"] - tol]
        first = reached.iloc[0] if len(reached) else None
        rows.append({
            "algorithm": algorithm, "seed": seed,
            "episodes": first["episode"] if first is not None else math.nan,
            "env_steps": first["cum_env_steps"] if first is not None else math.nan,
            "planning_updates": first["cum_planning_updates"] if first is not None else math.nan,
            "wall_time_s": first["cum_wall_time_s"] if first is not None else math.nan})
    return pd.DataFrame(rows)


def summary_table(result: ComparisonResult) -> pd.DataFrame:
    """Per algorithm, mean and 95 % CI over seeds of the cost to reach the optimal test return
    and of the totals over the whole training."""
    costs = cost_to_optimal(result)
    last = result.episodes.groupby(["algorithm", "seed"]).agg(
        total_env_steps=("env_steps", "sum"), total_cache_hits=("cache_hits", "sum"),
        total_agent_steps=("length", "sum"), total_planning=("planning_updates", "sum"),
        total_wall_time_s=("wall_time_s", "sum")).reset_index()
    last["cache_fraction"] = last["total_cache_hits"] / last["total_agent_steps"]
    merged = costs.merge(last, on=["algorithm", "seed"])
    rows = []
    columns = {"episodes": "episodes_to_optimal", "env_steps": "sim_steps_to_optimal",
               "wall_time_s": "wall_time_to_optimal_s", "total_env_steps": "total_sim_steps",
               "total_planning": "total_planning_updates",
               "total_wall_time_s": "total_wall_time_s", "cache_fraction": "cache_fraction"}
    for algorithm in result.config.algorithms:
        part = merged[merged["algorithm"] == algorithm]
        row = {"algorithm": LABELS[algorithm], "n_seeds": len(part),
               "seeds_reaching_optimal": int(part["episodes"].notna().sum())}
        for column, name in columns.items():
            mean, low, high = mean_ci(part[column])
            row[name] = mean
            row[f"{name}_ci_low"] = low
            row[f"{name}_ci_high"] = high
        rows.append(row)
    return pd.DataFrame(rows)


def paired_ratio(result: ComparisonResult, algorithm: str, baseline: str, column: str):
    """Mean and 95 % CI over seeds of cost_to_optimal[column] of ``algorithm`` / ``baseline``."""
    costs = cost_to_optimal(result).set_index(["algorithm", "seed"])[column]
    ratios = [costs[(algorithm, s)] / costs[(baseline, s)]
              for s in range(result.config.n_seeds)]
    return mean_ci(ratios)


def total_ratio(result: ComparisonResult, algorithm: str, baseline: str, column: str):
    """Mean and 95 % CI over seeds of the training total of ``column`` (a per-episode column,
    e.g. ``wall_time_s``) of ``algorithm`` / ``baseline``."""
    totals = result.episodes.groupby(["algorithm", "seed"])[column].sum()
    return mean_ci([totals[(algorithm, s)] / totals[(baseline, s)]
                    for s in range(result.config.n_seeds)])


def wall_time_per_sim_step_ratio(result: ComparisonResult, algorithm: str, baseline: str):
    """Mean and 95 % CI over seeds of (training wall time / simulator steps) of ``algorithm``
    over that of ``baseline``: the extra cost per real step (Dyna-Q's planning, §4.7)."""
    totals = result.episodes.groupby(["algorithm", "seed"])[["wall_time_s", "env_steps"]].sum()
    per_step = totals["wall_time_s"] / totals["env_steps"]
    return mean_ci([per_step[(algorithm, s)] / per_step[(baseline, s)]
                    for s in range(result.config.n_seeds)])


def cache_fraction(result: ComparisonResult, first: int, last: int):
    """Mean and 95 % CI over seeds of the fraction of TRQ-learning's steps served by its tables
    in training episodes ``first`` to ``last`` (1-based, inclusive)."""
    episodes = result.episodes
    part = episodes[(episodes["algorithm"] == "trq") & (episodes["episode"] >= first)
                    & (episodes["episode"] <= last)]
    sums = part.groupby("seed")[["cache_hits", "length"]].sum()
    return mean_ci(sums["cache_hits"] / sums["length"])


def value_table(result: ComparisonResult, states) -> pd.DataFrame:
    """Per algorithm, mean and 95 % CI over seeds of the fraction of ``states`` whose greedy
    action is optimal under Q*, and of max over ``states`` of |max_a Q - V*|."""
    q_star = result.optimal_q
    states = np.asarray(states)
    best = q_star[states].max(axis=1)
    rows = []
    for algorithm in result.config.algorithms:
        optimal_share, worst_error = [], []
        for i in range(result.config.n_seeds):
            q = result.q_tables[(algorithm, i)]
            greedy = q[states].argmax(axis=1)
            optimal_share.append(np.mean(q_star[states, greedy] >= best - 1e-9))
            worst_error.append(np.max(np.abs(q[states].max(axis=1) - best)))
        row = {"algorithm": LABELS[algorithm]}
        for name, values in [("greedy_optimal_state_fraction", optimal_share),
                             ("max_abs_value_error", worst_error)]:
            row[name], row[f"{name}_ci_low"], row[f"{name}_ci_high"] = mean_ci(values)
        rows.append(row)
    return pd.DataFrame(rows)


SIZES = {  # our choice: run sizes per profile
    "smoke": {"taxi_episodes": 100, "cliff_episodes": 50, "seeds": 2, "eval_every": 25,
              "n_test": 5},
    "quick": {"taxi_episodes": 5000, "cliff_episodes": 1000, "seeds": 5, "eval_every": 100,
              "n_test": 30},
    "full": {"taxi_episodes": 20000, "cliff_episodes": 4000, "seeds": 20, "eval_every": 100,
             "n_test": 100},
}
"""Run sizes of ``notebooks/ch4_rl_algorithms`` per profile; our choice."""
NOTEBOOK_SETTINGS = AgentSettings(alpha=0.5, gamma=0.95, epsilon=0.2, max_steps=100,
                                  planning_steps=10)
"""The learning parameters the notebook's three algorithms share; our choice."""


def notebook_configs(profile: str, n_seeds: int = 0) -> tuple[ComparisonConfig, ComparisonConfig]:
    """The Taxi-v4 and CliffWalking-v1 studies ``notebooks/ch4_rl_algorithms`` runs at
    ``profile`` (``n_seeds=0``: the profile's seeds)."""
    from hosekit import check_profile

    size = SIZES[check_profile(profile)]
    seeds = n_seeds if n_seeds > 0 else size["seeds"]
    taxi = ComparisonConfig(env_id="Taxi-v4", settings=NOTEBOOK_SETTINGS,
                            n_episodes=size["taxi_episodes"], eval_every=size["eval_every"],
                            n_test_episodes=size["n_test"], n_seeds=seeds)
    cliff = ComparisonConfig(env_id="CliffWalking-v1", settings=NOTEBOOK_SETTINGS,
                             n_episodes=size["cliff_episodes"], eval_every=10,
                             n_test_episodes=1, n_seeds=seeds)
    return taxi, cliff
