"""The hose-deployment task of chapter 5: state variables, rewards, Algorithm 5.1, terminals."""

import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hosekit  # noqa: F401  (registers the environment)
from hosekit.deploy import HoseDeployEnv, TaskConfig
from hosekit.deploy import rewards as rw
from hosekit.deploy.base import FORCE_LIMIT, REFUSED, SELF_CROSSING, STRAIN_CAP
from hosekit.deploy.initial import random_polyline
from hosekit.geometry import self_intersects


@pytest.fixture(scope="module")
def env():
    return HoseDeployEnv(state_model="X2", reward_code=10, state_pool=False)


def test_i_is_set_when_the_robot_goal_segment_crosses_the_hose(env):
    hose = np.array([[0, 0], [0.6, 0], [0.6, 0.4]])  # east, then north: tip at (0.6, 0.4)
    env.set_configuration(hose, goal=(0.3, 0.6))  # up and left: clear of the hose
    assert env.variables["i"] == 0
    env.set_configuration(hose, goal=(0.3, -0.3))  # down and left: across the first leg
    assert env.variables["i"] == 1


def test_c_is_set_when_the_robot_goal_box_meets_the_hose(env):
    hose = np.array([[0, 0], [0.6, 0], [0.6, 0.4]])
    env.set_configuration(hose, goal=(0.9, 0.9))  # box [0.6, 0.9] x [0.4, 0.9]: empty
    assert env.variables["c"] == 0
    env.set_configuration(hose, goal=(0.2, -0.2))  # box [0.2, 0.6] x [-0.2, 0.4] holds a leg
    assert env.variables["c"] == 1


def _rotation(quarter_turns):
    c, s = np.round(np.cos(quarter_turns * np.pi / 2)), np.round(np.sin(quarter_turns * np.pi / 2))
    return np.array([[c, -s], [s, c]])


@pytest.mark.parametrize("quarter_turns", [0, 1, 2, 3])
def test_each_v_flag_marks_the_actions_that_run_into_the_hose(env, quarter_turns):
    """A U-shaped hose (east, north, west) leaves its tip above its first leg: from there,
    moving south crosses the first leg and moving east the second; north and west are clear.
    Rotating the picture by quarter turns moves these flags through every action."""
    rotation = _rotation(quarter_turns)
    u_shape = np.array([[0, 0], [0.5, 0], [0.5, 0.25], [0.25, 0.25]]) @ rotation.T
    env.set_configuration(u_shape, goal=rotation @ np.array([-0.9, -0.9]))
    blocked = [rotation @ np.array([0.0, -1.0]), rotation @ np.array([1.0, 0.0])]
    steps = {0: (0, 1), 1: (0, -1), 2: (1, 0), 3: (-1, 0)}
    for action, step in steps.items():
        expected = any(np.allclose(step, b) for b in blocked)
        assert bool(env.variables["V"] >> action & 1) == expected, (action, env.variables)


@pytest.mark.parametrize("code", [10, 20, 30, 40, 50, 60, 70, 80, 90])
def test_reward_codes_follow_table_5_1(code):
    goal, fail = rw.TERMINAL_REWARDS[code]
    assert rw.reward(code, "goal", 50.0) == goal
    assert rw.reward(code, "failure", 50.0) == fail
    d, i, c = 80.0, 1, 1
    expected = {10: 0, 20: 0, 50: 0, 30: -(d / 10 + 10 * i + 10 * c),
                40: (100 - d / 2) - 10 * i - 10 * c, 60: 100 - d / 2,
                70: (100 - d / 2) - 10 * i - 10 * c, 80: -(d / 10 + 10 * i + 10 * c),
                90: d + 100 * i}[code]
    assert rw.reward(code, "inconclusive", d, i, c) == pytest.approx(expected)


def test_terminal_rewards_of_table_5_1_as_written():
    assert rw.TERMINAL_REWARDS[50] == (1.0, 0.0)
    assert rw.TERMINAL_REWARDS[90] == (-1000.0, 1000.0)
    assert rw.TERMINAL_REWARDS[30][1] == -1000.0 and rw.TERMINAL_REWARDS[80][1] == -100.0


def test_algorithm_5_1_polylines_are_smooth_non_crossing_and_inside():
    rng = np.random.default_rng(4)
    for _ in range(200):
        poly = random_polyline(rng, 1.0, 3, 60.0)
        lengths = np.hypot(*np.diff(poly, axis=0).T)
        assert np.allclose(lengths, 1 / 3)
        headings = np.arctan2(*np.diff(poly, axis=0).T[::-1])
        turns = (np.diff(headings) + np.pi) % (2 * np.pi) - np.pi
        assert np.all(np.abs(turns) <= np.radians(60) + 1e-12)
        assert not self_intersects(poly)
        assert np.all(np.abs(poly) <= 1.0)


