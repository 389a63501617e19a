"""Benchmark: how long each callback of the notebooks' widgets (:mod:`hosekit.interactive`)
takes to answer, as a slider's change or a button's click does in JupyterLab: the computation
(a GEDS move and the task's verdicts, the chapter 3 closed loop twice, a greedy step) and the
redraw of the picture (the figure's artists updated in place and rendered over its still part,
then its PNG), without the browser's round trip: ``bench_widgets_browser.py`` times click to
picture in Chromium.

Each callback is called once to warm up (Numba's kernels, matplotlib's fonts), then ``--repeats``
times; the median and the slowest call are printed, with the median CPU time of the process
(which other work on the machine disturbs less than the wall clock) and the computation alone
(no picture) beside them. The browser's click to picture should stay within 0.3 s, so a
callback within about 0.2 s.

Run: ``python benchmarks/bench_interactive.py [--repeats 7]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("HOSEKIT_WIDGETS", "0")  # the widgets' own state; no browser here

from hosekit.interactive import ConsensusExplorer, HosePlayground, PolicyReplay  # noqa: E402

TARGET_S = 0.2
"""The answer time a callback should stay within, s (the browser's 0.3 s less its round
trip)."""


def _times(call, repeats: int, clock=time.perf_counter) -> list[float]:
    call(0)  # warm-up
    times = []
    for k in range(1, repeats + 1):
        tic = clock()
        call(k)
        times.append(clock() - tic)
    return times


def playground_cases():
    """The playground's callbacks: a move of the target, a new stiffness, a new length."""
    playground = HosePlayground()
    playground.widget  # noqa: B018 (the live picture, redrawn by every callback)
    targets = [(0.9, 0.3), (0.8, 0.45), (0.95, 0.1), (0.85, 0.35)]

    def move(k):
        if len(playground.moves) > 6:  # keep the hose near its start
            playground.reset()
        playground.move_to(*targets[k % len(targets)])

    def stiffness(k):
        playground.set_hose(youngs_modulus=(2e6, 5e6)[k % 2])

    def length(k):
        playground.set_hose(length=(0.9, 1.0)[k % 2])

    return {"playground: move the target (GEDS move + 2 verdicts)": move,
            "playground: Young's modulus (the last move again)": stiffness,
            "playground: length (a new hose; the strain axis moves)": length}, playground


def consensus_cases():
    """The explorer's callbacks: a new Ks or weak Fmax (two closed loops), a new time (a
    redraw only)."""
    explorer = ConsensusExplorer()
    explorer.widget  # noqa: B018

    def stiffness(k):
        explorer.update(stiffness=(40.0, 80.0)[k % 2])

    def weak_fmax(k):
        explorer.update(weak_fmax=(1.5, 2.5)[k % 2])

    def moment(k):
        explorer.show_time((0.2, 0.6)[k % 2])

    return {"ch3 explorer: Ks (closed loop with and without the hose)": stiffness,
            "ch3 explorer: weak Fmax (the bars' scale moves)": weak_fmax,
            "ch3 explorer: time slider (redraw only; the view moves)": moment}, explorer


def replay_cases(task: str):
    """The replay's callback: one greedy step (restarting the episode when it ends)."""
    replay = PolicyReplay(task=task, profile="smoke", configuration_seed=1)
    replay.widget  # noqa: B018

    def step(k):
        if replay.done:
            replay.restart()
        replay.step()

    return {f"policy replay ({task}): one greedy step": step}, replay


def computation_only(widget, call, repeats: int) -> float:
    """The median time of ``call`` with the picture not drawn (the live widget's picture
    left as it is)."""
    drawn = widget.refresh
    widget.refresh = lambda: None
    try:
        return statistics.median(_times(call, repeats))
    finally:
        widget.refresh = drawn


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7,
                        help="timed calls per callback after one warm-up (default 7)")
    args = parser.parse_args(argv)
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores")
    print(f"{'callback':<60} {'median':>8} {'slowest':>8} {'CPU':>8} {'no picture':>11}")
    slow = []
    for cases, widget in (playground_cases(), consensus_cases(), replay_cases("single"),
                          replay_cases("team")):
        for name, call in cases.items():
            times = _times(call, args.repeats)
            median = statistics.median(times)
            cpu = statistics.median(_times(call, args.repeats, time.process_time))
            bare = computation_only(widget, call, args.repeats)
            print(f"{name:<60} {1e3 * median:6.0f} ms {1e3 * max(times):6.0f} ms "
                  f"{1e3 * cpu:6.0f} ms {1e3 * bare:8.1f} ms")
            if median > TARGET_S:
                slow.append(name)
    print(f"target: within {TARGET_S:g} s; "
          + ("all callbacks within it" if not slow else f"slower: {', '.join(slow)}"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
