"""Chapter 5 scored under every test harness: which test did the thesis run?

The thesis never says through which dynamics its test episodes ran (§5.6, §5.9; see
:mod:`hosekit.experiment.harness`). Each job here trains exactly as the chapter's own job
(:func:`hosekit.ch5.single.train_and_test`, :func:`hosekit.ch5.team.train_and_test`: the same
configuration, the same random streams, so the simulator column reproduces the committed
tables) and then tests the one greedy policy on the same fresh configurations under the three
harnesses, with:

- the **outcome split** per harness: goal, failure, inconclusive and ``off_model``, and the
  success over decisive episodes, goals / (goals + failures) (the denominator the thesis's
  remark on inconclusive episodes "biasing the success statistics" suggests, lines 5321-5323);
- the **Markov gap** of the state, in the simulator: the share of test steps whose simulated
  successor differs from T(s, a) (TRQ's and Dyna-Q's tables; the first successor seen in
  training for Q-learning) and from the most frequent successor seen in training, the
  episodes that leave the model, and the success of those that stay on it.

Q-learning keeps no model, so its ``model`` and ``hybrid`` columns are its simulator test
(``tested_in`` says so): under the hypothesis that the thesis tested TRQ-learning in its own
model, Q-learning could still only have been tested in the simulator.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from hosekit.agents import make_agent
from hosekit.ch5 import single, team
from hosekit.deploy import HoseDeployEnv
from hosekit.experiment import greedy_outcomes
from hosekit.experiment.harness import (
    HARNESS_OUTCOMES,
    HARNESSES,
    OFF_MODEL,
    Model,
    TransitionCounter,
    agent_model,
    representative_restore,
)
from hosekit.stats import mean_ci

RATES = ("success", "failure", "inconclusive", "off_model", "decisive_success")
"""The rates of each harness's row: the four outcomes over all test episodes, and goals over
goals + failures."""

GAP_COLUMNS = ("model_gap", "frequent_gap", "left_model", "on_model_success",
               "branching_pairs")
"""The Markov-gap measures of a run (simulator harness): shares of known test steps whose
successor differs from T(s, a) and from the most frequent training successor, the share of
test episodes that leave the model, the success of those that stay on it, and the share of
pairs executed more than once in training whose successors differ."""


def _rates(counts: dict, n: int) -> dict:
    goals, failures = counts["goal"], counts["failure"]
    rates = {"success": goals / n, "failure": failures / n,
             "inconclusive": counts["inconclusive"] / n,
             "off_model": counts.get(OFF_MODEL, 0) / n,
             "decisive_success": goals / (goals + failures) if goals + failures else np.nan}
    rates["simulator_steps"] = counts.get("simulator_steps", counts["steps"])
    rates["steps"] = counts["steps"]
    return rates


def _gap(counts: dict, n: int, counter: TransitionCounter | None) -> dict:
    stayed = n - counts["left_model"]
    repeated, branching = counter.branching() if counter is not None else (0, 0)
    frequent = counts.get("frequent_steps", 0)
    return {"model_gap": counts["model_mismatch"] / max(counts["model_steps"], 1),
            "frequent_gap": counts["frequent_mismatch"] / frequent if frequent else np.nan,
            "left_model": counts["left_model"] / n,
            "on_model_success": counts["on_model_goal"] / stayed if stayed else np.nan,
            "branching_pairs": branching / repeated if repeated else np.nan,
            "known_steps": counts["model_steps"] / max(counts["steps"], 1)}


def score(agent, train_env, test_env, n: int, seed) -> dict:
    """Test ``agent``'s greedy policy on ``n`` fresh configurations drawn from ``seed`` under
    every harness; ``train_env`` is the environment it trained on (a
    :class:`TransitionCounter` adds the most frequent training successors to the Markov gap;
    an agent without a model needs one). Returns ``{"<harness>_<rate>": ...}`` for every
    :data:`RATES` and :data:`HARNESSES`, the simulator's calls per harness,
    :data:`GAP_COLUMNS`, ``known_steps`` (the share of simulator test steps whose pair the
    model knows) and ``tested_in_model`` (whether the agent had a model to be tested in)."""
    policy = agent.greedy_policy()
    model = agent_model(agent)
    shape = agent.q.shape
    counter = train_env if isinstance(train_env, TransitionCounter) else None
    if model is None and counter is None:
        raise ValueError("train_env must be a TransitionCounter for an agent without a model "
                         "(its Markov gap needs the training successors)")
    first = model.next_state if model is not None else counter.first_seen(shape)
    frequent = counter.most_frequent(shape) if counter is not None else None
    gap_model = model if model is not None else Model(first, np.zeros(shape), np.zeros(shape))
    runs = {"simulator": greedy_outcomes(test_env, policy, n, seed, model=gap_model,
                                         frequent=frequent)}
    if model is not None:
        runs["model"] = greedy_outcomes(test_env, policy, n, seed, harness="model",
                                        model=model)
        runs["hybrid"] = greedy_outcomes(test_env, policy, n, seed, harness="hybrid",
                                         model=model, restore=representative_restore(train_env))
    result = {"tested_in_model": model is not None}
    for name in HARNESSES:
        counts = runs.get(name, runs["simulator"])
        result.update({f"{name}_{key}": value for key, value in _rates(counts, n).items()})
    result.update(_gap(runs["simulator"], n, counter))
    return result


def single_job(config: single.DeployRun, rng: np.random.Generator) -> dict:
    """Train one single-robot run as :func:`hosekit.ch5.single.train_and_test` does (same
    streams; no learning curve) and :func:`score` it on its ``n_validation`` configurations."""
    train_seed, _, validation_seed, _ = single.job_streams(rng)
    task = config.task
    train_env = TransitionCounter(HoseDeployEnv(task, hose_params=config.hose, state_pool=True))
    test_env = HoseDeployEnv(task, hose_params=config.hose, state_pool=False)
    agent = make_agent(config.algorithm, train_env, config.settings(),
                       rng=np.random.default_rng(train_seed))
    single.train_blocks(config, agent, train_env)
    result = score(agent, train_env, test_env, config.n_validation, validation_seed)
    return {**result, "episodes": agent.counters.episodes, "env_steps": agent.counters.env_steps,
            "states_visited": len(train_env.unwrapped.representatives)}


def team_job(config: team.TeamRun, rng: np.random.Generator) -> dict:
    """Train one team run as :func:`hosekit.ch5.team.train_and_test` does (same streams) and
    :func:`score` it on its ``n_validation`` configurations."""
    train_seed, validation_seed = team.job_streams(rng)
    train_env, test_env = team.learning_envs(config)
    counted = TransitionCounter(train_env)
    agent = team.trained_agent(config, counted, train_seed)
    states = len(train_env.index)
    result = score(agent, counted, test_env, config.n_validation, validation_seed)
    return {**result, "episodes": agent.counters.episodes, "env_steps": agent.counters.env_steps,
            "states_visited": states}


def single_configs(size: single.StudySize, base: single.DeployRun) -> list[single.DeployRun]:
    """Table 5.3's runs (and X0 with TRQ-learning) at ``size``: those of the chapter's table."""
    return single.table_5_3_configs(size, base)


def team_configs(base: team.TeamRun, sizes: dict) -> list[team.TeamRun]:
    """Every two-robot cell of Figs. 5.20-5.22 (reward × algorithm × cell size) at the
    reading's force limit: the chapter's grid without its team-size and force studies."""
    return [c for c in team.sweep_configs(base, sizes, base.task.reading)
            if c.n_robots == 2 and c.robot_max_force == base.robot_max_force]


RUN_COLUMNS = ("cell_size", "state_model", "reward_code", "algorithm", "n_episodes")
"""The configuration columns of a single-robot harness run."""

TEAM_COLUMNS = ("cell_size", "reward_code", "algorithm", "n_episodes")
"""The configuration columns of a two-robot harness run."""


def runs_frame(sweep, columns=RUN_COLUMNS, of: type | None = None) -> pd.DataFrame:
    """One row per finished harness job (of the configuration class ``of`` only, if given):
    its configuration columns, the :data:`ONE_CHANGES` reading of its task, replicate and
    results."""
    rows = []
    for job, result in sweep.done():
        if of is not None and not isinstance(job.config, of):
            continue
        row = {name: getattr(job.config, name) for name in columns}
        rows.append({**row, "task_reading": reading_of(job.config), "replicate": job.replicate,
                     **result})
    return pd.DataFrame(rows)


def harness_table(runs: pd.DataFrame, keys) -> pd.DataFrame:
    """The runs in long form, one row per configuration and harness: each rate's mean over
    seeds with its 95 % Student-t interval (clipped to [0, 1]), the seeds and the simulator
    calls per test episode, plus the simulator's Markov-gap measures on the simulator rows."""
    rows = []
    for key, group in runs.groupby(list(keys), sort=True):
        base = dict(zip(keys, key if isinstance(key, tuple) else (key,), strict=True))
        for name in HARNESSES:
            row = {**base, "harness": name, "n_seeds": len(group),
                   "tested_in": name if bool(group["tested_in_model"].all()) else "simulator"}
            for rate in RATES:
                values = group[f"{name}_{rate}"].dropna().to_numpy()
                mean, low, high = mean_ci(values) if len(values) else (np.nan,) * 3
                row[rate], row[f"{rate}_low"], row[f"{rate}_high"] = \
                    mean, max(0.0, low), min(1.0, high)
            row["simulator_steps"] = float(group[f"{name}_simulator_steps"].mean())
            for column in GAP_COLUMNS:
                row[column] = float(group[column].mean()) if name == "simulator" else np.nan
            rows.append(row)
    return pd.DataFrame(rows)


