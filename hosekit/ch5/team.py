"""The train/test protocol of thesis §5.6 on the team task of §5.8–5.9, as sweep jobs.

:class:`TeamRun` is one training run (team task fields, algorithm, training length, test
protocol); :func:`train_and_test` is the job that :func:`hosekit.sweeps.run_sweep` calls as
``train_and_test(config, rng)``:

1. train with ε-greedy (ε = 0.2, γ = 0.9, α = 1, thesis §5.3/§5.6) on a training environment
   with a pool of initial states (§5.6);
2. validate with ``n_validation`` greedy episodes from fresh Algorithm 5.1 configurations on a
   test environment drawn from an independent seed stream; the test environment shares the
   training environment's :class:`~hosekit.deploy.team.StateIndex`, so a state has one row of
   the Q-table in both.

The generator handed to the job is split once into independent ``SeedSequence`` children
(training, validation). :func:`results_frame` and :func:`summarise` turn a sweep into tables
with confidence intervals over seeds (Student t; Wilson for a single seed). The interval
helpers are copies of those of :mod:`hosekit.ch5.single` (kept here so this module
depends only on the stable pieces).
"""

from __future__ import annotations

import dataclasses
import time
from collections import Counter
from dataclasses import dataclass

import numpy as np
import pandas as pd

from hosekit.agents import AgentSettings, make_agent
from hosekit.deploy.team import TEAM_ACTIONS, HoseTeamEnv, TeamConfig
from hosekit.stats import mean_ci, rate_ci, wilson_interval

OUTCOMES = ("goal", "failure", "inconclusive")
"""Outcome classes of a test episode (§5.3): S_G, S_F, or the step limit reached in S_I."""

ALGORITHM_LABELS = {"q_learning": "Q-learning", "trq": "TRQ-learning"}
"""Display names of the algorithms of §5.9."""

FAILURE_KINDS = {
    "infeasible move (robot force above its limit)": "blocked",
    "hose crosses itself": "self_crossing",
    "hose leaves the workspace": "hose_out",
}
"""Short names of failure reasons; a robot running into the hose is ``collision``, a robot
leaving the workspace ``robot_out``. ``blocked`` is our reading of §5.9's "blocking state":
the hose pulled taut, so that the move would need more than the robot's force limit."""


def failure_kind(reason: str) -> str:
    """Short name of a failure reason of :class:`HoseTeamEnv`."""
    if reason in FAILURE_KINDS:
        return FAILURE_KINDS[reason]
    if reason.endswith("runs into the hose"):
        return "collision"
    if reason.endswith("leaves the workspace"):
        return "robot_out"
    return "other"


