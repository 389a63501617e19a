"""The §2.2 proof-of-concept experiments: bounding-box measure, heuristic states, quantised PID,
robots dragged by the cable, input validation."""

import math

import numpy as np
import pytest

from hosekit.ch2 import poc


def test_segment_box_of_a_straight_segment_has_ratio_zero():
    points = np.column_stack([np.linspace(0.0, 0.8, 50), np.full(50, 0.3)])
    box = poc.segment_box(points, heading=0.0)
    assert box.length == pytest.approx(0.8)
    assert box.width == pytest.approx(0.0, abs=1e-12)
    assert box.ratio == pytest.approx(0.0, abs=1e-12)


def test_segment_box_of_a_straight_segment_at_the_heading_angle():
    angle = 0.7
    s = np.linspace(0.0, 0.5, 30)
    points = np.column_stack([s * math.cos(angle), s * math.sin(angle)])
    assert poc.segment_box(points, heading=angle).ratio == pytest.approx(0.0, abs=1e-9)
    assert poc.segment_box(points, heading=0.0).ratio == pytest.approx(math.tan(angle))


def test_segment_box_ratio_grows_as_the_segment_folds():
    ratios = []
    for chord in (0.74, 0.6, 0.45, 0.3):
        arc = poc.bulged_centerline([[0.0, 0.0], [chord, 0.0]], 0.75)
        ratios.append(poc.segment_box(arc, 0.0).ratio)
    assert np.all(np.diff(ratios) > 0)
    # a semicircle (chord = 2 L / pi) has width / length = radius / diameter = 1/2
    semicircle = poc.bulged_centerline([[0.0, 0.0], [2 * 0.75 / math.pi, 0.0]], 0.75)
    assert poc.segment_box(semicircle, 0.0).ratio == pytest.approx(0.5, rel=1e-3)


def test_segment_box_of_a_fold_back_is_wider_than_long():
    t = np.linspace(0.0, math.pi, 80)
    hairpin = np.column_stack([0.05 * np.sin(t), 0.2 * np.cos(t)])  # a U standing across the line
    box = poc.segment_box(hairpin, 0.0)
    assert box.ratio > 1.0
    assert poc.segment_state(box.ratio, poc.LineFollowingParams()) == "stretching"


def test_segment_states_and_speeds():
    params = poc.LineFollowingParams()
    assert poc.segment_state(0.6, params) == "stretching"
    assert poc.segment_state(0.15, params) == "advancing"
    assert poc.segment_state(0.01, params) == "shrinking"
    assert poc.segment_state(math.inf, params) == "stretching"
    assert poc.follower_speed("stretching", params) == 0.0
    assert poc.follower_speed("advancing", params) == params.cruise_speed
    assert poc.follower_speed("shrinking", params) == params.fast_speed


@pytest.mark.parametrize("demand, level", [(0.0, 0.0), (0.2, 0.0), (0.3, 0.5), (0.74, 0.5),
                                           (0.75, 1.0), (3.0, 1.0)])
def test_speed_level_three_values(demand, level):
    assert poc.speed_level(demand, 0.25, 0.75) == level


