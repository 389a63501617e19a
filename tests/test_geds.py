"""Physics of the GEDS hose against analytic results (thesis §2.3)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hosekit.ch2 import validation
from hosekit.geds import Hose, HoseParams, SimulationError, SolverParams

PARAMS = HoseParams()


def test_axial_stretch_matches_hooke_within_1_percent():
    case = validation.axial_stretch(PARAMS, force=5.0)
    assert case["rel_error"] < 0.01


def test_cantilever_tip_deflection_within_2_percent():
    case = validation.cantilever_tip(PARAMS, force=1e-3)
    assert case["rel_error"] < 0.02


def test_large_deflection_converges_in_the_number_of_control_points():
    errors = [validation.elastica_case(PARAMS, 2.0, n)["rel_error"] for n in (5, 7, 10)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3


def test_energy_gradient_and_hessian_match_finite_differences():
    rng = np.random.default_rng(0)
    hose = Hose.straight(PARAMS)
    hose.control_points += 0.05 * rng.standard_normal(hose.control_points.shape)
    grad = hose.energy_gradient().ravel()
    hess = hose.energy_hessian(exact=True)
    start = hose.control_points.copy()
    eps = 1e-6
    fd_grad = np.zeros_like(grad)
    fd_hess = np.zeros_like(hess)
    for k in range(grad.size):
        for sign in (1, -1):
            hose.control_points[:] = start
            hose.control_points.reshape(-1)[k] += sign * eps
            fd_grad[k] += sign * hose.potential_energy() / (2 * eps)
            fd_hess[:, k] += sign * hose.energy_gradient().ravel() / (2 * eps)
    assert np.abs(fd_grad - grad).max() < 1e-6 * np.abs(grad).max()
    assert np.abs(fd_hess - hess).max() < 1e-6 * np.abs(hess).max()


def test_straight_unstretched_hose_has_zero_energy_and_force():
    hose = Hose.straight(PARAMS, angle=0.7)
    assert hose.potential_energy() < 1e-20
    assert np.abs(hose.energy_gradient()).max() < 1e-10


def test_drag_force_equals_ground_friction():
    case = validation.drag_force(PARAMS, speed=0.5)
    assert case["rel_error"] < 0.01


def test_energy_is_conserved_without_friction():
    case = validation.free_motion_energy(PARAMS, duration=1.0, scheme="midpoint")
    assert case["simulated"] < 0.01
    dissipative = validation.free_motion_energy(PARAMS, duration=1.0, scheme="backward_euler")
    assert dissipative["simulated"] > case["simulated"]


def test_robot_work_equals_the_energy_it_gives_the_hose():
    balanced = validation.robot_work_balance(PARAMS, dt=0.005, scheme="midpoint")
    assert balanced["rel_error"] < 0.01
    dissipative = validation.robot_work_balance(PARAMS, dt=0.005, scheme="backward_euler")
    assert dissipative["reference"] > dissipative["simulated"] > 0  # work > energy gained


def test_robot_constraint_residual_and_forces_after_a_move():
    hose = Hose.straight(PARAMS, robot_knots=[0.5, 1.0])
    result = hose.move_robots([[0.45, 0.2], [0.8, 0.5]], duration=1.0)
    assert hose.constraint_residual() < 1e-9
    assert np.allclose(hose.robot_positions(), [[0.45, 0.2], [0.8, 0.5]], atol=1e-9)
    assert result.robot_forces.shape == (20, 2, 2)
    assert np.all(np.isfinite(result.robot_forces))
    assert np.abs(result.robot_forces).max() > 1e-3


def test_clamped_source_keeps_its_tangent():
    hose = Hose.straight(PARAMS, source="clamped", robot_knots=[1.0])
    hose.move_robots([[0.6, 0.6]], duration=1.0)
    tangent = hose.tangents([0.0])[0]
    assert np.allclose(tangent, [1.0, 0.0], atol=1e-9)


def test_pulling_beyond_the_length_raises_instead_of_exploding():
    hose = Hose.straight(PARAMS, robot_knots=[1.0])
    with pytest.raises(SimulationError, match="strain"):
        hose.move_robots([[3.0, 0.0]], duration=0.5)
    assert np.all(np.isfinite(hose.control_points))


def _gentle_arc(turn):
    """A hose bent by ``turn`` radians in all: real hoses are never perfectly straight."""
    theta = np.linspace(0.0, turn, 100)
    return np.column_stack([np.sin(theta), 1.0 - np.cos(theta)]) / turn


def test_pushing_the_tip_towards_the_source_buckles_the_hose_sideways():
    hose = Hose.from_centerline(_gentle_arc(0.05), PARAMS, robot_knots=[1.0])
    tip = hose.robot_positions()[0]
    hose.move_robots([0.5 * tip], duration=1.0)
    assert abs(hose.arc_length() - PARAMS.length) < 0.01
    assert np.abs(hose.points()[:, 1]).max() > 0.2


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(0.25, 0.9), st.floats(-np.pi, np.pi)),
                min_size=1, max_size=4))
def test_random_moves_stay_finite_and_constrained(moves):
    """Every move either succeeds with the invariants intact, or raises SimulationError and
    leaves the hose as it was (a planar loop pulled tight cannot be represented: the model's
    limit, reported, never a NaN)."""
    hose = Hose.from_centerline(_gentle_arc(0.2), PARAMS, robot_knots=[1.0])
    for radius, angle in moves:
        before = hose.get_state()
        try:
            hose.move_robots([[radius * np.cos(angle), radius * np.sin(angle)]], duration=1.0)
        except SimulationError:
            assert np.array_equal(hose.control_points, before["control_points"])
            break
        assert np.all(np.isfinite(hose.control_points))
        assert hose.constraint_residual() < 1e-9
        assert abs(hose.arc_length() - PARAMS.length) < 0.05 * PARAMS.length


@pytest.mark.parametrize("field, value, message", [
    ("youngs_modulus", -1.0, "youngs_modulus must lie"),
    ("length", 0.0, "length must lie"),
    ("inner_radius", 0.02, "inner_radius must lie"),
    ("coulomb_friction", float("nan"), "coulomb_friction must be a finite number"),
])
def test_invalid_hose_parameters_name_the_field(field, value, message):
    with pytest.raises(ValueError, match=message):
        PARAMS.replace(**{field: value})


def test_invalid_solver_and_attachment_arguments():
    with pytest.raises(ValueError, match="n_control"):
        SolverParams(n_control=3)
    with pytest.raises(ValueError, match="scheme"):
        SolverParams(scheme="rk4")
    with pytest.raises(ValueError, match="robot_knots"):
        Hose.straight(PARAMS, robot_knots=[1.5])
    with pytest.raises(ValueError, match="robot_knots"):
        Hose.straight(PARAMS, robot_knots=[0.0])
    with pytest.raises(ValueError, match="source"):
        Hose.straight(PARAMS, source="glued")
    with pytest.raises(ValueError, match="robot positions"):
        Hose.straight(PARAMS, robot_knots=[1.0]).move_robots([[np.nan, 0.0]], 1.0)


def test_a_free_hose_without_robots_slides_to_rest_under_friction():
    hose = Hose.straight(PARAMS, source="free")
    hose.velocities[:, 1] = 0.3
    start = hose.kinetic_energy()
    hose.settle(1.0)
    assert hose.constraints.shape == (0, 2 * hose.n_control)
    assert hose.kinetic_energy() < 1e-6 * start
    assert 0.0 < hose.control_points[:, 1].mean() < 0.3


@pytest.mark.parametrize("source, knots", [("pinned", [1.0]), ("clamped", [1.0]),
                                           ("free", [0.5, 1.0]), ("pinned", [0.37, 0.81])])
def test_banded_solver_matches_the_dense_reference(source, knots):
    """The default banded KKT solve (substitution + Schur complement) against plain dense LU,
    for single-coordinate and interior-knot constraints."""
    results = {}
    for solver in ("banded", "dense"):
        hose = Hose.from_centerline(_gentle_arc(0.8), PARAMS, SolverParams(linear_solver=solver),
                                    robot_knots=knots, source=source)
        turn = np.array([[np.cos(0.2), -np.sin(0.2)], [np.sin(0.2), np.cos(0.2)]])
        move = hose.move_robots(hose.robot_positions() @ turn.T, duration=1.0)
        results[solver] = (hose.control_points.copy(), move.robot_forces)
    assert np.abs(results["banded"][0] - results["dense"][0]).max() < 1e-12
    assert np.abs(results["banded"][1] - results["dense"][1]).max() < 1e-9


def test_non_finite_forces_and_velocities_are_rejected_by_name():
    hose = Hose.straight(PARAMS, robot_knots=[1.0])
    bad = np.zeros((hose.n_control, 2))
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="external_forces"):
        hose.move_robots([[0.9, 0.1]], 1.0, external_forces=bad)
    with pytest.raises(ValueError, match="external_forces"):
        hose.equilibrium(np.zeros(3))
    with pytest.raises(ValueError, match="velocities"):
        Hose(hose.control_points, PARAMS, velocities=bad)


def test_point_masses_add_to_the_total_mass():
    """Eq. 2.18 with point masses: the x block of M sums to the hose's mass plus the loads'."""
    hose = Hose.straight(PARAMS, source="free", point_masses=[(0.3, 0.5), (1.0, 0.25)])
    hose_mass = PARAMS.linear_density * PARAMS.length
    assert hose.mass[0::2, 0::2].sum() == pytest.approx(hose_mass + 0.75, rel=1e-12)
    assert hose.mass[1::2, 1::2].sum() == pytest.approx(hose_mass + 0.75, rel=1e-12)
    assert np.abs(hose.mass[0::2, 1::2]).max() == 0.0  # x and y stay uncoupled
    assert hose.total_mass == pytest.approx(hose_mass + 0.75, rel=1e-12)
    # the hose alone keeps its own matrix, and the ground friction is lumped from it
    assert hose.hose_mass[0::2, 0::2].sum() == pytest.approx(hose_mass, rel=1e-12)
    assert hose.lumped_mass.sum() == pytest.approx(hose_mass, rel=1e-12)
    # replacing the loads replaces, not accumulates
    hose.set_point_masses([0.5], [2.0])
    assert hose.mass[0::2, 0::2].sum() == pytest.approx(hose_mass + 2.0, rel=1e-12)
    hose.set_point_masses([], [])
    np.testing.assert_array_equal(hose.mass, hose.hose_mass)


def test_a_point_mass_is_m_times_the_outer_product_of_the_basis():
    hose = Hose.straight(PARAMS, source="free")
    u, m = 0.37, 0.8
    loaded = hose.copy()
    loaded.set_point_masses([u], [m])
    basis = hose.point_load(u, [1.0, 0.0])[:, 0]  # N_i(u)
    np.testing.assert_allclose(loaded.mass[0::2, 0::2] - hose.mass[0::2, 0::2],
                               m * np.outer(basis, basis), rtol=1e-13, atol=1e-15)


def test_a_free_hose_with_a_point_mass_accelerates_as_its_total_mass():
    """Without friction, a constant force F on a free hose carrying a point mass m moves its
    centre of mass at F / (M_hose + m): the momentum 1^T M v grows by F h each step
    (eq. 2.20 summed over the control points; the elastic forces sum to zero)."""
    frictionless = PARAMS.replace(coulomb_friction=0.0, viscous_friction=0.0)
    u, m, force, duration = 0.6, 0.4, np.array([0.3, 0.1]), 1.0
    hose = Hose.straight(frictionless, SolverParams(dt=0.02), source="free",
                         point_masses=[(u, m)])
    total = frictionless.linear_density * frictionless.length + m
    hose.move_robots(np.zeros((0, 2)), duration, external_forces=hose.point_load(u, force))
    momentum = (hose.mass @ hose.velocities.ravel()).reshape(-1, 2).sum(axis=0)
    np.testing.assert_allclose(momentum, force * duration, rtol=1e-9)
    centre_velocity = momentum / total
    expected = force / total * duration
    np.testing.assert_allclose(centre_velocity, expected, rtol=1e-9)
    # the hose alone would have gone faster by the mass ratio
    assert np.linalg.norm(expected) < np.linalg.norm(force / (total - m) * duration)
    # backward Euler moves the centre of mass by a h^2 K (K + 1) / 2 after K steps
    weights = hose.mass[0::2, 0::2].sum(axis=0) / total
    start = Hose.straight(frictionless, source="free").control_points
    steps = round(duration / 0.02)
    np.testing.assert_allclose(weights @ (hose.control_points - start),
                               force / total * 0.02**2 * steps * (steps + 1) / 2, rtol=1e-9)


def test_point_masses_are_validated_and_copied():
    hose = Hose.straight(PARAMS, source="free", point_masses=[(1.0, 0.5)])
    assert hose.copy().mass[0::2, 0::2].sum() == pytest.approx(hose.total_mass)
    with pytest.raises(ValueError, match="point_masses"):
        Hose.straight(PARAMS, point_masses=[(0.5,)])
    with pytest.raises(ValueError, match="knots"):
        hose.set_point_masses([1.5], [0.1])
    with pytest.raises(ValueError, match="masses"):
        hose.set_point_masses([0.5], [-0.1])
    with pytest.raises(ValueError, match="masses"):
        hose.set_point_masses([0.5, 0.6], [0.1])
