"""The hose-deployment tasks as native vector environments: a batch of tasks stepped at once,
their GEDS moves made in one compiled call (thesis §5.3–5.8 for the tasks, §2.3 for the hose).

``gymnasium.make_vec("hosekit/HoseDeploy-v0", num_envs=N,
vectorization_mode="vector_entry_point")`` returns a :class:`HoseDeployVectorEnv` (and
``"hosekit/HoseDeployTeam-v0"`` a :class:`HoseTeamVectorEnv`); further keywords are the single
environment's (``observation``, ``cell_size``, ``reward_code``, ...) and ``autoreset_mode``.

Each of the ``N`` tasks is a single environment (:class:`~hosekit.deploy.env.HoseDeployEnv`
or :class:`~hosekit.deploy.team.HoseTeamEnv`) with its own hose, robots, goal, step counter
and random stream. A step runs every task's step *plan* (see :mod:`hosekit.deploy.base`): the
per-task logic in Python up to its GEDS move, then the moves of all tasks in one call of
:class:`hosekit.geds.batch.HoseBatch` (spread over numba's threads), then the rest of each
step; a reset that must lay Algorithm 5.1's hose again asks for another round. The tasks run
the code of the single environment, so ``N`` tasks in one batch give, step by step, the
observations, rewards, ends and infos of ``N`` single environments with the same seeds and
actions (``tests/test_vector_env.py``).

The semantics are Gymnasium 1.x's (those of ``gymnasium.vector.SyncVectorEnv``): the
``autoreset_mode`` (``NEXT_STEP``, the default, ``SAME_STEP`` or ``DISABLED``), ``info``
stacked with a ``_key`` mask per key, ``reset(seed=s)`` seeding task ``i`` with ``s + i`` (or
a list, one seed per task) and ``options={"reset_mask": mask}`` resetting some tasks only.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space, create_empty_array

from hosekit.deploy.base import HoseTaskEnv
from hosekit.deploy.env import HoseDeployEnv
from hosekit.deploy.team import HoseTeamEnv
from hosekit.geds import Hose, SimulationError
from hosekit.geds.batch import HoseBatch

STACK_BY_KEY = 4
"""From this many infos on, :meth:`HoseVectorEnv._stacked` builds each key's array at once
(measured: about 2x faster than Gymnasium's one-info-at-a-time stacking at 16 tasks, 2x slower
at one)."""

AUTORESET_MODES = tuple(mode.value for mode in AutoresetMode)
"""The autoreset modes a vector environment takes (Gymnasium's ``AutoresetMode`` values)."""


def _autoreset_mode(mode) -> AutoresetMode:
    """``mode`` (an ``AutoresetMode`` or its value) as an ``AutoresetMode``; ``ValueError``
    naming the allowed values otherwise."""
    try:
        return AutoresetMode(mode)
    except ValueError:
        raise ValueError(f"autoreset_mode must be one of {AUTORESET_MODES} (gymnasium.vector."
                         f"AutoresetMode), got {mode!r}") from None


def _kind(value) -> str:
    """How ``VectorEnv._add_info`` stacks ``value``: "dict", "number", "array" or "object"."""
    if isinstance(value, dict):
        return "dict"
    if type(value) in (int, float, bool) or issubclass(type(value), np.number):
        return "number"
    return "array" if isinstance(value, np.ndarray) else "object"


class HoseVectorEnv(gym.vector.VectorEnv):
    """A batch of ``num_envs`` hose-deployment tasks of one kind (:attr:`env_class`) stepped
    together; see the module's docstring. ``num_envs`` is a positive integer,
    ``autoreset_mode`` one of :data:`AUTORESET_MODES`, ``threads`` the numba threads the GEDS
    moves are spread over (default 1; None: numba's setting, ``numba.get_num_threads()``),
    ``workers`` the processes the tasks are shared out over (default 1: all in this process;
    ``k`` > 1 starts ``k`` worker processes, each a batch of its block of tasks on
    ``threads`` threads, so that the tasks' Python runs in parallel too; the results are the
    same); the other keywords build each task as the single environment takes
    them. ``envs`` holds the tasks (``envs[i].state`` is task ``i``'s tabular state), or is
    None when they live in workers (:meth:`get_attr` and :meth:`call` reach them there)."""

    env_class: type[HoseTaskEnv] = HoseTaskEnv

    def __init__(self, num_envs: int = 1, *, autoreset_mode=AutoresetMode.NEXT_STEP,
                 threads: int | None = 1, workers: int = 1,
                 max_episode_steps: int | None = None, **env_kwargs):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) \
                or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if isinstance(workers, bool) or not isinstance(workers, int | np.integer) \
                or not 1 <= workers <= num_envs:
            raise ValueError(f"workers must be an integer in [1, num_envs={num_envs}], got "
                             f"{workers!r}")
        if max_episode_steps is not None:
            raise ValueError("max_episode_steps is not taken by the hose tasks: their episodes "
                             f"end at the task's max_steps, got {max_episode_steps!r}")
        self.num_envs = int(num_envs)
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self._workers = None
        if workers > 1:  # the tasks live in the workers; one here gives the spaces
            self.envs = None
            first = self.env_class(**env_kwargs)
            self._workers = _Workers(type(self), self.num_envs, int(workers),
                                     self.autoreset_mode, threads, env_kwargs)
        else:
            self.envs = [self.env_class(**env_kwargs) for _ in range(self.num_envs)]
            first = self.envs[0]
        self._actions_named = ", ".join(first.actions)
        self.metadata = {**first.metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = first.render_mode
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._n_actions = int(self.single_action_space.n)
        self._batch = None
        if self.envs and all(isinstance(env.hose, Hose) for env in self.envs):  # GEDS
            steps = max(max(env._n_move_steps, env._n_settle_steps) for env in self.envs)
            self._batch = HoseBatch([env.hose for env in self.envs], steps, threads)
        self._observations = create_empty_array(self.single_observation_space, self.num_envs)
        self._rewards = np.zeros(self.num_envs)
        self._terminations = np.zeros(self.num_envs, dtype=np.bool_)
        self._truncations = np.zeros(self.num_envs, dtype=np.bool_)
        self._autoreset_envs = np.zeros(self.num_envs, dtype=np.bool_)

    # ------------------------------------------------------------------ plans
    def _run_plans(self, plans: dict[int, object]) -> dict:
        """Run the plans of several tasks (``{task: plan}``) side by side; each round makes
        the GEDS moves they ask for in one batched call. Returns ``{task: its plan's
        value}``."""
        values, pending = {}, {}
        for i, plan in plans.items():
            try:
                pending[i] = next(plan)
            except StopIteration as stop:
                values[i] = stop.value
        while pending:
            requests = [(i, *request) for i, request in pending.items()]
            outcomes = self._drive(requests)
            pending = {}
            for (i, *_), outcome in zip(requests, outcomes, strict=True):
                try:
                    pending[i] = plans[i].send(outcome)
                except StopIteration as stop:
                    values[i] = stop.value
        return values

    def _drive(self, requests) -> list:
        """The outcome (forces or the ``SimulationError``) of each ``(task, robot_positions,
        duration, n_steps)`` drive request, as ``envs[task].hose.drive`` gives it."""
        if self._batch is not None and len(requests) > 1:
            return self._batch.drive(requests)
        outcomes = []
        for i, positions, duration, n_steps in requests:  # one move, or the simple model
            try:
                outcomes.append(self.envs[i].hose.drive(positions, duration, n_steps))
            except SimulationError as error:
                outcomes.append(error)
        return outcomes

    def _same_step_plan(self, env: HoseTaskEnv, action: int):
        """A step and, if it ends the episode, the reset after it (``SAME_STEP``):
        ``(observation, reward, terminated, truncated, info, final or None)``, ``final``
        being ``{"final_obs": ..., "final_info": ...}`` of the step."""
        observation, reward, terminated, truncated, info = yield from env._step_plan(action)
        if not (terminated or truncated):
            return observation, reward, terminated, truncated, info, None
        final = {"final_obs": observation, "final_info": info}
        observation, info = yield from env._reset_plan()
        return observation, reward, terminated, truncated, info, final

    def _stacked(self, entries) -> dict:
        """The infos ``[(task, info), ...]`` (tasks in increasing order) stacked as Gymnasium's
        ``VectorEnv._add_info`` stacks them one by one: a value array and a ``_key`` mask per
        key, nested dictionaries stacked in turn, ``final_obs`` an object array. Built a key
        at a time (one array per key, not one lookup per task and key); a key whose values
        are not all of one type, and fewer than :data:`STACK_BY_KEY` infos (where one at a
        time is faster), are left to ``_add_info``."""
        n = self.num_envs
        if len(entries) < STACK_BY_KEY:
            return self._added(entries)
        columns: dict[str, list] = {}
        for i, info in entries:
            for key, value in info.items():
                columns.setdefault(key, []).append((i, value))
        infos: dict = {}
        for key, items in columns.items():
            first = items[0][1]
            kind = type(first)
            if any(type(value) is not kind for _, value in items):
                return self._added(entries)
            every = len(items) == n  # each task once, in order
            stack = "object" if key == "final_obs" else _kind(first)
            if stack == "dict":
                array = self._stacked(items)
            elif stack == "number" and every:
                array = np.array([value for _, value in items], dtype=kind)
            else:
                if stack == "number":
                    array = np.zeros(n, dtype=kind)
                elif stack == "array":
                    array = np.zeros((n, *first.shape), dtype=first.dtype)
                else:
                    array = np.empty(n, dtype=object)
                for i, value in items:
                    array[i] = value
            if every:
                mask = np.ones(n, dtype=np.bool_)
            else:
                mask = np.zeros(n, dtype=np.bool_)
                mask[[i for i, _ in items]] = True
            infos[key], infos[f"_{key}"] = array, mask
        return infos

    def _added(self, entries) -> dict:
        infos: dict = {}
        for i, info in entries:
            infos = self._add_info(infos, info, i)
        return infos

    # ------------------------------------------------------------------ Gymnasium API
    def _seeds(self, seed) -> list:
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed must be None, an int or a list of num_envs={self.num_envs}"
                             f" seeds, got a list of {len(seeds)}")
        return seeds

    def _reset_mask(self, options: dict | None) -> np.ndarray:
        """The tasks a reset resets: ``options["reset_mask"]`` (removed from ``options``) or
        all of them."""
        if options is None or "reset_mask" not in options:
            return np.ones(self.num_envs, dtype=np.bool_)
        mask = options.pop("reset_mask")
        if not isinstance(mask, np.ndarray) or mask.shape != (self.num_envs,) \
                or mask.dtype != np.bool_ or not mask.any():
            raise ValueError(f"options['reset_mask'] must be a bool numpy array of shape "
                             f"({self.num_envs},) with at least one True, got {mask!r}")
        return mask

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        """Reset the tasks (those of ``options["reset_mask"]``, default all): task ``i`` with
        ``seed + i`` if ``seed`` is an int, ``seed[i]`` if it is a list, else unseeded.
        Returns the stacked observations and infos."""
        seeds = self._seeds(seed)
        mask = self._reset_mask(options)
        if self._workers is not None:
            values = self._workers.reset(seeds, mask, options)
        else:
            values = self._reset_tasks(seeds, mask, options)
        entries = []
        for i in sorted(values):
            observation, info = values[i]
            self._observations[i] = observation
            entries.append((i, info))
        return self._observations.copy(), self._stacked(entries)

    def _reset_tasks(self, seeds: list, mask: np.ndarray, options: dict | None) -> dict:
        """Reset this process's tasks of ``mask`` with their ``seeds``: ``{task:
        (observation, info)}``."""
        chosen = [int(i) for i in np.flatnonzero(mask)]
        values = self._run_plans({i: self.envs[i]._reset_plan(seeds[i], options)
                                  for i in chosen})
        self._terminations[mask] = False
        self._truncations[mask] = False
        self._autoreset_envs[mask] = False
        return values

    def _checked_actions(self, actions) -> list[int]:
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,):
            raise ValueError(f"actions must have shape (num_envs,) = ({self.num_envs},), got "
                             f"shape {actions.shape}")
        if not np.issubdtype(actions.dtype, np.integer) or actions.min() < 0 \
                or actions.max() >= self._n_actions:
            raise ValueError(f"actions must be integers in [0, {self._n_actions}) "
                             f"({self._actions_named}), got {actions.tolist()!r}")
        return actions.tolist()

    def step_tasks(self, actions) -> list[tuple]:
        """:meth:`step` task by task, unstacked: per task ``(observation, reward, terminated,
        truncated, info, final)``, ``final`` being ``{"final_obs": ..., "final_info": ...}``
        of a step that ended and was reset in it (``SAME_STEP``, ``info`` then the reset's),
        else None; a ``NEXT_STEP`` reset gives reward 0 and no end."""
        actions = self._checked_actions(actions)
        if self._workers is not None:
            results = self._workers.step(actions)
        else:
            results = self._step_tasks(actions)
        for i, value in enumerate(results):
            self._terminations[i] = value[2]
            self._truncations[i] = value[3]
        np.logical_or(self._terminations, self._truncations, out=self._autoreset_envs)
        return results

    def _step_tasks(self, actions: list[int]) -> list[tuple]:
        """:meth:`step_tasks` of this process's tasks, on checked actions."""
        mode = self.autoreset_mode
        plans = {}
        for i, (env, action) in enumerate(zip(self.envs, actions, strict=True)):
            if mode == AutoresetMode.NEXT_STEP and self._autoreset_envs[i]:
                plans[i] = env._reset_plan()
            elif mode == AutoresetMode.SAME_STEP:
                plans[i] = self._same_step_plan(env, action)
            else:
                if mode == AutoresetMode.DISABLED and self._autoreset_envs[i]:
                    raise ValueError(f"task {i} ended and autoreset_mode is DISABLED: reset it "
                                     "(options={'reset_mask': ...}) before stepping it")
                plans[i] = env._step_plan(action)
        values = self._run_plans(plans)
        results = []
        for i in range(self.num_envs):
            value = values[i]
            if len(value) == 2:  # a NEXT_STEP reset
                value = (value[0], 0.0, False, False, value[1], None)
            elif len(value) == 5:
                value = (*value, None)
            results.append(value)
            self._autoreset_envs[i] = value[2] or value[3]
        return results

    def step(self, actions):
        """Step every task with its action (an integer array of shape ``(num_envs,)``);
        returns the stacked observations, rewards, terminations, truncations and infos, as
        ``SyncVectorEnv`` does in the same ``autoreset_mode``."""
        entries = []
        for i, (observation, reward, _, _, info, final) in enumerate(self.step_tasks(actions)):
            self._observations[i] = observation
            self._rewards[i] = reward
            if final is not None:
                entries.append((i, final))
            entries.append((i, info))
        return (self._observations.copy(), self._rewards.copy(), self._terminations.copy(),
                self._truncations.copy(), self._stacked(entries))

    def render(self):
        """Each task's :meth:`render` (``render_mode="rgb_array"``), as a tuple."""
        if self.render_mode is None:
            return None
        return self.call("render")

    def close_extras(self, **kwargs) -> None:
        if self._workers is not None:
            self._workers.close()
            self._workers = None

    def call(self, name: str, *args, **kwargs) -> tuple:
        """Each task's attribute ``name``, called with the arguments if it is callable."""
        if self._workers is not None:
            return self._workers.gather("call", (name, args, kwargs))
        results = []
        for env in self.envs:
            value = getattr(env, name)
            results.append(value(*args, **kwargs) if callable(value) else value)
        return tuple(results)

    def get_attr(self, name: str) -> tuple:
        """Each task's attribute ``name``."""
        if self._workers is not None:
            return self._workers.gather("get_attr", name)
        return tuple(getattr(env, name) for env in self.envs)

    def set_attr(self, name: str, values) -> None:
        """Set attribute ``name`` of each task to ``values[i]`` (or all to one value)."""
        if not isinstance(values, list | tuple):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"values must hold num_envs={self.num_envs} values, got "
                             f"{len(values)}")
        if self._workers is not None:
            self._workers.scatter("set_attr", name, list(values))
            return
        for env, value in zip(self.envs, values, strict=True):
            setattr(env, name, value)


