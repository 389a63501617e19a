"""GEDS speed: the cost of one chapter-5 action (the tip robot moving one 0.5 m cell in 1 s)
and the wall time per simulated second of a drag, at 10, 20 and 50 control points, for the
banded KKT solve (the default) and the plain dense LU reference, measured side by side in one
run (interleaved, so machine load hits both alike).

Run: ``.venv/bin/python benchmarks/bench_geds.py``. Target: one action at 10 control
points in at most 200 us on a 2-core machine. The shape error column says what a time step costs
in accuracy: the largest distance between hose points after four actions and those of a
0.002 s reference. A last table puts the two friction laws (``SolverParams.friction``) side by
side at 10 control points: time per action, shape error, and the peak robot force of the first
action (a move from rest, where the lagged law overstates friction) against the 0.002 s one.

The last table (target: one action in at most 60 us) puts the speed levers side by side:
``SolverParams`` fields alone and in combination, the task's own (``TASK_SOLVER``) among them,
against ``EARLIER`` (SolverParams' defaults at a 0.2 s step), timed interleaved
(every round runs each lever on the same start and action, in a rotating order) over chapter-5
actions on Algorithm 5.1 hoses; their shape error against dt = 0.002 s (largest and median over
the moves both accept, the median against the implicit friction law's dt = 0.002 s too, and the
arc above after four actions) and how many 10 N force verdicts (``ok``, ``force``, or the
refusal's kind) agree with ``EARLIER`` and with the fine
reference. ``--levers`` prints that table alone; ``--designs`` the solver designs of
:data:`DESIGNS` the same way, with their Newton iterations; ``--floor`` what an action costs
and why (the kernel's time per Newton iteration, the Python around it, and the iterations under
one-change counterfactuals). ``--iterations`` prints instead
where the task's Newton iterations go, from the counters the kernel keeps in ``Work.stats``
when it has rows for them: per step of the move and per friction regime. The machine is
shared: read the ratios, not the microseconds, and run it twice before trusting a difference of
10 %.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from numba import njit

from hosekit.geds import Hose, HoseParams, SimulationError, SolverParams
from hosekit.geds.dynamics import STAT_FIELDS, Numerics, Physics, Work, _step, allocate_work
from hosekit.geds.params import TASK_SOLVER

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



# ---------------------------------------------------------------- speed levers
LEVER_TARGET_US = 60.0
"""Target: one chapter-5 action in at most 60 us on one core."""
FORCE_LIMIT = 10.0
"""The physical reading's robot force limit, N (``hosekit.deploy.settings``): a move's verdict
is whether its peak robot force exceeds it (or the simulator refuses the move)."""
EARLIER = {"dt": 0.2, "friction": "lagged", "newton_tol": 1e-8, "n_quad": 4,
           "newton_stop": "update"}
"""SolverParams' own defaults at a 0.2 s step, the solver every lever is timed against (and
the base each lever's fields are laid on). The task's solver is the row marked ``(task)``."""
LEVERS = {
    "earlier (dt 0.2)": {},
    "newton_tol 1e-6": {"newton_tol": 1e-6},
    "newton_tol 1e-5": {"newton_tol": 1e-5},
    "newton_tol 1e-4": {"newton_tol": 1e-4},
    "newton_stop predicted": {"newton_stop": "predicted"},
    "n_quad 3": {"n_quad": 3},
    "n_quad 2": {"n_quad": 2},
    "dt 0.25": {"dt": 0.25},
    "dt 1/3": {"dt": 1 / 3},
    "implicit friction": {"friction": "implicit"},
    "implicit, dt 1/3": {"friction": "implicit", "dt": 1 / 3},
    "implicit, dt 0.5": {"friction": "implicit", "dt": 0.5},
    "implicit, dt 0.5, tol 1e-4": {"friction": "implicit", "dt": 0.5, "newton_tol": 1e-4},
    "implicit, dt 0.5, tol 1e-4, n_quad 3": {"friction": "implicit", "dt": 0.5,
                                             "newton_tol": 1e-4, "n_quad": 3},
    "implicit, dt 0.5, tol 1e-4, n_quad 2": {"friction": "implicit", "dt": 0.5,
                                             "newton_tol": 1e-4, "n_quad": 2},
    "(task) implicit, dt 0.5, tol 1e-4, n_quad 2, predicted": TASK_SOLVER,
    "implicit, dt 1, tol 1e-4, n_quad 2": {"friction": "implicit", "dt": 1.0,
                                           "newton_tol": 1e-4, "n_quad": 2},
    "implicit, dt 1, tol 1e-4, n_quad 2, predicted": {"friction": "implicit", "dt": 1.0,
                                                      "newton_tol": 1e-4, "n_quad": 2,
                                                      "newton_stop": "predicted"},
    "implicit, dt 1/3, tol 1e-4, n_quad 3": {"friction": "implicit", "dt": 1 / 3,
                                             "newton_tol": 1e-4, "n_quad": 3},
}
"""Each lever alone (SolverParams fields on top of :data:`EARLIER`), then combinations."""


def _lever_solver(fields, n_control=10):
    return SolverParams(**{"n_control": n_control, **EARLIER, **fields})


def _hose_from(start, solver, params=None):
    """A copy of a chapter-5 hose (pinned source, the robot at the tip) with another solver
    (and other ``HoseParams``, if given)."""
    return Hose(start.control_points, start.params if params is None else params, solver,
                robot_knots=[start.params.length], velocities=start.velocities)


def task_configurations(n_configurations, seed=0):
    """Chapter-5 starting hoses of Algorithm 5.1 (``HoseDeployEnv`` resets), seeded."""
    from hosekit.deploy import HoseDeployEnv

    env = HoseDeployEnv(cell_size=0.5)
    rng = np.random.default_rng(seed)
    hoses = []
    for _ in range(n_configurations):
        env.reset(seed=int(rng.integers(2**31)))
        hoses.append(env.hose.copy())
    return hoses


def _verdict(hose, step):
    """'ok', 'force' (peak robot force above 10 N) or the SimulationError kind; and the hose
    points after the move (None if refused)."""
    try:
        move = hose.move_robots(hose.robot_positions() + np.array(step), 1.0)
    except SimulationError as error:
        return error.kind, None
    peak = float(np.linalg.norm(move.robot_forces, axis=-1).max())
    return ("force" if peak > FORCE_LIMIT else "ok"), hose.points(201)


def _timed_move(move, *args):
    """Wall time (s) of ``move(*args)``, a move the simulator may refuse."""
    begin = time.perf_counter()
    try:
        move(*args)
    except SimulationError:
        pass
    return time.perf_counter() - begin


def time_levers(starts, repeats, levers=None):
    """Median wall time (s) of one chapter-5 action per lever (of ``levers``, default
    :data:`LEVERS`), interleaved: each round runs every lever once on the same start and action,
    in a rotating order."""
    levers = LEVERS if levers is None else levers
    names = list(levers)
    times = {name: [] for name in names}
    for k in range(repeats):
        start = starts[k % len(starts)]
        step = np.array(ACTIONS[(k // len(starts)) % 4])
        order = names[k % len(names):] + names[:k % len(names)]
        for name in order:
            hose = _hose_from(start, _lever_solver(levers[name]))
            times[name].append(_timed_move(hose.move_robots, hose.robot_positions() + step, 1.0))
    return {name: np.array(t) for name, t in times.items()}


def lever_accuracy(starts, levers=None):
    """Per lever (of ``levers``, default :data:`LEVERS`): the largest shape error (m) over the
    moves both it and the dt = 0.002 s reference accept, the bench arc's 4-action error, and
    the verdicts of every move."""
    moves = [(start, step) for start in starts for step in ACTIONS]
    reference = [_verdict(_hose_from(start, _lever_solver({"dt": 0.002})), step)
                 for start, step in moves]
    # the same fine step with the implicit friction law: at dt = 0.002 s the lagged law is not
    # converged yet (its coefficient jumps on the 2.5 ms scale v_reg / (mu_c g) of a move from
    # rest), and the two references differ by about 8 mm (median)
    implicit_reference = [_verdict(_hose_from(start, _lever_solver(
        {"dt": 0.002, "friction": "implicit"})), step) for start, step in moves]
    arc_reference = shape_after_actions(10, 0.002)[0]
    results = {}
    for name, fields in (LEVERS if levers is None else levers).items():
        verdicts, errors, implicit_errors = [], [], []
        for (start, step), (_, ref_points), (_, implicit_points) in zip(
                moves, reference, implicit_reference, strict=True):
            verdict, points = _verdict(_hose_from(start, _lever_solver(fields)), step)
            verdicts.append(verdict)
            if points is not None and ref_points is not None:
                errors.append(np.abs(points - ref_points).max())
            if points is not None and implicit_points is not None:
                implicit_errors.append(np.abs(points - implicit_points).max())
        arc = _start_hose(10, 0.2)
        arc = _hose_from(arc, _lever_solver(fields))
        for step in ACTIONS:
            arc.move_robots(arc.robot_positions() + np.array(step), 1.0)
        results[name] = {"verdicts": verdicts, "max_error": float(np.max(errors)),
                         "median_error": float(np.median(errors)),
                         "implicit_error": float(np.median(implicit_errors)),
                         "arc_error": float(np.abs(arc.points(201) - arc_reference).max())}
    results["reference"] = {"verdicts": [v for v, _ in reference]}
    return results


def report_levers(n_configurations=25, repeats=2000):
    """Print the speed levers side by side (one run, interleaved timings)."""
    starts = task_configurations(n_configurations)
    time_levers(starts, 2 * len(LEVERS))  # compile every variant before timing
    accuracy = lever_accuracy(starts)
    times = time_levers(starts, repeats)
    base = "earlier (dt 0.2)"
    earlier_verdicts = accuracy[base]["verdicts"]
    reference_verdicts = accuracy["reference"]["verdicts"]
    n_moves = len(earlier_verdicts)
    counts = {v: reference_verdicts.count(v) for v in sorted(set(reference_verdicts))}
    print(f"\nspeed levers: one chapter-5 action, {repeats} interleaved timings over "
          f"{n_configurations} Algorithm 5.1 hoses x 4 moves; shape error (mm) against "
          f"dt = 0.002 s: largest and median over the {n_moves} moves ('med err i': median "
          f"against the implicit law's dt = 0.002 s), and the bench arc after "
          f"4 actions; 10 N verdicts (reference: {counts}) agreeing with the earlier "
          f"solver's and with the reference")
    print(f"{'lever':>55} {'median (us)':>11} {'IQR (us)':>12} {'earlier/this':>12} "
          f"{'this/60us':>9} {'max err':>8} {'med err':>8} {'med err i':>9} {'arc err':>8} "
          f"{'=earlier':>8} {'=ref':>7}")
    t0 = np.median(times[base])
    for name in LEVERS:
        t = times[name]
        a = accuracy[name]
        same_earlier = sum(x == y for x, y in zip(a["verdicts"], earlier_verdicts, strict=True))
        same_ref = sum(x == y for x, y in zip(a["verdicts"], reference_verdicts, strict=True))
        q1, q3 = np.percentile(t, [25, 75]) * 1e6
        print(f"{name:>55} {np.median(t) * 1e6:>11.1f} {q1:>5.0f}-{q3:<6.0f} "
              f"{t0 / np.median(t):>12.2f} {np.median(t) * 1e6 / LEVER_TARGET_US:>9.2f} "
              f"{a['max_error'] * 1e3:>8.2f} {a['median_error'] * 1e3:>8.2f} "
              f"{a['implicit_error'] * 1e3:>9.2f} "
              f"{a['arc_error'] * 1e3:>8.2f} {same_earlier:>4}/{n_moves:<3} "
              f"{same_ref:>3}/{n_moves:<3}")


# ------------------------------------------------------------- solver designs
DESIGNS = {
    "(task)": TASK_SOLVER,
    "one step, split past 8 iterations": {**TASK_SOLVER, "dt": 1.0, "max_newton": 8},
    "one step, split past 12 iterations": {**TASK_SOLVER, "dt": 1.0, "max_newton": 12},
    "two steps, split past 12 iterations": {**TASK_SOLVER, "max_newton": 12},
}
"""Designs of the GEDS action, each a ``SolverParams`` set timed against the task's own
(``TASK_SOLVER``): one step per action with the step split when Newton needs more than
``max_newton`` iterations (a convergence-controlled split), and the task's two steps with the
same control. Two designs that changed the kernel were measured the same way and removed, since
neither was faster (``docs/speed.md`` has their rows, ``CHANGELOG.md`` the commit that measured
them): Newton's matrix of the implicit friction law from a dual variable of the friction
direction (primal-dual Newton), and Newton started from the constraint motion (a kinematic
predictor on ``C p = b``)."""


def report_designs(n_configurations=25, repeats=2000):
    """Print the solver designs side by side: time per chapter-5 action (interleaved, as the
    levers), Newton's iterations per accepted move and per step, the shape error against the
    dt = 0.002 s reference and the 10 N verdicts equal to the reference's."""
    starts = task_configurations(n_configurations)
    time_levers(starts, 2 * len(DESIGNS), DESIGNS)  # compile every design before timing
    accuracy = lever_accuracy(starts, DESIGNS)
    times = time_levers(starts, repeats, DESIGNS)
    reference = accuracy["reference"]["verdicts"]
    print(f"\nsolver designs: one chapter-5 action, {repeats} interleaved timings over "
          f"{n_configurations} Algorithm 5.1 hoses x 4 moves; Newton iterations per accepted "
          f"move and per whole step of it; shape error (mm, median) against dt = 0.002 s "
          f"(implicit law); 10 N verdicts equal to the reference's")
    print(f"{'design':>30} {'median (us)':>11} {'task/this':>9} {'this/60us':>9} "
          f"{'accepted':>8} {'it/move':>7} {'step 1':>6} {'step 2':>6} {'med err':>7} "
          f"{'=ref':>7}")
    t0 = np.median(times["(task)"])
    for name, fields in DESIGNS.items():
        rows = newton_statistics(starts, fields)
        accepted = [r for r in rows if not r["refused"]]
        n_accepted = len({r["move"] for r in accepted})
        whole = [r for r in accepted if r["split"] == 0 and r["status"] >= 0]
        per_step = [f"{np.mean(its):>6.2f}" if its else f"{'-':>6}" for its in
                    ([r["iterations"] for r in whole if r["step"] == k] for k in (0, 1))]
        a = accuracy[name]
        same = sum(x == y for x, y in zip(a["verdicts"], reference, strict=True))
        t = np.median(times[name])
        print(f"{name:>30} {t * 1e6:>11.1f} {t0 / t:>9.2f} {t * 1e6 / LEVER_TARGET_US:>9.2f} "
              f"{n_accepted:>8} {sum(r['iterations'] for r in accepted) / n_accepted:>7.2f} "
              f"{per_step[0]} {per_step[1]} {a['implicit_error'] * 1e3:>7.2f} "
              f"{same:>3}/{len(reference):<3}")


