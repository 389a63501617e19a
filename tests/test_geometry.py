import numpy as np
import pytest

from hosekit import geometry


def test_crossing_touching_and_disjoint_segments():
    assert geometry.segments_intersect((0, 0), (1, 1), (0, 1), (1, 0))
    assert geometry.segments_intersect((0, 0), (1, 0), (1, 0), (2, 1))  # shared end point
    assert geometry.segments_intersect((0, 0), (2, 0), (1, 0), (3, 0))  # collinear overlap
    assert not geometry.segments_intersect((0, 0), (1, 0), (2, 0), (3, 0))  # collinear apart
    assert not geometry.segments_intersect((0, 0), (1, 0), (0, 1), (1, 1))  # parallel


def test_segment_and_box_against_a_zigzag_hose():
    hose = np.array([[0, 0], [1, 1], [2, 0], [3, 1]], dtype=float)
    assert geometry.segment_hits_polyline((0.5, -1), (0.5, 2), hose)
    assert not geometry.segment_hits_polyline((0.5, -1), (0.5, 2), hose, skip_first=1)
    assert not geometry.segment_hits_polyline((4, 0), (5, 1), hose)
    assert geometry.box_hits_polyline((0.9, 0.9), (1.1, 1.1), hose)  # vertex inside
    assert geometry.box_hits_polyline((0.4, 0.0), (0.6, 1.0), hose)  # segment crosses box
    assert not geometry.box_hits_polyline((0.6, 0.0), (0.9, 0.2), hose)


def test_self_intersection_and_workspace():
    loop = np.array([[0, 0], [2, 0], [2, 1], [1, -1]], dtype=float)
    assert geometry.self_intersects(loop)
    theta = np.linspace(0, 1.5 * np.pi, 60)
    assert not geometry.self_intersects(np.column_stack([np.cos(theta), np.sin(theta)]))
    assert geometry.inside_box(loop, (-1, -1), (2, 1))
    assert not geometry.inside_box(loop, (-1, -0.5), (2, 1))


def test_distance_to_polyline():
    hose = np.array([[0, 0], [1, 0], [1, 1]], dtype=float)
    assert geometry.distance_to_polyline((0.5, 0.3), hose) == pytest.approx(0.3)
    assert geometry.distance_to_polyline((2, 2), hose) == pytest.approx(np.sqrt(2))


def test_bad_polylines_are_rejected():
    with pytest.raises(ValueError, match="polyline"):
        geometry.self_intersects(np.zeros((1, 2)))
    with pytest.raises(ValueError, match="skip_first"):
        geometry.segment_hits_polyline((0, 0), (1, 1), np.zeros((3, 2)), skip_first=3)
    with pytest.raises(ValueError, match="lower < upper"):
        geometry.inside_box(np.zeros((3, 2)), (1, 1), (0, 0))
