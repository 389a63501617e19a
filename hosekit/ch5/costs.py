"""What the chapter 5 notebooks cost, for ``python -m hosekit.run --estimate``.

:func:`single_robot_plan` and :func:`two_robots_plan` list the jobs the notebooks
``ch5_single_robot`` and ``ch5_two_robots`` run, from the same size tables and configuration
functions (:data:`~hosekit.ch5.single.STUDY_SIZES`, :func:`~hosekit.ch5.single.table_5_3_configs`,
:data:`~hosekit.ch5.team.TEAM_SIZES`, :func:`~hosekit.ch5.team.sweep_configs`, ...), as
:class:`hosekit.costs.Work` items. What is timed (the probes, a fraction of a second each):

- a Q-learning training episode of each task (reset plus simulator steps); greedy test episodes
  are charged at the same price per episode;
- TRQ-learning on each task: its per-episode time is fitted as ``a + b × simulator calls`` over
  the sampled episodes, so ``a`` is the price of an episode the cache serves (a reset and the
  cached steps) and ``b`` that of one simulator call (with its restore);
- the ceiling searches and the move-feasibility study are charged as resets and simulator
  steps at the TRQ probe's prices, with the steps per search of the recorded ceiling runs
  (``data/ch5_ceiling_<reading>.csv``, ``data/ch5_two_robots_ceiling_<reading>.csv``; a hose
  length without a record was not laid and is not searched) and four moves per robot and
  configuration for the feasibility study.

What is modeled: how many times TRQ-learning calls the simulator in ``n`` episodes. It grows
far slower than ``n`` (the cache fills up), and the only way to know it is to run: the model
interpolates, on log-log axes, the recorded runs of the checkout's ``data/`` folder
(``ch5_trq_determinism_<reading>.csv`` for the single robot at the quick profile's length,
``ch5_thesis_scale*.csv`` for X1 at the thesis's 17.39 M episodes,
``ch5_two_robots_runs_<reading>.csv``
for the teams), starting from one episode's steps, and extrapolates beyond the longest record
with the slope of the longest single-robot record (the thesis-scale X1 run) or, for the teams,
the slope of their last segment (an upper bound: the cache's growth slows with time). Without
records every TRQ step is charged as a simulator call (an upper bound).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from hosekit import REPO_ROOT, check_profile
from hosekit.agents import make_agent
from hosekit.ch5 import single, team
from hosekit.ch5.protocol import notebook_base
from hosekit.costs import Probe, Sample, Work, timed
from hosekit.deploy.env import HoseDeployEnv
from hosekit.deploy.planner import CEILING_PARTS, DEFAULT_MAX_NODES

PROBE_BUDGET = 0.2
"""Seconds each probe times (at least a few episodes whatever the budget); our choice, so
that every profile's estimate takes well under 30 s."""


# --- probes -----------------------------------------------------------------------------------

def _training_env(config):
    if isinstance(config, team.TeamRun):
        return team.learning_envs(config)[0]
    return HoseDeployEnv(config.task, hose_params=config.hose, state_pool=True)


def _train_sample(config, budget: float) -> pd.DataFrame:
    """Train ``config.algorithm`` for about ``budget`` seconds; its per-episode history, with
    the wall times scaled to a free core (by the process's CPU time over its wall time)."""
    env = _training_env(config)
    agent = make_agent(config.algorithm, env, config.settings(), rng=np.random.default_rng(0))
    restore = team.restore_row if isinstance(config, team.TeamRun) else None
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

def _records(data_dir, name: str) -> pd.DataFrame | None:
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


def _single_trq_model(reading: str, data_dir):
    """``(points by state model, one episode's steps, tail slope, note)`` for the single
    robot under ``reading``."""
    quick = _records(data_dir, f"ch5_trq_determinism_{reading}")
    scale = _records(data_dir, "ch5_thesis_scale")
    curves = _records(data_dir, "ch5_thesis_scale_curves")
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


def _team_trq_model(reading: str, data_dir):
    runs = _records(data_dir, f"ch5_two_robots_runs_{reading}")
    points: dict[tuple, list] = {}
    firsts: dict[tuple, float] = {}
    if runs is not None:
        for (n_robots, cell, algorithm), group in runs.groupby(
                ["n_robots", "cell_size", "algorithm"]):
            per = group.groupby("n_episodes")["env_steps"].mean()
            if algorithm == "trq":
                points[n_robots, cell] = list(per.items())
            else:
                firsts[n_robots, cell] = float((per / per.index).mean())
    for key, first in firsts.items():
        points.setdefault(key, [])
        points[key].append((1, first))
    for key in points:  # teams without a Q-learning record start from the two-robot one
        if not any(e == 1 for e, _ in points[key]) and (2, key[1]) in firsts:
            points[key].append((1, firsts[2, key[1]]))
    note = ("team TRQ simulator calls modeled from data/ch5_two_robots_runs_*.csv (log-log, "
            "extrapolated with the slope of the last segment: an upper bound)") if points else \
        "team TRQ simulator calls: no recorded run in data/, every TRQ step charged as a call"
    return points, note


