"""Hard moves of the GEDS hose: the chapter-5 fold at the task's time step, impossible moves and
the kind of each refusal (thesis §2.3.5–2.3.6, §5.3)."""

import math

import numpy as np
import pytest

from hosekit.geds import (
    KINDS,
    Hose,
    HoseParams,
    NotConvergedError,
    NotFiniteError,
    SimulationError,
    SolverParams,
    StrainLimitError,
)

PARAMS = HoseParams()
FOLD_TARGET = [[0.2, 0.4]]
"""The tip of a straight 1 m hose carried from (1, 0) back over it, in 1 s."""


def _task_hose(dt, source="pinned", **solver_fields):
    """A straight hose as the chapter-5 task builds it (``hosekit.deploy.base``: 10 control
    points, the robot at the tip, the source pinned)."""
    solver = SolverParams(n_control=10, dt=dt, **solver_fields)
    return Hose.straight(PARAMS, solver, robot_knots=[1.0], source=source)


def _fold(dt, source="pinned", **solver_fields):
    hose = _task_hose(dt, source, **solver_fields)
    move = hose.move_robots(FOLD_TARGET, 1.0, round(1.0 / dt))
    return hose, move


@pytest.mark.parametrize("source", ["pinned", "clamped"])
def test_the_fold_move_succeeds_at_the_task_time_step(source):
    """At dt = 0.2 s plain Newton wandered to a root 76 % stretched and the clamped move was
    refused; the globalised Newton finds the physical step. Backward Euler's own error at 5 steps
    per move stays: 32 mm from the dt = 0.05 s shape (which is 4-6 mm from dt = 0.002 s)."""
    hose, move = _fold(0.2, source)
    reference, _ = _fold(0.05, source)
    assert hose.constraint_residual() < 1e-9
    np.testing.assert_allclose(hose.robot_positions(), FOLD_TARGET, atol=1e-9)
    assert move.strain.shape == (5,)
    assert move.strain.max() < 0.03  # the spurious root had 0.76
    assert np.abs(hose.points(201) - reference.points(201)).max() < 0.04


def test_the_fold_move_with_implicit_friction_agrees_with_a_small_step():
    """Friction at the step's own velocity removes most of dt = 0.2 s's error on the task's
    hose: 5.7 mm from the dt = 0.05 s shape (the lagged law: 32 mm)."""
    hose, _ = _fold(0.2, friction="implicit")
    reference, _ = _fold(0.05, friction="implicit")
    assert np.abs(hose.points(201) - reference.points(201)).max() < 0.008


def test_lagged_friction_overstates_the_first_step_from_rest():
    """The lagged Coulomb coefficient at rest is mu m g / v_reg: at dt = 0.2 s a 0.5 m move of a
    bent hose asks 2.5 times the peak force of fine steps (5.3 N against 2.1 N). Friction at
    the step's own velocity does not: its first step ends after the 0.04 s peak (1.2 N)."""
    theta = np.linspace(0.0, 1.2, 200)
    arc = np.column_stack([np.sin(theta), 1.0 - np.cos(theta)]) / 1.2
    peaks = {}
    for friction, dt in [("lagged", 0.01), ("lagged", 0.2), ("implicit", 0.2)]:
        hose = Hose.from_centerline(arc, PARAMS, SolverParams(dt=dt, friction=friction),
                                    robot_knots=[1.0])
        move = hose.move_robots(hose.robot_positions() + [[-0.5, 0.0]], 1.0)
        peaks[friction, dt] = np.linalg.norm(move.robot_forces[:, 0], axis=1).max()
    fine = peaks["lagged", 0.01]
    assert peaks["lagged", 0.2] > 2.0 * fine
    assert 0.4 * fine < peaks["implicit", 0.2] < fine


def test_implicit_friction_drags_with_the_friction_force():
    """At constant speed both friction laws give the steady drag of eq. 2.25."""
    speed, duration = 0.5, 2.0
    forces = {}
    for friction in ("lagged", "implicit"):
        hose = Hose.straight(PARAMS, SolverParams(dt=0.05, friction=friction),
                             robot_knots=[1.0], source="free")
        move = hose.move_robots([[1.0 + speed * duration, 0.0]], duration, smooth=False)
        forces[friction] = move.robot_forces[move.times > 1.5, 0, 0].mean()
    v, vr = speed, PARAMS.friction_regularisation
    drag = PARAMS.length * (PARAMS.linear_density * PARAMS.coulomb_friction * PARAMS.gravity
                            * v / math.sqrt(v * v + vr * vr) + PARAMS.viscous_friction * v)
    assert forces["implicit"] == pytest.approx(drag, rel=1e-3)
    assert forces["lagged"] == pytest.approx(drag, rel=1e-3)


def test_a_pull_beyond_the_length_is_a_strain_limit_and_leaves_the_hose():
    hose = _task_hose(0.2)
    before = hose.get_state()
    with pytest.raises(StrainLimitError, match="max_strain=0.2") as caught:
        hose.move_robots([[3.0, 0.0]], 1.0, 5)
    error = caught.value
    assert isinstance(error, SimulationError)
    assert error.kind == "strain_limit"
    assert error.strain > 0.2
    assert 0.0 <= error.time < 1.0
    for key, value in before.items():
        np.testing.assert_array_equal(hose.get_state()[key], value)


