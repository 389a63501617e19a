"""The §2.2 proof-of-concept experiments: bounding-box measure, heuristic states, quantised PID,
robots dragged by the cable, input validation."""

import math

import numpy as np
import pytest

from hosekit import bspline
from hosekit.ch2 import experiments, heuristics, robots


def test_segment_box_of_a_straight_segment_has_ratio_zero():
    points = np.column_stack([np.linspace(0.0, 0.8, 50), np.full(50, 0.3)])
    box = heuristics.segment_box(points, heading=0.0)
    assert box.length == pytest.approx(0.8)
    assert box.width == pytest.approx(0.0, abs=1e-12)
    assert box.ratio == pytest.approx(0.0, abs=1e-12)


def test_segment_box_of_a_straight_segment_at_the_heading_angle():
    angle = 0.7
    s = np.linspace(0.0, 0.5, 30)
    points = np.column_stack([s * math.cos(angle), s * math.sin(angle)])
    assert heuristics.segment_box(points, heading=angle).ratio == pytest.approx(0.0, abs=1e-9)
    assert heuristics.segment_box(points, heading=0.0).ratio == pytest.approx(math.tan(angle))


def test_segment_box_ratio_grows_as_the_segment_folds():
    ratios = []
    for chord in (0.74, 0.6, 0.45, 0.3):
        arc = robots.bulged_centerline([[0.0, 0.0], [chord, 0.0]], 0.75)
        ratios.append(heuristics.segment_box(arc, 0.0).ratio)
    assert np.all(np.diff(ratios) > 0)
    # a semicircle (chord = 2 L / pi) has width / length = radius / diameter = 1/2
    semicircle = robots.bulged_centerline([[0.0, 0.0], [2 * 0.75 / math.pi, 0.0]], 0.75)
    assert heuristics.segment_box(semicircle, 0.0).ratio == pytest.approx(0.5, rel=1e-3)


def test_segment_box_of_a_fold_back_is_wider_than_long():
    t = np.linspace(0.0, math.pi, 80)
    hairpin = np.column_stack([0.05 * np.sin(t), 0.2 * np.cos(t)])  # a U standing across the line
    box = heuristics.segment_box(hairpin, 0.0)
    assert box.ratio > 1.0
    assert heuristics.segment_state(box.ratio, heuristics.LineFollowingParams()) == "stretching"


def test_segment_states_and_speeds():
    params = heuristics.LineFollowingParams()
    assert heuristics.segment_state(0.6, params) == "stretching"
    assert heuristics.segment_state(0.15, params) == "advancing"
    assert heuristics.segment_state(0.01, params) == "shrinking"
    assert heuristics.segment_state(math.inf, params) == "stretching"
    assert heuristics.follower_speed("stretching", params) == 0.0
    assert heuristics.follower_speed("advancing", params) == params.cruise_speed
    assert heuristics.follower_speed("shrinking", params) == params.fast_speed


@pytest.mark.parametrize("demand, level", [(0.0, 0.0), (0.2, 0.0), (0.3, 0.5), (0.74, 0.5),
                                           (0.75, 1.0), (3.0, 1.0)])
def test_speed_level_three_values(demand, level):
    assert heuristics.speed_level(demand, 0.25, 0.75) == level


def test_path_controller_commands_zero_half_and_full_speed():
    params = heuristics.PathFollowingParams(kp=2.0, zero_below=0.25, full_above=0.75)
    controller = heuristics.PathController(params, 3)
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
    team = robots.Team.unlinked(np.zeros((2, 2)))
    for _ in range(20):
        team.advance([[0.1, 0.0], [1.0, 0.0]], 0.1)
    np.testing.assert_allclose(team.velocities[:, 0], [0.1, team.robot.max_speed], rtol=1e-3)


def _short_cases(case, linked=None):
    params = heuristics.PathFollowingParams(duration=5.0, heading_noise=0.0)
    return experiments.run_path_following(case, params, linked=linked)


def test_switched_off_robot_is_dragged_when_linked_and_stays_put_unlinked():
    linked = _short_cases("switched_off")
    unlinked = _short_cases("switched_off", linked=False)
    assert linked.travelled()[2] > 0.2  # dragged along by the cable
    assert unlinked.travelled()[2] == 0.0
    np.testing.assert_array_equal(unlinked.positions[-1, 2], unlinked.positions[0, 2])
    # the others still move in both
    assert unlinked.travelled()[0] > 0.4 and linked.travelled()[0] > 0.4


def test_switched_off_robot_that_resists_more_than_the_team_pulls_holds_it_back():
    params = heuristics.PathFollowingParams(duration=5.0, heading_noise=0.0)
    stuck = experiments.run_path_following("switched_off", params,
                                   robot=robots.RobotParams(off_resistance=50.0))
    assert stuck.travelled()[2] < 0.01
    assert stuck.errors[-1, :2].min() > 0.1  # both others are held far from their references


def test_switched_off_robot_slows_the_robot_that_drags_it():
    linked = _short_cases("linked")
    off = _short_cases("switched_off")
    assert off.errors[:, 1].mean() > 2 * linked.errors[:, 1].mean()


def test_linked_team_keeps_the_cable_attached_at_the_robots():
    run = _short_cases("linked")
    ends = bspline.evaluate(run.knots, run.control_points[-1], [run.knots[-1], 0.0])
    np.testing.assert_allclose(ends, run.positions[-1, [0, 2]], atol=1e-12)


def test_line_following_middle_robot_waits_then_advances():
    run = experiments.run_line_following(heuristics.LineFollowingParams(duration=4.0))
    assert run.states[0].tolist() == ["stretching", "stretching"]
    assert run.state_sequence(1)[:2] == ["stretching", "advancing"]
    assert run.positions[-1, 0, 0] - run.positions[0, 0, 0] > 0.25  # the leader advanced