def test_reset_gives_a_valid_non_terminal_configuration():
    env = HoseDeployEnv(state_model="X1", state_pool=False)
    for seed in range(20):
        env.reset(seed=seed)
        poly = env.polyline()
        assert np.all(np.abs(poly) <= 1.0) and not self_intersects(poly)
        assert env.perception.cell(env.robot) != env.perception.cell(env.goal)
        assert np.linalg.norm(env.goal) <= 1.0


def test_terminal_conditions():
    env = HoseDeployEnv(state_model="X0", reward_code=20, state_pool=False)
    hose = np.array([[0, 0], [0.6, 0], [0.6, 0.4]])  # tip (0.6, 0.4) in cell (col 3, row 2)
    env.set_configuration(hose, goal=(0.2, 0.3))  # goal in cell (col 2, row 2): one west
    _, r, terminated, truncated, info = env.step(3)
    assert info["outcome"] == "goal" and terminated and not truncated and r == 100
    env.set_configuration(np.array([[0, 0], [1.0, 0]]), goal=(-0.5, 0.5))
    _, r, terminated, _, info = env.step(2)  # east from the east edge
    assert info["reason"] == "tip leaves the workspace" and terminated and r == -100
    env.set_configuration(np.array([[0, 0], [0.5, 0], [0.5, 0.25], [0.25, 0.25]]),
                          goal=(-0.9, 0.9))
    _, _, terminated, _, info = env.step(1)  # south, across the first leg
    assert info["reason"] == "robot runs into the hose" and terminated
    env.set_configuration(np.array([[0, 0], [0.8, 0], [0.8, 0.2]]), goal=(-0.9, 0.9))
    before = env.robot.copy()
    _, _, terminated, _, info = env.step(0)  # north to about (0.8, 0.7): 1.06 m away
    assert info["reason"].startswith("infeasible") and terminated
    assert np.array_equal(env.robot, before)  # the robot stalled


def test_step_limit_truncates():
    env = HoseDeployEnv(state_model="X0", reward_code=10, max_steps=1, state_pool=False)
    env.set_configuration(np.array([[0, 0], [0, 0.3], [0.7, 0.3]]), goal=(-0.9, -0.9))
    _, _, terminated, truncated, info = env.step(1)  # south: clear and feasible
    assert info["outcome"] == "inconclusive" and truncated and not terminated


def test_restore_state_loads_the_representative():
    env = HoseDeployEnv(state_model="X1", state_pool=True)
    state, _ = env.reset(seed=1)
    representative = env.representatives[state]["hose"]["control_points"].copy()
    env.step(int(np.argmin([env.variables["V"] >> k & 1 for k in range(4)])))
    env.restore_state(state)
    assert env.state == state
    assert np.array_equal(env.hose.control_points, representative)