def test_path_controller_commands_zero_half_and_full_speed():
    params = poc.PathFollowingParams(kp=2.0, zero_below=0.25, full_above=0.75)
    controller = poc.PathController(params, 3)
    max_speed = np.full(3, 0.15)
    # errors of 1 cm, 3 cm and 20 cm along +y: demands of 0.02, 0.06, 0.4 m/s
    positions = np.zeros((3, 2))
    references = np.array([[0.0, 0.01], [0.0, 0.03], [0.0, 0.2]])
    commands, levels = controller.command(positions, references, max_speed, 0.1)
    np.testing.assert_array_equal(levels, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(np.hypot(*commands.T), [0.0, 0.075, 0.15])
    np.testing.assert_allclose(commands[1:, 0], 0.0, atol=1e-12)  # toward the reference
    assert np.all(commands[1:, 1] > 0)


def test_unlinked_robot_reaches_commanded_speed_and_is_capped():
    team = poc.Team.unlinked(np.zeros((2, 2)))
    for _ in range(20):
        team.advance([[0.1, 0.0], [1.0, 0.0]], 0.1)
    np.testing.assert_allclose(team.velocities[:, 0], [0.1, team.robot.max_speed], rtol=1e-3)


def _short_cases(case, linked=None):
    params = poc.PathFollowingParams(duration=5.0, heading_noise=0.0)
    return poc.run_path_following(case, params, linked=linked)


def test_switched_off_robot_is_dragged_when_linked_and_stays_put_unlinked():
    linked = _short_cases("switched_off")
    unlinked = _short_cases("switched_off", linked=False)
    assert linked.travelled()[2] > 0.2  # dragged along by the cable
    assert unlinked.travelled()[2] == 0.0
    np.testing.assert_array_equal(unlinked.positions[-1, 2], unlinked.positions[0, 2])
    # the others still move in both
    assert unlinked.travelled()[0] > 0.4 and linked.travelled()[0] > 0.4


def test_switched_off_robot_that_resists_more_than_the_team_pulls_holds_it_back():
    params = poc.PathFollowingParams(duration=5.0, heading_noise=0.0)
    stuck = poc.run_path_following("switched_off", params,
                                   robot=poc.RobotParams(off_resistance=50.0))
    assert stuck.travelled()[2] < 0.01
    assert stuck.errors[-1, :2].min() > 0.1  # both others are held far from their references


def test_switched_off_robot_slows_the_robot_that_drags_it():
    linked = _short_cases("linked")
    off = _short_cases("switched_off")
    assert off.errors[:, 1].mean() > 2 * linked.errors[:, 1].mean()


def test_linked_team_keeps_the_cable_attached_at_the_robots():
    run = _short_cases("linked")
    from hosekit import bspline
    ends = bspline.evaluate(run.knots, run.control_points[-1], [run.knots[-1], 0.0])
    np.testing.assert_allclose(ends, run.positions[-1, [0, 2]], atol=1e-12)


def test_line_following_middle_robot_waits_then_advances():
    run = poc.run_line_following(poc.LineFollowingParams(duration=4.0))
    assert run.states[0].tolist() == ["stretching", "stretching"]
    assert run.state_sequence(1)[:2] == ["stretching", "advancing"]
    assert run.positions[-1, 0, 0] - run.positions[0, 0, 0] > 0.25  # the leader advanced


@pytest.mark.parametrize("call, name", [
    (lambda: poc.cable_params("rubber"), "kind"),
    (lambda: poc.RobotParams(max_speed=-1.0), "max_speed"),
    (lambda: poc.RobotParams(traction=math.nan), "traction"),
    (lambda: poc.LineFollowingParams(fold_ratio=0.05, taut_ratio=0.1), "taut_ratio"),
    (lambda: poc.PathFollowingParams(zero_below=0.8, full_above=0.5), "zero_below"),
    (lambda: poc.PathFollowingParams(slow_factor=1.5), "slow_factor"),
    (lambda: poc.PathFollowingParams(ki=-1.0), "ki"),
    (lambda: poc.run_path_following("broken"), "case"),
    (lambda: poc.run_path_following("linked", seed=-1), "seed"),
    (lambda: poc.segment_box(np.zeros((1, 2)), 0.0), "points"),
    (lambda: poc.segment_state(-0.1, poc.LineFollowingParams()), "ratio"),
    (lambda: poc.follower_speed("idle", poc.LineFollowingParams()), "state"),
    (lambda: poc.speed_level(math.nan, 0.25, 0.75), "demand"),
    (lambda: poc.bulged_centerline([[0, 0], [1, 0]], 0.5), "segment_length"),
    (lambda: poc.Team.unlinked(np.zeros((3, 2))).switch_off(3), "robot"),
    (lambda: poc.Team.unlinked(np.zeros((3, 2))).advance(np.zeros((2, 2)), 0.1), "commands"),
])
def test_validation_errors_name_the_parameter(call, name):
    with pytest.raises(ValueError, match=name):
        call()
