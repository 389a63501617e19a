"""GEDS speed: wall time per simulated second of the drag scenario, and the cost of one
chapter-5 action (the tip robot moving one 0.5 m cell), at 10, 20 and 50 control points.

Run: ``.venv/bin/python benchmarks/bench_geds.py``. Target (issue 2): one action at 10 control
points in at most 200 us on a 2-core machine. Also prints the accuracy of the action at each time
step against a fine-step reference, so the speed is read beside what it costs in accuracy.
"""

from __future__ import annotations

import time

import numpy as np

from hosekit.geds import Hose, HoseParams, SolverParams

ACTIONS = [(-0.5, 0.0), (0.0, -0.5), (0.5, 0.0), (0.0, 0.5)]
"""A cycle of four cell moves of the tip robot: W, S, E, N (m), all within reach."""


def _start_hose(n_control, dt):
    theta = np.linspace(0.0, 1.2, 200)
    centerline = np.column_stack([np.sin(theta), 1.0 - np.cos(theta)]) / 1.2
    return Hose.from_centerline(centerline, HoseParams(), SolverParams(n_control=n_control,
                                                                       dt=dt),
                                robot_knots=[1.0])


def time_actions(n_control, dt, duration=1.0, repeats=40):
    """Median wall time of one cell move (s) and the tip-side hose after 4 moves."""
    hose = _start_hose(n_control, dt)
    times = []
    for k in range(repeats):
        step = np.array(ACTIONS[k % 4])
        target = hose.robot_positions() + step
        start = time.perf_counter()
        hose.move_robots(target, duration)
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def shape_after_actions(n_control, dt, duration=1.0):
    hose = _start_hose(n_control, dt)
    for step in ACTIONS:
        hose.move_robots(hose.robot_positions() + np.array(step), duration)
    return hose.points(201)


def time_drag(n_control, dt, seconds=2.0):
    """Wall time per simulated second: the tip robot drags the hose in a circle arc."""
    hose = _start_hose(n_control, dt)
    start = time.perf_counter()
    n = 8
    for k in range(n):
        angle = 0.25 + k * 0.12
        hose.move_robots([[0.9 * np.cos(angle), 0.9 * np.sin(angle)]], seconds / n,
                         smooth=False)
    return (time.perf_counter() - start) / seconds


def main():
    for n in (10, 20, 50):  # compile and warm up
        time_actions(n, 0.1, repeats=2)
        time_drag(n, 0.1)
    print("one chapter-5 action: the tip robot moves 0.5 m in 1 s (median of 40)")
    print(f"{'n_control':>9} {'dt (s)':>7} {'action (us)':>12} {'shape error (mm)':>17}")
    for n in (10, 20, 50):
        reference = shape_after_actions(n, 0.002)
        for dt in (0.02, 0.05, 0.1, 0.2):
            error = np.abs(shape_after_actions(n, dt) - reference).max() * 1e3
            print(f"{n:>9} {dt:>7.2f} {time_actions(n, dt) * 1e6:>12.0f} {error:>17.2f}")
    print("\ndrag scenario: wall time per simulated second")
    print(f"{'n_control':>9} {'dt (s)':>7} {'ms per sim s':>13}")
    for n in (10, 20, 50):
        for dt in (0.01, 0.05):
            print(f"{n:>9} {dt:>7.2f} {time_drag(n, dt) * 1e3:>13.2f}")


if __name__ == "__main__":
    main()
