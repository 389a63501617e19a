"""The GEDS speed levers: ``SolverParams`` fields whose defaults keep the integrator as the
chapter-2 results computed it, and each of which, switched on, keeps the chapter-2 validation
cases within their tolerances (``benchmarks/bench_geds.py`` measures what each one buys); the
task's combination is the preset ``TASK_SOLVER``."""

from pathlib import Path

import numpy as np
import pytest

from hosekit.ch2 import validation
from hosekit.geds import Hose, HoseParams, SimulationError, SolverParams
from hosekit.geds.params import TASK_SOLVER

EARLIER = {"dt": 0.2, "friction": "lagged", "newton_tol": 1e-8, "n_quad": 4,
           "newton_stop": "update"}
"""A second GEDS solver for these tests: SolverParams' own defaults at a 0.2 s step."""

PARAMS = HoseParams()
REFERENCE = Path(__file__).parent / "data" / "geds_default_sequence.npz"
"""50 chapter-5 moves of the default integrator, refusals included (control points after each
move, the robot's forces, NaN where refused, and the refusal kinds); written by
``python tests/test_geds_speed_levers.py`` from the default path. Compared to ``TOLERANCE``,
not by a digest: a digest pins the last bit, which differs between CPUs (an AMD EPYC gives
another digest of the same sequence from the same code)."""
TOLERANCE = 1e-9
"""Largest difference of a control point (m) or force (N) from the reference that still counts
as the same path: far below the Newton tolerance (1e-8 m), far above rounding (1e-15 m)."""
LEVERS = {
    "newton_tol 1e-4": {"newton_tol": 1e-4},
    "newton_stop predicted": {"newton_stop": "predicted"},
    "n_quad 3": {"n_quad": 3},
    "n_quad 2": {"n_quad": 2},
    "implicit friction": {"friction": "implicit"},
    "best combination": {k: v for k, v in TASK_SOLVER.items() if k != "dt"},
}
"""Each lever the benchmark measures (the time step is a lever too, but every validation case
sets its own)."""


def _sequence(solver) -> dict:
    rng = np.random.default_rng(2026)
    hose = Hose.straight(PARAMS, solver, robot_knots=[1.0])
    steps = np.array([[0.0, 0.5], [0.0, -0.5], [0.5, 0.0], [-0.5, 0.0]])
    points, forces, kinds = [], [], []
    for _ in range(50):
        try:
            move = hose.move_robots(hose.robot_positions() + steps[rng.integers(4)], 1.0)
            forces.append(move.robot_forces)
            kinds.append("")
        except SimulationError as error:
            forces.append(np.full((5, 1, 2), np.nan))
            kinds.append(error.kind)
        points.append(hose.control_points.copy())
    return {"control_points": np.array(points), "robot_forces": np.array(forces),
            "kinds": np.array(kinds)}


def _same_path(sequence, reference) -> bool:
    return bool(np.array_equal(sequence["kinds"], reference["kinds"])
                and np.allclose(sequence["control_points"], reference["control_points"],
                                rtol=0.0, atol=TOLERANCE)
                and np.allclose(sequence["robot_forces"], reference["robot_forces"], rtol=0.0,
                                atol=TOLERANCE, equal_nan=True))


def test_the_levers_are_off_by_default():
    solver = SolverParams()
    assert (solver.newton_tol, solver.n_quad, solver.friction, solver.newton_stop) \
        == (1e-8, 4, "lagged", "update")
    assert SolverParams(dt=0.2) == SolverParams(**EARLIER)


def test_the_task_preset_is_the_tasks_default_solver():
    """TaskSettings' solver fields default to TASK_SOLVER; the preset is a valid solver."""
    from hosekit.deploy.settings import TaskSettings

    task = TaskSettings()
    assert {name: getattr(task, name) for name in TASK_SOLVER} == TASK_SOLVER
    assert {name: getattr(task.replace(**EARLIER), name) for name in EARLIER} \
        == EARLIER
    solver = SolverParams(**TASK_SOLVER)
    assert (solver.dt, solver.friction, solver.newton_tol, solver.n_quad, solver.newton_stop) \
        == (0.5, "implicit", 1e-4, 2, "predicted")


@pytest.mark.parametrize("field", ["newton_matrix", "chord_ratio", "predictor"])
def test_the_removed_levers_are_no_fields(field):
    """Chord Newton and the scaled predictor measured slower and were removed: the fields are
    refused, by name."""
    with pytest.raises(TypeError, match=field):
        SolverParams(**{field: "chord"})
    with pytest.raises(TypeError, match=field):
        SolverParams().replace(**{field: 0.5})


def test_the_default_path_is_the_integrator_before_the_levers():
    reference = dict(np.load(REFERENCE))
    sequence = _sequence(SolverParams(n_control=10, dt=0.2))
    assert np.array_equal(sequence["kinds"], reference["kinds"])
    assert "strain_limit" in set(reference["kinds"]) and "" in set(reference["kinds"])
    np.testing.assert_allclose(sequence["control_points"], reference["control_points"],
                               rtol=0.0, atol=TOLERANCE)
    assert _same_path(sequence, reference)


