"""GEDS speed: the cost of one chapter-5 action (the tip robot moving one 0.5 m cell in 1 s)
and the wall time per simulated second of a drag, at 10, 20 and 50 control points, for the
banded KKT solve (the default) and the plain dense LU it replaced, measured side by side in one
run (interleaved, so machine load hits both alike).

Run: ``.venv/bin/python benchmarks/bench_geds.py``. Target (issue 2): one action at 10 control
points in at most 200 us on a 2-core machine. The shape error column says what a time step costs
in accuracy: the largest distance between hose points after four actions and those of a
0.002 s reference. A last table puts the two friction laws (``SolverParams.friction``) side by
side at 10 control points: time per action, shape error, and the peak robot force of the first
action (a move from rest, where the lagged law overstates friction) against the 0.002 s one.
"""

from __future__ import annotations

import time

import numpy as np

from hosekit.geds import Hose, HoseParams, SolverParams

ACTIONS = [(-0.5, 0.0), (0.0, -0.5), (0.5, 0.0), (0.0, 0.5)]
"""A cycle of four cell moves of the tip robot: W, S, E, N (m), all within reach."""
TARGET_US = 200.0


def _start_hose(n_control, dt, linear_solver="banded", friction="lagged"):
    theta = np.linspace(0.0, 1.2, 200)
    centerline = np.column_stack([np.sin(theta), 1.0 - np.cos(theta)]) / 1.2
    solver = SolverParams(n_control=n_control, dt=dt, linear_solver=linear_solver,
                          friction=friction)
    return Hose.from_centerline(centerline, HoseParams(), solver, robot_knots=[1.0])


def time_actions(n_control, dt, repeats=40):
    """Median wall time (s) of one cell move, banded and dense, interleaved."""
    hoses = {name: _start_hose(n_control, dt, name) for name in ("banded", "dense")}
    times = {name: [] for name in hoses}
    for k in range(repeats):
        for name, hose in hoses.items():
            target = hose.robot_positions() + np.array(ACTIONS[k % 4])
            start = time.perf_counter()
            hose.move_robots(target, 1.0)
            times[name].append(time.perf_counter() - start)
    return {name: float(np.median(t)) for name, t in times.items()}


def shape_after_actions(n_control, dt, friction="lagged"):
    hose = _start_hose(n_control, dt, friction=friction)
    first_peak = 0.0
    for k, step in enumerate(ACTIONS):
        move = hose.move_robots(hose.robot_positions() + np.array(step), 1.0)
        if k == 0:
            first_peak = float(np.linalg.norm(move.robot_forces[:, 0], axis=1).max())
    return hose.points(201), first_peak


def time_friction_laws(n_control, dt, repeats=40):
    """Median wall time (s) of one cell move with each friction law, interleaved."""
    hoses = {law: _start_hose(n_control, dt, friction=law) for law in ("lagged", "implicit")}
    times = {law: [] for law in hoses}
    for k in range(repeats):
        for law, hose in hoses.items():
            target = hose.robot_positions() + np.array(ACTIONS[k % 4])
            start = time.perf_counter()
            hose.move_robots(target, 1.0)
            times[law].append(time.perf_counter() - start)
    return {law: float(np.median(t)) for law, t in times.items()}


def time_drag(n_control, dt, linear_solver, seconds=2.0):
    """Wall time per simulated second: the tip robot drags the hose along a circle arc."""
    hose = _start_hose(n_control, dt, linear_solver)
    start = time.perf_counter()
    for k in range(8):
        angle = 0.25 + k * 0.12
        hose.move_robots([[0.9 * np.cos(angle), 0.9 * np.sin(angle)]], seconds / 8,
                         smooth=False)
    return (time.perf_counter() - start) / seconds


def main():
    for n in (10, 20, 50):  # compile and warm up
        time_actions(n, 0.2, repeats=2)
    print("one chapter-5 action: the tip robot moves 0.5 m in 1 s (median of 40)")
    print(f"{'n_control':>9} {'dt (s)':>7} {'banded (us)':>12} {'dense (us)':>11} "
          f"{'dense/banded':>13} {'banded/target':>14} {'shape err (mm)':>15}")
    for n in (10, 20, 50):
        reference = shape_after_actions(n, 0.002)[0]
        for dt in (0.05, 0.1, 0.2):
            t = time_actions(n, dt)
            error = np.abs(shape_after_actions(n, dt)[0] - reference).max() * 1e3
            print(f"{n:>9} {dt:>7.2f} {t['banded'] * 1e6:>12.0f} {t['dense'] * 1e6:>11.0f} "
                  f"{t['dense'] / t['banded']:>13.2f} {t['banded'] * 1e6 / TARGET_US:>14.2f} "
                  f"{error:>15.2f}")
    print("\ndrag scenario: wall time per simulated second (ms)")
    print(f"{'n_control':>9} {'dt (s)':>7} {'banded':>8} {'dense':>8} {'dense/banded':>13}")
    for n in (10, 20, 50):
        for dt in (0.01, 0.05):
            banded, dense = time_drag(n, dt, "banded"), time_drag(n, dt, "dense")
            print(f"{n:>9} {dt:>7.2f} {banded * 1e3:>8.2f} {dense * 1e3:>8.2f} "
                  f"{dense / banded:>13.2f}")
    print("\nfriction laws at 10 control points: time per action, shape error and the first "
          "action's peak force against dt = 0.002 s (same law)")
    print(f"{'friction':>9} {'dt (s)':>7} {'time (us)':>10} {'shape err (mm)':>15} "
          f"{'peak force (N)':>15} {'reference (N)':>14}")
    for law in ("lagged", "implicit"):
        reference, reference_peak = shape_after_actions(10, 0.002, law)
        for dt in (0.05, 0.1, 0.2):
            t = time_friction_laws(10, dt)[law]
            shape, peak = shape_after_actions(10, dt, law)
            error = np.abs(shape - reference).max() * 1e3
            print(f"{law:>9} {dt:>7.2f} {t * 1e6:>10.0f} {error:>15.2f} {peak:>15.2f} "
                  f"{reference_peak:>14.2f}")


if __name__ == "__main__":
    main()
