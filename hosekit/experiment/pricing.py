"""What a learning run or a ceiling search costs, for ``python -m hosekit.run --estimate``.

Each chapter's plan function (named in its notebooks' metadata ``hosekit.plan``) lists its runs
as :class:`hosekit.costs.Work` items built here. What is timed (the probes, a fraction of a
second each):

- a Q-learning training episode of each task (reset plus simulator steps); greedy test episodes
  are charged at the same price per episode;
- TRQ-learning on each task: its per-episode time is fitted as ``a + b × simulator calls`` over
  the sampled episodes, so ``a`` is the price of an episode the cache serves (a reset and the
  cached steps) and ``b`` that of one simulator call (with its restore);
- a ceiling search (:func:`search_work`) is charged as resets and simulator steps at the TRQ
  probe's prices.

What is modeled: how many times TRQ-learning calls the simulator in ``n`` episodes. It grows
far slower than ``n`` (the cache fills up), and the only way to know it is to run:
:func:`trq_calls` interpolates, on log-log axes, the recorded runs of the checkout's ``data/``
folder (:func:`single_robot_trq_model`: ``ch5_trq_determinism_<reading>.csv`` for the single
robot at the quick profile's length, ``ch5_thesis_scale*.csv`` for X1 at the thesis's 17.39 M
episodes), starting from one episode's steps, and extrapolates beyond the longest record with
the slope of the longest record. Without records every TRQ step is charged as a simulator call
(an upper bound).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from hosekit import REPO_ROOT
from hosekit.agents import make_agent
from hosekit.costs import Probe, Sample, Work, timed
from hosekit.deploy.env import HoseDeployEnv
from hosekit.deploy.settings import TeamConfig
from hosekit.deploy.team import HoseTeamEnv, StateIndex, TabularIndex, restore_row
from hosekit.experiment.planner import CEILING_PARTS, DEFAULT_MAX_NODES
from hosekit.experiment.protocol import LearningRun

PROBE_BUDGET = 0.2
"""Seconds each probe times (at least a few episodes whatever the budget); our choice, so
that every profile's estimate takes well under 30 s."""


# --- probes -----------------------------------------------------------------------------------

PROBE_STATE_CAPACITY = 200_000
"""Rows of a team probe's Q-table (distinct states numbered on first visit; our choice, the
team runs' default)."""


def _training_env(config):
    """The training environment of ``config``'s task (with its pool of initial states)."""
    if isinstance(config.task, TeamConfig):
        return TabularIndex(HoseTeamEnv(config.task, hose_params=config.hose, state_pool=True),
                            StateIndex(getattr(config, "state_capacity", PROBE_STATE_CAPACITY)))
    return HoseDeployEnv(config.task, hose_params=config.hose, state_pool=True)


def _train_sample(config, budget: float) -> pd.DataFrame:
    """Train ``config.algorithm`` for about ``budget`` seconds; its per-episode history, with
    the wall times scaled to a free core (by the process's CPU time over its wall time)."""
    env = _training_env(config)
    agent = make_agent(config.algorithm, env, config.settings(), rng=np.random.default_rng(0))
    restore = restore_row if isinstance(config.task, TeamConfig) else None
    extra = {"deterministic": True, "restore_state": restore} if config.algorithm == "trq" \
        else {}
    agent.train(env, 2, progress=False, **extra)  # compile and warm up outside the sample
    warm = agent.counters.episodes

    def block():
        agent.train(env, 5, progress=False, **extra)
        return 0.0

    wall, cpu = time.perf_counter(), time.process_time()
    timed(block, budget, minimum=2)
    share = (time.process_time() - cpu) / (time.perf_counter() - wall)
    history = agent.history().iloc[warm:].copy()
    # price a free core: the wall time of each episode times the share of a core this
    # process had while the sample ran (below 1 when other work shares the cores)
    history["wall_time_s"] *= min(share, 1.0)
    return history


def q_episode_sample(config, budget: float = PROBE_BUDGET) -> Sample:
    """Seconds and simulator steps per Q-learning training episode of ``config``'s task."""
    history = _train_sample(config.replace(algorithm="q_learning"), budget)
    seconds = float(history["wall_time_s"].mean())
    steps = float(history["env_steps"].mean())
    return Sample(seconds, steps, f"{_task_label(config)}: {len(history)} Q-learning "
                  f"episodes timed, {1e3 * seconds:.2f} ms and {steps:.1f} simulator steps each")


