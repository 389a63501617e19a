"""The GEDS speed levers: every one is an opt-in ``SolverParams`` field
whose default keeps the integrator bit for bit as it was (the chapter-5 results were computed
with it), and each, switched on, keeps the chapter-2 validation cases within their tolerances
(``benchmarks/bench_geds.py`` measures what each one buys)."""

from pathlib import Path

import numpy as np
import pytest

from hosekit.ch2 import validation
from hosekit.geds import Hose, HoseParams, SimulationError, SolverParams

PARAMS = HoseParams()
REFERENCE = Path(__file__).parent / "data" / "geds_default_sequence.npz"
"""50 chapter-5 moves of the default integrator, refusals included (control points after each
move, the robot's forces, NaN where refused, and the refusal kinds); written by
``python tests/test_geds_speed_levers.py`` from the default path. It replaced a SHA-256 digest
of the same sequence, which pinned the last bit and so failed on another CPU (an AMD EPYC gave
a different digest from the same code): the comparison is now to ``TOLERANCE``."""
TOLERANCE = 1e-9
"""Largest difference of a control point (m) or force (N) from the reference that still counts
as the same path: far below the Newton tolerance (1e-8 m), far above rounding (1e-15 m)."""
LEVERS = {
    "newton_tol 1e-4": {"newton_tol": 1e-4},
    "chord": {"newton_matrix": "chord"},
    "chord_move": {"newton_matrix": "chord_move"},
    "predictor scaled": {"predictor": "scaled"},
    "newton_stop predicted": {"newton_stop": "predicted"},
    "n_quad 3": {"n_quad": 3},
    "n_quad 2": {"n_quad": 2},
    "implicit friction": {"friction": "implicit"},
    "best combination": {"friction": "implicit", "newton_tol": 1e-4, "n_quad": 2,
                         "newton_stop": "predicted"},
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
    assert (solver.newton_matrix, solver.predictor, solver.chord_ratio, solver.newton_stop) \
        == ("exact", "velocity", 0.5, "update")
    assert (solver.newton_tol, solver.n_quad, solver.friction) == (1e-8, 4, "lagged")


def test_the_default_path_is_the_integrator_before_the_levers():
    reference = dict(np.load(REFERENCE))
    sequence = _sequence(SolverParams(n_control=10, dt=0.2))
    assert np.array_equal(sequence["kinds"], reference["kinds"])
    assert "strain_limit" in set(reference["kinds"]) and "" in set(reference["kinds"])
    np.testing.assert_allclose(sequence["control_points"], reference["control_points"],
                               rtol=0.0, atol=TOLERANCE)
    assert _same_path(sequence, reference)


@pytest.mark.parametrize("lever", [{"newton_matrix": "chord"}, {"newton_tol": 1e-4}])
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


@pytest.mark.parametrize("fields", [{"predictor": "scaled"}, {"newton_stop": "predicted"}])
def test_the_scaled_predictor_and_the_predicted_stop_reach_the_same_steps(fields):
    """The predictor changes Newton's start, the predicted stop its last iteration, not the
    root, even through the fold."""
    exact, scaled = _two_moves(), _two_moves(**fields)
    assert np.abs(exact[0] - scaled[0]).max() < 1e-8
    assert np.abs(exact[1] - scaled[1]).max() < 1e-5
    assert np.abs(exact[2].control_points - scaled[2].control_points).max() < 1e-8


@pytest.mark.parametrize("matrix", ["chord", "chord_move"])
def test_chord_newton_moves_are_valid_but_may_take_another_path(matrix):
    """Chord Newton contracts linearly: at a tight tolerance some steps run out of Newton
    iterations and are split, which changes the discretisation (here 0.3 mm after one action),
    and in the fold (a non-convex step) it may reach another of its solutions. The move stays
    valid: constraints met, strain small."""
    exact, chord = _two_moves(), _two_moves(newton_matrix=matrix)
    assert np.abs(exact[0] - chord[0]).max() < 1e-3
    hose, fold = chord[2], chord[3]
    assert hose.constraint_residual() < 1e-9
    assert fold.strain.max() < 0.03
    assert abs(hose.arc_length() - PARAMS.length) < 0.01


def test_chord_newton_on_interior_robots_matches_exact_newton():
    """The reused factorisation's Schur complement (robots at interior knots, a clamp): with
    Newton iterations enough that no step is split, chord Newton finds exact Newton's steps."""
    ends = {}
    for matrix in ("exact", "chord_move"):
        solver = SolverParams(newton_tol=1e-10, newton_matrix=matrix, max_newton=200)
        hose = Hose.straight(PARAMS, solver, robot_knots=[0.37, 0.81], source="clamped")
        hose.move_robots([[0.3, 0.15], [0.7, 0.35]], 1.0)
        ends[matrix] = hose.control_points.copy()
    assert np.abs(ends["exact"] - ends["chord_move"]).max() < 1e-8


@pytest.mark.parametrize("field, value", [("newton_matrix", "broyden"), ("predictor", "quad"),
                                          ("chord_ratio", 0.0), ("chord_ratio", 1.0),
                                          ("newton_stop", "never")])
def test_invalid_lever_values_name_their_field(field, value):
    with pytest.raises(ValueError, match=field):
        SolverParams(**{field: value})


def test_chord_newton_needs_the_banded_solver():
    with pytest.raises(ValueError, match="newton_matrix"):
        SolverParams(newton_matrix="chord", linear_solver="dense")


if __name__ == "__main__":  # rewrite the reference from the default path of this checkout
    np.savez_compressed(REFERENCE, **_sequence(SolverParams(n_control=10, dt=0.2)))
    print("wrote", REFERENCE)
