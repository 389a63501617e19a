"""The hose carried by a team of robots (thesis §5.8–5.9): round robin, Tables 5.4–5.5, the
middle robot's attachment, stable state codes and the tabular index built from them, the
Gymnasium API."""

import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from hosekit.ch5.team import TeamRun, train_and_test
from hosekit.deploy import settings as tm
from hosekit.deploy.rewards import spacing_ratio, team_reward, team_spacing_ratio
from hosekit.deploy.settings import TeamConfig
from hosekit.deploy.team import HoseTeamEnv, StateCapacityError, StateIndex, TabularIndex

ENV_ID = "hosekit/HoseDeployTeam-v0"

U_SHAPE = np.array([[0, 0], [0.5, 0], [0.5, 0.3], [0.3, 0.3]])
"""Source east 0.5 m, north, back west: robot 2 (u = L/2) sits near (0.47, 0.07), the tip
near (0.19, 0.30); robot 2 moving North runs into the hose, the tip moving East is feasible."""
NONE = 4


@pytest.fixture(scope="module")
def env():
    return HoseTeamEnv(cell_size=0.2, reward_code=210)


# --- round robin -------------------------------------------------------------------------

@pytest.mark.parametrize("n_robots", [2, 3, 4])
def test_robot_k_acts_at_steps_congruent_to_k(n_robots):
    env = HoseTeamEnv(n_robots=n_robots, cell_size=0.2, max_steps=50)
    _, info = env.reset(seed=1)
    assert env.turn == 0 and info["variables"]["turn"] == 0
    for t in range(2 * n_robots + 1):
        _, _, terminated, truncated, info = env.step(NONE)
        assert info["robot"] == t % n_robots
        assert info["variables"]["turn"] == (t + 1) % n_robots
        assert not terminated and not truncated


def test_only_the_robot_whose_turn_it_is_moves(env):
    env.set_configuration(U_SHAPE, goal=(-0.8, -0.8))
    start = env.robots.copy()
    _, _, terminated, _, info = env.step(2)  # turn 0: the tip moves East
    assert info["robot"] == 0 and not terminated, info
    np.testing.assert_allclose(env.robots[0], start[0] + [0.2, 0.0], atol=1e-12)
    np.testing.assert_array_equal(env.robots[1], start[1])
    moved = env.robots.copy()
    _, _, terminated, _, info = env.step(NONE)  # turn 1: robot 2 stays, so nobody moves
    assert info["robot"] == 1 and not terminated
    np.testing.assert_array_equal(env.robots, moved)
    env.set_configuration(U_SHAPE, goal=(-0.8, -0.8))
    env.step(NONE)
    _, _, terminated, _, info = env.step(0)  # turn 1 again: robot 2 moving North hits the hose
    assert info["robot"] == 1 and terminated and info["reason"] == "robot 2 runs into the hose"


def test_the_turn_is_part_of_the_state(env):
    """Same configuration, different robot to act: different tabular states."""
    first = env.set_configuration(U_SHAPE, goal=(-0.8, -0.8))
    poly, robots = env.polyline(), env.robots.copy()
    second, *_ = env.step(NONE)
    assert env.turn == 1 and np.allclose(env.polyline(), poly, atol=5e-3)
    np.testing.assert_array_equal(env.robots, robots)
    assert env.decode(first)[1:] == env.decode(second)[1:]
    assert first != second


# --- rewards of Tables 5.4-5.5 -------------------------------------------------------------

def test_spacing_ratio_is_g_of_tables_5_4_5_5():
    lead, middle = np.array([0.6, 0.8]), np.array([0.0, 0.2])
    r1 = np.linalg.norm(lead - middle) / np.linalg.norm(middle)
    assert spacing_ratio(lead, middle) == pytest.approx(max(r1, 1 / r1))
    assert spacing_ratio([0.6, 0.8], [0.3, 0.4]) == pytest.approx(1.0)
    assert spacing_ratio([0.6, 0.8], [0.0, 0.0]) == math.inf  # d(pr2, 0) = 0: r1 = inf
    assert spacing_ratio([0.3, 0.4], [0.3, 0.4]) == math.inf  # d(pr1, pr2) = 0: r2 = inf
    assert spacing_ratio([0.0, 0.0], [0.0, 0.0]) == math.inf
    assert team_spacing_ratio([lead, middle]) == spacing_ratio(lead, middle)


@pytest.mark.parametrize("code, k, with_flags", [(200, 20, False), (210, 20, True),
                                                 (220, 70, True)])