# ------------------------------------------------------------- the action's floor
def _first_step_kernel(hose, step, repeats):
    """Wall time (s) of the first implicit step of a chapter-5 move from ``hose``'s state (the
    robot half-way, as the smoothstep profile has it after one of two steps), ``repeats`` times
    in one compiled loop, and its Newton iterations; the hose is left as it was."""
    physics, numerics, work = hose._move_arguments()
    targets = hose._robot_targets(hose.robot_positions() + 0.5 * np.asarray(step))
    b = hose.targets + 0.5 * (targets - hose.targets)
    h = 1.0 / hose.settle_steps(1.0)
    _repeat_step(hose.control_points, hose.velocities, hose.constraints, b, hose._no_force, h,
                 physics, numerics, work, 1)
    begin = time.perf_counter()
    iterations = _repeat_step(hose.control_points, hose.velocities, hose.constraints, b,
                              hose._no_force, h, physics, numerics, work, repeats)
    return (time.perf_counter() - begin) / repeats, iterations


@njit(cache=True)
def _repeat_step(p, v, cons, b, f_ext, h, physics_fields, numerics_fields, work_fields, repeats):
    """``repeats`` calls of :func:`hosekit.geds.dynamics._step` from the same state; the
    iterations of one (a negative status if it failed)."""
    physics = Physics(*physics_fields)
    numerics = Numerics(*numerics_fields)
    work = Work(*work_fields)
    status = 0
    for _ in range(repeats):
        work.inertia_of[0] = 0.0
        status = _step(p, v, cons, b, f_ext, h, physics, numerics, work)
    return status


