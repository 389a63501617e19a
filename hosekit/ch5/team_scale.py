"""Two-robot learning long enough to see its trend (thesis §5.9, Fig. 5.20), resumable.

The thesis gives no training length for §5.9. :func:`run_long` trains one :class:`TeamRun` in
chunks whose ends double (1,000, 2,000, 4,000, ... episodes); after each chunk it tests the
greedy policy on the *same* fixed fresh configurations (a point of the learning curve) and saves
a checkpoint (the agent, the state index, the training environment's pool and TRQ's
representatives, the curve so far), so an interrupted run resumes where it stopped. At the end
it validates on ``n_validation`` fresh episodes.

Run from a shell (one run per process)::

    python -m hosekit.ch5.team_scale --reward 210 --distance cell_centres --sign -1 --seed 0
    python -m hosekit.ch5.team_scale --reward 10 --episodes 256000 --seed 2

Results are appended to ``data/ch5_two_robots_long.csv`` and
``data/ch5_two_robots_long_curves.csv`` (profile ``full``), keyed by reading, reward code,
distance reading, o(V) sign and seed.
"""

from __future__ import annotations

import argparse
import hashlib
import pickle
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from hosekit import REPO_ROOT, sweeps, validate
from hosekit.agents import TabularAgent, make_agent
from hosekit.ch5.team import TeamRun, greedy_outcomes, learning_envs
from hosekit.ch5.thesis_scale import CHECKPOINT_DIR, _append, validation_rates
from hosekit.deploy.settings import REWARD_DISTANCE_READINGS, TEAM_REWARD_CODES_ALL
from hosekit.deploy.team import restore_row
from hosekit.sweeps import canonical

KEYS = ("reading", "cell_size", "reward_code", "distance_reading", "collision_sign", "seed")
"""Columns that identify a run in the tables."""


def curve_points(n_episodes: int, first: int = 1000) -> list[int]:
    """Episode counts after which the curve is measured: ``first`` doubling up to
    ``n_episodes`` (included)."""
    validate.integer("n_episodes", n_episodes, 1)
    validate.integer("first", first, 1)
    points, point = [], first
    while point < n_episodes:
        points.append(point)
        point *= 2
    return [*points, n_episodes]


def checkpoint_name(config: TeamRun, seed: int) -> str:
    """The checkpoint name of a run: reading, cell size, reward, distance reading, o(V) sign,
    episodes, seed, and a tag of every other field (the strain rule, the GEDS solver, the
    Q-table's rows...), so that a run never resumes from another's checkpoint."""
    sign = "plus" if config.collision_sign > 0 else "minus"
    tag = hashlib.sha1(canonical(config).encode()).hexdigest()[:8]
    return (f"team_{config.task.reading}_{config.cell_size:g}_{config.reward_code}_"
            f"{config.distance_reading}_{sign}_{config.n_episodes}_{seed}_{tag}")


