"""The declared readings of the task's rules: the reward formulas' distance unit (thesis §5.6,
"discrete coordinates"), the sign of o(V) in reward systems 210 and 220 (Tables 5.4–5.5), and
what a move refused at the strain cap does under each reading (§5.3's S_F)."""

import math

import numpy as np
import pytest

from hosekit.deploy import HoseDeployEnv
from hosekit.deploy.base import STRAIN_CAP, STRAIN_REFUSED
from hosekit.deploy.rewards import team_reward
from hosekit.deploy.settings import (
    READINGS,
    REWARD_DISTANCE_READINGS,
    TaskConfig,
    TeamConfig,
)
from hosekit.deploy.team import HoseTeamEnv

BENT = [(0.0, 0.0), (0.7, 0.0), (0.7, 0.3)]
"""A 1 m centerline whose tip lies in cell (row 2, col 3) of the 4 x 4 grid at 0.5 m."""
GOAL = (-0.8, -0.8)
"""A goal in cell (row 0, col 0), centre (-0.75, -0.75)."""


def _single(reading: str, **fields) -> HoseDeployEnv:
    env = HoseDeployEnv(TaskConfig.for_reading("thesis", reward_code=30,
                                               **REWARD_DISTANCE_READINGS[reading], **fields))
    env.set_configuration(BENT, GOAL)
    return env


def test_reward_distance_readings_on_a_hand_built_state():
    env = _single("centimetres")
    tip = env.robots[0]
    assert env.cell(tip) == 2 * 4 + 3 and env.cell(GOAL) == 0
    continuous = math.hypot(tip[0] - GOAL[0], tip[1] - GOAL[1])
    centres = math.hypot(0.75 + 0.75, 0.25 + 0.75)  # between the two cells' centres, m
    expected = {"centimetres": continuous / 0.01, "metres": continuous,
                "cells": continuous / 0.5, "cell_centres": centres / 0.5}
    for reading, distance in expected.items():
        env = _single(reading)
        assert env.config.distance_reading == reading
        assert env.reward_distance(env.robots[0], env.goal) == pytest.approx(distance, rel=1e-12)
        i, c = env.variables["i"], env.variables["c"]
        # reward system 30 on S_I: f30 = -(d/10 + 10 i + 10 c) in the reading's unit
        assert env.reward("inconclusive") == pytest.approx(-(distance / 10 + 10 * i + 10 * c))
    assert expected["cell_centres"] == pytest.approx(math.sqrt(13.0))


def test_collision_sign_of_reward_210_by_hand():
    # d = 20, i = 1, c = 0, g = 2, three V flags: -(20/10 + 10) + 20/2 +- 5 * 3
    assert team_reward(210, "inconclusive", 20.0, 1, 0, 2.0, 3) == pytest.approx(13.0)
    assert team_reward(210, "inconclusive", 20.0, 1, 0, 2.0, 3, -1.0) == pytest.approx(-17.0)
    assert team_reward(200, "inconclusive", 20.0, 1, 0, 2.0, 3, -1.0) == pytest.approx(-2.0)
    assert team_reward(220, "inconclusive", 20.0, 0, 0, 7.0, 2, -1.0) == pytest.approx(-2.0)
    assert team_reward(210, "goal", 20.0, 1, 0, 2.0, 3, -1.0) == 100.0


def test_team_reward_follows_the_task_readings():
    fields = dict(reward_code=210, collision_sign=-1.0, **REWARD_DISTANCE_READINGS["cells"])
    env = HoseTeamEnv(TeamConfig.for_reading("thesis", **fields))
    env.set_configuration(BENT, GOAL)
    lead, middle = env.robots
    d = math.hypot(*(lead - np.asarray(GOAL))) / 0.5
    flags = sum(bin(v).count("1") for v in env.variables["V"])
    outer, inner = math.hypot(*(lead - middle)), math.hypot(*middle)
    g = max(outer / inner, inner / outer)
    i, c = env.variables["i"], env.variables["c"]
    assert env.reward("inconclusive") == pytest.approx(-(d / 10 + 10 * i + 10 * c) + 20 / g
                                                       - 5 * flags)


def test_bad_reading_fields_are_refused_by_name():
    with pytest.raises(ValueError, match="reward_distance"):
        TaskConfig(reward_distance="km")
    with pytest.raises(ValueError, match="collision_sign"):
        TeamConfig(collision_sign=0.5)
    with pytest.raises(ValueError, match="strain_cap_fails"):
        TaskConfig(strain_cap_fails="no")
    with pytest.raises(ValueError, match="collision_sign"):
        team_reward(210, "inconclusive", 1.0, collision_sign=2.0)