# --- the study's size and runs ------------------------------------------------------------

HARNESS_SEEDS = {"smoke": 1, "quick": 5, "full": 5}
"""Seeds of every configuration of the harness study per profile (our choice: 5 at quick, the
Table 5.3 runs' own)."""

ONE_CHANGES = {"cell centres": {"robot_positions": "cell_centres"},
               "V lookahead": {"collision_flags": "lookahead"}}
"""The Markov-gap study's one-change readings of the task (each a field of
:class:`~hosekit.deploy.settings.TaskSettings`; a one-change run draws its own streams, and
its rates carry their own intervals over seeds)."""


def single_study(profile: str, base: single.DeployRun, n_seeds: int = 0):
    """``(configs, seeds)`` of the single-robot harness runs: Table 5.3's runs at the
    profile's size, as the chapter's notebook runs them."""
    seeds = n_seeds or HARNESS_SEEDS[profile]
    size = single.STUDY_SIZES[profile].with_seeds(seeds)
    return single_configs(size, base), seeds


def team_study(profile: str, base: team.TeamRun, n_seeds: int = 0):
    """``(configs, seeds)`` of the two-robot harness runs: every cell of Figs. 5.20-5.22."""
    sizes = team.TEAM_SIZES[profile]
    return team_configs(team.sized_base(base, sizes), sizes), n_seeds or HARNESS_SEEDS[profile]


