"""A native hose vector environment (:mod:`hosekit.deploy.vector`) as Stable-Baselines3's
``VecEnv``, so that its algorithms step the whole batch in one call.

Needs the optional extra ``hosekit[deep]`` (``make deep``); importing this module imports
Stable-Baselines3. SB3's ``VecEnv`` resets an ended environment in the step that ended it
and keeps its last observation in ``info["terminal_observation"]``, and says in
``info["TimeLimit.truncated"]`` whether the step limit (not the task) ended it: the vector
environment must therefore run with ``autoreset_mode=SAME_STEP``. Per task the infos, rewards
and observations are those of SB3's ``DummyVecEnv`` over the single environments.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from hosekit.deploy.vector import HoseVectorEnv


class HoseSB3VecEnv(VecEnv):
    """Stable-Baselines3's ``VecEnv`` over ``vector_env`` (a :class:`~hosekit.deploy.vector.
    HoseVectorEnv` in ``SAME_STEP`` mode).

    ``observation`` optionally maps one task's observation to what the network sees, in
    ``observation_space`` (default: the task's own observation and space), as an observation
    wrapper of each single environment would.
    """

    def __init__(self, vector_env: HoseVectorEnv,
                 observation: Callable[[object], np.ndarray] | None = None,
                 observation_space: spaces.Space | None = None):
        if not isinstance(vector_env, HoseVectorEnv):
            raise ValueError(f"vector_env must be a HoseVectorEnv, got "
                             f"{type(vector_env).__name__}")
        if vector_env.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError("vector_env must reset an ended task in the same step, as SB3's "
                             "VecEnv does: build it with autoreset_mode=AutoresetMode.SAME_STEP,"
                             f" got {vector_env.autoreset_mode}")
        if (observation is None) != (observation_space is None):
            raise ValueError("observation and observation_space go together: give both or "
                             "neither")
        self.venv = vector_env
        self._observation = observation or (lambda value: value)
        space = observation_space or vector_env.single_observation_space
        self._actions = None
        super().__init__(vector_env.num_envs, space, vector_env.single_action_space)

    def _stacked(self, observations) -> np.ndarray:
        return np.array([self._observation(value) for value in observations],
                        dtype=self.observation_space.dtype)

    def reset(self):
        seeds = list(self._seeds)
        observations, _ = self.venv.reset(seed=seeds)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return self._stacked(observations)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self):
        results = self.venv.step_tasks(self._actions)
        infos = []
        for i, (_, _, terminated, truncated, info, final) in enumerate(results):
            if final is not None:  # ended, and reset in this step
                self.reset_infos[i] = info
                info = dict(final["final_info"])
                info["TimeLimit.truncated"] = truncated and not terminated
                info["terminal_observation"] = self._stacked([final["final_obs"]])[0]
            else:
                info = dict(info)
                info["TimeLimit.truncated"] = truncated and not terminated
            infos.append(info)
        observations = self._stacked([result[0] for result in results])
        rewards = np.array([result[1] for result in results], dtype=np.float32)
        dones = np.array([result[2] or result[3] for result in results], dtype=bool)
        return observations, rewards, dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices=None) -> list:
        values = self.venv.get_attr(attr_name)
        return [values[i] for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        values = list(self.venv.get_attr(attr_name))
        for i in self._get_indices(indices):
            values[i] = value
        self.venv.set_attr(attr_name, values)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        values = self.venv.call(method_name, *method_args, **method_kwargs)
        return [values[i] for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> list:
        return list(self.venv.render() or [None] * self.num_envs)


__all__ = ["HoseSB3VecEnv"]
