"""The train/test protocol of thesis §5.6 on the team task of §5.8–5.9, as sweep jobs.

:class:`TeamRun` is one training run (team task fields, algorithm, training length, test
protocol); :func:`train_and_test` is the job that :func:`hosekit.sweeps.run_sweep` calls as
``train_and_test(config, rng)``:

1. train with ε-greedy (ε = 0.2, γ = 0.9, α = 1, thesis §5.3/§5.6) on a training environment
   with a pool of initial states (§5.6);
2. validate with ``n_validation`` greedy episodes from fresh Algorithm 5.1 configurations on a
   test environment drawn from an independent seed stream. Both environments are wrapped in a
   :class:`~hosekit.deploy.team.TabularIndex` sharing one
   :class:`~hosekit.deploy.team.StateIndex`, so a state has one row of the Q-table in both.

The generator handed to the job is split once into independent ``SeedSequence`` children
(training, validation). :func:`results_frame` and :func:`summarise` turn a sweep into tables
with confidence intervals over seeds (Student t; Wilson for a single seed), both from
:mod:`hosekit.experiment.protocol`.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass
from types import SimpleNamespace
from typing import ClassVar

import numpy as np
import pandas as pd

from hosekit import sweeps, validate
from hosekit.agents import make_agent
from hosekit.deploy.base import (
    FORCE_LIMIT,
    HOSE_OUT,
    REFUSED,
    SELF_CROSSING,
    SIMULATOR_ERROR,
    STRAIN_CAP,
)
from hosekit.deploy.settings import REWARD_DISTANCE_READINGS, TEAM_REWARD_CODES_ALL, TeamConfig
from hosekit.deploy.team import HoseTeamEnv, StateIndex, TabularIndex, restore_row
from hosekit.experiment import protocol
from hosekit.experiment.protocol import (  # noqa: F401
    ALGORITHM_LABELS,
    OUTCOMES,
    LearningRun,
    train_within,
)
from hosekit.geds import HoseParams
from hosekit.stats import RATE_COLUMNS, mean_ci, rate_ci, summarise, wilson_interval  # noqa: F401
from hosekit.sweeps import grid

FAILURE_KINDS = {
    FORCE_LIMIT: "blocked",
    STRAIN_CAP: "strain_cap",
    SELF_CROSSING: "self_crossing",
    HOSE_OUT: "hose_out",
}
"""Short names of failure reasons; a robot running into the hose is ``collision``, a robot
leaving the workspace ``robot_out``, a failed simulation step ``simulator_error``. ``blocked``
is our reading of §5.9's "blocking state": the hose pulled taut, so that the move would need
more than the robot's force limit; ``strain_cap``: it would stretch the hose beyond the
solver's cap (both refuse the move)."""

FAILURE_KIND_NAMES = ("blocked", "strain_cap", "collision", "self_crossing", "hose_out",
                      "robot_out", "simulator_error", "other")
"""Every failure kind, in table order."""


def failure_kind(reason: str) -> str:
    """Short name of a failure reason of :class:`HoseTeamEnv`."""
    if reason in FAILURE_KINDS:
        return FAILURE_KINDS[reason]
    if reason.endswith("runs into the hose"):
        return "collision"
    if reason.endswith("leaves the workspace"):
        return "robot_out"
    if reason.startswith(SIMULATOR_ERROR):
        return "simulator_error"
    return "other"


@dataclass(frozen=True)
class TeamRun(LearningRun):
    """One training run of §5.9: the team task, the hose, the algorithm, the training length
    and the test protocol."""

    task_class: ClassVar[type] = TeamConfig

    task: TeamConfig = None
    """The team task (:class:`~hosekit.deploy.settings.TeamConfig`); None = its defaults."""
    algorithm: str = "trq"
    """"q_learning" or "trq" (TRQ-learning); thesis §5.9 compares both."""
    n_episodes: int = 1000
    """Training episodes; the thesis gives no count for §5.9 (our profiles choose)."""
    n_validation: int = 100
    """Fresh greedy test episodes after training; our choice (thesis §5.6 uses 1000)."""
    state_capacity: int = 200_000
    """Rows of the Q-table (distinct states numbered on first visit); our choice."""

    def __post_init__(self):
        super().__post_init__()
        validate.integer("state_capacity", self.state_capacity, 1)


