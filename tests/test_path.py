"""The path H(s) shared by chapters 2 and 3: its heading and the distance of a point to it."""

import math

import numpy as np
import pytest

from hosekit import geometry
from hosekit.control import Path


def _poc_curve():
    """The §2.2 s-curve: straight 1.0, left quarter arc r 0.6, straight 0.4, right quarter arc
    r 0.6, straight 0.6."""
    arc = 0.6 * math.pi / 2
    return Path([(1.0, 0.0), (arc, 1 / 0.6), (0.4, 0.0), (arc, -1 / 0.6), (0.6, 0.0)])


def test_heading_on_each_piece_and_beyond_the_ends():
    path = _poc_curve()
    arc = 0.6 * math.pi / 2
    s = [-0.3, 0.5, 1.0 + arc / 2, 1.0 + arc + 0.2, 1.4 + arc + arc / 3, path.length,
         path.length + 1.0]
    np.testing.assert_allclose(path.heading(s), [0.0, 0.0, math.pi / 4, math.pi / 2,
                                                 math.pi / 2 - math.pi / 6, 0.0, 0.0],
                               atol=1e-12)
    assert isinstance(path.heading(0.5), float)
    assert path.heading(np.zeros((2, 3))).shape == (2, 3)


def test_heading_is_the_direction_of_dH_ds():
    path = Path.s_curve()
    s = np.linspace(0.01, path.length - 0.01, 301)
    step = 1e-6
    d = (path.point(s + step) - path.point(s - step)) / (2 * step)
    np.testing.assert_allclose(np.cos(path.heading(s)), d[:, 0], atol=1e-6)
    np.testing.assert_allclose(np.sin(path.heading(s)), d[:, 1], atol=1e-6)


def test_distance_is_exact_on_straights_and_arcs():
    path = _poc_curve()
    assert path.distance([0.4, 0.25]) == pytest.approx(0.25, abs=1e-14)
    assert path.distance([0.4, -0.1]) == pytest.approx(0.1, abs=1e-14)
    # the left arc is centred at (1.0, 0.6), radius 0.6: a point 0.1 m inside its middle
    middle = np.array([1.0, 0.6]) + 0.5 * np.array([math.sin(math.pi / 4), -math.cos(math.pi / 4)])
    assert path.distance(middle) == pytest.approx(0.1, abs=1e-14)
    assert path.distance([1.0, 0.6]) == pytest.approx(0.6, abs=1e-14)
    for s in np.linspace(0.0, path.length, 17):
        assert path.distance(path.point(s)) < 1e-13


def test_distance_stops_at_the_ends_of_the_path():
    """Unlike point(), which continues along the end tangents, distance() measures to the path
    itself, s in [0, length]."""
    path = _poc_curve()
    end = path.point(path.length)
    assert path.distance(end + [0.5, 0.0]) == pytest.approx(0.5, abs=1e-13)
    assert path.distance([-0.3, 0.4]) == pytest.approx(0.5, abs=1e-13)


def test_distance_matches_a_dense_polyline_and_takes_many_points():
    path = Path.s_curve()
    dense = path.point(np.linspace(0.0, path.length, 20001))
    rng = np.random.default_rng(4)
    points = rng.uniform([-1.0, -1.0], [5.0, 3.5], size=(200, 2))
    exact = path.distance(points)
    assert exact.shape == (200,)
    polyline = np.array([geometry.distance_to_polyline(p, dense) for p in points])
    np.testing.assert_allclose(exact, polyline, atol=1e-6)


def test_heading_and_distance_reject_bad_input_by_name():
    path = Path.straight(1.0)
    with pytest.raises(ValueError, match="s must be finite"):
        path.heading([0.0, math.nan])
    with pytest.raises(ValueError, match="point"):
        path.distance([0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="point"):
        path.distance([math.inf, 0.0])