@dataclass(frozen=True)
class TeamRun:
    """One training run of §5.9: team task, algorithm, training length and test protocol."""

    n_robots: int = 2
    """Robots on the hose; thesis §5.8: 2 (3 and 4: beyond the thesis)."""
    cell_size: float = 0.5
    """Side of a discretisation cell, m; thesis §5.8 (0.5 or 0.2)."""
    reward_code: int = 210
    """Reward system: Table 5.1 (lead robot only) or Tables 5.4–5.5; thesis §5.9."""
    algorithm: str = "trq"
    """"q_learning" or "trq" (TRQ-learning); thesis §5.9 compares both."""
    n_episodes: int = 1000
    """Training episodes; the thesis gives no count for §5.9 (our profiles choose)."""
    n_validation: int = 100
    """Fresh greedy test episodes after training; our choice (thesis §5.6 uses 1000)."""
    state_capacity: int = 200_000
    """Rows of the Q-table (distinct states numbered on first visit); our choice."""
    robot_max_force: float = 10.0
    """Force limit of every robot, N; our choice (the single-robot task's 10 N; other values
    only for the sensitivity study)."""
    alpha: float = 1.0
    """Step size α; thesis §5.3 (1: deterministic environment assumed)."""
    gamma: float = 0.9
    """Discount rate γ; thesis §5.3 (0.9)."""
    epsilon: float = 0.2
    """Exploration probability of ε-greedy; thesis §5.6 (0.2)."""

    def __post_init__(self):
        if self.algorithm not in ALGORITHM_LABELS:
            raise ValueError(f"algorithm must be one of {sorted(ALGORITHM_LABELS)}, got "
                             f"{self.algorithm!r}")
        for name, minimum in (("n_episodes", 0), ("n_validation", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
                raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
        self.task()
        self.settings()

    def task(self) -> TeamConfig:
        """The :class:`TeamConfig` of this run (other fields at their defaults)."""
        return TeamConfig(n_robots=self.n_robots, cell_size=self.cell_size,
                          reward_code=self.reward_code, state_capacity=self.state_capacity,
                          robot_max_force=self.robot_max_force)

    def settings(self) -> AgentSettings:
        """The agent's settings; its step limit is the task's (§5.8)."""
        return AgentSettings(alpha=self.alpha, gamma=self.gamma, policy="epsilon_greedy",
                             epsilon=self.epsilon, max_steps=self.task().step_limit)

    def replace(self, **changes) -> TeamRun:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


# --- greedy testing ---------------------------------------------------------------------------

def greedy_outcomes(env: HoseTeamEnv, policy: np.ndarray, n_episodes: int, seed) -> dict:
    """Run ``n_episodes`` greedy episodes of ``policy`` (no learning) and count outcomes.

    Returns ``{"goal", "failure", "inconclusive": counts, "steps": total steps,
    "failures": Counter of failure kinds (:func:`failure_kind`)}``.
    """
    if isinstance(n_episodes, bool) or not isinstance(n_episodes, int) or n_episodes < 1:
        raise ValueError(f"n_episodes must be an integer >= 1, got {n_episodes!r}")
    seeds = np.random.default_rng(seed).integers(0, 2**63 - 1, size=n_episodes)
    counts = dict.fromkeys(OUTCOMES, 0)
    failures: Counter = Counter()
    steps = 0
    for episode_seed in seeds:
        state, info = env.reset(seed=int(episode_seed))
        for _ in range(env.config.step_limit):
            state, _, terminated, truncated, info = env.step(int(policy[state]))
            steps += 1
            if terminated or truncated:
                break
        counts[info["outcome"]] += 1
        if info["outcome"] == "failure":
            failures[failure_kind(info["reason"])] += 1
    return {**counts, "steps": steps, "failures": failures}


def greedy_episode(env: HoseTeamEnv, policy: np.ndarray, seed: int) -> dict:
    """One greedy episode recorded for drawing: hose polyline and robot positions after every
    step, the acting robot and action of each step, the outcome and its reason."""
    state, info = env.reset(seed=int(seed))
    hoses, robots, actions = [env.polyline()], [env.robots.copy()], []
    for _ in range(env.config.step_limit):
        action = int(policy[state])
        state, _, terminated, truncated, info = env.step(action)
        hoses.append(env.polyline())
        robots.append(env.robots.copy())
        actions.append((info["robot"], TEAM_ACTIONS[action]))
        if terminated or truncated:
            break
    return {"hoses": np.array(hoses), "robots": np.array(robots), "actions": actions,
            "goal": env.goal.copy(), "goal_cell": env.cell_center(env.cell(env.goal)),
            "cell_size": env.config.cell_size, "workspace": env.config.workspace,
            "outcome": info["outcome"], "reason": info["reason"], "seed": int(seed)}


# --- the job ----------------------------------------------------------------------------------

def train_and_test(config: TeamRun, rng: np.random.Generator) -> dict:
    """Train one agent on the team task and validate it; the job of a sweep.

    Returns plain values: ``episodes``; validation ``success``, ``failure``, ``inconclusive``
    (rates summing to 1), ``n_validation`` and ``blocked`` (rate of validation episodes ending
    in an infeasible move) with the other failure kinds as ``fail_<kind>`` rates;
    ``env_steps`` (simulator steps while training), ``cache_hits``, ``restores``,
    ``cache_fraction``, ``agent_steps``; ``train_time_s`` and ``job_time_s``;
    ``states_visited`` (distinct states numbered during training) and ``states_after_test``;
    ``policy_steps`` (mean steps of a validation episode).
    """
    if not isinstance(config, TeamRun):
        raise ValueError(f"config must be a TeamRun, got {type(config).__name__}")
    tic = time.perf_counter()
    train_seed, validation_seed = np.random.SeedSequence(
        rng.integers(0, 2**63 - 1, size=4)).spawn(2)
    task = config.task()
    train_env = HoseTeamEnv(task, state_pool=True)
    test_env = HoseTeamEnv(task, state_index=train_env.state_index)
    agent = make_agent(config.algorithm, train_env, config.settings(),
                       rng=np.random.default_rng(train_seed))
    agent.train(train_env, config.n_episodes, deterministic=True, progress=False)
    states_visited = len(train_env.state_index)
    counts = greedy_outcomes(test_env, agent.greedy_policy(), config.n_validation,
                             validation_seed)
    n = config.n_validation
    counters = agent.counters
    result = {
        "episodes": counters.episodes,
        "success": counts["goal"] / n,
        "failure": counts["failure"] / n,
        "inconclusive": counts["inconclusive"] / n,
        "n_validation": n,
        "policy_steps": counts["steps"] / n,
        "env_steps": counters.env_steps,
        "cache_hits": counters.cache_hits,
        "restores": counters.restores,
        "agent_steps": counters.agent_steps,
        "cache_fraction": counters.cache_fraction,
        "train_time_s": counters.wall_time_s,
        "states_visited": states_visited,
        "states_after_test": len(train_env.state_index),
    }
    for kind in ("blocked", "collision", "self_crossing", "hose_out", "robot_out", "other"):
        result["blocked" if kind == "blocked" else f"fail_{kind}"] = counts["failures"][kind] / n
    result["job_time_s"] = time.perf_counter() - tic
    return result


def move_feasibility(config: TeamConfig, n_configurations: int,
                     rng: np.random.Generator) -> pd.DataFrame:
    """How often each robot's moves can be executed from fresh Algorithm 5.1 configurations.

    For ``n_configurations`` fresh configurations, every robot tries each of the four moves
    from the same starting configuration (the others hold still). Returns one row per robot:
    the fraction of moves that are executed (inconclusive or goal) and the fractions that fail
    as blocked (force limit), collision (robot runs into the hose) or other.
    """
    if isinstance(n_configurations, bool) or not isinstance(n_configurations, int) or \
            n_configurations < 1:
        raise ValueError(f"n_configurations must be an integer >= 1, got {n_configurations!r}")
    env = HoseTeamEnv(config)
    counts = [Counter() for _ in range(config.n_robots)]
    for seed in rng.integers(0, 2**63 - 1, size=n_configurations):
        env.reset(seed=int(seed))
        start = env._snapshot()
        for robot in range(config.n_robots):
            for action in range(4):
                env._load({**start, "turn": robot})
                env._observe()
                _, _, _, _, info = env.step(action)
                kind = "executed" if info["outcome"] != "failure" else \
                    failure_kind(info["reason"])
                counts[robot][kind if kind in ("executed", "blocked", "collision")
                              else "other"] += 1
    total = 4 * n_configurations
    return pd.DataFrame([{"robot": r + 1, "robot_max_force": config.robot_max_force,
                          **{k: counts[r][k] / total
                             for k in ("executed", "blocked", "collision", "other")}}
                         for r in range(config.n_robots)])


def example_episode(config: TeamRun, rng: np.random.Generator, n_search: int = 50) -> dict:
    """Train one agent as :func:`train_and_test` does, then record a greedy test episode for
    drawing: the first of ``n_search`` fresh test configurations that reaches the goal, else
    the one in which the robots move most. Returns :func:`greedy_episode`'s record plus
    ``searched`` (episodes tried)."""
    train_seed, test_seed = np.random.SeedSequence(rng.integers(0, 2**63 - 1, size=4)).spawn(2)
    task = config.task()
    train_env = HoseTeamEnv(task, state_pool=True)
    test_env = HoseTeamEnv(task, state_index=train_env.state_index)
    agent = make_agent(config.algorithm, train_env, config.settings(),
                       rng=np.random.default_rng(train_seed))
    agent.train(train_env, config.n_episodes, deterministic=True, progress=False)
    policy = agent.greedy_policy()
    best = None
    seeds = np.random.default_rng(test_seed).integers(0, 2**63 - 1, size=n_search)
    for k, seed in enumerate(seeds):
        episode = greedy_episode(test_env, policy, int(seed))
        episode["searched"] = k + 1
        if episode["outcome"] == "goal":
            return episode
        episode["moves"] = int(np.count_nonzero(np.any(np.diff(episode["robots"], axis=0) != 0,
                                                        axis=(1, 2))))
        if best is None or episode["moves"] > best["moves"]:
            best = episode
    return best


# --- tables from sweeps -----------------------------------------------------------------------

CONFIG_COLUMNS = ("n_robots", "cell_size", "reward_code", "algorithm", "n_episodes",
                  "robot_max_force")
RATE_COLUMNS = ("success", "failure", "inconclusive", "blocked")


def results_frame(sweep) -> pd.DataFrame:
    """One row per finished job of a sweep of :func:`train_and_test`."""
    rows = []
    for job, result in sweep.done():
        row = {name: getattr(job.config, name) for name in CONFIG_COLUMNS}
        row["replicate"] = job.replicate
        row.update(result)
        rows.append(row)
    return pd.DataFrame(rows)


def summarise(frame: pd.DataFrame, by, columns=RATE_COLUMNS,
              confidence: float = 0.95) -> pd.DataFrame:
    """Mean and CI of ``columns`` over seeds per group ``by`` (:func:`rate_ci` for rates)."""
    by = list(by)
    rows = []
    for key, group in frame.groupby(by, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip(by, key, strict=True))
        row["n_seeds"] = len(group)
        for column in columns:
            if column in RATE_COLUMNS:
                mean, low, high = rate_ci(group[column], int(group["n_validation"].iloc[0]),
                                          confidence)
            else:
                mean, low, high = mean_ci(group[column], confidence)
            row[column], row[f"{column}_low"], row[f"{column}_high"] = mean, low, high
        rows.append(row)
    return pd.DataFrame(rows)


def best_reward_share(frame: pd.DataFrame, reward_code: int,
                      within=("cell_size", "algorithm")) -> np.ndarray:
    """Per replicate, the fraction of combinations ``within`` in which ``reward_code`` has the
    highest validation success of the reward systems run (ties count as best)."""
    keys = [*within, "replicate"]
    best = frame.groupby(keys)["success"].transform("max")
    chosen = frame[frame["reward_code"] == reward_code]
    is_best = (chosen["success"] >= best.loc[chosen.index] - 1e-12).astype(float)
    return is_best.groupby(chosen["replicate"]).mean().to_numpy()


__all__ = ["ALGORITHM_LABELS", "OUTCOMES", "TeamRun", "best_reward_share", "example_episode",
           "failure_kind", "greedy_episode", "greedy_outcomes", "mean_ci", "move_feasibility",
           "rate_ci", "results_frame", "summarise", "train_and_test", "wilson_interval"]
