"""The simple hose model carrying a team: robots on the chain's control
points, sub-chains projected between their anchors, the team task run on it with the GEDS
team task's spaces."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from hosekit.chain import TOLERANCE, ChainHose, OutOfReachError
from hosekit.deploy.base import OUT_OF_REACH
from hosekit.deploy.team import HoseTeamEnv

NONE = 4
NORTH, WEST = 0, 3
BENT = np.array([[0, 0], [0.7, 0], [0.7, 0.3]])
"""East 0.7 m, then north: the middle robot (p_4, rest arc 3/7 m) on the east leg."""

HOOK = np.array([[0, 0], [0.3, 0], [0.3, 0.4], [0, 0.4]])
"""East, north, back west: the middle robot on the north leg, slack on both sides."""


def _links(points):
    return np.linalg.norm(np.diff(points, axis=0), axis=1)


def test_robots_hold_the_control_points_nearest_their_knots():
    chain = ChainHose.straight(robot_knots=[1.0, 0.5])
    assert chain.robot_indices.tolist() == [9, 4]
    np.testing.assert_allclose(chain.attachment_knots, [1.0, 3 / 7])
    np.testing.assert_allclose(chain.reaches, [3 / 7, 4 / 7])
    np.testing.assert_array_equal(chain.targets[2:].reshape(2, 2), chain.robot_positions())
    three = ChainHose.straight(robot_knots=[1.0, 2 / 3, 1 / 3])
    assert three.robot_indices.tolist() == [9, 6, 3]


@pytest.mark.parametrize("knots, mover", [([1.0, 0.5], 1), ([1.0, 2 / 3, 1 / 3], 1),
                                          ([1.0, 2 / 3, 1 / 3], 2), ([0.5], 0)])
def test_a_middle_robot_drags_its_point_and_the_others_stay(knots, mover):
    chain = ChainHose.straight(robot_knots=knots)
    rest = chain.rest_lengths.copy()
    chain.move_robots(0.7 * chain.robot_positions(), 1.0)  # slack in every sub-chain
    held = chain.robot_positions()
    targets = held.copy()
    targets[mover] += [-0.05, 0.1]
    chain.move_robots(targets, 1.0, 5)
    points = chain.control_points
    np.testing.assert_allclose(_links(points), rest, atol=10 * TOLERANCE)
    assert np.array_equal(points[0], [0.0, 0.0])
    positions = chain.robot_positions()
    assert np.max(np.linalg.norm(positions - targets, axis=1)) <= TOLERANCE
    assert np.array_equal(chain.targets[2:].reshape(-1, 2), targets)
    assert np.linalg.norm(positions[mover] - held[mover]) > 0.11  # it did move
    others = np.arange(len(knots)) != mover
    assert np.all(np.abs(positions[others] - held[others]) <= TOLERANCE)


def test_a_straight_sub_chain_buckles_when_its_anchors_close_in():
    chain = ChainHose.straight(robot_knots=[1.0, 0.5])
    rest = chain.rest_lengths.copy()
    chain.move_robots([[0.9, 0.0], [0.35, 0.0]], 1.0)  # both robots along the line, inwards
    np.testing.assert_allclose(_links(chain.control_points), rest, atol=10 * TOLERANCE)
    errors = np.linalg.norm(chain.robot_positions() - [[0.9, 0.0], [0.35, 0.0]], axis=1)
    assert np.max(errors) <= TOLERANCE


def test_a_sub_chain_pulled_beyond_its_reach_is_refused():
    chain = ChainHose.straight(robot_knots=[1.0, 0.5])
    chain.move_robots([[0.8, 0.3], [0.3, 0.2]], 1.0)
    before = chain.get_state()
    with pytest.raises(OutOfReachError) as caught:  # the tip 0.62 m from the middle: > 4/7
        chain.move_robots([[0.8, 0.3], [0.2, 0.2]], 1.0)
    assert caught.value.kind == "out_of_reach" and "4..9" in str(caught.value)
    assert np.array_equal(chain.control_points, before["control_points"])
    assert np.array_equal(chain.targets, before["targets"])
    with pytest.raises(OutOfReachError, match="0..4"):  # the middle 0.45 m from the source
        chain.move_robots([[0.8, 0.3], [0.35, 0.28]], 1.0)
    assert np.array_equal(chain.control_points, before["control_points"])
    stretchy = ChainHose.straight(robot_knots=[1.0, 0.5], max_stretch=0.2)
    stretchy.move_robots([[1.0, 0.0], [0.5, 0.0]], 1.0)  # the first sub-chain taut, +16.7 %
    assert _links(stretchy.control_points)[:4].sum() == pytest.approx(0.5, rel=1e-9)


def test_check_env_and_stable_observations():
    env = HoseTeamEnv(cell_size=0.5, hose_model="simple")
    check_env(env, skip_render_check=True)
    geds = HoseTeamEnv(cell_size=0.5)
    assert env.observation_space == geds.observation_space
    assert env.action_space == geds.action_space
    other = HoseTeamEnv(cell_size=0.5, hose_model="simple")
    for seed in range(4):
        state, info = env.reset(seed=seed)
        assert other.reset(seed=seed)[0] == state
        assert np.array_equal(env.hose.control_points, other.hose.control_points)
        assert env.decode(state) == env.state_tuple(info["variables"])
        np.testing.assert_allclose(env.robots, env.hose.robot_positions(), atol=TOLERANCE)
        for action in (NONE, NONE):
            step = env.step(action)
            assert other.step(action)[0] == step[0]
            assert env.decode(step[0]) == env.state_tuple(step[4]["variables"])


def test_the_team_env_moves_the_middle_robot_on_the_chain():
    env = HoseTeamEnv(cell_size=0.2, hose_model="simple")
    env.set_configuration(HOOK, goal=(-0.8, -0.8))
    rest = env.hose.rest_lengths
    tip = env.robots[0].copy()
    for action in (NONE, WEST):  # the tip waits; robot 2 moves West, towards the source
        before = env.robots[1].copy()
        _, _, terminated, _, info = env.step(action)
        assert not terminated and info["outcome"] == "inconclusive", info
    np.testing.assert_allclose(env.robots[1], before + [-0.2, 0.0], atol=1e-12)
    np.testing.assert_allclose(_links(env.hose.control_points), rest, atol=10 * TOLERANCE)
    assert np.linalg.norm(env.hose.control_points[9] - tip) <= TOLERANCE
    assert np.array_equal(env.hose.control_points[4], env.robots[1])


def test_the_team_env_fails_a_move_beyond_the_reach():
    env = HoseTeamEnv(cell_size=0.2, hose_model="simple")
    env.set_configuration(BENT, goal=(-0.8, -0.8))
    env.step(NONE)
    robots, points = env.robots.copy(), env.hose.control_points.copy()
    _, _, terminated, _, info = env.step(NORTH)  # robot 2 to 0.47 m from the source
    assert terminated and info["reason"] == OUT_OF_REACH
    assert np.array_equal(env.robots, robots)
    assert np.array_equal(env.hose.control_points, points)
