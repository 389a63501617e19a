"""The simple hose model (an inextensible chain of control points, thesis ch. 6) and the task
run on it: the same environment tests as the GEDS task."""

import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from hosekit.chain import ChainHose, OutOfReachError
from hosekit.deploy import HoseDeployEnv, TaskConfig
from hosekit.deploy.base import OUT_OF_REACH
from hosekit.deploy.settings import TeamConfig
from hosekit.geds import Hose, HoseParams, SimulationError, SolverParams
from hosekit.sweeps import canonical


def _links(points):
    return np.linalg.norm(np.diff(points, axis=0), axis=1)


def test_the_straight_chain_has_the_geds_hose_layout():
    solver = SolverParams(n_control=10)
    chain = ChainHose.straight(HoseParams(), solver, robot_knots=[1.0])
    geds = Hose.straight(HoseParams(), solver, robot_knots=[1.0])
    assert np.allclose(chain.control_points, geds.control_points)
    assert np.allclose(chain.knots, geds.knots)
    assert chain.targets.shape == geds.targets.shape
    assert chain.rest_lengths.sum() == pytest.approx(1.0)


def test_a_drag_keeps_the_source_fixed_and_the_links_rigid():
    chain = ChainHose.straight(robot_knots=[1.0])
    rest = chain.rest_lengths.copy()
    result = chain.move_robots([[0.3, 0.6]], 1.0, 5)
    points = chain.control_points
    assert np.allclose(points[0], 0.0)
    assert np.allclose(_links(points), rest, atol=1e-9)
    assert np.linalg.norm(points[-1] - [0.3, 0.6]) < 1e-5
    assert np.array_equal(chain.targets[2:], [0.3, 0.6])
    assert not np.any(result.robot_forces)  # no forces in this model


def test_a_target_beyond_reach_is_refused_and_leaves_the_chain_as_it_was():
    chain = ChainHose.straight(robot_knots=[1.0])
    chain.move_robots([[0.5, 0.5]], 1.0)
    before = chain.get_state()
    with pytest.raises(OutOfReachError) as caught:
        chain.move_robots([[0.5, 1.0]], 1.0)
    assert isinstance(caught.value, SimulationError) and caught.value.kind == "out_of_reach"
    assert np.array_equal(chain.control_points, before["control_points"])
    stretchy = ChainHose.straight(robot_knots=[1.0], max_stretch=0.2)
    stretchy.move_robots([[1.1, 0.0]], 1.0)  # taut and stretched by 10 %
    assert _links(stretchy.control_points).sum() == pytest.approx(1.1, rel=1e-6)


def test_the_chain_refuses_robots_off_its_own_points():
    with pytest.raises(ValueError, match="robot_knots"):
        ChainHose.straight(robot_knots=[0.5, 0.45])  # both on p_4
    with pytest.raises(ValueError, match="robot_knots"):
        ChainHose.straight(robot_knots=[0.01])  # the source's point
    with pytest.raises(ValueError, match="robot_knots"):
        ChainHose.straight(robot_knots=[1.5])
    assert TeamConfig(hose_model="simple").hose_model == "simple"
    with pytest.raises(ValueError, match="hose_model"):
        TaskConfig(hose_model="spring")


def test_the_model_choice_is_in_the_seed():
    """A run on the chain draws its own streams, as every other change of a task does."""
    assert TaskConfig().hose_model == "geds"
    simple = TaskConfig(hose_model="simple")
    assert canonical(simple, seed=True) != canonical(TaskConfig(), seed=True)


def test_the_readings_map_onto_the_chain_stretch():
    assert TaskConfig.for_reading("physical").chain_max_stretch == 0.0
    thesis = TaskConfig.for_reading("thesis")
    assert thesis.chain_max_stretch == thesis.max_strain and thesis.robot_max_force == math.inf


def test_check_env_and_stable_observations():
    config = TaskConfig(state_model="X1", reward_code=50, hose_model="simple")
    env = HoseDeployEnv(config, render_mode="rgb_array")
    check_env(env, skip_render_check=False)
    other = HoseDeployEnv(config)
    for seed in range(5):
        state, info = env.reset(seed=seed)
        assert other.reset(seed=seed)[0] == state
        assert np.array_equal(env.hose.control_points, other.hose.control_points)
        assert env.decode(state) == {k: info["variables"][k] for k in config.variables}
        assert env.set_configuration(env.polyline(), env.goal) in range(config.n_states)


def test_a_q_table_of_one_model_indexes_the_other():
    geds = HoseDeployEnv(state_model="X1")
    simple = HoseDeployEnv(state_model="X1", hose_model="simple")
    assert geds.observation_space == simple.observation_space
    assert geds.action_space == simple.action_space


def test_terminal_conditions_on_hand_built_configurations():
    env = HoseDeployEnv(state_model="X0", reward_code=20, hose_model="simple")
    hose = np.array([[0, 0], [0.6, 0], [0.6, 0.4]])
    env.set_configuration(hose, goal=(0.2, 0.3))  # goal one cell west of the tip
    _, r, terminated, truncated, info = env.step(3)
    assert info["outcome"] == "goal" and terminated and not truncated and r == 100
    env.set_configuration(np.array([[0, 0], [1.0, 0]]), goal=(-0.5, 0.5))
    _, r, terminated, _, info = env.step(2)
    assert info["reason"] == "tip leaves the workspace" and terminated and r == -100
    env.set_configuration(np.array([[0, 0], [0.5, 0], [0.5, 0.25], [0.25, 0.25]]),
                          goal=(-0.9, 0.9))
    _, _, terminated, _, info = env.step(1)
    assert info["reason"] == "robot runs into the hose" and terminated
    env.set_configuration(np.array([[0, 0], [0.8, 0], [0.8, 0.2]]), goal=(-0.9, 0.9))
    before = env.robot.copy()
    _, _, terminated, _, info = env.step(0)  # north to about (0.8, 0.7): 1.06 m away
    assert info["reason"] == OUT_OF_REACH and terminated
    assert np.array_equal(env.robot, before)
    thesis = HoseDeployEnv(TaskConfig.for_reading("thesis", state_model="X0",
                                                  hose_model="simple"))
    thesis.set_configuration(np.array([[0, 0], [0.8, 0], [0.8, 0.2]]), goal=(-0.9, 0.9))
    _, _, terminated, _, info = thesis.step(0)  # the thesis reading: the chain stretches
    assert not terminated and info["outcome"] == "inconclusive"
    env.set_configuration(np.array([[0, 0], [0, 0.3], [0.7, 0.3]]), goal=(-0.9, -0.9))
    env.steps = env.config.step_limit - 1
    _, _, terminated, truncated, info = env.step(1)  # south: clear and feasible
    assert info["outcome"] == "inconclusive" and truncated and not terminated


def test_restore_state_loads_the_representative():
    env = HoseDeployEnv(state_model="X1", hose_model="simple", state_pool=True)
    state, _ = env.reset(seed=1)
    representative = env.representatives[state]["hose"]["control_points"].copy()
    env.step(int(np.argmin([env.variables["V"] >> k & 1 for k in range(4)])))
    env.restore_state(state)
    assert env.state == state and np.array_equal(env.hose.control_points, representative)
