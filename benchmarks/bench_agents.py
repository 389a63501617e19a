"""Benchmark: TRQ-learning updates served from the cache (thesis §4.6, eq. 4.4), one core.

Target: at least 10 million tabular updates per second when no simulator is needed.
The task is a W x H torus grid with 4 moves whose transitions T(s, a) and rewards R(s, a) are all
stored already, so every step is the cached branch of Algorithm 4.3: ε-greedy choice, table
read, update of eq. (4.4). The same loop written in plain Python over NumPy arrays runs in the
same process for comparison.

Run: ``python benchmarks/bench_agents.py [--steps 20000000] [--reference-steps 200000]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hosekit.agents import AgentSettings, TRQLearning, kernels


def torus_agent(width: int, height: int, seed: int) -> TRQLearning:
    """A TRQ agent whose tables hold every transition of a torus grid (no terminal state)."""
    settings = AgentSettings(alpha=0.1, gamma=0.95, epsilon=0.2)
    agent = TRQLearning(width * height, 4, settings, rng=np.random.SeedSequence(seed))
    x, y = np.divmod(np.arange(width * height), height)
    moves = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    for a, (dx, dy) in enumerate(moves):
        agent.next_state[:, a] = ((x + dx) % width) * height + (y + dy) % height
    agent.reward[:] = agent.rng.normal(size=agent.reward.shape)
    return agent


def run_cached(agent: TRQLearning, n_steps: int) -> float:
    """Seconds to run ``n_steps`` cached TRQ steps with the agent's numba kernel."""
    s = agent.settings
    totals = np.zeros(2)
    path = np.empty(n_steps + 1, dtype=np.int64)
    tables = (agent.next_state, agent.reward, agent.terminal)
    rule = (kernels.EPSILON_GREEDY, s.epsilon, s.tau, s.alpha, s.gamma)
    state, steps = 0, 0
    tic = time.perf_counter()
    while steps < n_steps:
        state, _, steps, reason = kernels.trq_cached_steps(
            agent.q, tables, state, steps, n_steps, rule, agent._uniforms, agent._cursor,
            totals, path)
        if reason == kernels.STOP_REFILL:
            agent._refill()
        elif reason != kernels.STOP_STEP_LIMIT:
            raise RuntimeError(f"unexpected stop {reason}: the torus has no misses or ends")
    return time.perf_counter() - tic


def run_reference(agent: TRQLearning, n_steps: int) -> float:
    """Seconds for the same cached steps in plain Python over NumPy arrays."""
    s = agent.settings
    q, next_state, reward = agent.q, agent.next_state, agent.reward
    n_actions = q.shape[1]
    uniforms = agent.rng.random(2 * n_steps)
    state = 0
    tic = time.perf_counter()
    for i in range(n_steps):
        if uniforms[2 * i] < s.epsilon:
            action = int(uniforms[2 * i + 1] * n_actions)
        else:
            row = q[state]
            ties = np.flatnonzero(row == row.max())
            action = int(ties[int(uniforms[2 * i + 1] * len(ties))])
        s_next = next_state[state, action]
        target = reward[state, action] + s.gamma * q[s_next].max()
        q[state, action] += s.alpha * (target - q[state, action])
        state = s_next
    return time.perf_counter() - tic


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000_000)
    parser.add_argument("--reference-steps", type=int, default=200_000)
    parser.add_argument("--width", type=int, default=100)
    parser.add_argument("--height", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)

    kernels.warm_up()
    agent = torus_agent(args.width, args.height, seed=0)
    run_cached(agent, 10_000)
    cached = min(run_cached(agent, args.steps) for _ in range(args.repeats))
    reference = run_reference(torus_agent(args.width, args.height, seed=0), args.reference_steps)
    cached_rate = args.steps / cached
    reference_rate = args.reference_steps / reference
    print(f"task: {args.width}x{args.height} torus, 4 actions, every transition cached")
    print(f"numba kernel    : {cached_rate / 1e6:8.2f} M updates/s "
          f"({1e9 / cached_rate:6.1f} ns/update, best of {args.repeats} x {args.steps:,})")
    print(f"Python + NumPy  : {reference_rate / 1e6:8.3f} M updates/s "
          f"({1e9 / reference_rate:6.0f} ns/update, {args.reference_steps:,} steps)")
    print(f"speed-up        : {cached_rate / reference_rate:8.0f} x")
    target = 10e6
    verdict = "meets" if cached_rate >= target else "MISSES"
    print(f"target 10 M updates/s: {verdict}")


if __name__ == "__main__":
    main()