def test_gymnasium_make_and_check_env():
    env = gymnasium.make("hosekit/HoseDeploy-v0", cell_size=0.5, state_model="X1",
                         reward_code=50, max_steps=10, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 0


@pytest.mark.parametrize("fields, message", [
    ({"reward_code": 15}, "reward_code"),
    ({"cell_size": 0.3}, "cell_size"),
    ({"state_model": "X9"}, "state_model"),
    ({"cell_size": 0.2, "state_model": "XP"}, "states"),
    ({"max_steps": 0}, "max_steps"),
])
def test_invalid_task_settings_name_the_field(fields, message):
    with pytest.raises(ValueError, match=message):
        TaskConfig(**fields)


def test_transition_mismatch_sees_a_state_whose_configurations_disagree():
    """One discrete state, two hoses: from the U-shaped one, South runs into the hose (the
    robot stays); from the one arriving from the north, South is free (the robot moves). The
    cached transition of the first must count as a mismatch against the second."""
    env = HoseDeployEnv(state_model="X0", reward_code=10, state_pool=False)
    goal = (-0.9, -0.9)
    state = env.set_configuration(np.array([[0, 0], [0.5, 0], [0.5, 0.25], [0.25, 0.25]]), goal)
    transitions = np.full((env.config.n_states, 4), -1)
    transitions[state, 1], *_ = env.step(1)
    assert env.variables["Pr"] == env.decode(state)["Pr"]  # it did not move
    other = env.set_configuration(np.array([[0, 0], [0, 0.5], [0.25, 0.5], [0.25, 0.25]]), goal)
    assert other == state
    env.latest[state] = env.snapshot()
    result = env.transition_mismatch(transitions, np.random.default_rng(0))
    assert result["compared"] == 1 and result["mismatch_fraction"] == 1.0
    assert env.state == state  # the measurement leaves the environment where it was
    env.latest[state] = {"hose": {"control_points": env.sources[(state, 1)]}}
    assert env.transition_mismatch(transitions, np.random.default_rng(0))["compared"] == 0


# --- the two readings of the task's rules (§5.3) ----------------------------------------------

def _one_move(reading, cell_size, centerline, action, **fields):
    env = HoseDeployEnv(TaskConfig.for_reading(reading, cell_size=cell_size, **fields))
    env.set_configuration(np.array(centerline, dtype=float), goal=(-0.9, -0.9))
    before = env.robot.copy()
    _, _, terminated, _, info = env.step(action)
    return env, before, terminated, info


def test_the_readings_are_named_presets():
    assert TaskConfig().reading == "physical"  # the physical reading stays the default
    thesis = TaskConfig.for_reading("thesis", cell_size=0.2)
    assert thesis.reading == "thesis" and thesis.robot_max_force == math.inf
    assert thesis.cell_size == 0.2 and thesis.max_strain > TaskConfig().max_strain
    assert TaskConfig(robot_max_force=25.0).reading == "custom"
    with pytest.raises(ValueError, match="reading"):
        TaskConfig.for_reading("literal")


def test_a_force_limit_refusal_has_its_own_reason():
    """North by 0.1 m from a taut hose stretches it by 8 %: about 80 N, over the 10 N limit of
    the physical reading; under the thesis reading the robot just pulls."""
    tip = (0.6, 0.8)
    env, before, terminated, info = _one_move("physical", 0.1, [(0, 0), tip], 0)
    assert terminated and info["reason"] == FORCE_LIMIT
    assert np.array_equal(env.robot, before)  # refused: nothing moved
    env, _, terminated, info = _one_move("thesis", 0.1, [(0, 0), tip], 0)
    assert not terminated and info["outcome"] == "inconclusive"
    assert np.linalg.norm(env.robot) == pytest.approx(np.hypot(0.6, 0.9))


def test_a_strain_cap_refusal_is_not_reported_as_a_force_limit():
    """East by 0.4 m from a taut hose would stretch it by 25 %: the physical reading's 20 %
    strain cap refuses the move (with any force limit); the thesis reading lets it happen."""
    tip = (0.5, 0.86)
    for force in (10.0, math.inf):
        env, before, terminated, info = _one_move("physical", 0.4, [(0, 0), tip], 2,
                                                  robot_max_force=force)
        assert terminated and info["reason"] == STRAIN_CAP
        assert np.array_equal(env.robot, before)
    env, before, terminated, info = _one_move("thesis", 0.4, [(0, 0), tip], 2)
    assert not terminated and info["outcome"] == "inconclusive"
    assert info["reason"] not in REFUSED  # executed: the hose stretches by 25 % < 0.9
    assert env.robot[0] == pytest.approx(before[0] + 0.4)


def test_self_crossing_is_a_failure_unless_switched_off():
    """A hook whose tip is dragged south across its own first leg: with the robot's collision
    flag out of the way (the leg lies beyond the tip clearance only for the hose, not for the
    robot's path), the only rule that can end the move is the self-crossing one."""
    hook = [(0, 0), (0.45, 0), (0.45, 0.2), (0.25, 0.2), (0.25, 0.05)]
    results = {}
    for crossing_fails in (True, False):
        env = HoseDeployEnv(TaskConfig.for_reading("thesis", cell_size=0.25,
                                                   self_crossing_fails=crossing_fails))
        env.set_configuration(np.array(hook), goal=(-0.9, -0.9))
        env._flags = (0,)  # look past the V flag: this test is about the hose, not the robot
        _, _, terminated, _, info = env.step(1)  # south by 0.25 m, to (0.25, -0.1)
        results[crossing_fails] = (terminated, info["reason"], env.polyline())
    from hosekit.geometry import self_intersects

    crossed = self_intersects(results[False][2])
    assert results[True][:2] == ((True, SELF_CROSSING) if crossed else (False, ""))
    assert results[False][0] is False and results[False][1] == ""
    assert crossed  # the hand-built move does make the hose cross itself


def test_the_task_solver_fields_reach_the_hose_and_are_checked():
    """The GEDS solver of the task is declared in TaskSettings: the environment's hose runs
    it, another solver's fields give that one, and a bad field is named in the error."""
    earlier_solver = {"dt": 0.2, "friction": "lagged", "newton_tol": 1e-8, "n_quad": 4,
                      "newton_stop": "update"}

    solver = HoseDeployEnv(TaskConfig()).hose.solver
    assert (solver.dt, solver.friction, solver.newton_tol, solver.n_quad, solver.newton_stop) \
        == (0.5, "implicit", 1e-4, 2, "predicted")
    earlier = HoseDeployEnv(TaskConfig().replace(**earlier_solver)).hose.solver
    assert (earlier.dt, earlier.friction, earlier.newton_tol, earlier.n_quad,
            earlier.newton_stop) == (0.2, "lagged", 1e-8, 4, "update")
    assert TaskConfig().solver_label != TaskConfig(**earlier_solver).solver_label
    for field, value in (("friction", "wet"), ("newton_tol", -1.0), ("n_quad", 0),
                         ("newton_stop", "never"), ("dt", 0.0)):
        with pytest.raises(ValueError, match=field):
            TaskConfig(**{field: value})