def _serve(pipe, vector_class, num_envs, autoreset_mode, threads, env_kwargs) -> None:
    """A worker process: its share of the tasks, as a vector environment in this process,
    answering :class:`_Workers`' commands until ``close``."""
    tasks = vector_class(num_envs, autoreset_mode=autoreset_mode, threads=threads,
                         **env_kwargs)
    commands = {"reset": lambda payload: tasks._reset_tasks(*payload),
                "step": tasks._step_tasks,
                "call": lambda payload: tasks.call(payload[0], *payload[1], **payload[2]),
                "get_attr": tasks.get_attr,
                "set_attr": lambda payload: tasks.set_attr(*payload)}
    while True:
        command, payload = pipe.recv()
        if command == "close":
            pipe.close()
            return
        try:
            pipe.send((True, commands[command](payload)))
        except Exception as error:  # raised again in the main process
            pipe.send((False, error))


class _Workers:
    """The tasks of a vector environment shared out over ``workers`` processes (started by
    ``spawn``: safe beside numba's and PyTorch's threads), each holding a contiguous block of
    them as an in-process vector environment with ``threads`` numba threads."""

    def __init__(self, vector_class, num_envs: int, workers: int, autoreset_mode, threads,
                 env_kwargs: dict):
        import multiprocessing

        context = multiprocessing.get_context("spawn")
        self.blocks = [block.tolist() for block in np.array_split(np.arange(num_envs), workers)]
        self.pipes, self.processes = [], []
        for block in self.blocks:
            mine, theirs = context.Pipe()
            process = context.Process(target=_serve, daemon=True, args=(
                theirs, vector_class, len(block), autoreset_mode, threads, env_kwargs))
            process.start()
            theirs.close()
            self.pipes.append(mine)
            self.processes.append(process)

    def _ask(self, command: str, payloads) -> list:
        for pipe, payload in zip(self.pipes, payloads, strict=True):
            pipe.send((command, payload))
        answers = [pipe.recv() for pipe in self.pipes]
        for ok, value in answers:
            if not ok:
                raise value
        return [value for _, value in answers]

    def reset(self, seeds: list, mask: np.ndarray, options) -> dict:
        payloads = [([seeds[i] for i in block], mask[block], options) for block in self.blocks]
        values = {}
        for block, answer in zip(self.blocks, self._ask("reset", payloads), strict=True):
            values.update({block[k]: value for k, value in answer.items()})
        return values

    def step(self, actions: list[int]) -> list[tuple]:
        answers = self._ask("step", [[actions[i] for i in block] for block in self.blocks])
        return [value for answer in answers for value in answer]

    def gather(self, command: str, payload) -> tuple:
        answers = self._ask(command, [payload] * len(self.pipes))
        return tuple(value for answer in answers for value in answer)

    def scatter(self, command: str, name: str, values: list) -> None:
        self._ask(command, [(name, [values[i] for i in block]) for block in self.blocks])

    def close(self) -> None:
        for pipe in self.pipes:
            pipe.send(("close", None))
            pipe.close()
        for process in self.processes:
            process.join(timeout=10)


class HoseDeployVectorEnv(HoseVectorEnv):
    """``num_envs`` single-robot tasks (:class:`~hosekit.deploy.env.HoseDeployEnv`, thesis
    §5.3–5.6) in one batch: ``gymnasium.make_vec("hosekit/HoseDeploy-v0", num_envs,
    vectorization_mode="vector_entry_point", **task_keywords)``."""

    env_class = HoseDeployEnv


class HoseTeamVectorEnv(HoseVectorEnv):
    """``num_envs`` team tasks (:class:`~hosekit.deploy.team.HoseTeamEnv`, thesis §5.8–5.9)
    in one batch: ``gymnasium.make_vec("hosekit/HoseDeployTeam-v0", num_envs,
    vectorization_mode="vector_entry_point", **task_keywords)``."""

    env_class = HoseTeamEnv


__all__ = ["AUTORESET_MODES", "HoseDeployVectorEnv", "HoseTeamVectorEnv", "HoseVectorEnv"]
