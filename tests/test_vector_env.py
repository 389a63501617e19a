"""The native vector environments (hosekit.deploy.vector) and the batched GEDS drive
(hosekit.geds.batch): N tasks in one batch step as N single environments do, bit for bit."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

import hosekit  # noqa: F401  (registers the environments)
from hosekit.deploy import TaskConfig, TeamConfig
from hosekit.deploy.vector import HoseDeployVectorEnv, HoseTeamVectorEnv
from hosekit.geds import Hose, HoseParams, SimulationError, SolverParams
from hosekit.geds.batch import HoseBatch

TASKS = {"single": ("hosekit/HoseDeploy-v0", TaskConfig),
         "team": ("hosekit/HoseDeployTeam-v0", TeamConfig)}


def _pair(task, reading, observation, n, mode=AutoresetMode.NEXT_STEP, threads=1, **fields):
    """The native vector environment and n single environments in Gymnasium's
    SyncVectorEnv (which stacks their results as a VectorEnv must), same task."""
    env_id, kind = TASKS[task]
    config = kind.for_reading(reading, **fields)
    native = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                          config=config, observation=observation, autoreset_mode=mode,
                          threads=threads)
    singles = gym.vector.SyncVectorEnv(
        [lambda: gym.make(env_id, config=config, observation=observation)
         for _ in range(n)], autoreset_mode=mode)
    return native, singles


def _same_run(native, singles, n_steps, seed=3):
    """Step both with the same seeds and random actions; assert equal results at every
    step and equal hoses at the end. Returns how many steps had some, not all, tasks end."""
    assert data_equivalence(native.reset(seed=seed), singles.reset(seed=seed), exact=True)
    rng = np.random.default_rng(seed)
    partial = 0
    for step in range(n_steps):
        actions = rng.integers(native.single_action_space.n, size=native.num_envs)
        ours, theirs = native.step(actions), singles.step(actions)
        assert data_equivalence(ours, theirs, exact=True), step
        assert native.observation_space.contains(ours[0])
        ended = ours[2] | ours[3]
        partial += int(ended.any() and not ended.all())
    for task, single in zip(native.unwrapped.envs, singles.envs, strict=True):
        assert np.array_equal(task.hose.control_points, single.unwrapped.hose.control_points)
        assert np.array_equal(task.robots, single.unwrapped.robots)
    return partial


@pytest.mark.parametrize("observation", ["tabular", "hose"])
@pytest.mark.parametrize("reading", ["thesis", "physical"])
@pytest.mark.parametrize("task", ["single", "team"])
def test_a_batch_steps_as_single_environments_do(task, reading, observation):
    native, singles = _pair(task, reading, observation, 4)
    assert isinstance(native, HoseDeployVectorEnv if task == "single" else HoseTeamVectorEnv)
    assert _same_run(native, singles, 30) > 0  # tasks reset in the middle of the batch


def test_a_batch_on_every_numba_thread_steps_as_single_environments():
    native, singles = _pair("single", "physical", "hose", 5, threads=None)
    assert _same_run(native, singles, 20) > 0


def test_same_step_autoreset_gives_final_observations_as_gymnasium():
    native, singles = _pair("single", "physical", "hose", 3, AutoresetMode.SAME_STEP)
    _same_run(native, singles, 20)


def test_the_simple_hose_model_steps_as_single_environments():
    native, singles = _pair("team", "thesis", "tabular", 3, hose_model="simple")
    assert native.unwrapped._batch is None
    _same_run(native, singles, 20)


def test_lookahead_flags_simulate_inside_a_batched_step_as_alone():
    native, singles = _pair("team", "thesis", "tabular", 2, collision_flags="lookahead")
    _same_run(native, singles, 8)


def test_seeds_are_per_environment_and_a_masked_reset_resets_only_those():
    native, singles = _pair("single", "thesis", "tabular", 3)
    seeds = [11, None, 7]
    native.reset(seed=seeds)
    singles.reset(seed=seeds)
    again = native.reset(seed=[11, 12, 7])[0]
    assert again[0] == native.reset(seed=[11, 0, 0])[0][0]  # task 0's stream is its seed's
    native.reset(seed=5)
    singles.reset(seed=5)
    assert data_equivalence(native.step(np.zeros(3, dtype=int)),
                            singles.step(np.zeros(3, dtype=int)), exact=True)
    mask = np.array([False, True, False])
    ours = native.reset(seed=[0, 9, 0], options={"reset_mask": mask})
    theirs = singles.reset(seed=[0, 9, 0], options={"reset_mask": mask})
    assert data_equivalence(ours, theirs, exact=True)
    assert list(ours[1]["_outcome"]) == [False, True, False]
    _same_run(native, singles, 0, seed=2)


def test_the_vector_spaces_metadata_and_outputs_are_gymnasiums():
    native = gym.make_vec("hosekit/HoseDeployTeam-v0", num_envs=5,
                          vectorization_mode="vector_entry_point", observation="hose")
    single = native.unwrapped.envs[0]
    assert native.num_envs == 5
    assert native.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert native.spec.id == "hosekit/HoseDeployTeam-v0"
    assert native.single_observation_space == single.observation_space
    assert native.observation_space == batch_space(single.observation_space, 5)
    assert native.action_space == batch_space(single.action_space, 5)
    observations, infos = native.reset(seed=0)
    assert native.observation_space.contains(observations)
    assert infos["_outcome"].all() and infos["outcome"].dtype == object
    observations, rewards, terminated, truncated, infos = native.step(
        native.action_space.sample())
    assert observations.dtype == np.float32 and observations.shape == (5, single.
                                                                         observation_space.shape[0])
    assert rewards.dtype == np.float64 and terminated.dtype == truncated.dtype == np.bool_
    assert set(infos["variables"]) >= {"turn", "pr", "_turn", "_pr"}
    native.close()


@pytest.mark.parametrize("num_envs", [0, -2, 2.5, "4", True, None])
def test_a_bad_num_envs_is_named(num_envs):
    with pytest.raises(ValueError, match="num_envs must be a positive integer"):
        HoseDeployVectorEnv(num_envs)


def test_bad_actions_autoreset_modes_and_seeds_are_named():
    native = HoseDeployVectorEnv(3)
    native.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(num_envs,\) = \(3,\)"):
        native.step(np.zeros((3, 1), dtype=int))
    with pytest.raises(ValueError, match=r"actions must have shape"):
        native.step([0, 1])
    with pytest.raises(ValueError, match=r"actions must be integers in \[0, 4\)"):
        native.step(np.array([0, 4, 1]))
    with pytest.raises(ValueError, match=r"actions must be integers"):
        native.step(np.array([0.0, 1.0, 2.0]))
    with pytest.raises(ValueError, match="autoreset_mode must be one of"):
        HoseDeployVectorEnv(2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="seed must be None, an int or a list of num_envs=3"):
        native.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="reset_mask"):
        native.reset(options={"reset_mask": np.zeros(3, dtype=bool)})


def test_disabled_autoreset_refuses_to_step_an_ended_task():
    native = HoseDeployVectorEnv(2, autoreset_mode="Disabled")
    native.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(50):
        ended = native.step(rng.integers(4, size=2))
        if (ended[2] | ended[3]).any():
            break
    with pytest.raises(ValueError, match="reset it"):
        native.step(np.zeros(2, dtype=int))
    mask = ended[2] | ended[3]
    native.reset(options={"reset_mask": mask})
    native.step(np.zeros(2, dtype=int))


def _hoses(count, layout=(0.5, 1.0)):
    solver = SolverParams(dt=0.5, friction="implicit", newton_tol=1e-4, n_quad=2, max_strain=0.2)
    return [Hose.straight(HoseParams(), solver, angle=0.3 * k, robot_knots=layout)
            for k in range(count)]


def test_a_batched_drive_is_each_hoses_drive_bit_for_bit():
    batched, alone = _hoses(4), _hoses(4)
    batch = HoseBatch(batched, max_steps=4)
    rng = np.random.default_rng(0)
    failures = 0
    for _ in range(3):
        requests = []
        for k, hose in enumerate(alone):
            positions = hose.targets[2:].reshape(2, 2) + rng.normal(0, 0.05, (2, 2))
            requests.append((k, positions, 1.0, 2 + k % 2))
        # an impossible pull on hose 1: it fails as its own drive does
        requests[1] = (1, requests[1][1] + np.array([[3.0, 0.0], [0.0, 0.0]]), 1.0, 2)
        outcomes = batch.drive(requests[::-1])[::-1]
        for (k, positions, duration, n_steps), outcome in zip(requests, outcomes, strict=True):
            try:
                expected = alone[k].drive(positions, duration, n_steps)
            except SimulationError as error:
                assert isinstance(outcome, type(error)) and str(outcome) == str(error)
                failures += 1
            else:
                assert np.array_equal(outcome, expected)
            for name in ("control_points", "velocities", "targets"):
                assert np.array_equal(getattr(batched[k], name), getattr(alone[k], name))
            assert batched[k].time == alone[k].time
    assert 3 <= failures < 12  # hose 1 fails every time, most others move
    batched[0].undo_drive()
    alone[0].undo_drive()
    assert np.array_equal(batched[0].control_points, alone[0].control_points)


def test_a_batch_needs_one_layout():
    with pytest.raises(ValueError, match="hoses must share one layout"):
        HoseBatch(_hoses(1) + _hoses(1, layout=(1.0,)), max_steps=2)
    with pytest.raises(ValueError, match="hoses must be a non-empty sequence"):
        HoseBatch([], max_steps=2)
    with pytest.raises(ValueError, match="max_steps must be a positive integer"):
        HoseBatch(_hoses(1), max_steps=0)


def _sb3():
    return pytest.importorskip("stable_baselines3")


@pytest.mark.parametrize("observation", ["hose", "onehot"])
def test_the_sb3_adapter_steps_as_sb3s_own_vector_env(observation):
    _sb3()
    from stable_baselines3.common.vec_env import DummyVecEnv

    from hosekit.ch6.deep import DeepRun

    run = DeepRun(task=TaskConfig.for_reading("physical"), observation=observation, n_envs=3)
    ours = run.make_vec_env().venv  # without VecMonitor's episode records
    theirs = DummyVecEnv([run.make_env for _ in range(3)])
    assert ours.observation_space == theirs.observation_space
    ours.seed(4)
    theirs.seed(4)
    assert np.array_equal(ours.reset(), theirs.reset())
    rng = np.random.default_rng(0)
    dones = 0
    for _ in range(25):
        actions = rng.integers(4, size=3)
        ours.step_async(actions)
        theirs.step_async(actions)
        a, b = ours.step_wait(), theirs.step_wait()
        for x, y in zip(a[:3], b[:3], strict=True):
            assert x.dtype == y.dtype and np.array_equal(x, y)
        assert data_equivalence(a[3], b[3], exact=True)
        dones += int(a[2].sum())
    assert dones > 0


def test_the_sb3_adapter_needs_same_step_autoreset():
    _sb3()
    from hosekit.deploy.sb3 import HoseSB3VecEnv

    with pytest.raises(ValueError, match="autoreset_mode=AutoresetMode.SAME_STEP"):
        HoseSB3VecEnv(HoseDeployVectorEnv(2))


def test_a_deep_run_trains_on_a_native_batch_and_one_task_stays_the_default():
    _sb3()
    from hosekit.ch6.deep import DeepRun, deep_job
    from hosekit.sweeps import canonical

    assert DeepRun().n_envs == 1
    assert "n_envs=1)" in canonical(DeepRun()) and "n_envs=4)" in canonical(DeepRun(n_envs=4))
    with pytest.raises(ValueError, match="n_envs must divide PPO's rollout"):
        DeepRun(algorithm="ppo", n_envs=3)
    run = DeepRun(algorithm="ppo", n_envs=4, total_steps=600, test_every=600,
                  n_curve_tests=2, n_validation=3)
    result = deep_job(run, np.random.default_rng(0))
    assert result["env_steps"] >= 600 and result["episodes"] > 0


def test_threads_are_checked_and_leave_numbas_setting_as_it_was():
    import numba

    with pytest.raises(ValueError, match="threads must be None or an integer in"):
        HoseBatch(_hoses(1), max_steps=2, threads=0)
    before = numba.get_num_threads()
    native = HoseDeployVectorEnv(2, threads=1)
    native.reset(seed=0)
    native.step(np.zeros(2, dtype=int))
    assert numba.get_num_threads() == before


def test_tasks_shared_out_over_worker_processes_step_as_single_environments():
    env_id, kind = TASKS["team"]
    config = kind.for_reading("thesis")
    native = gym.make_vec(env_id, num_envs=5, vectorization_mode="vector_entry_point",
                          config=config, observation="hose", workers=2)
    singles = gym.vector.SyncVectorEnv([lambda: gym.make(env_id, config=config,
                                                         observation="hose")] * 5)
    try:
        assert native.unwrapped.envs is None
        assert data_equivalence(native.reset(seed=[1, 2, 3, 4, 5]),
                                singles.reset(seed=[1, 2, 3, 4, 5]), exact=True)
        rng = np.random.default_rng(1)
        for _ in range(15):
            actions = rng.integers(5, size=5)
            assert data_equivalence(native.step(actions), singles.step(actions), exact=True)
        states = native.get_attr("state")
        assert states == tuple(env.unwrapped.state for env in singles.envs)
        native.set_attr("steps", 0)
        assert native.get_attr("steps") == (0,) * 5
        with pytest.raises(ValueError, match="workers must be an integer in"):
            HoseTeamVectorEnv(2, workers=3)
    finally:
        native.close()