def run_long(config: TeamRun, seed: int, *, n_curve_tests: int = 200,
             checkpoint_dir=CHECKPOINT_DIR, progress: bool = True,
             harnesses: bool = False) -> dict:
    """Train ``config`` for ``config.n_episodes`` with a curve point at each of
    :func:`curve_points`, checkpointing after each; validate at the end. Resumes from the
    checkpoint of the same run. Returns the final rates with Wilson intervals, the failure
    kinds, refused moves, training counters and the curve (a DataFrame); with ``harnesses``
    also ``"harness"``, the same validation configurations scored under every test harness
    (:func:`hosekit.ch5.harness.score`)."""
    if not isinstance(config, TeamRun):
        raise ValueError(f"config must be a TeamRun, got {type(config).__name__}")
    validate.integer("seed", seed, 0)
    validate.integer("n_curve_tests", n_curve_tests, 1)
    folder = Path(checkpoint_dir)
    folder.mkdir(parents=True, exist_ok=True)
    name = checkpoint_name(config, seed)
    state_path = folder / f"{name}.env.pkl"
    train_seed, curve_seed, validation_seed = sweeps.job_streams(seed, 3)
    train_env, test_env = learning_envs(config)
    agent = make_agent(config.algorithm, train_env, config.settings(),
                       rng=np.random.default_rng(train_seed))
    curve: list[dict] = []
    if state_path.exists():  # the state file names the agent file saved with it
        with open(state_path, "rb") as handle:
            saved = pickle.load(handle)
        agent = TabularAgent.load(folder / saved["agent"])
        task = train_env.unwrapped
        task.pool, task.representatives = saved["pool"], saved["representatives"]
        train_env.index._index, train_env.index._codes = saved["index"]
        curve = saved["curve"]
    bar = tqdm(total=config.n_episodes, initial=agent.counters.episodes, desc=name,
               disable=not progress, unit="episode")
    for point in curve_points(config.n_episodes):
        if point <= agent.counters.episodes:
            continue
        block = point - agent.counters.episodes
        agent.train(train_env, block, deterministic=True, restore_state=restore_row,
                    progress=False, keep_history=False)
        counts = greedy_outcomes(test_env, agent.greedy_policy(), n_curve_tests, curve_seed)
        curve.append({"episodes": agent.counters.episodes,
                      "success": counts["goal"] / n_curve_tests,
                      "failure": counts["failure"] / n_curve_tests,
                      "inconclusive": counts["inconclusive"] / n_curve_tests,
                      "refused_episodes": counts["refused_episodes"] / n_curve_tests,
                      "states_visited": len(train_env.index),
                      "env_steps": agent.counters.env_steps,
                      "wall_time_s": agent.counters.wall_time_s})
        # the agent under a name of its episode count first, then the state file that names
        # it (atomically): a run stopped between the two resumes from the earlier pair
        agent_file = f"{name}.{agent.counters.episodes}.agent.npz"
        agent.save(folder / agent_file)
        task = train_env.unwrapped
        tmp = state_path.with_name(state_path.name + ".tmp")
        with open(tmp, "wb") as handle:
            pickle.dump({"pool": task.pool, "representatives": task.representatives,
                         "index": (train_env.index._index, train_env.index._codes),
                         "curve": curve, "agent": agent_file}, handle)
        tmp.replace(state_path)
        for old in folder.glob(f"{name}.*.agent.npz"):
            if old.name != agent_file:
                old.unlink()
        bar.update(block)
    bar.close()
    n = config.n_validation
    counts = greedy_outcomes(test_env, agent.greedy_policy(), n, validation_seed)
    kinds = {f"fail_{kind}": k / n for kind, k in sorted(counts["failures"].items())}
    scored = {}
    if harnesses:
        from hosekit.ch5.harness import score

        scored = {"harness": score(agent, train_env, test_env, n, validation_seed)}
    return {**scored, "episodes": agent.counters.episodes, **validation_rates(counts, n),
            "n_validation": n, "kinds": kinds,
            "refused_episodes": counts["refused_episodes"] / n,
            "train_time_s": agent.counters.wall_time_s, "env_steps": agent.counters.env_steps,
            "cache_fraction": agent.counters.cache_fraction,
            "states_visited": len(train_env.index), "curve": pd.DataFrame(curve)}


def long_table(data_dir) -> pd.DataFrame | None:
    """The recorded long runs (``ch5_two_robots_long.csv``) summarised over seeds: mean
    success, failure and inconclusive rates with Student-t intervals over seeds (Wilson on
    the pooled episodes for one seed), seeds, episodes and mean training time; None if none."""
    from hosekit.stats import rate_ci

    path = Path(data_dir) / "ch5_two_robots_long.csv"
    if not path.exists():
        return None
    runs = pd.read_csv(path)
    rows = []
    for key, group in runs.groupby(list(KEYS[:-1]), sort=True):
        row = dict(zip(KEYS[:-1], key, strict=True))
        row.update(n_seeds=len(group), episodes=int(group["episodes"].min()),
                   train_time_s=float(group["train_time_s"].mean()))
        for rate in ("success", "failure", "inconclusive"):
            row[rate], row[f"{rate}_low"], row[f"{rate}_high"] = rate_ci(
                group[rate], int(group["n_validation"].iloc[0]))
        row["refused_episodes"] = float(group["refused_episodes"].mean())
        rows.append(row)
    return pd.DataFrame(rows)


def record_replication(data_dir) -> list[dict]:
    """Replication rows (profile ``full``, thesis reading in the quantity) of the long runs in
    ``data_dir/ch5_two_robots_long.csv``, written to ``data_dir/replication.csv``."""
    from hosekit.ch5.tables import FIG_5_20_BEST, reading_label
    from hosekit.experiment.protocol import tag_rows
    from hosekit.report import replication_row, update_replication

    table = long_table(data_dir)
    if table is None:
        return []
    rows = []
    for _, run in table.iterrows():
        what = FIG_5_20_BEST.replace("reward 210", f"reward {run.reward_code}").replace(
            "0.5 m", f"{run.cell_size:g} m")
        if run.reward_code >= 200:
            what += f", {reading_label(run.distance_reading, run.collision_sign)}"
        part = [replication_row("fig_5_20", f"{what}, after {run.episodes:,} episodes",
                                "almost 90 % (0.9)", run.success, run.success_low,
                                run.success_high, run.n_seeds, "full")]
        rows += tag_rows(part, run.reading)
    update_replication(rows, data_dir)
    return rows


