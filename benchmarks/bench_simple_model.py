"""Benchmark: the cost of one action of the hose-deployment task on GEDS and on the simple
chain model (``TaskConfig.hose_model``), side by side in one run (thesis ch. 6's future work).

Both models replay the same actions from the same configurations: fresh Algorithm 5.1
configurations of the GEDS task, each walked with uniformly random actions until a terminal
state or the step limit. Timed apart, interleaved action by action: the move alone
(``hose.move_robots``, what the model costs) and the whole ``env.step`` (the move plus the
task's perception, rewards and terminal tests, what a learner pays); resets (Algorithm 5.1 and
the hose's relaxation) are timed per reset. The printed ratios are GEDS over simple.

Run: ``python benchmarks/bench_simple_model.py [--configurations 200] [--cell-size 0.5]
[--reading thesis] [--seed 0]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hosekit.deploy import HoseDeployEnv, TaskConfig
from hosekit.geds import SimulationError


def measure(reading: str, cell_size: float, n_configurations: int, seed: int) -> dict:
    """Seconds per move, per step and per reset of each model over the same walks."""
    task = TaskConfig.for_reading(reading, cell_size=cell_size, state_model="X1")
    envs = {model: HoseDeployEnv(task.replace(hose_model=model)) for model in ("geds", "simple")}
    totals = {model: {"move": 0.0, "step": 0.0, "reset": 0.0} for model in envs}
    rng = np.random.default_rng(seed)
    for env in envs.values():  # compile and warm up outside the timing
        env.reset(seed=0)
        env.step(0)
    moves = steps = 0
    for episode_seed in rng.integers(0, 2**63 - 1, size=n_configurations):
        for model, env in envs.items():
            tic = time.perf_counter()
            env.reset(seed=int(episode_seed))
            totals[model]["reset"] += time.perf_counter() - tic
        geds = envs["geds"]
        for _ in range(task.step_limit):
            action = int(rng.integers(4))
            snapshot = geds.snapshot()
            _, targets = geds._targets(action)
            for model, env in envs.items():
                env.load_snapshot(snapshot)
                env.observe()
                before = env.hose.get_state()
                tic = time.perf_counter()
                try:
                    env.hose.move_robots(targets, task.move_duration, env._n_move_steps)
                except SimulationError:
                    pass
                totals[model]["move"] += time.perf_counter() - tic
                env.hose.set_state(before)
            moves += 1
            results = {}
            for model, env in envs.items():
                tic = time.perf_counter()
                results[model] = env.step(action)
                totals[model]["step"] += time.perf_counter() - tic
            steps += 1
            _, _, terminated, truncated, _ = results["geds"]
            if terminated or truncated:
                break
    return {model: {"move": t["move"] / moves, "step": t["step"] / steps,
                    "reset": t["reset"] / n_configurations} for model, t in totals.items()} | {
        "moves": moves, "resets": n_configurations}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configurations", type=int, default=200)
    parser.add_argument("--cell-size", type=float, default=0.5)
    parser.add_argument("--reading", default="thesis", choices=("thesis", "physical"))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    result = measure(args.reading, args.cell_size, args.configurations, args.seed)
    print(f"{args.reading} reading, {args.cell_size:g} m cells, {result['moves']} actions from "
          f"{result['resets']} configurations, one core")
    print(f"{'':>8} {'GEDS':>10} {'simple':>10} {'GEDS/simple':>12}")
    for what in ("move", "step", "reset"):
        geds, simple = result["geds"][what] * 1e3, result["simple"][what] * 1e3
        print(f"{what:>8} {geds:>8.3f}ms {simple:>8.3f}ms {geds / simple:>11.1f}x")


if __name__ == "__main__":
    main()