TEAM_SIZES = {  # our choice: run sizes per profile ("full" is the thesis's breadth, not its length)
    "smoke": {"rewards_05": [210, 220], "rewards_02": [210], "episodes_05": 60,
              "episodes_02": 30, "validation": 10, "seeds": 2, "team_sizes": [2, 3],
              "capacity": 20_000, "feasibility": 5, "lengths": [1.0, 1.5],
              "ceiling_05": 5, "ceiling_02": 3, "ceiling_nodes": 500, "tabular_samples": 30},
    "quick": {"rewards_05": [10, 30, 200, 210, 220], "rewards_02": [30, 210],
              "episodes_05": 2000, "episodes_02": 1000, "validation": 100, "seeds": 3,
              "team_sizes": [2, 3, 4], "capacity": 200_000, "feasibility": 100,
              "lengths": [1.0, 1.5, 2.0], "ceiling_05": 200, "ceiling_02": 50,
              "ceiling_nodes": 2000, "tabular_samples": 20_000},
    "full": {"rewards_05": list(TEAM_REWARD_CODES_ALL), "rewards_02": list(TEAM_REWARD_CODES_ALL),
             "episodes_05": 1_000_000, "episodes_02": 1_000_000, "validation": 1000,
             "seeds": 10, "team_sizes": [2, 3, 4], "capacity": 2_000_000,
             "feasibility": 1000, "lengths": [1.0, 1.5, 2.0], "ceiling_05": 1000,
             "ceiling_02": 400, "ceiling_nodes": 20_000, "tabular_samples": 120_000},
}
"""Run sizes of ``notebooks/ch5_two_robots.ipynb`` per profile: reward systems at 0.5 m and
0.2 m cells, training episodes at each, validation episodes, seeds, team sizes, Q-table rows,
configurations of the move-feasibility study, hose lengths, ceiling configurations per cell
size, the ceiling planner's node budget, and the random episodes of the empirical MDP
(its policy: an estimate, not a bound) at 0.5 m (:mod:`hosekit.experiment.tabular_ceiling`)."""

TEAM_ALGORITHMS = ("q_learning", "trq")
"""The algorithms the two-robot study compares (thesis §5.9)."""


def sized_base(reading_base: TeamRun, sizes: dict) -> TeamRun:
    """The notebook's base run: ``reading_base`` with the profile's validation episodes and
    Q-table rows."""
    return reading_base.replace(n_validation=sizes["validation"],
                                state_capacity=sizes["capacity"])


def sweep_configs(base: TeamRun, sizes: dict, label: str) -> list[TeamRun]:
    """Every training run of the two-robot notebook, in its order: the team sizes (TRQ #210
    at 0.2 m), the two-robot grid of reward systems × algorithms at both cell sizes, and, under
    the physical reading (``label``), TRQ #210 without the force limit. Team sizes come first
    so that their wall times are measured under similar load; the two-robot TRQ #210 runs are
    shared by both studies."""
    configs = grid(base.replace(cell_size=0.5, n_episodes=sizes["episodes_05"]),
                   reward_code=sizes["rewards_05"], algorithm=list(TEAM_ALGORITHMS))
    configs += grid(base.replace(cell_size=0.2, n_episodes=sizes["episodes_02"]),
                    reward_code=sizes["rewards_02"], algorithm=list(TEAM_ALGORITHMS))
    team_configs = grid(base.replace(cell_size=0.2, n_episodes=sizes["episodes_02"],
                                     reward_code=210, algorithm="trq"),
                        n_robots=sizes["team_sizes"])
    force_configs = [base.replace(cell_size=cell, n_episodes=sizes[key], reward_code=210,
                                  algorithm="trq", robot_max_force=1e12)
                     for cell, key in ((0.5, "episodes_05"), (0.2, "episodes_02"))
                     if label == "physical"]  # the force limit is the physical reading's
    return list(dict.fromkeys(team_configs + configs + force_configs))