def one_change_configs(single_configs_, team_configs_) -> list:
    """The Markov-gap runs: Table 5.3's TRQ runs on X1 and X2 and its Q-learning run, and
    TRQ-learning with #10 and #210 at 0.5 m on two robots, each under every
    :data:`ONE_CHANGES` reading."""
    picked = [c for c in single_configs_ if c.state_model in ("X1", "X2") or
              c.algorithm == "q_learning"]
    picked += [c for c in team_configs_ if c.algorithm == "trq" and c.cell_size == 0.5
               and c.reward_code in (10, 210)]
    return [c.replace(**change) for c in picked for change in ONE_CHANGES.values()]


def reading_of(config) -> str:
    """The :data:`ONE_CHANGES` name of a run's task reading, ``"as declared"`` for neither."""
    for name, change in ONE_CHANGES.items():
        if all(getattr(config, k) == v for k, v in change.items()):
            return name
    return "as declared"


__all__ = ["GAP_COLUMNS", "HARNESS_OUTCOMES", "HARNESS_SEEDS", "ONE_CHANGES", "RATES",
           "RUN_COLUMNS", "TEAM_COLUMNS", "harness_table", "one_change_configs", "reading_of",
           "runs_frame", "score", "single_configs", "single_job", "single_study",
           "team_configs", "team_job", "team_study"]
