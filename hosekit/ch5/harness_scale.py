"""Long two-robot runs scored under every test harness (thesis §5.9, Fig. 5.20), resumable.

TRQ-learning with reward #10 and with #210 under both signs of o(V) (as printed, +1, and
subtracted, -1; d in centimetres), at 0.5 m and 0.2 m cells, thesis reading, trained by
:func:`hosekit.ch5.team_scale.run_long` (checkpointed after every curve point, so an
interrupted run resumes where it stopped) and validated on the same 1,000 fresh
configurations per seed under the simulator, the agent's model and the hybrid harness
(:mod:`hosekit.experiment.harness`).

Run from a shell, one run per process, or the whole plan in order (recorded runs are skipped)::

    python -m hosekit.ch5.harness_scale --reward 10 --cell-size 0.5 --seed 0
    python -m hosekit.ch5.harness_scale --all --workers 2

Results go to ``data/ch5_harness_long.csv`` (one row per run and harness) and
``data/ch5_harness_long_curves.csv`` (the simulator's curve on 200 fixed configurations).
"""

from __future__ import annotations

import argparse
import fcntl
import functools
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd

from hosekit import REPO_ROOT
from hosekit.ch5.team import TeamRun
from hosekit.ch5.thesis_scale import CHECKPOINT_DIR, _append
from hosekit.experiment.harness import HARNESSES
from hosekit.stats import rate_ci

KEYS = ("reading", "cell_size", "reward_code", "distance_reading", "collision_sign",
        "episodes", "seed")
"""Columns that identify a run."""

PLAN = tuple((seed, cell, code, sign) for cell in (0.5, 0.2) for seed in (0, 1, 2)
             for code, sign in ((10, 1.0), (210, 1.0), (210, -1.0)))
"""The long runs, the coarse cells first, seed by seed: (seed, cell size, reward code, o(V)
sign)."""

EPISODES = 1_000_000
"""Training episodes of every long run (our choice: four times the 256,000 of
:mod:`hosekit.ch5.team_scale`'s runs)."""

CAPACITY = {0.5: 2_000_000, 0.2: 6_000_000}
"""Q-table rows per cell size (our choice: above the states a run meets)."""


def long_config(reward: int, cell_size: float, sign: float, episodes: int = EPISODES,
                reading: str = "thesis") -> TeamRun:
    """The TRQ-learning run of one plan entry (two robots, d in centimetres, 1,000
    validation episodes)."""
    return TeamRun.for_reading(reading, reward_code=reward, cell_size=cell_size,
                               algorithm="trq", n_episodes=episodes, n_validation=1000,
                               state_capacity=CAPACITY.get(cell_size, 6_000_000),
                               collision_sign=sign)


def run_one(reward: int, cell_size: float, sign: float, seed: int, *, episodes: int = EPISODES,
            data_dir=REPO_ROOT / "data", checkpoint_dir=CHECKPOINT_DIR,
            progress: bool = True) -> pd.DataFrame:
    """Train, validate and record one long run; returns its rows (one per harness)."""
    from hosekit.ch5.team_scale import run_long

    config = long_config(reward, cell_size, sign, episodes)
    tic = time.perf_counter()
    result = run_long(config, seed, checkpoint_dir=checkpoint_dir, progress=progress,
                      harnesses=True)
    keys = {"reading": config.task.reading, "cell_size": cell_size, "reward_code": reward,
            "distance_reading": "centimetres", "collision_sign": sign,
            "episodes": result["episodes"], "seed": seed}
    scored = result["harness"]
    rows = []
    for name in HARNESSES:
        row = {**keys, "harness": name, "n_validation": config.n_validation}
        row.update({rate: scored[f"{name}_{rate}"] for rate in
                    ("success", "failure", "inconclusive", "off_model", "decisive_success",
                     "simulator_steps")})
        row.update({k: scored[k] for k in ("model_gap", "left_model", "on_model_success",
                                            "known_steps")})
        row.update(train_time_s=result["train_time_s"], env_steps=result["env_steps"],
                   states_visited=result["states_visited"],
                   wall_time_s=time.perf_counter() - tic)
        rows.append(row)
    frame = pd.DataFrame(rows)
    data_dir = Path(data_dir)
    Path(checkpoint_dir).mkdir(parents=True, exist_ok=True)
    with open(Path(checkpoint_dir) / "ch5_harness_long.lock", "w") as lock:  # parallel runs
        fcntl.flock(lock, fcntl.LOCK_EX)
        _append(data_dir / "ch5_harness_long.csv", frame, [*KEYS, "harness"])
        _append(data_dir / "ch5_harness_long_curves.csv", result["curve"].assign(**keys),
                list(KEYS))
        record(data_dir)
    return frame