# --- work items -------------------------------------------------------------------------------

def _test_episodes(config) -> int:
    curve = 0
    if hasattr(config, "test_every"):
        points = 1 + math.ceil(config.n_episodes / config.test_every)
        curve = points * config.n_curve_tests
    return curve + config.n_validation


def _run_work(label: str, config, jobs: int, sweep: str, calls_model, reading: str) -> Work:
    """One training configuration run ``jobs`` times in ``sweep``."""
    q_probe = Probe(q_episode_sample, (_probe_config(config, "q_learning", reading),))
    tests = _test_episodes(config)
    parts = [(q_probe, tests)]
    if config.algorithm == "q_learning":
        parts.append((q_probe, config.n_episodes))
        return Work(label, tuple(parts), jobs, sweep, config.n_episodes, tests)
    trq = _probe_config(config, "trq", reading)
    calls, note = calls_model(config)
    calls += getattr(config, "mismatch_samples", 0)
    parts += [(Probe(trq_episode_sample, (trq,)), config.n_episodes),
              (Probe(trq_call_sample, (trq,)), calls)]
    return Work(label, tuple(parts), jobs, sweep, config.n_episodes, tests, model=note)


def _probe_config(config, algorithm: str, reading: str):
    """The run a probe times: one per reading, cell size and team size, with the task's
    default reward system, X0 for Q-learning and X1 for TRQ-learning (one robot), the
    reading's own force limit and the hose of ``config``'s base (variants of the force limit,
    the stiffness or the hose length are charged at the base's price: a model)."""
    task = type(config.task).for_reading(reading)
    changes = {"cell_size": config.task.cell_size}
    if isinstance(config, team.TeamRun):
        changes["n_robots"] = config.task.n_robots
    else:
        changes["state_model"] = "X1" if algorithm == "trq" else "X0"
    return type(config)(task=task.replace(**changes), algorithm=algorithm)


def _search_work(label: str, config, n_configurations: int, nodes: float | None,
                 sweep: str | None, reading: str) -> Work:
    """``n_configurations`` searches of ``nodes`` simulator steps each (a reset and the
    steps), priced by the TRQ probe of ``config``'s task, in the jobs :func:`run_ceilings
    <hosekit.deploy.planner.run_ceilings>` splits them into."""
    trq = _probe_config(config, "trq", reading)
    model = "" if nodes is not None else \
        "ceiling: no recorded run in data/, each search charged its whole node budget"
    nodes = nodes if nodes is not None else getattr(config, "max_nodes", DEFAULT_MAX_NODES)
    parts = min(CEILING_PARTS, n_configurations)  # run_ceilings' split
    per_job = n_configurations / parts
    return Work(label, ((Probe(trq_episode_sample, (trq,)), per_job),
                        (Probe(trq_call_sample, (trq,)), per_job * nodes)),
                parts, sweep, sim_steps=per_job * nodes, model=model)


def _ceiling_nodes(data_dir, name: str, n_robots: int, cell: float, length: float):
    """Simulator steps per configuration of a recorded ceiling search, or None."""
    frame = _records(data_dir, name)
    if frame is None:
        return None
    rows = frame[(frame.n_robots == n_robots) & np.isclose(frame.cell_size, cell)
                 & np.isclose(frame.hose_length, length)]
    return float(rows.nodes_per_configuration.mean()) if len(rows) else None


