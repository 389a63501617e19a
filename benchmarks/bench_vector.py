"""Benchmark: environment steps per second of the hose-deployment task alone and in batches
of N = 1, 4, 16, 64: Gymnasium's ``SyncVectorEnv`` and ``AsyncVectorEnv`` (one process per
environment) over single environments, and the native vector environment
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, its GEDS moves in one
call spread over numba's threads; and shared out over one worker process per core, each a
native batch), on 1 and on 2 cores, in one run; and PPO's training steps
per second in ``hosekit.ch6.deep`` on one environment and on native batches (if the deep
extra is installed).

Every environment takes uniformly random actions from seeded resets (0.5 m cells, thesis
reading by default); every vector environment resets an ended environment in the same step
(``SAME_STEP``), so that each counted step is a transition and a reset is paid inside the
time, as one environment reset by hand pays it. Each vector environment is timed in
windows alternating with one environment's, and its ratio is the median of the pairs' (the
host's load may change between measurements). Each core count runs in its own process
pinned to that many cores (``os.sched_setaffinity``; numba's threads and the asynchronous
workers inherit it), with as many numba threads. The table gives one environment's steps per
second and each vector environment's as a ratio to it, on the same cores; the load average
of the host is printed beside it (the cores may be shared).

Run: ``python benchmarks/bench_vector.py [--seconds 4] [--robots 1] [--observation tabular]
[--sizes 1 4 16 64] [--cores 1 2] [--no-ppo]``
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

ENV_IDS = {1: "hosekit/HoseDeploy-v0", 2: "hosekit/HoseDeployTeam-v0"}
KINDS = ("sync", "async", "native", "threads", "workers")
"""The vector environments: Gymnasium's two over single environments, the native one in this
process on one thread (its default), the same with its moves spread over one numba thread
per core (``threads=``) and the native one shared out over one worker process per core
(``workers=``), each worker a native batch on one thread."""
PPO_ENVS = (1, 4, 16)
"""Tasks PPO trains on side by side in the PPO rows (1: one environment, SB3's own wrapper)."""


def _kwargs(args) -> dict:
    from hosekit.deploy import TaskConfig, TeamConfig

    kind = TeamConfig if args.robots > 1 else TaskConfig
    fields = {"n_robots": args.robots} if args.robots > 1 else {}
    return {"config": kind.for_reading(args.reading, **fields),
            "observation": args.observation}


def _rate(step, batch: int, seconds: float) -> float:
    """Steps per second of ``step()`` (``batch`` environment steps a call) over at least
    ``seconds``."""
    calls, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        step()
        calls += 1
    return calls * batch / (time.perf_counter() - start)


def one_env(args):
    """One environment reset by hand: ``(step, 10)``, ``step()`` taking 10 steps."""
    import gymnasium as gym

    env = gym.make(ENV_IDS[min(args.robots, 2)], **_kwargs(args))
    rng = np.random.default_rng(args.seed)
    env.reset(seed=args.seed)
    n = int(env.action_space.n)

    def step():
        for _ in range(10):
            _, _, terminated, truncated, _ = env.step(int(rng.integers(n)))
            if terminated or truncated:
                env.reset()

    step()  # compiled or loaded outside the timing
    return step, 10


def vector(args, kind: str, n_envs: int):
    """A vector environment of ``kind`` (:data:`KINDS`) on ``n_envs`` environments:
    ``(step, n_envs, close)``."""
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    env_id, kwargs = ENV_IDS[min(args.robots, 2)], _kwargs(args)
    mode = AutoresetMode.SAME_STEP
    if kind in ("native", "threads", "workers"):
        cores = len(os.sched_getaffinity(0))
        workers = min(n_envs, cores) if kind == "workers" else 1
        envs = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                            autoreset_mode=mode, workers=workers,
                            threads=cores if kind == "threads" else 1, **kwargs)
    else:
        make = [lambda: gym.make(env_id, **kwargs) for _ in range(n_envs)]
        cls = gym.vector.SyncVectorEnv if kind == "sync" else gym.vector.AsyncVectorEnv
        envs = cls(make, autoreset_mode=mode)
    rng = np.random.default_rng(args.seed)
    envs.reset(seed=args.seed)
    n = int(envs.single_action_space.n)

    def step():
        envs.step(rng.integers(n, size=n_envs))

    step()
    return step, n_envs, envs.close


def side_by_side(one, other, seconds: float, repeats: int) -> tuple[float, list, float]:
    """``other``'s steps per second and its ratio to ``one``'s, timed alternately in
    ``repeats`` pairs of windows (``seconds`` in all for each): the median ratio of the
    pairs, so that a change of the host's load between them cancels. Returns (median rate
    of ``other``, ``one``'s rates, median ratio)."""
    window = seconds / repeats
    ones, others = [], []
    for _ in range(repeats):
        ones.append(_rate(*one, window))
        others.append(_rate(*other, window))
    ratios = [b / a for a, b in zip(ones, others, strict=True)]
    return float(np.median(others)), ones, float(np.median(ratios))