def test_without_a_strain_cap_the_hose_stretches_as_the_physics_gives():
    """max_strain = inf: the tip pulled to 3 m stretches a 1 m hose by 200 %, and the robot
    holds it with E A eps (eq. 2.9) once the hose is at rest."""
    hose = _task_hose(0.2, max_strain=math.inf)
    hose.move_robots([[3.0, 0.0]], 1.0, 5)
    hose.settle(2.0)
    strain = hose.energies()["max_strain"]
    assert strain == pytest.approx(2.0, rel=1e-3)
    move = hose.settle(0.2)
    assert np.linalg.norm(move.robot_forces[-1, 0]) == pytest.approx(
        PARAMS.stretching_stiffness * strain, rel=1e-3)


def test_newton_that_does_not_converge_is_not_converged():
    hose = _task_hose(0.2, max_newton=1, max_split=1)
    before = hose.get_state()
    with pytest.raises(NotConvergedError, match="2 sub-steps") as caught:
        hose.move_robots([[0.8, 0.3]], 1.0, 5)
    assert caught.value.kind == "not_converged"
    assert caught.value.strain is None
    np.testing.assert_array_equal(hose.control_points, before["control_points"])


def test_a_non_finite_state_is_not_finite():
    hose = _task_hose(0.2)
    hose.velocities[4, 1] = np.nan  # a corrupted state: nothing in the simulator makes one
    before = hose.get_state()
    with pytest.raises(NotFiniteError) as caught:
        hose.move_robots([[0.8, 0.3]], 1.0, 5)
    assert caught.value.kind == "not_finite"
    np.testing.assert_array_equal(hose.velocities, before["velocities"])  # NaN where it was
    np.testing.assert_array_equal(hose.control_points, before["control_points"])


def test_an_overstretched_equilibrium_is_a_strain_limit():
    hose = Hose.straight(PARAMS, SolverParams(), robot_knots=[1.0])
    with pytest.raises(StrainLimitError) as caught:
        hose.equilibrium(robot_positions=[[1.5, 0.0]])
    assert caught.value.kind == "strain_limit"
    assert caught.value.strain == pytest.approx(0.5, rel=1e-6)
    assert caught.value.time is None


def test_the_kinds_are_the_subclasses():
    assert KINDS == tuple(cls.kind for cls in (StrainLimitError, NotConvergedError,
                                               NotFiniteError))
    for cls in (StrainLimitError, NotConvergedError, NotFiniteError):
        assert issubclass(cls, SimulationError)


@pytest.mark.parametrize("force", [10.0, 100.0])
def test_a_pull_stretches_the_hose_by_force_over_ea(force):
    """The strain a robot's pull gives the default hose (E = 5 MPa, E A = 1005 N): 0.99 % at
    10 N, 9.9 % at 100 N (eq. 2.9: the axial force is E A eps_s exactly)."""
    hose = Hose.straight(PARAMS, SolverParams(), source="clamped")
    hose.equilibrium(hose.point_load(PARAMS.length, [force, 0.0]))
    assert hose.energies()["max_strain"] == pytest.approx(force / PARAMS.stretching_stiffness,
                                                          rel=1e-9)


def test_the_move_reports_the_strain_of_each_step():
    hose = _task_hose(0.2)
    move = hose.move_robots([[0.95, 0.2]], 1.0, 5)
    assert move.strain.shape == (5,)
    assert np.all(move.strain >= 0.0)
    assert move.strain[-1] == pytest.approx(hose.energies()["max_strain"], abs=1e-6)


@pytest.mark.parametrize("value", [math.inf, 1.0, 1.5, 1e-3])
def test_the_strain_cap_may_be_any_positive_number_or_off(value):
    assert SolverParams(max_strain=value).max_strain == value


@pytest.mark.parametrize("field, value", [
    ("max_strain", 0.0), ("max_strain", -0.1), ("max_strain", float("nan")),
    ("max_strain", -math.inf), ("max_strain", "0.2"), ("max_split", -1), ("max_split", 2.0),
    ("friction", "wet"),
])
def test_invalid_solver_fields_name_themselves(field, value):
    with pytest.raises(ValueError, match=field):
        SolverParams(**{field: value})


def test_a_move_follows_parameters_replaced_after_the_first():
    """A hose keeps its kernel's arguments from move to move (``Hose._move_arguments``) and
    builds them again when its parameters, its solver or its shape's arrays are replaced: after
    ``hose.params`` and ``hose.solver`` are swapped, a move equals, bit for bit, that of a fresh
    hose built with them and differs from one with the old ones, and a strain cap swapped in
    refuses the move it would refuse."""
    hose = _task_hose(0.5, friction="implicit")
    hose.move_robots([[0.8, 0.4]], 1.0)
    before = hose.copy()
    hose.params = PARAMS.replace(youngs_modulus=5e5)
    hose.solver = hose.solver.replace(newton_tol=1e-10)
    fresh = hose.copy()
    for h in (hose, fresh, before):
        h.move_robots([[0.6, 0.6]], 1.0)
    np.testing.assert_array_equal(hose.control_points, fresh.control_points)
    assert np.abs(hose.control_points - before.control_points).max() > 1e-6
    hose.reset_shape(before.control_points)  # new constraint arrays
    hose.move_robots([[0.5, 0.7]], 1.0)
    np.testing.assert_allclose(hose.robot_positions(), [[0.5, 0.7]], atol=1e-9)
    hose.solver = hose.solver.replace(max_strain=1e-4)
    with pytest.raises(StrainLimitError):
        hose.move_robots([[0.4, 0.6]], 1.0)
