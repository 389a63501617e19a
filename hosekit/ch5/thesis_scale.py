"""Table 5.3 at the thesis's own training lengths, resumable (thesis §5.3, §5.6).

The thesis trained X(0) with Q-learning for 76 million episodes (623,000 s) and X(1), X(2) with
TRQ-learning for 17.39 and 14.26 million (21,000 s and 18,000 s). :func:`run_at_scale` trains one
such run in chunks; after every chunk it tests the greedy policy on fresh configurations (a point
of the learning curve) and saves a checkpoint (the agent, the training environment's pool of
initial states and TRQ's representatives, the curve so far), so an interrupted run resumes where
it stopped and loses at most one chunk. At the end it validates on ``n_validation`` fresh
episodes, as Table 5.3 does.

Run from a shell (one run per process; ``--episodes`` defaults to the thesis's count)::

    python -m hosekit.ch5.thesis_scale --state-model X1 --reading thesis
    python -m hosekit.ch5.thesis_scale --state-model X0 --algorithm q_learning --episodes 2000000

Results are appended to ``data/ch5_thesis_scale.csv`` and ``data/ch5_thesis_scale_curves.csv``
(profile ``full``), keyed by reading, state model, algorithm and seed.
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
from hosekit.ch5.single import THESIS_TABLE_5_3, DeployRun
from hosekit.deploy import HoseDeployEnv
from hosekit.experiment.protocol import greedy_outcomes
from hosekit.stats import wilson_interval
from hosekit.sweeps import default_cache_dir

CHECKPOINT_DIR = default_cache_dir().parent / "checkpoints"
"""Where :func:`run_at_scale` keeps its checkpoints by default."""


def thesis_episodes(state_model: str) -> int:
    """The thesis's training length of Table 5.3's run on ``state_model``."""
    return int(round(1000 * THESIS_TABLE_5_3[state_model]["episodes_k"]))


def checkpoint_name(config: DeployRun, seed: int) -> str:
    """The default checkpoint name of a run: reading, state model, algorithm, seed and a tag of
    the GEDS solver (a run never resumes from a checkpoint another solver made)."""
    solver_tag = hashlib.sha1(config.task.solver_label.encode()).hexdigest()[:8]
    return f"{config.task.reading}_{config.state_model}_{config.algorithm}_{seed}_{solver_tag}"


def _paths(folder: Path, name: str) -> tuple[Path, Path]:
    return folder / f"{name}.agent.npz", folder / f"{name}.env.pkl"


def run_at_scale(config: DeployRun, seed: int, *, chunk: int = 250_000,
                 n_curve_tests: int = 200, checkpoint_dir=CHECKPOINT_DIR, name: str = "",
                 progress: bool = True) -> dict:
    """Train ``config`` for ``config.n_episodes`` in chunks of ``chunk`` episodes, testing and
    checkpointing after each; validate at the end. Resumes from ``checkpoint_dir/name.*``.

    Returns ``{"episodes", "success", "failure", "inconclusive" (rates), "ci" (Wilson intervals
    of the three), "n_validation", "train_time_s" (summed over sessions), "env_steps",
    "cache_fraction", "states_visited", "failure_reasons", "curve" (a DataFrame)}``.
    """
    validate.integer("seed", seed, 0)
    validate.integer("chunk", chunk, 1)
    validate.integer("n_curve_tests", n_curve_tests, 1)
    folder = Path(checkpoint_dir)
    folder.mkdir(parents=True, exist_ok=True)
    name = name or checkpoint_name(config, seed)
    agent_path, env_path = _paths(folder, name)
    train_seed, curve_seed, validation_seed = sweeps.job_streams(seed, 3)
    train_env = HoseDeployEnv(config.task, hose_params=config.hose, state_pool=True)
    test_env = HoseDeployEnv(config.task, hose_params=config.hose)
    agent = make_agent(config.algorithm, train_env, config.settings(),
                       rng=np.random.default_rng(train_seed))
    curve_rng = np.random.default_rng(curve_seed)
    curve: list[dict] = []
    if agent_path.exists() and env_path.exists():
        agent = TabularAgent.load(agent_path)
        with open(env_path, "rb") as handle:
            saved = pickle.load(handle)
        train_env.pool, train_env.representatives = saved["pool"], saved["representatives"]
        curve, curve_rng.bit_generator.state = saved["curve"], saved["curve_rng"]
    bar = tqdm(total=config.n_episodes, initial=agent.counters.episodes, desc=name,
               disable=not progress, unit="episode")
    while agent.counters.episodes < config.n_episodes:
        block = min(chunk, config.n_episodes - agent.counters.episodes)
        agent.train(train_env, block, deterministic=True, progress=False, keep_history=False)
        counts = greedy_outcomes(test_env, agent.greedy_policy(), n_curve_tests,
                                 curve_rng.integers(0, 2**63 - 1))
        curve.append({"episodes": agent.counters.episodes,
                      "success": counts["goal"] / n_curve_tests,
                      "failure": counts["failure"] / n_curve_tests,
                      "inconclusive": counts["inconclusive"] / n_curve_tests,
                      "env_steps": agent.counters.env_steps,
                      "wall_time_s": agent.counters.wall_time_s})
        agent.save(agent_path)
        tmp = env_path.with_name(env_path.name + ".tmp")
        with open(tmp, "wb") as handle:
            pickle.dump({"pool": train_env.pool, "representatives": train_env.representatives,
                         "curve": curve, "curve_rng": curve_rng.bit_generator.state}, handle)
        tmp.replace(env_path)
        bar.update(block)
    bar.close()
    n = config.n_validation
    counts = greedy_outcomes(test_env, agent.greedy_policy(), n, validation_seed)
    return {"episodes": agent.counters.episodes, **validation_rates(counts, n),
            "status": "complete", "n_validation": n, "train_time_s": agent.counters.wall_time_s,
            "env_steps": agent.counters.env_steps,
            "cache_fraction": agent.counters.cache_fraction,
            "states_visited": len(train_env.representatives),
            "failure_reasons": {k: v / n for k, v in sorted(counts["reasons"].items())},
            "curve": pd.DataFrame(curve)}


def validation_rates(counts: dict, n: int) -> dict:
    """The success, failure and inconclusive rates of ``n`` greedy test episodes
    (:func:`~hosekit.experiment.protocol.greedy_outcomes`'s counts) and ``ci``, their Wilson
    intervals."""
    rates = {outcome: counts[key] / n for outcome, key in
             (("success", "goal"), ("failure", "failure"), ("inconclusive", "inconclusive"))}
    return {**rates, "ci": {k: wilson_interval(round(v * n), n) for k, v in rates.items()}}


def partial_result(config: DeployRun, seed: int, *, checkpoint_dir=CHECKPOINT_DIR,
                   name: str = "", n_curve_tests: int = 200) -> dict:
    """What the checkpoint of an unfinished :func:`run_at_scale` holds, in its result's form:
    the learning curve so far, and the last curve point's rates (over its ``n_curve_tests``
    test episodes, reported as ``n_validation``) as the result, with ``status`` ``"partial"``.
    """
    name = name or checkpoint_name(config, seed)
    agent_path, env_path = _paths(Path(checkpoint_dir), name)
    if not (agent_path.exists() and env_path.exists()):
        raise ValueError(f"no checkpoint {name!r} in {checkpoint_dir}")
    agent = TabularAgent.load(agent_path)
    with open(env_path, "rb") as handle:
        saved = pickle.load(handle)
    curve = pd.DataFrame(saved["curve"])
    last = curve.iloc[-1]
    n = validate.integer("n_curve_tests", n_curve_tests, 1)
    rates = {k: float(last[k]) for k in ("success", "failure", "inconclusive")}
    return {"episodes": agent.counters.episodes, **rates, "status": "partial",
            "ci": {k: wilson_interval(round(v * n), n) for k, v in rates.items()},
            "n_validation": n, "train_time_s": agent.counters.wall_time_s,
            "env_steps": agent.counters.env_steps,
            "cache_fraction": agent.counters.cache_fraction,
            "states_visited": len(saved["representatives"]), "failure_reasons": {},
            "curve": curve}


def _append(path: Path, rows: pd.DataFrame, keys: list[str]) -> None:
    if path.exists():
        old = pd.read_csv(path)
        merged = old.merge(rows[keys].drop_duplicates(), on=keys, how="left", indicator=True)
        rows = pd.concat([old[(merged["_merge"] == "left_only").to_numpy()], rows],
                         ignore_index=True)
    rows.to_csv(path, index=False)


def record_replication(data_dir) -> list[dict]:
    """Replication rows (profile ``full``, reading in the quantity) of every complete run in
    ``data_dir/ch5_thesis_scale.csv``, written to ``data_dir/replication.csv``; returns them."""
    from hosekit.experiment.protocol import ALGORITHM_LABELS, tag_rows
    from hosekit.report import replication_row, update_replication

    path = Path(data_dir) / "ch5_thesis_scale.csv"
    if not path.exists():
        return []
    rows = []
    for _, run in pd.read_csv(path).iterrows():
        if run.status != "complete" or THESIS_TABLE_5_3[run.state_model]["algorithm"] \
                != run.algorithm:
            continue
        item = f"Table 5.3 ({run.state_model}, {ALGORITHM_LABELS[run.algorithm]})"
        part = [replication_row(item, f"{rate} rate (%)", 100 * run[f"thesis_{rate}"],
                                100 * run[rate], 100 * run[f"{rate}_low"],
                                100 * run[f"{rate}_high"], 1, "full")
                for rate in ("success", "failure", "inconclusive")]
        part.append(replication_row(item, "training episodes (thousands)",
                                    run.thesis_episodes / 1000, run.episodes / 1000,
                                    n_seeds=1, profile="full"))
        rows += tag_rows(part, run.reading)
    if rows:
        update_replication(rows, data_dir)
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hosekit.ch5.thesis_scale",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--state-model", default="X1", choices=sorted(THESIS_TABLE_5_3))
    parser.add_argument("--algorithm", default="", help="default: the thesis's for the model")
    parser.add_argument("--reading", default="thesis", choices=["thesis", "physical"])
    parser.add_argument("--episodes", type=int, default=0, help="default: the thesis's count")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--chunk", type=int, default=250_000)
    parser.add_argument("--validation", type=int, default=1000)
    parser.add_argument("--data", type=Path, default=REPO_ROOT / "data")
    parser.add_argument("--checkpoints", type=Path, default=CHECKPOINT_DIR)
    parser.add_argument("--partial", action="store_true",
                        help="do not train: write what the checkpoint holds (an unfinished run: "
                             "its learning curve, and its last curve point as the result)")
    args = parser.parse_args(argv)
    algorithm = args.algorithm or THESIS_TABLE_5_3[args.state_model]["algorithm"]
    episodes = args.episodes or thesis_episodes(args.state_model)
    config = DeployRun.for_reading(args.reading, state_model=args.state_model,
                                   algorithm=algorithm, n_episodes=episodes,
                                   n_validation=args.validation)
    tic = time.perf_counter()
    if args.partial:
        result = partial_result(config, args.seed, checkpoint_dir=args.checkpoints)
    else:
        result = run_at_scale(config, args.seed, chunk=args.chunk,
                              checkpoint_dir=args.checkpoints)
    keys = {"reading": args.reading, "state_model": args.state_model, "algorithm": algorithm,
            "seed": args.seed}
    thesis = THESIS_TABLE_5_3[args.state_model]
    row = {**keys, "episodes": result["episodes"],
           "thesis_episodes": thesis_episodes(args.state_model),
           "train_time_s": result["train_time_s"], "thesis_time_s": 1000 * thesis["time_ks"],
           "env_steps": result["env_steps"], "cache_fraction": result["cache_fraction"],
           "states_visited": result["states_visited"], "n_validation": result["n_validation"],
           "status": result["status"], "profile": "full", "solver": config.task.solver_label}
    for rate in ("success", "failure", "inconclusive"):
        row[rate] = result[rate]
        row[f"{rate}_low"], row[f"{rate}_high"] = result["ci"][rate]
        row[f"thesis_{rate}"] = thesis[rate]
    row["failure_reasons"] = "; ".join(f"{k}: {v:.3f}" for k, v in
                                       result["failure_reasons"].items())
    _append(args.data / "ch5_thesis_scale.csv", pd.DataFrame([row]), list(keys))
    _append(args.data / "ch5_thesis_scale_curves.csv",
            result["curve"].assign(**keys), list(keys))
    record_replication(args.data)
    print(f"{config.label} ({args.reading}): success {result['success']:.3f} after "
          f"{result['episodes']:,} episodes, {result['train_time_s']:.0f} s of training "
          f"({time.perf_counter() - tic:.0f} s in this process)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