def ppo(args, n_envs: int) -> float:
    """PPO's training steps per second in ``ch6.deep`` on ``n_envs`` tasks (the comparison's
    single-robot task, the hose observation)."""
    from hosekit.ch6.deep import SINGLE_TASK, DeepRun, _model
    from hosekit.deploy import TaskConfig

    config = DeepRun(task=TaskConfig.for_reading(args.reading, **SINGLE_TASK),
                     algorithm="ppo", observation="hose", n_envs=n_envs)
    model = _model(config, config.make_train_env(), args.seed)
    model.learn(512)  # set up outside the timing
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < 2 * args.seconds or steps < 2048:
        model.learn(1024, reset_num_timesteps=False)
        steps += 1024
    return steps / (time.perf_counter() - start)


def measure(args) -> dict:
    """Every rate on this process's cores: async first (its workers are forked before numba
    starts its threads), then sync, then the native ones."""
    import numba

    import hosekit  # noqa: F401  (registers the environments)
    from hosekit.ch6.deep import deep_available

    cores = len(os.sched_getaffinity(0))
    numba.set_num_threads(cores)
    rates = {"cores": cores, "load_before": os.getloadavg()[0]}
    one, ones = one_env(args), []
    for kind in ("async", "sync", "native", "threads", "workers"):
        for n_envs in args.sizes:
            step, batch, close = vector(args, kind, n_envs)
            rate, mine, ratio = side_by_side(one, (step, batch), args.seconds, args.repeats)
            close()
            rates[f"{kind}_{n_envs}"], rates[f"{kind}_{n_envs}_ratio"] = rate, ratio
            ones += mine
    rates["one"] = float(np.median(ones))
    if args.ppo and deep_available():
        for n_envs in PPO_ENVS:
            rates[f"ppo_{n_envs}"] = ppo(args, n_envs)
    rates["load_after"] = os.getloadavg()[0]
    return rates


def _child(args, cores: int) -> dict:
    command = [sys.executable, __file__, "--child", str(cores), "--seconds", str(args.seconds),
               "--repeats", str(args.repeats),
               "--robots", str(args.robots), "--observation", args.observation, "--reading",
               args.reading, "--seed", str(args.seed), "--sizes", *map(str, args.sizes)]
    if not args.ppo:
        command.append("--no-ppo")
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def report(results: list[dict], args) -> None:
    print(f"{args.robots} robot(s), {args.reading} reading, {args.observation} observation, "
          f"0.5 m cells, random actions, resets in the time; ratios to one environment on "
          f"the same cores")
    print(f"{'cores':>5} {'N':>4} {'1 env (steps/s)':>16} {'Sync':>7} {'Async':>7} "
          f"{'native':>7} {'threads':>8} {'workers':>8} {'native (steps/s)':>17}")
    for rates in results:
        for n_envs in args.sizes:
            ratios = [rates[f"{kind}_{n_envs}_ratio"] for kind in KINDS]
            print(f"{rates['cores']:>5} {n_envs:>4} {rates['one']:>16,.0f} "
                  + " ".join(f"{r:>6.2f}x" for r in ratios[:3])
                  + "".join(f" {r:>7.2f}x" for r in ratios[3:])
                  + f" {rates[f'native_{n_envs}']:>17,.0f}")
        print(f"{'':>5} load average {rates['load_before']:.1f} -> {rates['load_after']:.1f}")
    for rates in results:
        if "ppo_1" in rates:
            parts = ", ".join(f"{n} tasks {rates[f'ppo_{n}']:,.0f} "
                              f"({rates[f'ppo_{n}'] / rates['ppo_1']:.2f}x)"
                              for n in PPO_ENVS[1:])
            print(f"PPO (ch6.deep, hose observation) on {rates['cores']} core(s): one task "
                  f"{rates['ppo_1']:,.0f} steps/s; native batch of {parts}")
    two = [rates for rates in results if rates["cores"] == 2]
    if two and 16 in args.sizes:
        rates = two[0]
        for kind, label in (("native", "native, 1 thread"), ("threads", "native, 2 threads"),
                            ("workers", "native, 2 workers")):
            at_16 = rates[f"{kind}_16_ratio"]
            ahead = all(rates[f"{kind}_{n}_ratio"] > rates[f"async_{n}_ratio"]
                        for n in args.sizes)
            print(f"target ({label}): N=16 on 2 cores >= 1.8x one environment: {at_16:.2f}x, "
                  f"{'met' if at_16 >= 1.8 else 'not met'}; ahead of AsyncVectorEnv at every "
                  f"N: {'yes' if ahead else 'no'}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=4.0,
                        help="least timing of each environment per measurement, s")
    parser.add_argument("--repeats", type=int, default=4,
                        help="alternating windows of one environment and the vector one")
    parser.add_argument("--robots", type=int, default=1)
    parser.add_argument("--observation", default="tabular", choices=("tabular", "hose"))
    parser.add_argument("--reading", default="thesis", choices=("thesis", "physical"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 4, 16, 64])
    parser.add_argument("--cores", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--no-ppo", dest="ppo", action="store_false")
    parser.add_argument("--child", type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        os.sched_setaffinity(0, sorted(os.sched_getaffinity(0))[:args.child])
        print(json.dumps(measure(args)))
        return
    available = len(os.sched_getaffinity(0))
    cores = [c for c in args.cores if c <= available]
    if len(cores) < len(args.cores):
        print(f"only {available} core(s) available: measuring on {cores}")
    report([_child(args, c) for c in cores], args)


if __name__ == "__main__":
    main()