FLOOR_CASES = {
    "task": ({}, {}, 1.0),
    "move x 0.5 (25 cm)": ({}, {}, 0.5),
    "move x 0.2 (10 cm)": ({}, {}, 0.2),
    "move x 0.05 (2.5 cm)": ({}, {}, 0.05),
    "Young's modulus / 10": ({"youngs_modulus": 5.0e5}, {}, 1.0),
    "Young's modulus x 10": ({"youngs_modulus": 5.0e7}, {}, 1.0),
    "no Coulomb friction": ({"coulomb_friction": 0.0}, {}, 1.0),
    "v_reg x 50 (0.5 m/s)": ({"friction_regularisation": 0.5}, {}, 1.0),
    "newton_tol 1e-3": ({}, {"newton_tol": 1e-3}, 1.0),
}
"""One-change counterfactuals of the task's moves: ``(HoseParams changes, SolverParams changes
on TASK_SOLVER, scale of the 0.5 m move)``; each says whether the amplitude of the move, the
hose's stiffness, the friction law or the tolerance sets Newton's iterations."""


def report_floor(n_configurations=25, repeats=200):
    """Print what one chapter-5 action costs and why: the kernel's time per Newton iteration
    (first steps of the task's moves, repeated in one compiled loop), the Python around it
    (``Hose.move_robots`` on a fresh hose as the levers are timed, ``Hose.drive`` as the task
    calls it), and Newton's iterations per accepted move under one-change counterfactuals."""
    starts = task_configurations(n_configurations)
    solver = _lever_solver(TASK_SOLVER)
    per_iteration, kernel = [], []
    for start in starts:
        for step in ACTIONS:
            seconds, iterations = _first_step_kernel(_hose_from(start, solver), step, repeats)
            if iterations > 0:
                per_iteration.append(seconds / iterations)
                kernel.append(seconds)
    fresh, drive = [], []
    for k in range(40 * len(starts)):
        start, step = starts[k % len(starts)], np.array(ACTIONS[(k // len(starts)) % 4])
        hose = _hose_from(start, solver)
        target = hose.robot_positions() + step
        fresh.append(_timed_move(hose.move_robots, target, 1.0))
        hose = _hose_from(start, solver)
        hose.move_robots(hose.robot_positions(), 1.0)  # a first call, then the one timed
        drive.append(_timed_move(hose.drive, target, 1.0, hose.settle_steps(1.0)))
    rows = newton_statistics(starts, TASK_SOLVER)
    accepted = [r for r in rows if not r["refused"]]
    iterations = sum(r["iterations"] for r in accepted) / len({r["move"] for r in accepted})
    us = 1e6 * float(np.median(per_iteration))
    print(f"\nthe floor of one chapter-5 action (task's solver, {n_configurations} Algorithm 5.1 "
          f"hoses x {len(ACTIONS)} moves)")
    print(f"  kernel, per Newton iteration (first steps, {repeats} repeats each): {us:.2f} us "
          f"(median); a first step {1e6 * np.median(kernel):.1f} us")
    print(f"  accepted move: {iterations:.2f} Newton iterations, about {iterations * us:.0f} us "
          f"of kernel; 60 us allows {LEVER_TARGET_US / us:.1f} iterations")
    print(f"  Hose.move_robots on a fresh hose (the levers' protocol): "
          f"{1e6 * np.median(fresh):.0f} us; Hose.drive on a hose in use (the task's call): "
          f"{1e6 * np.median(drive):.0f} us (medians, all moves)")
    print("\nNewton's iterations per accepted move under one change (the others as the task's); "
          "steps 1 and 2: those taken whole (not split), and the line search's halvings in "
          "step 1")
    print(f"{'case':>24} {'accepted':>8} {'it/move':>8} {'step 1':>7} {'step 2':>7} "
          f"{'halvings 1':>10}")
    for label, (params_changes, solver_changes, scale) in FLOOR_CASES.items():
        solver = _lever_solver({**TASK_SOLVER, **solver_changes})
        hoses = [_hose_from(start, solver, start.params.replace(**params_changes))
                 for start in starts]
        moves = [(hose, np.array(step) * scale) for hose in hoses for step in ACTIONS]
        counts = []
        for hose, step in moves:
            hose = _recording(hose.copy())
            try:
                hose.move_robots(hose.robot_positions() + step, 1.0)
            except SimulationError:
                continue
            table = hose._work.stats[1:int(hose._work.stats[0, 0]) + 1]
            column = STAT_FIELDS.index("iterations")
            whole = (table[:, STAT_FIELDS.index("split")] == 0) \
                & (table[:, STAT_FIELDS.index("status")] >= 0)
            first = table[whole & (table[:, STAT_FIELDS.index("step")] == 0)]
            second = table[whole & (table[:, STAT_FIELDS.index("step")] == 1)]
            counts.append((table[:, column].sum(),
                           first[0, column] if len(first) else np.nan,
                           second[0, column] if len(second) else np.nan,
                           first[0, STAT_FIELDS.index("halvings")] if len(first) else np.nan))
        means = np.nanmean(counts, axis=0) if counts else np.full(4, np.nan)
        print(f"{label:>24} {len(counts):>4}/{len(moves):<3} {means[0]:>8.2f} {means[1]:>7.2f} "
              f"{means[2]:>7.2f} {means[3]:>10.2f}")


# ------------------------------------------------------------- Newton's iterations
STATS_ROWS = 64
"""Steps whose Newton statistics one move records (two steps per action, more when split)."""


def _recording(hose):
    """The hose with work arrays that record each step's Newton statistics
    (:attr:`hosekit.geds.dynamics.Work.stats`)."""
    hose._work = allocate_work(hose.n_control, hose.constraints.shape[0], STATS_ROWS)
    hose._move_cache = None
    return hose


def _regime(speeds, v_reg):
    """A step's friction regime from its free interior control points' mean speeds (m/s):
    'sliding' if all move faster than the regularisation speed, 'sticking' if none does,
    'partly sticking' between."""
    sticking = int(np.sum(speeds < v_reg))
    if sticking == 0:
        return "sliding"
    return "sticking" if sticking == speeds.size else "partly sticking"


def newton_statistics(starts, fields=TASK_SOLVER):
    """One row per ``_step`` call of the chapter-5 moves of ``starts`` (every start, every
    move of :data:`ACTIONS`) with the task's solver: the kernel's counters
    (:data:`~hosekit.geds.dynamics.STAT_FIELDS`), the move's index, wall time (s) and whether
    it was refused, and the friction regime of the step (from the control points' mean speeds
    over it, the pinned source and the robot's tip left out)."""
    rows = []
    moves = [(start, step) for start in starts for step in ACTIONS]
    for index, (start, step) in enumerate(moves):
        hose = _recording(_hose_from(start, _lever_solver(fields)))
        stats = hose._work.stats
        v_reg = hose.params.friction_regularisation
        target = hose.robot_positions() + np.array(step)
        begin = time.perf_counter()
        try:
            move = hose.move_robots(target, 1.0, record=True)
        except SimulationError:
            move = None
        seconds = time.perf_counter() - begin
        n_steps = hose.settle_steps(1.0)
        for values in stats[1:int(stats[0, 0]) + 1]:
            row = dict(zip(STAT_FIELDS, values, strict=True))
            row.update(move=index, seconds=seconds, refused=move is None, regime="refused")
            if move is not None:
                k = int(row["step"])
                shift = move.snapshots[k + 1, 1:-1] - move.snapshots[k, 1:-1]
                row["regime"] = _regime(np.linalg.norm(shift, axis=1) * n_steps, v_reg)
            rows.append(row)
    return rows


_COUNTERS = ("iterations", "projected", "shifted", "halvings", "short_steps",
             "hessian_evaluations", "gradient_evaluations", "predicted_stop")


def _counter_line(label, rows):
    """A table line: how many steps ``rows`` holds and their mean Newton counters."""
    if not rows:
        return f"{label:>28} {0:>6}"
    means = [np.mean([row[name] for row in rows]) for name in _COUNTERS]
    return f"{label:>28} {len(rows):>6} " + " ".join(f"{m:>9.2f}" for m in means)


def episode_iterations(reading, n_steps=3000, seed=0):
    """Moves and Newton iterations of ``n_steps`` steps of chapter-5 episodes under a uniformly
    random policy (``HoseDeployEnv`` at ``reading``, seeded): ``{kind: (moves, iterations per
    move, of them in split sub-steps)}`` for the accepted and the refused moves."""
    from hosekit.deploy import HoseDeployEnv
    from hosekit.deploy.settings import TaskConfig

    env = HoseDeployEnv(TaskConfig.for_reading(reading), state_pool=True)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    tally = {"accepted": [0, 0.0, 0.0], "refused": [0, 0.0, 0.0]}
    for _ in range(n_steps):
        hose = env.hose
        if hose._work.stats.shape[0] == 1:
            _recording(hose)
        hose._work.stats[:] = 0.0
        _, _, terminated, truncated, _ = env.step(int(rng.integers(env.action_space.n)))
        rows = hose._work.stats[1:int(hose._work.stats[0, 0]) + 1]
        if len(rows):  # a move the simulator made (not one the task decided without it)
            entry = tally["refused" if rows[-1, STAT_FIELDS.index("status")] < 0
                          else "accepted"]
            iterations = rows[:, STAT_FIELDS.index("iterations")]
            entry[0] += 1
            entry[1] += iterations.sum()
            entry[2] += iterations[rows[:, STAT_FIELDS.index("split")] > 0].sum()
        if terminated or truncated:
            env.reset(seed=int(rng.integers(2**31)))
    return {kind: (moves, total / max(moves, 1), split / max(moves, 1))
            for kind, (moves, total, split) in tally.items()}


def report_iterations(n_configurations=25):
    """Print where the Newton iterations of the task's moves go: per move (accepted or refused,
    in whole steps, failed steps and the sub-steps of their splitting), per step of an accepted
    move and its friction regime, with the line search's halvings and the descent-direction
    fallbacks."""
    starts = task_configurations(n_configurations)
    _recording(_hose_from(starts[0], _lever_solver(TASK_SOLVER))).move_robots(
        starts[0].robot_positions() + np.array(ACTIONS[0]), 1.0)  # compile before timing
    rows = newton_statistics(starts)
    print(f"\nNewton's iterations of the task's solver: {n_configurations} Algorithm 5.1 hoses x "
          f"{len(ACTIONS)} moves, counted by the kernel (Work.stats)")
    print("per move: Newton iterations in all, in whole steps, in failed steps (split after) "
          "and in the sub-steps of split steps; the median wall time of a move and the share "
          "of the moves' time (from the medians)")
    print(f"{'moves':>16} {'moves':>6} {'iterations':>10} {'whole':>7} {'failed':>7} "
          f"{'split':>7} {'median (us)':>12} {'share':>6}")
    seconds = {r["move"]: r["seconds"] for r in rows}
    kinds = {"accepted": [False], "refused": [True], "all": [False, True]}
    chosen = {label: [r for r in rows if r["refused"] in refused]
              for label, refused in kinds.items()}
    moves = {label: sorted({r["move"] for r in chosen[label]}) for label in kinds}
    medians = {label: np.median([seconds[m] for m in moves[label]]) if moves[label] else 0.0
               for label in kinds}
    total = sum(len(moves[label]) * medians[label] for label in ("accepted", "refused"))
    for label in kinds:
        if not moves[label]:
            continue
        parts = [sum(r["iterations"] for r in chosen[label] if test(r)) / len(moves[label])
                 for test in (lambda r: True, lambda r: r["split"] == 0 and r["status"] >= 0,
                              lambda r: r["split"] == 0 and r["status"] < 0,
                              lambda r: r["split"] > 0)]
        share = len(moves[label]) * medians[label] / total if label != "all" else 1.0
        print(f"{label:>16} {len(moves[label]):>6} {parts[0]:>10.2f} {parts[1]:>7.2f} "
              f"{parts[2]:>7.2f} {parts[3]:>7.2f} {medians[label] * 1e6:>12.0f} {share:>6.2f}")
    print("\nper step, means ('short': iterations whose step the line search halved; "
          "'hessian_e', 'gradient_': evaluations of U with the Hessian, with the gradient "
          "alone; regimes from the interior control points' mean speeds against v_reg)")
    print(f"{'steps':>28} {'steps':>6} " + " ".join(f"{name[:9]:>9}" for name in _COUNTERS))
    whole = [r for r in rows if not r["refused"] and r["split"] == 0 and r["status"] >= 0]
    n_steps = int(max(r["step"] for r in rows)) + 1
    for k in range(n_steps):
        print(_counter_line(f"accepted, step {k + 1} of {n_steps}",
                            [r for r in whole if r["step"] == k]))
        for regime in ("sliding", "partly sticking", "sticking"):
            print(_counter_line(f"{regime}", [r for r in whole if r["step"] == k
                                              and r["regime"] == regime]))
    for status, name in ((-3, "strain cap"), (-1, "Newton failed")):
        print(_counter_line(f"failed: {name}", [r for r in rows if r["status"] == status]))
    for split in range(1, int(max(r["split"] for r in rows)) + 1):
        print(_counter_line(f"sub-steps, split {split}", [r for r in rows if r["split"] == split
                                                          and r["status"] >= 0]))
    counts = np.bincount([int(r["iterations"]) for r in whole])
    print("accepted whole steps by iterations: " + ", ".join(
        f"{i}: {c}" for i, c in enumerate(counts) if c))
    print("\nchapter-5 episodes, uniformly random actions, 3,000 steps per reading")
    print(f"{'reading':>10} {'moves':>16} {'moves':>6} {'iterations':>10} {'split':>7}")
    for reading in ("thesis", "physical"):
        for kind, (moves, iterations, split) in episode_iterations(reading).items():
            print(f"{reading:>10} {kind:>16} {moves:>6} {iterations:>10.2f} {split:>7.2f}")


def main(levers_only=False, iterations_only=False, designs_only=False, floor_only=False):
    if floor_only:
        report_floor()
        return
    if designs_only:
        report_designs()
        return
    if levers_only:
        report_levers()
        return
    if iterations_only:
        report_iterations()
        return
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
    report_levers()


if __name__ == "__main__":
    main(levers_only="--levers" in sys.argv[1:], iterations_only="--iterations" in sys.argv[1:],
         designs_only="--designs" in sys.argv[1:], floor_only="--floor" in sys.argv[1:])
