"""Benchmark: training episodes per second on the hose-deployment task (thesis §5.3, §5.6).

Q-learning and TRQ-learning train side by side, in one process, on the same task: 0.5 m cells,
reward system 10, the 10-step limit, ε = 0.2, γ = 0.9, α = 1, the pool of initial states of
§5.6. The state model is X(0) for Q-learning and X(1) for TRQ as in Table 5.3 (and X(0) for TRQ
as well, the like-for-like pair). Beside each rate, the thesis's: 76,000,000 Q-learning episodes
in 623,000 s (122 episodes/s) and 17,390,000 TRQ episodes in 21,000 s (828 episodes/s), on its
own machine; the printed ratios are ours over the thesis's.

TRQ's rate depends on how far learning has gone (a cache hit costs nanoseconds, a miss a GEDS
simulation), so the TRQ runs are timed after ``--warmup`` episodes and over the next
``--episodes``; Q-learning's cost per episode does not change with training (it is timed the
same way). The rate counts training episodes only, not the greedy tests of the protocol.

Run: ``python benchmarks/bench_deploy.py [--episodes 3000] [--warmup 3000] [--seed 0]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hosekit.agents import make_agent
from hosekit.ch5.single import DeployRun
from hosekit.deploy import HoseDeployEnv

THESIS = {"q_learning": (76_000_000, 623_000.0), "trq": (17_390_000, 21_000.0)}
"""(training episodes, seconds) of Table 5.3: X(0) with Q-learning, X(1) with TRQ."""


def episodes_per_second(config: DeployRun, warmup: int, episodes: int, seed: int) -> dict:
    """Train ``warmup`` episodes, then time ``episodes`` more; return the rate and counters."""
    env = HoseDeployEnv(config.task(), state_pool=True)
    agent = make_agent(config.algorithm, env, config.settings(),
                       rng=np.random.default_rng(seed))
    agent.train(env, warmup, deterministic=True, progress=False)
    before = (agent.counters.env_steps, agent.counters.cache_hits, agent.counters.env_resets)
    tic = time.perf_counter()
    agent.train(env, episodes, deterministic=True, progress=False)
    seconds = time.perf_counter() - tic
    steps = agent.counters.env_steps - before[0]
    hits = agent.counters.cache_hits - before[1]
    return {"rate": episodes / seconds, "seconds": seconds, "sim_steps": steps,
            "cache_hits": hits, "resets": agent.counters.env_resets - before[2]}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3000, help="timed training episodes")
    parser.add_argument("--warmup", type=int, default=3000,
                        help="training episodes before timing")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    runs = [("Q-learning, X0", DeployRun.of(state_model="X0", algorithm="q_learning")),
            ("TRQ-learning, X1", DeployRun.of(state_model="X1", algorithm="trq")),
            ("TRQ-learning, X0", DeployRun.of(state_model="X0", algorithm="trq"))]
    print(f"hose deployment, 0.5 m, reward 10, 10 steps; {args.warmup} warm-up episodes, "
          f"then {args.episodes} timed, one core")
    print(f"{'run':<18} {'ours ep/s':>10} {'thesis ep/s':>12} {'ours/thesis':>12} "
          f"{'sim steps/ep':>13} {'cache hits/ep':>14}")
    rates = {}
    for name, config in runs:
        result = episodes_per_second(config, args.warmup, args.episodes, args.seed)
        thesis_episodes, thesis_seconds = THESIS[config.algorithm]
        thesis_rate = thesis_episodes / thesis_seconds
        rates[name] = result["rate"]
        print(f"{name:<18} {result['rate']:>10.0f} {thesis_rate:>12.0f} "
              f"{result['rate'] / thesis_rate:>12.2f} "
              f"{result['sim_steps'] / args.episodes:>13.2f} "
              f"{result['cache_hits'] / args.episodes:>14.2f}")
    thesis_speedup = (THESIS["trq"][0] / THESIS["trq"][1]) / \
        (THESIS["q_learning"][0] / THESIS["q_learning"][1])
    print(f"TRQ (X1) / Q-learning (X0) episodes per second: ours "
          f"{rates['TRQ-learning, X1'] / rates['Q-learning, X0']:.2f}, thesis "
          f"{thesis_speedup:.2f}")
    print(f"TRQ (X0) / Q-learning (X0), same task: ours "
          f"{rates['TRQ-learning, X0'] / rates['Q-learning, X0']:.2f}")
    thesis_hours = THESIS["q_learning"][0] / rates["Q-learning, X0"] / 3600
    print(f"the thesis's 76,000,000 Q-learning episodes would take us {thesis_hours:.1f} h "
          f"on one core (the thesis: {THESIS['q_learning'][1] / 3600:.0f} h)")


if __name__ == "__main__":
    main()