READING_COLUMNS = ("distance_reading", "collision_sign", "strain_cap_fails", "max_strain",
                   "length")
"""Run fields that tell the reading variants of :func:`reading_configs` and
:func:`strain_rule_configs` apart (``length``: the hose's rest length, m)."""

REWARD_210_READINGS = tuple((distance, sign) for distance in REWARD_DISTANCE_READINGS
                            for sign in (1.0, -1.0))
"""Every declared reading of reward system 210: the distance reading
(:data:`~hosekit.deploy.settings.REWARD_DISTANCE_READINGS`) and the sign of o(V)."""

STRAIN_RULES = {
    "refused, episode goes on": {},
    "refused, episode fails": {"strain_cap_fails": True},
    "no strain cap": {"max_strain": math.inf},
    "1.5 m hose, cap fails": {"strain_cap_fails": True, "length": 1.5},
}
"""Candidate rules of the thesis reading for a move the hose cannot follow, as changes of the
thesis reading's run: the rule it keeps (a refused move spends the step), the strain cap as a
failure (the physical reading's rule), no cap at all (the solver's own limits then decide), and
a 1.5 m hose (an unstated value) whose moves from fresh Algorithm 5.1 configurations never
reach the cap (the hose-length study; later in an episode some still do)."""

RULE_FIELDS = ("strain_cap_fails", "max_strain", "length")
"""The run fields a :data:`STRAIN_RULES` candidate changes."""


def _best_run(base: TeamRun, sizes: dict) -> TeamRun:
    """Fig. 5.20's best run (TRQ, #210, 0.5 m) at the profile's size, from ``base``."""
    return base.replace(cell_size=0.5, n_episodes=sizes["episodes_05"], reward_code=210,
                        algorithm="trq")


def reading_configs(base: TeamRun, sizes: dict) -> list[TeamRun]:
    """TRQ-learning with reward system 210 at 0.5 m (Fig. 5.20's best run) under every
    reading of :data:`REWARD_210_READINGS` other than ``base``'s own (which the main sweep
    runs)."""
    run = _best_run(base, sizes)
    configs = [run.replace(collision_sign=sign, **REWARD_DISTANCE_READINGS[distance])
               for distance, sign in REWARD_210_READINGS]
    return [c for c in configs if c != run]


def strain_rule_configs(base: TeamRun, sizes: dict) -> list[TeamRun]:
    """Fig. 5.20's best run (TRQ, 210, 0.5 m) under each :data:`STRAIN_RULES` candidate but
    ``base``'s own rule (the first, which the main sweep runs); ``base`` must follow the thesis
    reading (the candidates are changes of its rules)."""
    if base.task.reading != "thesis":
        raise ValueError(f"base must follow the thesis reading (the strain rules are its "
                         f"candidates), got reading {base.task.reading!r}")
    run = _best_run(base, sizes)
    return [run.replace(**changes) for name, changes in STRAIN_RULES.items() if changes]


def variant_runs(main_sweep, variant_sweep, base: TeamRun, sizes: dict) -> pd.DataFrame:
    """The runs of Fig. 5.20's best configuration under every reading and strain rule: the
    variant sweep's (:func:`reading_configs`, :func:`strain_rule_configs`) and the main sweep's
    own run of it, with :data:`READING_COLUMNS` and ``strain_rule``."""
    run = _best_run(base, sizes)
    own = [(job, result) for job, result in main_sweep.done() if job.config == run]
    frames = [results_frame(SimpleNamespace(done=lambda: own), reading_columns=True, base=run),
              results_frame(variant_sweep, reading_columns=True, base=run)]
    return pd.concat(frames, ignore_index=True)