@pytest.mark.parametrize("lever", [{"newton_tol": 1e-4}, {"n_quad": 2}])
def test_a_lever_changes_the_path(lever):
    """The comparison sees a lever: the default's test above is not vacuous."""
    sequence = _sequence(SolverParams(n_control=10, dt=0.2, **lever))
    assert not _same_path(sequence, dict(np.load(REFERENCE)))


@pytest.fixture
def lever_solver(monkeypatch, request):
    """The validation cases build their own ``SolverParams``: give them the lever's fields."""
    fields = LEVERS[request.param]

    def with_lever(**kwargs):
        return SolverParams(**{**fields, **kwargs})

    monkeypatch.setattr(validation, "SolverParams", with_lever)
    return fields


@pytest.mark.parametrize("lever_solver", list(LEVERS), indirect=True)
def test_each_lever_keeps_the_validation_cases_within_tolerance(lever_solver):
    cases = [(validation.axial_stretch(PARAMS, 5.0), 0.01),
             (validation.cantilever_tip(PARAMS, 1e-3), 0.02),
             (validation.drag_force(PARAMS, 0.5), 0.01),
             (validation.free_motion_energy(PARAMS), 0.01),
             (validation.robot_work_balance(PARAMS), 0.01),
             (validation.elastica_case(PARAMS, 2.0, 10), 1e-3)]
    for case, tolerance in cases:
        assert case["rel_error"] <= tolerance, (lever_solver, case)


def _two_moves(**fields):
    solver = SolverParams(n_control=10, dt=0.2, newton_tol=1e-10, **fields)
    hose = Hose.straight(PARAMS, solver, robot_knots=[1.0])
    first = hose.move_robots([[0.9, 0.45]], 1.0)
    after_first = hose.control_points.copy()
    fold = hose.move_robots([[0.2, 0.4]], 1.0)  # back over the hose: a buckling fold
    return after_first, first.robot_forces, hose, fold


def test_the_predicted_stop_reaches_the_same_steps():
    """The predicted stop changes Newton's last iteration, not the root, even through the
    fold."""
    exact, predicted = _two_moves(), _two_moves(newton_stop="predicted")
    assert np.abs(exact[0] - predicted[0]).max() < 1e-8
    assert np.abs(exact[1] - predicted[1]).max() < 1e-5
    assert np.abs(exact[2].control_points - predicted[2].control_points).max() < 1e-8


@pytest.mark.parametrize("field, value", [("newton_stop", "never"), ("friction", "wet"),
                                          ("linear_solver", "sparse")])
def test_invalid_lever_values_name_their_field_and_the_allowed_ones(field, value):
    allowed = {"newton_stop": "'update', 'predicted'", "friction": "'lagged', 'implicit'",
               "linear_solver": "'banded', 'dense'"}[field]
    with pytest.raises(ValueError, match=f"{field} must be one of \\({allowed}\\)"):
        SolverParams(**{field: value})


if __name__ == "__main__":  # rewrite the reference from the default path of this checkout
    np.savez_compressed(REFERENCE, **_sequence(SolverParams(n_control=10, dt=0.2)))
    print("wrote", REFERENCE)


def test_newton_statistics_count_the_steps_without_changing_them():
    from hosekit.geds import dynamics

    solver = SolverParams(**{**EARLIER, **TASK_SOLVER})
    plain, counted = (Hose.straight(PARAMS, solver, robot_knots=[1.0]) for _ in range(2))
    counted._work = dynamics.allocate_work(counted.n_control, counted.constraints.shape[0], 64)
    counted._move_cache = None
    column = {name: i for i, name in enumerate(dynamics.STAT_FIELDS)}
    rng = np.random.default_rng(2026)
    steps = np.array([[0.0, 0.5], [0.0, -0.5], [0.5, 0.0], [-0.5, 0.0]])
    refused = 0
    for _ in range(12):
        step = steps[rng.integers(4)]
        counted._work.stats[:] = 0.0
        results = []
        for hose in (plain, counted):
            try:
                results.append(hose.move_robots(hose.robot_positions() + step, 1.0))
            except SimulationError as error:
                results.append(error.kind)
        assert np.array_equal(plain.control_points, counted.control_points)
        rows = counted._work.stats[1:int(counted._work.stats[0, 0]) + 1]
        accepted = rows[rows[:, column["status"]] >= 0]
        assert np.array_equal(accepted[:, column["iterations"]], accepted[:, column["status"]])
        if isinstance(results[0], str):
            assert results[0] == results[1] and rows[-1, column["status"]] < 0
            refused += 1
        else:
            assert np.array_equal(results[0].robot_forces, results[1].robot_forces)
            assert accepted[:, column["iterations"]].sum() == results[1].newton_iterations
    assert 0 < refused < 12
    assert plain._work.stats.shape == (1, len(dynamics.STAT_FIELDS))
    assert not plain._work.stats.any()