def record_tabular_ceiling(data_dir) -> list[dict]:
    """Replication rows (profile ``full``) of ``data_dir/ch5_two_robots_tabular_ceiling_full.csv``
    (the ``--tabular-ceiling`` command's table), written to ``data_dir/replication.csv``."""
    from hosekit.ch5.tables import tabular_ceiling_rows
    from hosekit.experiment.protocol import tag_rows
    from hosekit.report import update_replication

    path = Path(data_dir) / "ch5_two_robots_tabular_ceiling_full.csv"
    if not path.exists():
        return []
    table = pd.read_csv(path)
    rows = []
    for reading, part in table.groupby("reading"):
        rows += tag_rows(tabular_ceiling_rows(part, {"team": "fig_5_20"}, "full"), reading)
    update_replication(rows, data_dir)
    return rows


def _tabular_ceiling(args) -> int:
    """The ``--tabular-ceiling`` command: one estimate at the full profile's size."""
    from hosekit.ch5.tables import tabular_ceiling_table
    from hosekit.deploy.settings import TeamConfig
    from hosekit.experiment.tabular_ceiling import TabularCeilingRun, tabular_ceiling_job
    from hosekit.report import write_table
    from hosekit.sweeps import jobs, run_sweep

    config = TabularCeilingRun(task=TeamConfig.for_reading(args.reading, reward_code=10,
                                                           cell_size=args.cell_size),
                               n_sample_episodes=args.tabular_ceiling, n_test=args.validation)
    sweep = run_sweep(jobs(tabular_ceiling_job, [config]), root_seed=args.seed,
                      executor="serial", progress=False)
    sweep.raise_if_failed()
    table = tabular_ceiling_table(sweep).assign(reading=args.reading, profile="full")
    write_table(table, "ch5_two_robots_tabular_ceiling_full", args.data)
    record_tabular_ceiling(args.data)
    print(table[["sample_episodes", "success", "stationary_success", "estimate",
                 "aliased_share"]].to_string(index=False))
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hosekit.ch5.team_scale",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--reading", default="thesis", choices=["thesis", "physical"])
    parser.add_argument("--reward", type=int, default=210, choices=TEAM_REWARD_CODES_ALL)
    parser.add_argument("--distance", default="centimetres",
                        choices=sorted(REWARD_DISTANCE_READINGS))
    parser.add_argument("--sign", type=float, default=1.0, choices=[1.0, -1.0])
    parser.add_argument("--cell-size", type=float, default=0.5)
    parser.add_argument("--episodes", type=int, default=256_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--validation", type=int, default=1000)
    parser.add_argument("--capacity", type=int, default=2_000_000)
    parser.add_argument("--data", type=Path, default=REPO_ROOT / "data")
    parser.add_argument("--checkpoints", type=Path, default=CHECKPOINT_DIR)
    parser.add_argument("--tabular-ceiling", type=int, default=0, metavar="SAMPLES",
                        help="instead: the empirical MDP's policy of the two-robot task from "
                             "SAMPLES random episodes (written to "
                             "ch5_two_robots_tabular_ceiling_full.csv)")
    args = parser.parse_args(argv)
    if args.tabular_ceiling:
        return _tabular_ceiling(args)
    config = TeamRun.for_reading(args.reading, reward_code=args.reward,
                                 cell_size=args.cell_size, algorithm="trq",
                                 n_episodes=args.episodes, n_validation=args.validation,
                                 state_capacity=args.capacity, collision_sign=args.sign,
                                 **REWARD_DISTANCE_READINGS[args.distance])
    tic = time.perf_counter()
    result = run_long(config, args.seed, checkpoint_dir=args.checkpoints)
    keys = {"reading": args.reading, "cell_size": args.cell_size, "reward_code": args.reward,
            "distance_reading": args.distance, "collision_sign": args.sign, "seed": args.seed}
    row = {**keys, "algorithm": "trq",
           "episodes": result["episodes"], "train_time_s": result["train_time_s"],
           "env_steps": result["env_steps"], "cache_fraction": result["cache_fraction"],
           "states_visited": result["states_visited"], "n_validation": result["n_validation"],
           "refused_episodes": result["refused_episodes"], "profile": "full",
           "solver": config.task.solver_label}
    for rate in ("success", "failure", "inconclusive"):
        row[rate] = result[rate]
        row[f"{rate}_low"], row[f"{rate}_high"] = result["ci"][rate]
    row.update(result["kinds"])
    _append(args.data / "ch5_two_robots_long.csv", pd.DataFrame([row]), list(keys))
    _append(args.data / "ch5_two_robots_long_curves.csv", result["curve"].assign(**keys),
            list(keys))
    record_replication(args.data)
    print(f"TRQ #{args.reward} ({args.distance}, o(V) sign {args.sign:+g}, {args.reading}) seed "
          f"{args.seed}: success {result['success']:.3f} after {result['episodes']:,} episodes, "
          f"{result['train_time_s']:.0f} s of training ({time.perf_counter() - tic:.0f} s)")
    return 0


__all__ = ["curve_points", "long_table", "record_replication", "record_tabular_ceiling", "run_long"]

if __name__ == "__main__":
    sys.exit(main())