VARIANT_COLUMNS = ("success", "failure", "inconclusive", "refused_episodes", "refused_moves",
                   "fail_strain_cap", "fail_simulator_error", "fail_collision", "fail_robot_out",
                   "policy_steps")
"""Columns of the reading and strain-rule tables of Fig. 5.20's best run."""


def reading_summary(variants: pd.DataFrame, rule: str = next(iter(STRAIN_RULES))
                    ) -> pd.DataFrame:
    """Fig. 5.20's best run per reading of reward 210 under strain rule ``rule`` (default the
    thesis reading's own)."""
    chosen = variants[variants["strain_rule"] == rule]
    return summarise(chosen, ["distance_reading", "collision_sign"], columns=VARIANT_COLUMNS)


def strain_rule_summary(variants: pd.DataFrame, distance_reading: str = "centimetres",
                        collision_sign: float = 1.0) -> pd.DataFrame:
    """Fig. 5.20's best run per candidate strain rule (at one reading of reward 210)."""
    chosen = variants[(variants["distance_reading"] == distance_reading)
                      & (variants["collision_sign"] == collision_sign)]
    return summarise(chosen, ["strain_rule"], columns=VARIANT_COLUMNS)


def strain_rule_name(config: TeamRun, base: TeamRun) -> str:
    """The :data:`STRAIN_RULES` name of ``config``'s rule: the candidate whose change of
    ``base`` (a thesis-reading run) gives exactly ``config``'s :data:`RULE_FIELDS`; ``"other"``
    for none of them."""
    rules = tuple(getattr(config, k) for k in RULE_FIELDS)
    for name, changes in STRAIN_RULES.items():
        if rules == tuple(getattr(base.replace(**changes), k) for k in RULE_FIELDS):
            return name
    return "other"


def feasibility_cases(base: TeamRun, sizes: dict, label: str) -> list[tuple]:
    """``(n_robots, cell_size, robot_max_force)`` of the move-feasibility study; under the
    physical reading also two robots without the force limit (``inf``)."""
    cases = [(n, cell, base.robot_max_force) for cell in (0.5, 0.2) for n in sizes["team_sizes"]]
    if label == "physical":  # the force limit is the physical reading's
        cases += [(2, 0.5, np.inf), (2, 0.2, np.inf)]
    return cases


def learning_envs(config: TeamRun) -> tuple[TabularIndex, TabularIndex]:
    """The training (with a pool of initial states) and test environments of a run, sharing
    one :class:`StateIndex`."""
    index = StateIndex(config.state_capacity)
    train_env = TabularIndex(HoseTeamEnv(config.task, hose_params=config.hose,
                                         state_pool=True), index)
    test_env = TabularIndex(HoseTeamEnv(config.task, hose_params=config.hose), index)
    return train_env, test_env


def greedy_outcomes(env, policy: np.ndarray, n_episodes: int, seed) -> dict:
    """:func:`protocol.greedy_outcomes` with ``"failures"``, a Counter of failure kinds
    (:func:`failure_kind`)."""
    counts = protocol.greedy_outcomes(env, policy, n_episodes, seed)
    counts["failures"] = Counter()
    for reason, k in counts["reasons"].items():
        counts["failures"][failure_kind(reason)] += k
    return counts


greedy_episode = protocol.greedy_episode


def job_streams(rng: np.random.Generator) -> list[np.random.SeedSequence]:
    """The two streams of a :func:`train_and_test` job (and of :func:`example_episode`) drawn
    from its generator: training, then validation (or the example's test configurations)."""
    return sweeps.job_streams(rng, 2)