def record(data_dir) -> pd.DataFrame | None:
    """Write the tables the recorded long runs give (``ch5_harness_long_summary.csv``, and
    ``ch5_harness_verdicts_long.csv``: each run against Fig. 5.20's "almost 90 %") and their
    replication rows (profile ``full``, harness and length in the quantity); returns the
    verdicts, None without a recorded run."""
    from hosekit.ch5.harness_tables import team_verdicts
    from hosekit.experiment.protocol import tag_rows
    from hosekit.report import replication_row, update_replication, write_table

    summary = long_harness_table(data_dir)
    if summary is None:
        return None
    write_table(summary, "ch5_harness_long_summary", data_dir)
    verdicts = team_verdicts(None, summary)
    write_table(verdicts, "ch5_harness_verdicts_long", data_dir)
    rows = []
    for r in summary.itertuples():
        name = f"TRQ, reward {r.reward_code}" + ("" if r.reward_code < 200 else (
            ", o(V) added as printed" if r.collision_sign > 0 else ", o(V) subtracted"))
        rows += tag_rows([replication_row(
            "fig_5_20", f"success, {name}, {r.cell_size:g} m, two robots, after "
                        f"{r.episodes:,} episodes, {r.harness} harness", "almost 90 % (0.9)",
            r.success, r.success_low, r.success_high, r.n_seeds, "full")], r.reading)
    update_replication(rows, data_dir)
    return verdicts


def recorded(data_dir=REPO_ROOT / "data") -> set[tuple]:
    """The (seed, cell size, reward, sign) entries of :data:`PLAN` already recorded."""
    path = Path(data_dir) / "ch5_harness_long.csv"
    if not path.exists():
        return set()
    runs = pd.read_csv(path)
    return {(int(r.seed), float(r.cell_size), int(r.reward_code), float(r.collision_sign))
            for r in runs.itertuples()}


def long_harness_table(data_dir) -> pd.DataFrame | None:
    """The recorded long runs summarised over seeds, one row per configuration and harness:
    mean rates with Student-t intervals over seeds (clipped to [0, 1]; for one seed the
    Wilson interval of its test episodes, the decisive success's over all of them: an
    approximation); None if none."""
    path = Path(data_dir) / "ch5_harness_long.csv"
    if not path.exists():
        return None
    runs = pd.read_csv(path)
    group_keys = ["reading", "cell_size", "reward_code", "collision_sign", "episodes",
                  "harness"]
    rows = []
    for key, group in runs.groupby(group_keys, sort=True):
        row = dict(zip(group_keys, key, strict=True))
        row["n_seeds"] = len(group)
        n = int(group["n_validation"].iloc[0])
        for rate in ("success", "failure", "inconclusive", "off_model", "decisive_success"):
            row[rate], row[f"{rate}_low"], row[f"{rate}_high"] = \
                rate_ci(group[rate].dropna().to_numpy(), n)
        for column in ("model_gap", "left_model", "simulator_steps", "wall_time_s"):
            row[column] = float(group[column].mean())
        rows.append(row)
    return pd.DataFrame(rows)


def _plan_entry(data_dir, checkpoints, episodes, entry):
    seed, cell, code, sign = entry
    run_one(code, cell, sign, seed, episodes=episodes, data_dir=data_dir,
            checkpoint_dir=checkpoints, progress=False)
    return entry


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hosekit.ch5.harness_scale",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--reward", type=int, default=10, choices=[10, 210])
    parser.add_argument("--sign", type=float, default=1.0, choices=[1.0, -1.0])
    parser.add_argument("--cell-size", type=float, default=0.5, choices=[0.5, 0.2])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--episodes", type=int, default=EPISODES)
    parser.add_argument("--all", action="store_true",
                        help="every run of the plan not yet recorded, in order")
    parser.add_argument("--workers", type=int, default=1, help="processes for --all")
    parser.add_argument("--tables", action="store_true",
                        help="only rewrite the tables and replication rows of the recorded runs")
    parser.add_argument("--data", type=Path, default=REPO_ROOT / "data")
    parser.add_argument("--checkpoints", type=Path, default=CHECKPOINT_DIR)
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error(f"--workers must be at least 1, got {args.workers}")
    if args.tables:
        verdicts = record(args.data)
        print("no long run recorded" if verdicts is None else verdicts.round(3).to_string())
        return 0
    if not args.all:
        frame = run_one(args.reward, args.cell_size, args.sign, args.seed,
                        episodes=args.episodes, data_dir=args.data,
                        checkpoint_dir=args.checkpoints)
        print(frame[["harness", "success", "failure", "inconclusive", "off_model",
                     "wall_time_s"]].to_string(index=False))
        return 0
    todo = [entry for entry in PLAN if entry not in recorded(args.data)]
    print(f"{len(todo)} of {len(PLAN)} long runs to do", flush=True)
    with ProcessPoolExecutor(args.workers) as pool:
        task = functools.partial(_plan_entry, args.data, args.checkpoints, args.episodes)
        for entry in pool.map(task, todo):
            print("recorded", entry, flush=True)
    return 0


__all__ = ["EPISODES", "KEYS", "PLAN", "long_config", "long_harness_table", "main", "record",
           "recorded", "run_one"]

if __name__ == "__main__":
    sys.exit(main())
