"""The ``"hose"`` observation of both tasks: Gymnasium's checker passes, the fields hold the
configuration (by hand and from a live task), the bounds hold, and the dynamics, rewards and
tabular states are those of ``observation="tabular"``, step for step."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from hosekit.deploy import HoseDeployEnv, HoseTeamEnv
from hosekit.deploy.observations import BOUND, hose_observation, layout
from hosekit.deploy.team import StateIndex, TabularIndex

TASKS = [(HoseDeployEnv, {}), (HoseTeamEnv, {"n_robots": 2})]


@pytest.mark.parametrize("cls, fields", TASKS)
def test_gymnasium_checks_the_hose_observation(cls, fields):
    env = cls(observation="hose", **fields)
    check_env(env, skip_render_check=True)
    assert env.observation_space.shape == (max(s.stop for s in env.observation_fields.values()),)


def test_the_fields_by_hand():
    fields = layout(n_robots=2, n_control=3, n_moves=4, team=True)
    assert [(k, s.start, s.stop) for k, s in fields.items()] == [
        ("robots", 0, 4), ("goal", 4, 6), ("hose", 6, 12), ("i", 12, 13), ("c", 13, 14),
        ("V", 14, 22), ("turn", 22, 24)]
    out = hose_observation(fields, robots=[[0.5, -1.0], [0.0, 0.25]], goal=[1.0, 0.0],
                           control_points=[[0.0, 0.0], [0.5, 0.5], [9.0, 0.0]], half=1.0,
                           i=1, c=0, flags=[0b0101, 0b1000], n_moves=4, turn=1)
    assert out.dtype == np.float32
    np.testing.assert_array_equal(out, [0.5, -1.0, 0.0, 0.25, 1.0, 0.0,
                                        0.0, 0.0, 0.5, 0.5, BOUND, 0.0,  # 9 m clipped
                                        1, 0, 1, 0, 1, 0, 0, 0, 0, 1, 0, 1])


@pytest.mark.parametrize("cls, fields", TASKS)
def test_the_observation_holds_the_live_configuration(cls, fields):
    env = cls(observation="hose", **fields)
    obs, info = env.reset(seed=5)
    half = 0.5 * env.config.workspace
    f = env.observation_fields
    np.testing.assert_allclose(obs[f["robots"]], (env.robots / half).ravel(), rtol=1e-6)
    np.testing.assert_allclose(obs[f["goal"]], env.goal / half, rtol=1e-6)
    np.testing.assert_allclose(obs[f["hose"]], (env.hose.control_points / half).ravel(),
                               rtol=1e-6, atol=1e-7)
    assert obs[f["i"]][0] == info["variables"]["i"] and obs[f["c"]][0] == info["variables"]["c"]
    flags = info["variables"]["V"]
    flags = flags if isinstance(flags, list) else [flags]
    assert [int(b) for b in obs[f["V"]]] == [(v >> k) & 1 for v in flags for k in range(4)]
    if "turn" in f:
        assert list(obs[f["turn"]]) == [1.0, 0.0]  # the lead robot moves first


@pytest.mark.parametrize("cls, fields", TASKS)
def test_the_hose_observation_changes_nothing_but_the_observation(cls, fields):
    """Same seeds, same actions: the same tabular states, rewards and ends as the tabular
    task, so every result of the suite holds for both observations."""
    tabular, hose = cls(**fields), cls(observation="hose", **fields)
    rng = np.random.default_rng(0)
    for episode in range(4):
        state, _ = tabular.reset(seed=episode)
        obs, _ = hose.reset(seed=episode)
        assert hose.state == state and hose.observation_space.contains(obs)
        for _ in range(tabular.config.step_limit):
            action = int(rng.integers(tabular.action_space.n))
            state, r, term, trunc, info = tabular.step(action)
            obs, r2, term2, trunc2, info2 = hose.step(action)
            assert (hose.state, r2, term2, trunc2, info2) == (state, r, term, trunc, info)
            assert hose.observation_space.contains(obs)
            if term or trunc:
                break


def test_bad_observation_names_are_refused():
    with pytest.raises(ValueError, match="observation must be one of"):
        HoseDeployEnv(observation="pixels")
    with pytest.raises(ValueError, match="TabularIndex numbers tabular states"):
        TabularIndex(HoseTeamEnv(observation="hose"), StateIndex(10))


def test_gym_make_passes_the_observation():
    env = gym.make("hosekit/HoseDeployTeam-v0", observation="hose", n_robots=2)
    obs, _ = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape == (38,)
