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

import numpy as np

from hosekit import check_profile
from hosekit.ch5 import single, team
from hosekit.costs import Probe, Work
from hosekit.experiment.pricing import (
    probe_config,
    q_episode_sample,
    records,
    run_work,
    search_work,
    single_robot_trq_model,
    trq_calls,
)
from hosekit.experiment.protocol import notebook_base

# --- the team TRQ model -----------------------------------------------------------------------

def _team_trq_model(reading: str, data_dir):
    runs = records(data_dir, f"ch5_two_robots_runs_{reading}")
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

def _ceiling_nodes(data_dir, name: str, n_robots: int, cell: float, length: float):
    """Simulator steps per configuration of a recorded ceiling search, or None."""
    frame = records(data_dir, name)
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
    points, tail, note = single_robot_trq_model(reading, data_dir)

    def calls_model(config):
        cap = config.task.step_limit
        return trq_calls(config.n_episodes, points.get(config.state_model, []), cap, tail), note

    table = single.table_5_3_configs(size, base)
    items = [run_work(f"Table 5.3: {c.label}", c, size.table_seeds, "Table 5.3 runs",
                       calls_model, reading) for c in table]
    items += [run_work(f"reward sweep: {c.label}", c, size.n_seeds, "reward sweep",
                        calls_model, reading) for c in single.sweep_configs(size, base)]
    items += [run_work(f"alpha diagnostic: {c.label}", c, size.n_diagnostic_seeds,
                        "diagnostic runs",
                        calls_model, reading) for c in single.diagnostic_configs(size, base)]
    if label == "physical":
        x1_run = next(c for c in table if c.state_model == "X1" and c.algorithm == "trq")
        forces, moduli = single.SENSITIVITY_VALUES[profile]
        items += [run_work(f"force and stiffness: {c.label} {c.robot_max_force:g} N "
                            f"{c.youngs_modulus:g} Pa", c, size.sensitivity_seeds,
                            "force and stiffness study", calls_model, reading)
                  for c in single.sensitivity_configs(x1_run, forces, moduli)]
    reference = probe_config(base, "q_learning", reading)
    items.append(Work("reference controller (greedy episodes)",
                      ((Probe(q_episode_sample, (reference,)), size.n_validation),), 1, None,
                      tests=size.n_validation))
    for cell in (0.5, 0.2):
        nodes = _ceiling_nodes(data_dir, f"ch5_ceiling_{reading}", 1, cell, base.hose.length)
        items.append(search_work(f"ceiling, {cell:g} m", base.replace(cell_size=cell),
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

    items = [run_work(f"{c.task.n_robots} robots {c.task.cell_size:g} m r{c.reward_code} "
                       f"{c.algorithm}", c, n_runs, "two robots", calls_model, reading)
             for c in team.sweep_configs(base, sizes, label)]
    feasibility = sizes["feasibility"]
    for n_robots, cell, _ in team.feasibility_cases(base, sizes, label):
        config = base.replace(n_robots=n_robots, cell_size=cell)
        items.append(search_work(f"move feasibility: {n_robots} robots {cell:g} m",
                                  config, feasibility, 4.0 * n_robots, None, reading))
    for length in sizes["lengths"]:
        for cell in (0.5, 0.2):
            config = base.replace(cell_size=cell)
            items.append(search_work(f"hose length {length:g} m, {cell:g} m: feasibility",
                                      config, feasibility, 4.0 * config.task.n_robots, None,
                                      reading))
            nodes = _ceiling_nodes(data_dir, f"ch5_two_robots_ceiling_{reading}",
                                   config.task.n_robots, cell, float(length))
            key = "ceiling_05" if cell == 0.5 else "ceiling_02"
            if nodes is not None:  # a length without a record was not laid: not searched
                items.append(search_work(f"team ceiling, {length:g} m hose, {cell:g} m",
                                          config, sizes[key], nodes, "team ceiling",
                                          reading))
    example = base.replace(cell_size=0.5, reward_code=210, algorithm="trq",
                           n_episodes=sizes["episodes_05"])
    items.append(run_work("example episode (one training run)", example, 1, None, calls_model,
                          reading))
    return items


def harness_plan(profile: str, reading: str = "thesis", n_seeds: int = 0, data_dir=None,
                 **_) -> list[Work]:
    """The jobs of ``notebooks/ch5_test_harness.ipynb`` at ``profile``: Table 5.3's runs, the
    two-robot grid and the one-change runs, each tested under three harnesses (the model and
    hybrid tests are charged as simulator test episodes: an upper bound)."""
    from hosekit.ch5 import harness

    check_profile(profile)
    single_base, _ = notebook_base(single.DeployRun, reading, robot_max_force=0.0,
                                   youngs_modulus=0.0, hose_length=0.0, max_strain=0.0,
                                   max_turn_deg=0.0)
    team_base, _ = notebook_base(team.TeamRun, reading, robot_max_force=0.0,
                                 youngs_modulus=0.0, hose_length=0.0, max_strain=0.0,
                                 max_turn_deg=0.0)
    singles, single_seeds = harness.single_study(profile, single_base, n_seeds)
    teams, team_seeds = harness.team_study(profile, team_base, n_seeds)
    points, tail, single_note = single_robot_trq_model(reading, data_dir)
    team_points, team_note = _team_trq_model(reading, data_dir)

    def calls_model(config):
        cap = config.task.step_limit
        if isinstance(config, team.TeamRun):
            key = (config.task.n_robots, config.task.cell_size)
            return trq_calls(config.n_episodes, team_points.get(key, []), cap), team_note
        return trq_calls(config.n_episodes, points.get(config.state_model, []), cap,
                         tail), single_note

    items = []
    for configs, seeds, sweep in ((singles, single_seeds, "one robot"),
                                  (teams, team_seeds, "two robots"),
                                  (harness.one_change_configs(singles, teams), single_seeds,
                                   "one change")):
        items += [run_work(f"harness, {sweep}: {c.algorithm} r{c.reward_code} "
                           f"{c.task.cell_size:g} m", c, seeds, sweep, calls_model, reading,
                           tests=3 * c.n_validation) for c in configs]
    return items

