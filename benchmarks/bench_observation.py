"""Benchmark: environment steps per second of the hose-deployment tasks with the ``"hose"``
observation (:mod:`hosekit.deploy.observations`) beside the tabular one, alone and vectorised
over two worker processes (Gymnasium's ``AsyncVectorEnv``), measured side by side in one run.

Each environment takes uniformly random actions from seeded resets (thesis reading, 0.5 m
cells); a reset after each episode's end is counted in the time (Algorithm 5.1 and the hose's
relaxation), as a learner pays it. The printed ratios are the hose observation's over the
tabular one's, and two workers' over one environment's.

Run: ``python benchmarks/bench_observation.py [--steps 2000] [--robots 1] [--seed 0]``
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import hosekit  # noqa: F401  (registers the environments)

ENV_IDS = {1: "hosekit/HoseDeploy-v0", 2: "hosekit/HoseDeployTeam-v0"}


def _kwargs(n_robots: int, observation: str) -> dict:
    kwargs = {"observation": observation}
    if n_robots > 1:
        kwargs["n_robots"] = n_robots
    return kwargs


def single(n_robots: int, observation: str, n_steps: int, seed: int) -> float:
    """Steps per second of one environment (auto-reset by hand)."""
    env = gym.make(ENV_IDS[min(n_robots, 2)], **_kwargs(n_robots, observation))
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    env.step(0)  # compile outside the timing
    env.reset(seed=seed)
    start = time.perf_counter()
    for k in range(n_steps):
        _, _, terminated, truncated, _ = env.step(int(rng.integers(env.action_space.n)))
        if terminated or truncated:
            env.reset(seed=seed + k + 1)
    return n_steps / (time.perf_counter() - start)


def vectorised(n_robots: int, observation: str, n_steps: int, seed: int, workers: int) -> float:
    """Steps per second of ``workers`` environments in as many processes (each step of the
    vector environment counts ``workers`` steps; Gymnasium resets an ended one itself)."""
    make = [lambda: gym.make(ENV_IDS[min(n_robots, 2)], **_kwargs(n_robots, observation))
            for _ in range(workers)]
    envs = gym.vector.AsyncVectorEnv(make)
    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)
    envs.step(np.zeros(workers, dtype=int))  # compile in the workers outside the timing
    rounds = max(1, n_steps // workers)
    start = time.perf_counter()
    for _ in range(rounds):
        envs.step(rng.integers(envs.single_action_space.n, size=workers))
    elapsed = time.perf_counter() - start
    envs.close()
    return rounds * workers / elapsed


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--robots", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    rates = {}
    for observation in ("tabular", "hose"):
        rates[observation, 1] = single(args.robots, observation, args.steps, args.seed)
        rates[observation, args.workers] = vectorised(args.robots, observation, args.steps,
                                                      args.seed, args.workers)
    print(f"{args.robots} robot(s), thesis reading, 0.5 m cells, {args.steps} random steps each")
    print(f"{'observation':<12} {'1 env (steps/s)':>16} {f'{args.workers} workers (steps/s)':>22}"
          f" {'speed-up':>9}")
    for observation in ("tabular", "hose"):
        one, many = rates[observation, 1], rates[observation, args.workers]
        print(f"{observation:<12} {one:16.0f} {many:22.0f} {many / one:9.2f}x")
    print(f"hose / tabular, 1 env: {rates['hose', 1] / rates['tabular', 1]:.3f}x; "
          f"{args.workers} workers: "
          f"{rates['hose', args.workers] / rates['tabular', args.workers]:.3f}x")


if __name__ == "__main__":
    main()
