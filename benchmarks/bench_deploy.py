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

Before → after: ``--baseline REV`` (default ``main``) extracts REV's
``hosekit`` into a temporary directory as the package ``hosekit_baseline`` (its imports
rewritten) and trains REV's agents and this tree's in one process, in alternating chunks of
episodes (``--chunk`` Q-learning episodes, five times as many for TRQ), so that a machine whose
speed drifts (a shared virtual machine's can halve within minutes) slows both alike; each side
gets ``--warmup`` episodes first and ``--episodes`` timed ones, and the line says whether the
two Q tables came out identical (the same seed must give the same results). The
targets (a Q-learning X(0) training episode in at most 0.4 ms, TRQ on X(1) at least
10,000 episodes/s) and the load average are printed beside the rates. ``--baseline none``
times the current tree only. A last line times the GEDS move kernel alone inside Q-learning
X(0) episodes (its share of an episode, its Newton iterations): the floor under the 0.4 ms
target that no cut in the Python around it can lower.

Run: ``python benchmarks/bench_deploy.py [--episodes 3000] [--warmup 3000] [--seed 0]
[--chunk 200] [--baseline main]``
"""

from __future__ import annotations

import argparse
import importlib
import io
import os
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

THESIS = {"q_learning": (76_000_000, 623_000.0), "trq": (17_390_000, 21_000.0)}
"""(training episodes, seconds) of Table 5.3: X(0) with Q-learning, X(1) with TRQ."""


def _counts(agent) -> tuple[int, int, int]:
    counters = agent.counters
    return counters.env_steps, counters.cache_hits, counters.env_resets


def _stats(episodes: int, seconds: float, start: tuple, end: tuple) -> dict:
    """The rate and the counters' growth over ``episodes`` timed episodes."""
    return {"rate": episodes / seconds, "seconds": seconds, "sim_steps": end[0] - start[0],
            "cache_hits": end[1] - start[1], "resets": end[2] - start[2]}


def episodes_per_second(fields: dict, warmup: int, episodes: int, seed: int) -> dict:
    """Train ``warmup`` episodes, then time ``episodes`` more; return the rate and counters."""
    env, agent = _trainer("hosekit", fields, warmup, seed)
    start = _counts(agent)
    tic = time.perf_counter()
    agent.train(env, episodes, deterministic=True, progress=False)
    return _stats(episodes, time.perf_counter() - tic, start, _counts(agent))


RUNS = {"Q-learning, X0": {"state_model": "X0", "algorithm": "q_learning"},
        "TRQ-learning, X1": {"state_model": "X1", "algorithm": "trq"},
        "TRQ-learning, X0": {"state_model": "X0", "algorithm": "trq"}}
TARGETS = {"Q-learning, X0": 2500.0, "TRQ-learning, X1": 10_000.0}
"""The targets, episodes/s: Q-learning X(0) at most 0.4 ms per training episode,
TRQ X(1) at least 10,000 episodes per second."""
ROOT = Path(__file__).resolve().parents[1]


def kernel_share(warmup: int, episodes: int, seed: int) -> dict:
    """Q-learning X(0) once more, the GEDS move kernel (``dynamics.move``, with its numba
    dispatch) timed call by call over the timed episodes: how much of an episode the kernel
    alone takes, a floor no cut in the Python around it can lower."""
    from hosekit.geds import hose as hose_module

    kernel = hose_module.move
    spent = {"seconds": 0.0, "calls": 0, "iterations": 0}

    def timed(*args):
        tic = time.perf_counter()
        result = kernel(*args)
        spent["seconds"] += time.perf_counter() - tic
        spent["calls"] += 1
        spent["iterations"] += result[1]
        return result

    env, agent = _trainer("hosekit", RUNS["Q-learning, X0"], warmup, seed)
    hose_module.move = timed
    try:
        tic = time.perf_counter()
        agent.train(env, episodes, deterministic=True, progress=False)
        seconds = time.perf_counter() - tic
    finally:
        hose_module.move = kernel
    return {"episode_s": seconds / episodes, **spent}


def measure(warmup: int, episodes: int, seed: int) -> dict:
    """Every run of :data:`RUNS` on the code importable here."""
    return {name: episodes_per_second(fields, warmup, episodes, seed)
            for name, fields in RUNS.items()}


def baseline_package(revision: str, scratch: Path) -> str:
    """Extract ``revision``'s ``hosekit`` into ``scratch`` as the package ``hosekit_baseline``
    (every ``hosekit`` import rewritten) and make it importable; returns its name."""
    name = "hosekit_baseline"
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", revision, "hosekit"],
                             check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(scratch, filter="data")
    (scratch / "hosekit").rename(scratch / name)
    for path in (scratch / name).rglob("*.py"):
        path.write_text(re.sub(r"\bhosekit(?=[.\s]|$)", name, path.read_text(), flags=re.M))
    sys.path.insert(0, str(scratch))
    return name


def _trainer(package: str, fields: dict, warmup: int, seed: int):
    """An environment and an agent of ``package`` (``hosekit`` or a baseline), warmed up."""
    single = importlib.import_module(f"{package}.ch5.single")
    deploy = importlib.import_module(f"{package}.deploy")
    agents = importlib.import_module(f"{package}.agents")
    config = single.DeployRun.of(**fields)
    env = deploy.HoseDeployEnv(config.task, hose_params=config.hose, state_pool=True)
    agent = agents.make_agent(config.algorithm, env, config.settings(),
                              rng=np.random.default_rng(seed))
    agent.train(env, warmup, deterministic=True, progress=False)
    return env, agent


def before_after(baseline: str, warmup: int, episodes: int, seed: int, chunk: int) -> dict:
    """Rates of ``baseline`` (a git revision) and of the current tree, trained in one process
    in alternating chunks of episodes (TRQ's five times ``chunk``); per run, the rates and
    whether the two Q tables are identical at the end, and the current tree's
    :func:`episodes_per_second` result (``"stats"``)."""
    result = {}
    with tempfile.TemporaryDirectory() as scratch:
        old = baseline_package(baseline, Path(scratch))
        for name, fields in RUNS.items():
            size = chunk * (5 if fields["algorithm"] == "trq" else 1)
            sides = {"before": _trainer(old, fields, warmup, seed),
                     "after": _trainer("hosekit", fields, warmup, seed)}
            spent = {"before": 0.0, "after": 0.0}
            start = _counts(sides["after"][1])
            done = 0
            while done < episodes:
                n = min(size, episodes - done)
                order = ("before", "after") if (done // size) % 2 == 0 else ("after", "before")
                for side in order:
                    env, agent = sides[side]
                    tic = time.perf_counter()
                    agent.train(env, n, deterministic=True, progress=False)
                    spent[side] += time.perf_counter() - tic
                done += n
            result[name] = {"before": episodes / spent["before"],
                            "after": episodes / spent["after"],
                            "same_q": bool(np.array_equal(sides["before"][1].q,
                                                          sides["after"][1].q)),
                            "stats": _stats(episodes, spent["after"], start,
                                            _counts(sides["after"][1]))}
    return result


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3000, help="timed training episodes")
    parser.add_argument("--warmup", type=int, default=3000,
                        help="training episodes before timing")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--chunk", type=int, default=200,
                        help="Q-learning episodes per alternation of before and after")
    parser.add_argument("--baseline", default="main",
                        help="git revision timed as 'before' ('none': skip)")
    args = parser.parse_args(argv)
    baseline = None if args.baseline == "none" else args.baseline
    load = os.getloadavg()[0]
    if baseline is not None:  # the current tree's rates come with the comparison
        compared = before_after(baseline, args.warmup, args.episodes, args.seed, args.chunk)
        after = {name: compared[name]["stats"] for name in RUNS}
    else:
        compared = None
        after = measure(args.warmup, args.episodes, args.seed)
    print(f"hose deployment, 0.5 m, reward 10, 10 steps; {args.warmup} warm-up episodes, "
          f"then {args.episodes} timed, one core; load average {load:.1f} → "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if compared is not None:
        print(f"before = {baseline}, after = this tree, in one process, alternating chunks of "
              f"{args.chunk} Q-learning / {5 * args.chunk} TRQ episodes")
        print(f"{'run':<18} {'before ep/s':>12} {'after ep/s':>11} {'after/before':>13} "
              f"{'ms/ep before → after':>22} {'target ep/s':>12} {'after/target':>13} "
              f"{'same Q':>7}")
        for name in RUNS:
            b, a = compared[name]["before"], compared[name]["after"]
            target = TARGETS.get(name)
            tail = f"{target:>12.0f} {a / target:>13.2f}" if target else f"{'–':>12} {'–':>13}"
            same = "yes" if compared[name]["same_q"] else "NO"
            print(f"{name:<18} {b:>12.0f} {a:>11.0f} {a / b:>13.2f} "
                  f"{1e3 / b:>10.3f} → {1e3 / a:<9.3f} {tail} {same:>7}")
    print(f"{'run':<18} {'ours ep/s':>10} {'thesis ep/s':>12} {'ours/thesis':>12} "
          f"{'sim steps/ep':>13} {'cache hits/ep':>14}")
    rates = {}
    for name, fields in RUNS.items():
        result = after[name]
        thesis_episodes, thesis_seconds = THESIS[fields["algorithm"]]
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
    share = kernel_share(args.warmup, args.episodes, args.seed)
    per_episode = share["seconds"] / args.episodes
    calls = share["calls"] / args.episodes
    print(f"the GEDS move kernel alone in a Q-learning X0 episode (this tree, timed call by "
          f"call): {1e3 * per_episode:.3f} ms of {1e3 * share['episode_s']:.3f} "
          f"({100 * per_episode / share['episode_s']:.0f} %), {calls:.2f} moves of "
          f"{1e6 * per_episode / calls:.0f} us, {share['iterations'] / share['calls']:.1f} "
          f"Newton iterations each ({1e6 * share['seconds'] / share['iterations']:.1f} us per "
          f"iteration with the move's fixed costs): {per_episode / 0.4e-3:.2f}x the 0.4 ms "
          f"target by itself")
    thesis_hours = THESIS["q_learning"][0] / rates["Q-learning, X0"] / 3600
    print(f"the thesis's 76,000,000 Q-learning episodes would take us {thesis_hours:.1f} h "
          f"on one core (the thesis: {THESIS['q_learning'][1] / 3600:.0f} h)")


if __name__ == "__main__":
    main()