def trained_agent(config: TeamRun, train_env, seed):
    """A fresh agent of ``config`` trained on ``train_env`` (:func:`learning_envs`) from the
    training stream ``seed`` for ``config.n_episodes`` episodes (or its ``call_budget``),
    strain-refused moves restoring the state row (:func:`hosekit.deploy.team.restore_row`)."""
    agent = make_agent(config.algorithm, train_env, config.settings(),
                       rng=np.random.default_rng(seed))
    train_within(agent, train_env, config.n_episodes, config.call_budget, deterministic=True,
                 restore_state=restore_row, progress=False)
    return agent


# --- the job ----------------------------------------------------------------------------------

def train_and_test(config: TeamRun, rng: np.random.Generator) -> dict:
    """Train one agent on the team task and validate it; the job of a sweep.

    Returns plain values: ``episodes``; validation ``success``, ``failure``, ``inconclusive``
    (rates summing to 1), ``n_validation`` and ``blocked`` (rate of validation episodes ending
    in an infeasible move) with the other failure kinds as ``fail_<kind>`` rates;
    ``env_steps`` (simulator steps while training), ``cache_hits``, ``restores``,
    ``cache_fraction``, ``agent_steps``; ``train_time_s`` and ``job_time_s``;
    ``states_visited`` (distinct states numbered during training) and ``states_after_test``;
    ``policy_steps`` (mean steps of a validation episode); ``refused_moves`` (moves refused at
    the strain cap per validation episode, the episode going on: thesis reading) and
    ``refused_episodes`` (the share of validation episodes with one).
    """
    if not isinstance(config, TeamRun):
        raise ValueError(f"config must be a TeamRun, got {type(config).__name__}")
    tic = time.perf_counter()
    train_seed, validation_seed = job_streams(rng)
    train_env, test_env = learning_envs(config)
    agent = trained_agent(config, train_env, train_seed)
    states_visited = len(train_env.index)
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
        "states_after_test": len(train_env.index),
        "refused_moves": counts["refused"] / n,
        "refused_episodes": counts["refused_episodes"] / n,
    }
    for kind in FAILURE_KIND_NAMES:
        result["blocked" if kind == "blocked" else f"fail_{kind}"] = counts["failures"][kind] / n
    result["job_time_s"] = time.perf_counter() - tic
    return result


def move_feasibility(config: TeamConfig, n_configurations: int, rng: np.random.Generator,
                     hose_params: HoseParams | None = None) -> pd.DataFrame:
    """How often each robot's moves can be executed from fresh Algorithm 5.1 configurations.

    For ``n_configurations`` fresh configurations, every robot tries each of the four moves
    from the same starting configuration (the others hold still). Returns one row per robot:
    the fraction of moves that are executed (inconclusive or goal) and the fractions that are
    refused or fail as blocked (force limit), strain_cap (refused at the solver's strain cap:
    a failure if ``strain_cap_fails``, else the episode goes on), collision (robot runs into
    the hose) or other.
    """
    if isinstance(n_configurations, bool) or not isinstance(n_configurations, int) or \
            n_configurations < 1:
        raise ValueError(f"n_configurations must be an integer >= 1, got {n_configurations!r}")
    env = HoseTeamEnv(config, hose_params=hose_params)
    counts = [Counter() for _ in range(config.n_robots)]
    for seed in rng.integers(0, 2**63 - 1, size=n_configurations):
        env.reset(seed=int(seed))
        start = env.snapshot()
        for robot in range(config.n_robots):
            for action in range(4):
                env.load_snapshot({**start, "turn": robot})
                env.observe()
                _, _, _, _, info = env.step(action)
                if info["reason"] in REFUSED:  # refused, the episode going on
                    kind = "strain_cap"
                elif info["outcome"] != "failure":
                    kind = "executed"
                else:
                    kind = failure_kind(info["reason"])
                counts[robot][kind if kind in ("executed", "blocked", "strain_cap", "collision")
                              else "other"] += 1
    total = 4 * n_configurations
    return pd.DataFrame([{"robot": r + 1, "robot_max_force": config.robot_max_force,
                          "hose_length": env.hose_params.length,
                          **{k: counts[r][k] / total
                             for k in ("executed", "blocked", "strain_cap", "collision",
                                       "other")}}
                         for r in range(config.n_robots)])


