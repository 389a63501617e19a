import numpy as np
import pytest

from hosekit import bspline


def test_clamped_knots_shape_and_ends():
    knots = bspline.clamped_knots(10, 2.0)
    assert knots.size == 14
    assert np.all(knots[:4] == 0) and np.all(knots[-4:] == 2.0)
    assert np.allclose(np.diff(knots[3:11]), 2.0 / 7)


@pytest.mark.parametrize("n_control", [4, 5, 10, 23])
def test_basis_is_a_partition_of_unity_and_interpolates_ends(n_control):
    knots = bspline.clamped_knots(n_control, 1.0)
    u = np.linspace(0, 1, 57)
    basis = bspline.basis_matrix(knots, u)
    assert np.allclose(basis.sum(axis=1), 1.0)
    assert np.all(basis >= -1e-15)
    assert basis[0, 0] == pytest.approx(1.0) and basis[-1, -1] == pytest.approx(1.0)
    for deriv in (1, 2):
        assert np.allclose(bspline.basis_matrix(knots, u, deriv).sum(axis=1), 0.0, atol=1e-9)


@pytest.mark.parametrize("deriv", [1, 2, 3])
def test_derivatives_match_finite_differences(deriv):
    rng = np.random.default_rng(1)
    knots = bspline.clamped_knots(9, 1.5)
    points = rng.standard_normal((9, 2))
    u = np.array([0.11, 0.52, 0.97, 1.33])
    h = 1e-6
    fd = (bspline.evaluate(knots, points, u + h, deriv - 1)
          - bspline.evaluate(knots, points, u - h, deriv - 1)) / (2 * h)
    assert np.allclose(fd, bspline.evaluate(knots, points, u, deriv), rtol=1e-6, atol=1e-5)


def test_cubic_polynomials_are_reproduced_exactly():
    """A cubic spline space contains every cubic: interpolating one gives it back."""
    u = np.linspace(0, 1, 8)
    curve = np.column_stack([u, 0.3 * u**3 - 0.2 * u**2 + 0.1])
    knots, control = bspline.interpolate(curve, 1.0)
    v = np.linspace(0, 1, 101)
    assert np.allclose(bspline.evaluate(knots, control, v)[:, 1], 0.3 * v**3 - 0.2 * v**2 + 0.1)


def test_uniform_samples_are_equally_spaced_on_a_circle_arc():
    theta = np.linspace(0, np.pi, 400)
    arc = np.column_stack([np.cos(theta), np.sin(theta)])
    samples = bspline.uniform_samples(arc, 10)
    gaps = np.hypot(*np.diff(samples, axis=0).T)
    assert np.allclose(gaps, gaps[0], rtol=1e-3)
    snapped = bspline.uniform_samples(arc, 10, snap=True)
    assert np.all(np.isin(snapped, arc))


def test_interpolation_of_an_arc_converges_with_control_points():
    theta = np.linspace(0, np.pi / 2, 2000)
    arc = np.column_stack([np.cos(theta), np.sin(theta)])
    errors = []
    for n in (5, 10, 20):
        knots, control = bspline.interpolate(bspline.uniform_samples(arc, n), np.pi / 2)
        q = bspline.evaluate(knots, control, np.linspace(0, np.pi / 2, 300))
        errors.append(np.abs(np.hypot(q[:, 0], q[:, 1]) - 1).max())
    assert errors[0] > errors[1] > errors[2]
    assert errors[1] < 1e-4
    assert bspline.arc_length(knots, control) == pytest.approx(np.pi / 2, rel=1e-6)


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="n_control"):
        bspline.clamped_knots(3, 1.0)
    with pytest.raises(ValueError, match="length"):
        bspline.clamped_knots(10, -1.0)
    with pytest.raises(ValueError, match="u must lie"):
        bspline.basis_matrix(bspline.clamped_knots(5, 1.0), [1.2])
    with pytest.raises(ValueError, match="n_samples"):
        bspline.uniform_samples(np.zeros((3, 2)) + [[0, 0], [1, 0], [2, 0]], 1)