def _taut_team(reading: str) -> HoseTeamEnv:
    """Two robots on an L-shaped hose; the middle robot (at (0.1, 0.46), 0.5 m of hose from the
    source) is asked to move North by 0.5 m, which would stretch its half of the hose by
    about 100 %."""
    env = HoseTeamEnv(TeamConfig.for_reading(reading))
    env.set_configuration([(0.0, 0.0), (0.0, 0.5), (0.5, 0.5)], GOAL)
    env.turn = 1
    env.observe()
    return env


def test_the_thesis_reading_never_fails_a_move_on_strain():
    assert READINGS["thesis"]["strain_cap_fails"] is False
    assert TaskConfig.for_reading("thesis").strain_cap_fails is False
    assert TaskConfig.for_reading("physical").strain_cap_fails is True
    env = _taut_team("thesis")
    control, robots = env.hose.control_points.copy(), env.robots.copy()
    _, _, terminated, truncated, info = env.step(0)
    assert (info["outcome"], info["reason"]) == ("inconclusive", STRAIN_REFUSED)
    assert not terminated and not truncated
    assert np.array_equal(env.hose.control_points, control)
    assert np.array_equal(env.robots, robots)
    assert env.turn == 0 and env.steps == 1
    # the same move under the physical reading's rule fails the episode
    strict = HoseTeamEnv(TeamConfig.for_reading("thesis", strain_cap_fails=True))
    strict.set_configuration([(0.0, 0.0), (0.0, 0.5), (0.5, 0.5)], GOAL)
    strict.turn = 1
    strict.observe()
    _, reward, terminated, _, info = strict.step(0)
    assert (info["outcome"], info["reason"], terminated, reward) == \
        ("failure", STRAIN_CAP, True, -100.0)


def test_thesis_reading_random_episodes_record_no_strain_failure():
    env = HoseTeamEnv(TeamConfig.for_reading("thesis"))
    rng = np.random.default_rng(3)
    refused = 0
    for seed in range(15):
        env.reset(seed=seed)
        for _ in range(env.config.step_limit):
            _, _, terminated, truncated, info = env.step(int(rng.integers(5)))
            assert info["reason"] != STRAIN_CAP
            assert not info["reason"].startswith("simulator error")
            refused += info["reason"] == STRAIN_REFUSED
            if terminated or truncated:
                break
    assert refused > 0  # the rule was exercised: the middle robot's moves meet the cap


@pytest.fixture(scope="module")
def returns():
    from hosekit.ch5.returns import reward_returns

    return reward_returns().set_index(["task", "reward_code", "distance_reading",
                                       "collision_sign"])


def test_stalling_returns_by_hand(returns):
    gamma = 0.9
    # #10 pays 0 on S_I: stalling is worth 0, walking to the goal gamma^(moves - 1) >= 0.9^5
    # (6 moves between opposite corner cells), so the goal is best from every state
    ten = returns.loc[("single robot", 10, "metres", 1.0)]
    assert ten.stall_return_max == 0.0 and ten.goal_return_min == pytest.approx(gamma**5)
    assert ten.goal_optimal == 1.0
    # #60 in metres pays 100 - d/2 on S_I, d from 0.5 m (neighbouring cells) to 1.5 sqrt(2) m
    sixty = returns.loc[("single robot", 60, "metres", 1.0)]
    assert sixty.inconclusive_max == pytest.approx(99.75)
    assert sixty.inconclusive_min == pytest.approx(100 - 0.75 * math.sqrt(2))
    assert sixty.stall_return_min >= sixty.inconclusive_min * (1 - gamma**10) / (1 - gamma) - 1e-9
    assert sixty.stall_optimal == 1.0  # ten steps of ~99 beat one +100
    # the team holds still with None: the stall return is the reward times the discount sum
    team = returns.loc[("two robots", 210, "centimetres", 1.0)]
    assert team.stall_return_max == pytest.approx(team.inconclusive_max * (1 - gamma**30)
                                                  / (1 - gamma))
    assert team.stall_unbounded_max == pytest.approx(team.inconclusive_max / (1 - gamma))
    # o(V) as printed raises the reward by 5 per flag (8 flags: +40), as a penalty lowers it
    minus = returns.loc[("two robots", 210, "centimetres", -1.0)]
    assert team.inconclusive_max - minus.inconclusive_max == pytest.approx(40.0)
    assert team.stall_optimal > minus.stall_optimal