@pytest.mark.parametrize("g", [1.0, 2.5, math.inf])
def test_team_rewards_follow_their_formulas(code, k, with_flags, g):
    d, i, c, flags = 37.0, 1, 0, 3
    expected = -(d / 10 + 10 * i + 10 * c) + (0.0 if math.isinf(g) else k / g)
    expected += 5 * flags if with_flags else 0.0
    assert team_reward(code, "inconclusive", d, i, c, g, flags) == pytest.approx(expected)
    assert team_reward(code, "goal", d, i, c, g, flags) == 100.0
    assert team_reward(code, "failure", d, i, c, g, flags) == -100.0


def test_single_robot_codes_reward_the_lead_robot_only():
    from hosekit.deploy.rewards import reward

    for code in (10, 30, 90):
        assert team_reward(code, "inconclusive", 40.0, 1, 1, 3.0, 5) == \
            reward(code, "inconclusive", 40.0, 1, 1)


def test_the_environment_pays_the_formula_of_table_5_4(env):
    env.set_configuration(U_SHAPE, goal=(-0.8, -0.8))
    _, r, terminated, _, info = env.step(2)
    assert not terminated
    v = info["variables"]
    lead, middle = env.robots
    d = np.linalg.norm(lead - env.goal) / 0.01
    g = spacing_ratio(lead, middle)
    flags = sum(bin(x).count("1") for x in v["V"])
    expected = -(d / 10 + 10 * v["i"] + 10 * v["c"]) + 20 / g + 5 * flags
    assert r == pytest.approx(expected)


# --- the middle robot's constraint ---------------------------------------------------------

def test_the_middle_robot_holds_its_attachment_point():
    env = HoseTeamEnv(cell_size=0.2, robot_max_force=1e6)  # let the middle robot move
    env.set_configuration(U_SHAPE, goal=(-0.8, -0.8))
    commanded = []
    for action in (NONE, 3, NONE, 1):  # the tip waits; robot 2 moves West, then South
        before = env.robots[1].copy()
        _, _, terminated, _, info = env.step(action)
        assert not terminated, info
        if info["robot"] == 1:
            commanded.append(before + 0.2 * np.array(tm.TEAM_ACTION_STEPS[action]))
            np.testing.assert_allclose(env.robots[1], commanded[-1], atol=1e-12)
        attachment = env.hose.evaluate(np.array([0.5]))[0]
        assert np.max(np.abs(attachment - env.robots[1])) < 1e-9
        assert np.max(np.abs(env.hose.evaluate(np.array([1.0]))[0] - env.robots[0])) < 1e-9
    assert len(commanded) == 2 and np.linalg.norm(commanded[-1] - U_SHAPE[1]) > 0.2


def test_robots_sit_at_j_l_over_n():
    assert TeamConfig(n_robots=2).robot_knots(1.0) == [1.0, 0.5]
    assert TeamConfig(n_robots=4).robot_knots(1.0) == [1.0, 0.75, 0.5, 0.25]
    env = HoseTeamEnv(n_robots=3)
    env.reset(seed=0)
    np.testing.assert_allclose(env.hose.evaluate(np.array([1.0, 2 / 3, 1 / 3])), env.robots,
                               atol=1e-9)


# --- states --------------------------------------------------------------------------------

def test_states_are_numbered_on_first_visit_up_to_the_capacity():
    index = StateIndex(2)
    assert index.index(17) == 0 and index.index(5) == 1 and index.index(17) == 0
    with pytest.raises(StateCapacityError, match="capacity=2"):
        index.index(3)
    assert len(index) == 2 and index.code(1) == 5


def test_the_tabular_index_reports_an_exceeded_capacity():
    env = TabularIndex(HoseTeamEnv(cell_size=0.2), StateIndex(1))
    env.reset(seed=0)
    with pytest.raises(StateCapacityError, match="capacity"):
        env.step(NONE)  # the turn changes: a second state


def test_the_dense_state_space_is_an_encoding_not_a_table():
    config = TeamConfig(cell_size=0.5)
    assert config.n_states == 2 * (16 * 16) ** 2 * 4 * 16 == 8_388_608
    env = HoseTeamEnv(config)
    assert env.observation_space.n == config.n_states
    wrapped = TabularIndex(env, StateIndex(1000))
    assert wrapped.observation_space.n == 1000
    state, _ = env.reset(seed=4)
    assert env.decode(state) == env.state_tuple(env.variables)