@pytest.mark.parametrize("call, name", [
    (lambda: robots.cable_params("rubber"), "kind"),
    (lambda: robots.RobotParams(max_speed=-1.0), "max_speed"),
    (lambda: robots.RobotParams(traction=math.nan), "traction"),
    (lambda: heuristics.LineFollowingParams(fold_ratio=0.05, taut_ratio=0.1), "taut_ratio"),
    (lambda: heuristics.PathFollowingParams(zero_below=0.8, full_above=0.5), "zero_below"),
    (lambda: heuristics.PathFollowingParams(slow_factor=1.5), "slow_factor"),
    (lambda: heuristics.PathFollowingParams(ki=-1.0), "ki"),
    (lambda: experiments.run_path_following("broken"), "case"),
    (lambda: experiments.run_path_following("linked", seed=-1), "seed"),
    (lambda: heuristics.segment_box(np.zeros((1, 2)), 0.0), "points"),
    (lambda: heuristics.segment_state(-0.1, heuristics.LineFollowingParams()), "ratio"),
    (lambda: heuristics.follower_speed("idle", heuristics.LineFollowingParams()), "state"),
    (lambda: heuristics.speed_level(math.nan, 0.25, 0.75), "demand"),
    (lambda: robots.bulged_centerline([[0, 0], [1, 0]], 0.5), "segment_length"),
    (lambda: robots.Team.unlinked(np.zeros((3, 2))).switch_off(3), "robot"),
    (lambda: robots.Team.unlinked(np.zeros((3, 2))).advance(np.zeros((2, 2)), 0.1), "commands"),
])
def test_validation_errors_name_the_parameter(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_the_s_curve_is_made_of_exact_arcs_and_straights():
    path = experiments.s_curve()
    assert path.length == pytest.approx(1.0 + 0.4 + 0.6 + 2 * 0.6 * math.pi / 2, rel=1e-14)
    np.testing.assert_allclose(path.point(path.length), [2.8, 1.6], atol=1e-14)
    np.testing.assert_allclose(path.point(1.0 + 0.3 * math.pi), [1.6, 0.6], atol=1e-14)
    assert path.heading(1.2 + 0.3 * math.pi) == pytest.approx(math.pi / 2)
    assert path.heading(path.length) == pytest.approx(0.0, abs=1e-14)
    assert path.min_radius == pytest.approx(0.6)


def test_references_stop_at_the_end_of_the_path():
    from hosekit.control.path import Path
    params = heuristics.PathFollowingParams(duration=5.0, heading_noise=0.0)
    run = experiments.run_path_following("unlinked", params, path=Path.straight(1.3))
    # the leader's reference (0.1 m/s from s = 1.0) reaches the end at 3 s and waits there
    waiting = run.times >= 3.0 + 1e-9
    np.testing.assert_allclose(run.references[waiting, 0], [[1.3, 0.0]] * waiting.sum(),
                               atol=1e-12)
    assert run.references[-1, 2, 0] == pytest.approx(0.5)
    assert np.abs(run.positions[-1, 0] - [1.3, 0.0]).max() < 0.02


def test_a_linked_team_carries_its_robots_as_point_masses_of_the_hose():
    params = heuristics.LineFollowingParams()
    team = experiments.line_following_team(params)
    cable = team.hose.params
    robot_mass = team.robot.mass
    assert team.hose.total_mass == pytest.approx(cable.linear_density * cable.length
                                                 + 3 * robot_mass)
    hose_alone = team.hose.hose_mass.copy()
    team.advance(np.outer([0.08, 0.08, 0.08], [1.0, 0.0]), 0.1)
    np.testing.assert_array_equal(team.hose.hose_mass, hose_alone)
    # while its wheels grip, the implicit drive adds c h to a robot's mass, none if they slip
    added = team.hose.mass[0::2, 0::2].sum() - cable.linear_density * cable.length \
        - 3 * robot_mass
    gripping = added / (team.robot.drive_damping * team.dt)
    assert gripping == pytest.approx(round(gripping), abs=1e-9) and 1 <= round(gripping) <= 3


def test_replication_rows_cover_every_claim():
    from hosekit.ch2 import tables
    params = heuristics.PathFollowingParams(duration=2.0)
    line_run = experiments.run_line_following(heuristics.LineFollowingParams(duration=2.0))
    runs_by_seed = experiments.run_seeds(params, seeds=[0, 1])
    weak = experiments.link_effect(params, robots.WEAK_ROBOT, seeds=[0, 1])
    rows = tables.replication_rows(line_run, runs_by_seed, weak, "smoke")
    names = [row["quantity"] for row in rows]
    assert len(names) == len(set(names)) == 2 + len(experiments.THESIS_CLAIMS) + 2
    assert set(experiments.THESIS_CLAIMS) <= set(names)
    numeric = [row for row in rows if row["item"] != "fig_2_3"]
    assert all(row["n_seeds"] == 2 and math.isfinite(row["ours"]) for row in numeric)
    assert all(row["ci_low"] <= row["ours"] <= row["ci_high"] for row in numeric)
    travel = {row["quantity"]: row["ours"] for row in rows}
    assert travel["switched_off_travel_unlinked_m"] == 0.0
    assert travel["switched_off_travel_linked_m"] > 0.0


def test_settings_table_lists_every_field_and_rejects_other_objects():
    from hosekit.ch2 import tables
    frame = tables.settings_table({"robot": robots.RobotParams()})
    assert frame["field"].tolist()[:2] == ["mass", "max_speed"]
    with pytest.raises(ValueError, match="groups"):
        tables.settings_table({"robot": 3})