def _trq_fit(config, budget: float) -> tuple[float, float, int]:
    history = _train_sample(config.replace(algorithm="trq"), budget)
    calls = history["env_steps"].to_numpy(dtype=float)
    seconds = history["wall_time_s"].to_numpy()
    if np.ptp(calls) > 0:
        per_call, per_episode = np.polyfit(calls, seconds, 1)
    else:
        per_call, per_episode = 0.0, float(seconds.mean())
    served = seconds[calls == 0]
    if per_episode <= 0 or per_call <= 0:  # too few misses or hits to separate them
        per_episode = float(served.mean()) if served.size else float(seconds.mean())
        per_call = float((seconds.sum() - per_episode * len(seconds)) / max(calls.sum(), 1.0))
    if per_episode <= 0 or per_call <= 0:  # still noise (a loaded machine, a short sample):
        # one price for an episode and for a call, from the total
        per_episode = per_call = float(seconds.sum() / (len(seconds) + calls.sum()))
    return float(per_episode), float(per_call), len(history)


_FITS: dict = {}


def _cached_fit(config, budget):
    key = (config.replace(algorithm="trq"), budget)
    if key not in _FITS:
        _FITS[key] = _trq_fit(config, budget)
    return _FITS[key]


def trq_episode_sample(config, budget: float = PROBE_BUDGET) -> Sample:
    """Seconds per TRQ-learning episode the cache serves (the fit's intercept)."""
    per_episode, _, n = _cached_fit(config, budget)
    return Sample(per_episode, 0.0, f"{_task_label(config)}: {n} TRQ episodes timed, fit "
                  f"a + b x calls: a = {1e3 * per_episode:.3f} ms per cache-served episode")


def trq_call_sample(config, budget: float = PROBE_BUDGET) -> Sample:
    """Seconds per TRQ-learning simulator call, restore included (the fit's slope)."""
    _, per_call, n = _cached_fit(config, budget)
    return Sample(per_call, 1.0, f"{_task_label(config)}: same {n} TRQ episodes, "
                  f"b = {1e3 * per_call:.3f} ms per simulator call")


def _task_label(config) -> str:
    task = config.task
    robots = f"{task.n_robots} robots, " if task.n_robots > 1 else ""
    return f"{robots}{task.cell_size:g} m cells, {task.reading} reading"


# --- the TRQ model ----------------------------------------------------------------------------

def records(data_dir, name: str) -> pd.DataFrame | None:
    """The recorded table ``<name>.csv`` of ``data_dir``, else of the checkout's ``data/``, else
    None."""
    for folder in dict.fromkeys(Path(d) for d in (data_dir, REPO_ROOT / "data") if d):
        path = folder / f"{name}.csv"
        if path.exists():
            return pd.read_csv(path)
    return None


def trq_calls(n_episodes: int, points, cap_per_episode: float, tail_slope=None) -> float:
    """Simulator calls of a TRQ-learning run of ``n_episodes``, interpolated on log-log axes
    through ``points`` (``(episodes, calls)``, measured), extrapolated past the last point with
    ``tail_slope`` (default: the last segment's) and at most ``cap_per_episode`` per episode."""
    if n_episodes <= 0:
        return 0.0
    cap = cap_per_episode * n_episodes
    points = sorted((float(e), float(c)) for e, c in points if e > 0 and c > 0)
    if len(points) < 2:
        return cap
    x, y = np.log([p[0] for p in points]), np.log([p[1] for p in points])
    n = math.log(n_episodes)
    if n <= x[-1]:
        calls = math.exp(np.interp(n, x, y))
    else:
        slope = tail_slope if tail_slope is not None else (y[-1] - y[-2]) / (x[-1] - x[-2])
        calls = math.exp(y[-1] + slope * (n - x[-1]))
    return min(calls, cap)