def single_robot_plan(profile: str, reading: str = "thesis", n_seeds: int = 0,
                      robot_max_force: float = 0.0, youngs_modulus: float = 0.0,
                      hose_length: float = 0.0, max_strain: float = 0.0,
                      max_turn_deg: float = 0.0, data_dir=None, **_) -> list[Work]:
    """The jobs of ``notebooks/ch5_single_robot.ipynb`` at ``profile`` (its parameters)."""
    check_profile(profile)
    base, label = notebook_base(single.DeployRun, reading, robot_max_force=robot_max_force,
                                youngs_modulus=youngs_modulus, hose_length=hose_length,
                                max_strain=max_strain, max_turn_deg=max_turn_deg)
    size = single.STUDY_SIZES[profile].with_seeds(n_seeds)
    points, tail, note = _single_trq_model(reading, data_dir)

    def calls_model(config):
        cap = config.task.step_limit
        return trq_calls(config.n_episodes, points.get(config.state_model, []), cap, tail), note

    table = single.table_5_3_configs(size, base)
    items = [_run_work(f"Table 5.3: {c.label}", c, size.table_seeds, "Table 5.3 runs",
                       calls_model, reading) for c in table]
    items += [_run_work(f"reward sweep: {c.label}", c, size.n_seeds, "reward sweep",
                        calls_model, reading) for c in single.sweep_configs(size, base)]
    items += [_run_work(f"alpha diagnostic: {c.label}", c, size.n_diagnostic_seeds,
                        "diagnostic runs",
                        calls_model, reading) for c in single.diagnostic_configs(size, base)]
    if label == "physical":
        x1_run = next(c for c in table if c.state_model == "X1" and c.algorithm == "trq")
        forces, moduli = single.SENSITIVITY_VALUES[profile]
        items += [_run_work(f"force and stiffness: {c.label} {c.robot_max_force:g} N "
                            f"{c.youngs_modulus:g} Pa", c, size.sensitivity_seeds,
                            "force and stiffness study", calls_model, reading)
                  for c in single.sensitivity_configs(x1_run, forces, moduli)]
    reference = _probe_config(base, "q_learning", reading)
    items.append(Work("reference controller (greedy episodes)",
                      ((Probe(q_episode_sample, (reference,)), size.n_validation),), 1, None,
                      tests=size.n_validation))
    for cell in (0.5, 0.2):
        nodes = _ceiling_nodes(data_dir, f"ch5_ceiling_{reading}", 1, cell, base.hose.length)
        items.append(_search_work(f"ceiling, {cell:g} m", base.replace(cell_size=cell),
                                  size.n_ceiling, nodes, "ceiling", reading))
    return items


def two_robots_plan(profile: str, reading: str = "thesis", n_seeds: int = 0,
                    robot_max_force: float = 0.0, youngs_modulus: float = 0.0,
                    hose_length: float = 0.0, max_strain: float = 0.0,
                    max_turn_deg: float = 0.0, data_dir=None, **_) -> list[Work]:
    """The jobs of ``notebooks/ch5_two_robots.ipynb`` at ``profile`` (its parameters). The
    team ceiling is counted for every hose length of the length study (the notebook drops the
    lengths Algorithm 5.1 cannot lay: an upper bound)."""
    check_profile(profile)
    reading_base, label = notebook_base(team.TeamRun, reading, robot_max_force=robot_max_force,
                                        youngs_modulus=youngs_modulus, hose_length=hose_length,
                                        max_strain=max_strain, max_turn_deg=max_turn_deg)
    sizes = team.TEAM_SIZES[profile]
    base = team.sized_base(reading_base, sizes)
    n_runs = n_seeds or sizes["seeds"]
    points, note = _team_trq_model(reading, data_dir)

    def calls_model(config):
        key = (config.task.n_robots, config.task.cell_size)
        cap = config.task.step_limit
        return trq_calls(config.n_episodes, points.get(key, []), cap), note

    items = [_run_work(f"{c.task.n_robots} robots {c.task.cell_size:g} m r{c.reward_code} "
                       f"{c.algorithm}", c, n_runs, "two robots", calls_model, reading)
             for c in team.sweep_configs(base, sizes, label)]
    feasibility = sizes["feasibility"]
    for n_robots, cell, _ in team.feasibility_cases(base, sizes, label):
        config = base.replace(n_robots=n_robots, cell_size=cell)
        items.append(_search_work(f"move feasibility: {n_robots} robots {cell:g} m",
                                  config, feasibility, 4.0 * n_robots, None, reading))
    for length in sizes["lengths"]:
        for cell in (0.5, 0.2):
            config = base.replace(cell_size=cell)
            items.append(_search_work(f"hose length {length:g} m, {cell:g} m: feasibility",
                                      config, feasibility, 4.0 * config.task.n_robots, None,
                                      reading))
            nodes = _ceiling_nodes(data_dir, f"ch5_two_robots_ceiling_{reading}",
                                   config.task.n_robots, cell, float(length))
            key = "ceiling_05" if cell == 0.5 else "ceiling_02"
            if nodes is not None:  # a length without a record was not laid: not searched
                items.append(_search_work(f"team ceiling, {length:g} m hose, {cell:g} m",
                                          config, sizes[key], nodes, "team ceiling",
                                          reading))
    example = base.replace(cell_size=0.5, reward_code=210, algorithm="trq",
                           n_episodes=sizes["episodes_05"])
    items.append(_run_work("example episode (one training run)", example, 1, None, calls_model,
                           reading))
    return items