def test_observations_depend_on_the_state_alone():
    """Two fresh instances, one with another history first, and a sync vector environment see
    the same codes for the same configurations (first-visit numbering would give 11 and 1)."""
    fresh, used = HoseTeamEnv(), HoseTeamEnv()
    for seed in (5, 6, 7):
        used.reset(seed=seed)
        used.step(0)
    codes = []
    for env in (fresh, used):
        state, _ = env.reset(seed=3)
        codes.append([state] + [env.step(a)[0] for a in (NONE, NONE)])
    assert codes[0] == codes[1]
    vector = gymnasium.make_vec(ENV_ID, num_envs=2, vectorization_mode="sync")
    states, _ = vector.reset(seed=[3, 3])
    assert states[0] == states[1] == codes[0][0]
    states, *_ = vector.step(np.array([NONE, NONE]))
    assert states[0] == states[1] == codes[0][1]
    vector.close()


def test_restore_state_loads_the_representative_with_its_turn(env):
    first = env.set_configuration(U_SHAPE, goal=(-0.8, -0.8))
    saved, robots = env.polyline().copy(), env.robots.copy()
    env.step(2)
    assert env.turn == 1 and env.state != first
    env.restore_state(first)
    assert env.turn == 0 and env.state == first
    np.testing.assert_allclose(env.polyline(), saved)
    np.testing.assert_array_equal(env.robots, robots)
    with pytest.raises(KeyError):
        env.restore_state(env.config.n_states - 1)


# --- episode limits, Gymnasium ------------------------------------------------------------

def test_episode_limits_of_section_5_8():
    assert TeamConfig(cell_size=0.5).step_limit == 30
    assert TeamConfig(cell_size=0.2).step_limit == 100
    assert TeamConfig(cell_size=0.5, n_robots=4).step_limit == 60
    assert TeamConfig(cell_size=0.5, max_steps=7).step_limit == 7
    env = HoseTeamEnv(cell_size=0.5, max_steps=3)
    env.reset(seed=2)
    for _ in range(3):
        _, _, terminated, truncated, _ = env.step(NONE)
    assert truncated and not terminated


def test_check_env_and_gymnasium_make():
    check_env(HoseTeamEnv(cell_size=0.5), skip_render_check=True)
    made = gymnasium.make(ENV_ID, n_robots=3, cell_size=0.5, reward_code=200)
    _, info = made.reset(seed=0)
    assert made.unwrapped.n_robots == 3 and made.action_space.n == 5
    assert len(info["variables"]["pr"]) == 3


def test_trq_trains_with_restores():
    result = train_and_test(TeamRun.of(algorithm="trq", n_episodes=30, n_validation=3,
                                    state_capacity=5000), np.random.default_rng(0))
    assert result["episodes"] == 30 and result["env_steps"] > 0
    assert result["success"] + result["failure"] + result["inconclusive"] == pytest.approx(1)
    assert 0 < result["states_visited"] <= result["states_after_test"]


# --- validation ------------------------------------------------------------------------------

@pytest.mark.parametrize("fields, name", [
    ({"n_robots": 0}, "n_robots"), ({"n_robots": 2.0}, "n_robots"),
    ({"cell_size": 0.3}, "cell_size"), ({"cell_size": -1}, "cell_size"),
    ({"reward_code": 215}, "reward_code"), ({"max_steps": 0}, "max_steps"),
    ({"robot_max_force": 0}, "robot_max_force"),
    ({"attach_clearance": 0.3}, "attach_clearance"),
    ({"new_configuration_rate": 2}, "new_configuration_rate"),
])
def test_invalid_settings_name_the_parameter(fields, name):
    with pytest.raises(ValueError, match=name):
        TeamConfig(**fields)
    with pytest.raises(ValueError, match=name):
        HoseTeamEnv(**fields)


def test_other_invalid_arguments_name_the_parameter(env):
    with pytest.raises(ValueError, match="reward code"):
        team_reward(999, "goal", 1.0)
    with pytest.raises(ValueError, match="outcome"):
        team_reward(210, "won", 1.0)
    with pytest.raises(ValueError, match="spacing"):
        team_reward(210, "inconclusive", 1.0, spacing=0.5)
    with pytest.raises(ValueError, match="algorithm"):
        TeamRun.of(algorithm="sarsa")
    with pytest.raises(ValueError, match="n_episodes"):
        TeamRun.of(n_episodes=-1)
    with pytest.raises(ValueError, match="capacity"):
        StateIndex(0)
    with pytest.raises(ValueError, match="state_capacity"):
        TeamRun.of(state_capacity=0)
    with pytest.raises(ValueError, match="index"):
        TabularIndex(HoseTeamEnv(), index=3)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(5)