def single_robot_trq_model(reading: str, data_dir):
    """``(points by state model, one episode's steps, tail slope, note)`` for the single
    robot under ``reading``."""
    quick = records(data_dir, f"ch5_trq_determinism_{reading}")
    scale = records(data_dir, "ch5_thesis_scale")
    curves = records(data_dir, "ch5_thesis_scale_curves")
    points: dict[str, list] = {}
    first = None
    if quick is not None:
        for row in quick.itertuples():
            if row.algorithm == "trq":
                points.setdefault(row.state_model, []).append((row.episodes, row.env_steps))
            elif row.algorithm == "q_learning" and row.state_model == "X0":
                first = row.env_steps / row.episodes
    tail = None
    long_runs = []
    for frame in (scale, curves):
        if frame is not None:
            long_runs += [(r.state_model, r.episodes, r.env_steps) for r in frame.itertuples()
                          if r.reading == reading and r.algorithm == "trq"]
    for model, episodes, calls in long_runs:
        points.setdefault(model, []).append((episodes, calls))
    longest = max(long_runs, key=lambda r: r[1], default=None)
    if longest is not None and longest[0] in points:
        short = min(points[longest[0]])
        if short[0] < longest[1]:
            tail = math.log(longest[2] / short[1]) / math.log(longest[1] / short[0])
    if first is not None:
        for model in points:
            points[model].append((1, first))
    note = ("TRQ simulator calls modeled from the recorded runs in data/ (log-log "
            "interpolation" + (f", slope {tail:.3f} past the longest run, from the thesis-scale "
                               f"{longest[0]} run" if tail is not None else "") + ")")
    if not points:
        note = "TRQ simulator calls: no recorded run in data/, every TRQ step charged as a call"
    return points, tail, note


# --- work items -------------------------------------------------------------------------------

def curve_tests(n_episodes: int, test_every: int, n_curve_tests: int) -> int:
    """Greedy test episodes of a learning curve: ``n_curve_tests`` at the start and after every
    block of ``test_every`` of ``n_episodes`` training episodes."""
    return (1 + math.ceil(n_episodes / test_every)) * n_curve_tests


def test_episodes(config) -> int:
    """Greedy test episodes of a run: its learning-curve tests (if it has a curve) and its
    validation."""
    curve = 0
    if hasattr(config, "test_every"):
        curve = curve_tests(config.n_episodes, config.test_every, config.n_curve_tests)
    return curve + config.n_validation


def run_work(label: str, config, jobs: int, sweep: str, calls_model, reading: str,
             tests: int | None = None) -> Work:
    """One training configuration run ``jobs`` times in ``sweep``: its training episodes and
    ``tests`` greedy test episodes (default :func:`test_episodes`), TRQ-learning's simulator
    calls from ``calls_model(config) -> (calls, note)``."""
    q_probe = Probe(q_episode_sample, (probe_config(config, "q_learning", reading),))
    tests = test_episodes(config) if tests is None else tests
    parts = [(q_probe, tests)]
    if config.algorithm == "q_learning":
        parts.append((q_probe, config.n_episodes))
        return Work(label, tuple(parts), jobs, sweep, config.n_episodes, tests)
    trq = probe_config(config, "trq", reading)
    calls, note = calls_model(config)
    calls += getattr(config, "mismatch_samples", 0)
    parts += [(Probe(trq_episode_sample, (trq,)), config.n_episodes),
              (Probe(trq_call_sample, (trq,)), calls)]
    return Work(label, tuple(parts), jobs, sweep, config.n_episodes, tests, model=note)


def probe_config(config, algorithm: str, reading: str) -> LearningRun:
    """The run a probe times: one per reading, cell size and team size, with the task's
    default reward system, X0 for Q-learning and X1 for TRQ-learning (one robot), the
    reading's own force limit and the hose of ``config``'s base (variants of the force limit,
    the stiffness or the hose length are charged at the base's price: a model)."""
    task = type(config.task).for_reading(reading)
    changes = {"cell_size": config.task.cell_size}
    if isinstance(config.task, TeamConfig):
        changes["n_robots"] = config.task.n_robots
    else:
        changes["state_model"] = "X1" if algorithm == "trq" else "X0"
    return LearningRun(task=task.replace(**changes), algorithm=algorithm)


def search_work(label: str, config, n_configurations: int, nodes: float | None,
                 sweep: str | None, reading: str) -> Work:
    """``n_configurations`` searches of ``nodes`` simulator steps each (a reset and the
    steps), priced by the TRQ probe of ``config``'s task, in the jobs :func:`run_ceilings
    <hosekit.experiment.planner.run_ceilings>` splits them into."""
    trq = probe_config(config, "trq", reading)
    model = "" if nodes is not None else \
        "ceiling: no recorded run in data/, each search charged its whole node budget"
    nodes = nodes if nodes is not None else getattr(config, "max_nodes", DEFAULT_MAX_NODES)
    parts = min(CEILING_PARTS, n_configurations)  # run_ceilings' split
    per_job = n_configurations / parts
    return Work(label, ((Probe(trq_episode_sample, (trq,)), per_job),
                        (Probe(trq_call_sample, (trq,)), per_job * nodes)),
                parts, sweep, sim_steps=per_job * nodes, model=model)
