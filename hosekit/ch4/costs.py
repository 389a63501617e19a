"""What ``notebooks/ch4_rl_algorithms`` costs, for ``python -m hosekit.run --estimate``.

:func:`rl_algorithms_plan` lists the notebook's training runs (every algorithm and seed of the
Taxi-v4 and CliffWalking-v1 studies of :func:`~hosekit.ch4.comparison.notebook_configs`, one
after another in the notebook's process) with their greedy test episodes, as
:class:`hosekit.costs.Work` items. What is timed, on this machine:

- each algorithm on each task, trained from scratch for a fraction of a second: the time of
  an episode is fitted as ``a + b × agent steps (+ c × simulator calls for TRQ-learning)``;
- greedy test episodes of the optimal policy (value iteration) and of an untrained agent (which
  runs to ``max_steps``).

What is modeled: the agent steps and simulator calls of a run of ``n`` episodes, from the
recorded quick run in ``data/`` (``table_4_7_taxi_test_curves.csv``: cumulative simulator
calls at every evaluation, interpolated in ``n`` and extrapolated with the last interval's
slope; ``table_4_7_cliffwalking.csv``: the totals of the quick profile's run, scaled linearly
in ``n``). TRQ-learning takes Q-learning's steps (on a deterministic task it reproduces
Q-learning's Q-table, see :mod:`hosekit.ch4.comparison`) and its own recorded calls. A Taxi test
episode costs the optimal policy's price where the recorded evaluations terminated and the
untrained agent's where they did not; CliffWalking's test episodes are charged at the untrained
price (an upper bound). Without records every episode is charged ``max_steps`` steps.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd

from hosekit import REPO_ROOT, check_profile
from hosekit.agents import QLearning, make_agent, optimal_q_values
from hosekit.agents import kernels as agent_kernels
from hosekit.ch4 import comparison
from hosekit.costs import Probe, Sample, Work, timed, timed_on_free_core

ALGORITHM_NAMES = {"q_learning": "Q-learning", "dyna_q": "Dyna-Q", "trq": "TRQ-learning"}
"""As :data:`hosekit.ch4.comparison.LABELS` (the recorded tables' ``algorithm`` column)."""


def _config(env_id: str) -> comparison.ComparisonConfig:
    return comparison.ComparisonConfig(env_id=env_id, settings=comparison.NOTEBOOK_SETTINGS)


# --- probes -----------------------------------------------------------------------------------

_FITS: dict = {}


def _fit(env_id: str, algorithm: str, budget: float) -> tuple[float, float, float, int]:
    """``(a, b, c, episodes)``: seconds per episode, per agent step, per simulator call."""
    key = (env_id, algorithm, budget)
    if key in _FITS:
        return _FITS[key]
    agent_kernels.warm_up()  # as run_comparison does: compile outside the sample
    env = comparison.make_env(_config(env_id))
    agent = make_agent(algorithm, env, comparison.NOTEBOOK_SETTINGS, rng=0)
    # warm up outside the sample; TRQ-learning until its cache serves part of the steps, so
    # that the sample separates the price of a step from that of a simulator call
    warm = 200 if algorithm == "trq" else 5
    agent.train(env, warm, progress=False)

    def block():
        agent.train(env, 10, progress=False)
        return 0.0

    wall, cpu = time.perf_counter(), time.process_time()
    timed(block, budget, minimum=2)
    share = min((time.process_time() - cpu) / max(time.perf_counter() - wall, 1e-12), 1.0)
    history = agent.history().iloc[warm:]
    seconds = history["wall_time_s"].to_numpy(float) * share
    length = history["length"].to_numpy(float)
    calls = history["env_steps"].to_numpy(float)
    columns = [np.ones_like(length), length] + ([calls] if algorithm == "trq" else [])
    coefficients = np.linalg.lstsq(np.column_stack(columns), seconds, rcond=None)[0]
    coefficients = np.maximum(coefficients, 0.0)
    if coefficients[1] == 0.0:  # too little spread in the lengths: all of it per step
        coefficients = np.zeros_like(coefficients)
        coefficients[1] = seconds.sum() / max(length.sum(), 1.0)
    a, b = coefficients[:2]
    c = coefficients[2] if algorithm == "trq" else 0.0
    _FITS[key] = (float(a), float(b), float(c), len(history))
    return _FITS[key]


def episode_sample(env_id: str, algorithm: str, budget: float) -> Sample:
    """Seconds per training episode, apart from its steps (the fit's ``a``)."""
    a, b, c, n = _fit(env_id, algorithm, budget)
    return Sample(a, 0.0, f"{env_id} {algorithm}: {n} training episodes timed, fit a + b x "
                  f"steps (+ c x calls): a = {1e6 * a:.1f} us per episode")


def step_sample(env_id: str, algorithm: str, budget: float) -> Sample:
    """Seconds per agent step of a training episode (the fit's ``b``)."""
    a, b, c, n = _fit(env_id, algorithm, budget)
    return Sample(b, 0.0, f"{env_id} {algorithm}: same {n} episodes, b = {1e6 * b:.2f} us "
                  f"per agent step")


def call_sample(env_id: str, algorithm: str, budget: float) -> Sample:
    """Seconds per simulator call of TRQ-learning, beyond its step (the fit's ``c``)."""
    a, b, c, n = _fit(env_id, algorithm, budget)
    return Sample(c, 1.0, f"{env_id} {algorithm}: same {n} episodes, c = {1e6 * c:.2f} us "
                  f"per simulator call")


def test_sample(env_id: str, trained: bool, budget: float) -> Sample:
    """Seconds per greedy test episode of the optimal policy (``trained``) or of an untrained
    agent (to ``max_steps``)."""
    config = _config(env_id)
    env = comparison.make_env(config)
    agent = QLearning.for_env(env, config.settings, rng=0)
    if trained:
        agent.q[:] = optimal_q_values(env, config.settings.gamma)
    episodes = 10
    seconds, _, calls = timed_on_free_core(
        lambda: float(agent.evaluate(env, episodes, seed=0).mean_return is not None),
        budget, minimum=2)
    which = "optimal policy" if trained else "untrained agent"
    return Sample(seconds / episodes, 0.0, f"{env_id} greedy tests, {which}: "
                  f"{calls * episodes} timed, {1e6 * seconds / episodes:.0f} us each")


# --- the model of steps and calls -------------------------------------------------------------

def _record(data_dir, name: str) -> pd.DataFrame | None:
    for folder in dict.fromkeys(p for p in (data_dir, REPO_ROOT / "data") if p):
        path = Path(folder) / f"{name}.csv"
        if path.exists():
            return pd.read_csv(path)
    return None


def _along(points: pd.Series, n: int) -> float:
    """``points`` (index: episodes, values: cumulative count) at ``n``: interpolated,
    extrapolated past the last point with the last interval's slope."""
    x, y = points.index.to_numpy(float), points.to_numpy(float)
    if n <= x[-1]:
        return float(np.interp(n, x, y))
    slope = (y[-1] - y[-2]) / (x[-1] - x[-2]) if len(x) > 1 else y[-1] / x[-1]
    return float(y[-1] + slope * (n - x[-1]))


def run_counts(config: comparison.ComparisonConfig, algorithm: str, data_dir=None
               ) -> tuple[float, float, float, str]:
    """``(agent steps, simulator calls, share of terminated test episodes, model note)`` of
    one run of ``algorithm`` for ``config.n_episodes`` episodes."""
    n, cap = config.n_episodes, config.n_episodes * config.settings.max_steps
    stepper = "q_learning" if algorithm == "trq" else algorithm
    if config.env_id == "Taxi-v4":
        curves = _record(data_dir, "table_4_7_taxi_test_curves")
        if curves is not None:
            mean = curves.groupby(["algorithm", "episode"])[["cum_env_steps",
                                                              "test_terminated"]].mean()
            steps = _along(mean.loc[stepper]["cum_env_steps"], n)
            calls = _along(mean.loc[algorithm]["cum_env_steps"], n)
            tests = mean.loc[stepper]["test_terminated"]
            terminated = float(np.mean(list(tests[tests.index <= n])
                                       + [1.0] * int(max(n - tests.index.max(), 0)
                                                     // config.eval_every)))
            return min(steps, cap), min(calls, cap), terminated, (
                "Taxi steps and calls modeled from data/table_4_7_taxi_test_curves.csv "
                "(interpolated, extrapolated with the last interval's slope)")
    else:
        table = _record(data_dir, "table_4_7_cliffwalking")
        if table is not None:
            recorded = comparison.SIZES["quick"]["cliff_episodes"]
            rows = table.set_index("algorithm")["total_sim_steps"]
            scale = n / recorded
            steps = rows[ALGORITHM_NAMES[stepper]] * scale
            calls = rows[ALGORITHM_NAMES[algorithm]] * min(scale, 1.0) if algorithm == "trq" \
                else steps
            return min(steps, cap), min(calls, cap), 0.0, (
                "CliffWalking steps modeled from the quick run's totals in "
                "data/table_4_7_cliffwalking.csv, scaled linearly in episodes; its test episodes "
                "charged as an untrained agent's (an upper bound)")
    return cap, cap, 0.0, "ch4: no recorded run in data/, every episode charged max_steps steps"


# --- the plan ---------------------------------------------------------------------------------

def rl_algorithms_plan(profile: str, n_seeds: int = 0, data_dir=None, **_) -> list[Work]:
    """The work of ``notebooks/ch4_rl_algorithms.ipynb`` at ``profile`` (its parameters)."""
    check_profile(profile)
    items = []
    for config in comparison.notebook_configs(profile, n_seeds):
        env_id = config.env_id
        evaluations = config.n_episodes // config.eval_every + 1
        tests = evaluations * config.n_test_episodes
        for algorithm in config.algorithms:
            steps, calls, terminated, model = run_counts(config, algorithm, data_dir)
            parts = [(Probe(episode_sample, (env_id, algorithm)), float(config.n_episodes)),
                     (Probe(step_sample, (env_id, algorithm)), steps),
                     # the evaluations, and the optimal policy's own test return per run
                     (Probe(test_sample, (env_id, True)),
                      terminated * tests + config.n_test_episodes),
                     (Probe(test_sample, (env_id, False)), (1 - terminated) * tests)]
            if algorithm == "trq":
                parts.append((Probe(call_sample, (env_id, algorithm)), calls))
            items.append(Work(f"{env_id} {ALGORITHM_NAMES[algorithm]}", tuple(parts),
                              jobs=config.n_seeds, episodes=config.n_episodes, tests=tests,
                              sim_steps=calls, model=model))
    return items