def example_episode(config: TeamRun, rng: np.random.Generator, n_search: int = 50) -> dict:
    """Train one agent as :func:`train_and_test` does, then record a greedy test episode for
    drawing: the first of ``n_search`` fresh test configurations that reaches the goal, else
    the one in which the robots move most. Returns :func:`greedy_episode`'s record plus
    ``searched`` (episodes tried)."""
    train_seed, test_seed = job_streams(rng)
    train_env, test_env = learning_envs(config)
    policy = trained_agent(config, train_env, train_seed).greedy_policy()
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


def length_study(task: TeamConfig, lengths, cells, n_configurations: int,
                 rng: np.random.Generator) -> pd.DataFrame:
    """:func:`move_feasibility` of every robot for each hose length (m) and cell size (m), the
    task's other settings (its reading) as in ``task``. A length Algorithm 5.1 cannot lay in
    the workspace gets one row per robot with ``laid`` False and no rates."""
    tables = []
    for length in lengths:
        for cell in cells:
            config = task.replace(cell_size=cell)
            try:
                table = move_feasibility(config, n_configurations, rng,
                                         HoseParams(length=float(length)))
                table["laid"] = True
            except RuntimeError:  # Algorithm 5.1 found no valid configuration
                table = pd.DataFrame({"robot": range(1, config.n_robots + 1),
                                      "robot_max_force": config.robot_max_force,
                                      "hose_length": float(length), "laid": False})
            table.insert(0, "cell_size", cell)
            tables.append(table)
    return pd.concat(tables, ignore_index=True)


# --- tables from sweeps -----------------------------------------------------------------------

CONFIG_COLUMNS = ("n_robots", "cell_size", "reward_code", "algorithm", "n_episodes",
                  "robot_max_force")


def results_frame(sweep, reading_columns: bool = False, base: TeamRun | None = None
                  ) -> pd.DataFrame:
    """One row per finished job of a sweep of :func:`train_and_test`; with ``reading_columns``
    also the fields of :data:`READING_COLUMNS` and, given the thesis-reading run ``base`` the
    strain rules change, the rule's name (``strain_rule``, :func:`strain_rule_name`)."""
    if not reading_columns:
        return protocol.results_frame(sweep, CONFIG_COLUMNS)
    frame = protocol.results_frame(sweep, CONFIG_COLUMNS + READING_COLUMNS)
    if base is not None:
        frame["strain_rule"] = [strain_rule_name(job.config, base) for job, _ in sweep.done()]
    return frame


def best_reward_share(frame: pd.DataFrame, reward_code: int,
                      within=("cell_size", "algorithm")) -> np.ndarray:
    """Per replicate, the fraction of combinations ``within`` in which ``reward_code`` has the
    highest validation success of the reward systems run (ties count as best)."""
    keys = [*within, "replicate"]
    best = frame.groupby(keys)["success"].transform("max")
    chosen = frame[frame["reward_code"] == reward_code]
    is_best = (chosen["success"] >= best.loc[chosen.index] - 1e-12).astype(float)
    return is_best.groupby(chosen["replicate"]).mean().to_numpy()


def warmup_jobs() -> list:
    """The tiny job that compiles the team task's kernels ahead of a batch
    (:mod:`hosekit.warmup`; named in ``ch5_two_robots``'s metadata)."""
    return [("team", train_and_test,
             TeamRun.for_reading("thesis").replace(n_episodes=3, n_validation=2))]


__all__ = ["ALGORITHM_LABELS", "OUTCOMES", "TeamRun", "best_reward_share", "example_episode",
           "failure_kind", "greedy_episode", "greedy_outcomes", "mean_ci", "move_feasibility",
           "rate_ci", "results_frame", "summarise", "train_and_test", "wilson_interval"]
