"""Tabular reinforcement-learning agents of thesis chapter 4: Q-learning, Dyna-Q, TRQ-learning.

One small interface, :class:`TabularAgent`, with three algorithms:

- :class:`QLearning`, Algorithm 4.1, update eq. (4.3): every step calls the simulator.
- :class:`DynaQ`, Algorithm 4.2: every step calls the simulator, records Model(s, a) = (s', r)
  and then performs ``planning_steps`` (N) extra updates on randomly drawn observed pairs.
- :class:`TRQLearning`, Algorithm 4.3, update eq. (4.4): stores T(s, a) = s' and R(s, a) = r the
  first time (s, a) is executed and afterwards reads them instead of calling the simulator.

Action selection is ε-greedy or softmax/Boltzmann (eq. 4.2), see :class:`AgentSettings`.

Environments
------------
Any object with Gymnasium's ``reset(*, seed)`` / ``step(action)`` API whose
``observation_space`` and ``action_space`` are ``gymnasium.spaces.Discrete`` (starting at 0)
trains: the toy-text environments, and the hose-deployment task of chapter 5. The agent owns
the episode step limit (``AgentSettings.max_steps``); an environment's own truncation also ends
an episode (for TRQ keep ``max_steps`` within the environment's own limit: steps served from
the tables do not advance the environment's step counter). Each training episode resets the
environment with a seed drawn from the agent's generator; :meth:`TabularAgent.evaluate` resets
from a separate seed stream.

TRQ-learning needs two more things from an environment (thesis §4.6, §5.6):

1. **Determinism.** TRQ assumes s' = T(s, a) is a function. The agent takes the answer from, in
   order: the ``deterministic=`` argument of :meth:`TabularAgent.train`; an attribute
   ``env.unwrapped.deterministic``; for toy-text environments, the transition table ``P`` (every
   entry one outcome). If none answers, or the answer is ``False``, training raises
   ``ValueError``; passing ``deterministic=True`` accepts the assumption knowingly (as the thesis
   does for the discretised hose task, whose discrete state does not fix the physical one).
2. **A jump.** While TRQ serves steps from its tables the simulator does not move, so at the next
   cache miss it sits in an older state than the agent. Before executing the missing (s, a) the
   agent puts the simulator into state s with, in order: the ``restore_state=`` callable given to
   :meth:`TabularAgent.train` (called as ``restore_state(env, s)``); a method
   ``env.unwrapped.restore_state(s)``; for toy-text environments, setting ``env.unwrapped.s``;
   otherwise **replay**: reset with the episode's seed and re-execute the episode's actions so
   far (deterministic, but it costs simulator calls, counted in ``replay_steps``).

   The chapter 5 task should implement ``restore_state(s)`` by loading a stored representative
   physical configuration of discrete state s (for instance the first hose configuration
   observed in s, kept in a dict by the task). Every state the agent asks for has been observed
   by the simulator before (as a reset state or as the result of a real step), so a
   representative always exists. Restores are counted in ``AgentCounters.restores``.

Counting and timing
-------------------
:class:`AgentCounters` counts simulator steps, resets, cache hits, restores, replays, Q updates
and Dyna planning updates, and the wall time spent in training episodes; the per-episode record
is :meth:`TabularAgent.history`. These are the measured quantities of the comparison of §4.7.

Files
-----
:meth:`TabularAgent.save` writes one ``.npz`` file with the Q-table, the model tables, the
settings, the counters, the history and the generator state; :meth:`TabularAgent.load` restores
an identical agent (training resumes bit for bit). ``train(..., checkpoint_path=...)`` writes
such a file every ``checkpoint_every`` episodes and resumes from it when it exists.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from hosekit import validate
from hosekit.agents import kernels

FILE_FORMAT = "hosekit.agents/1"
POLICIES = {"epsilon_greedy": kernels.EPSILON_GREEDY, "softmax": kernels.SOFTMAX}
_MIN_UNIFORMS = 1 << 16
_HISTORY_COLUMNS = ("return", "length", "env_steps", "cache_hits", "planning_updates",
                    "restores", "wall_time_s")


@dataclass(frozen=True)
class AgentSettings:
    """Learning parameters shared by the three algorithms (validated on construction)."""

    alpha: float = 0.5
    """Step size α of eq. (4.3), dimensionless, in (0, 1]; thesis §4.4 (value: our choice)."""
    gamma: float = 0.9
    """Discount rate γ of eq. (4.3), dimensionless, in [0, 1]; thesis §4.3 (value: our choice)."""
    policy: str = "epsilon_greedy"
    """Action selection, "epsilon_greedy" or "softmax" (eq. 4.2); thesis §4.3 (§5.6: ε-greedy)."""
    epsilon: float = 0.2
    """Exploration probability ε of ε-greedy, in [0, 1]; thesis §5.6 (ε = 0.2)."""
    tau: float = 1.0
    """Softmax temperature τ of eq. (4.2), in reward units, > 0; thesis §4.3 (value: our choice)."""
    planning_steps: int = 10
    """Dyna-Q planning updates N per real step, ≥ 0 (Dyna-Q only); thesis §4.5 (N: our choice)."""
    q_init: float = 0.0
    """Initial value of every Q-table entry, reward units; our choice (Algorithm 4.1: arbitrary)."""
    max_steps: int = 100
    """Episode step limit, steps ≥ 1; our choice (thesis §5.6 uses 10 for the hose task)."""

    def __post_init__(self):
        validate.number("alpha", self.alpha, 0.0, 1.0, low_open=True)
        validate.number("gamma", self.gamma, 0.0, 1.0)
        validate.number("epsilon", self.epsilon, 0.0, 1.0)
        if self.policy not in POLICIES:
            raise ValueError(f"policy must be one of {sorted(POLICIES)}, got {self.policy!r}")
        if not _is_real(self.tau) or not self.tau > 0 or not math.isfinite(self.tau):
            raise ValueError(f"tau must be a finite number > 0, got {self.tau!r}")
        validate.integer("planning_steps", self.planning_steps, 0)
        validate.integer("max_steps", self.max_steps, 1)
        if not _is_real(self.q_init) or not math.isfinite(self.q_init):
            raise ValueError(f"q_init must be a finite number, got {self.q_init!r}")


@dataclass
class AgentCounters:
    """Cumulative work done by an agent while training (the measured side of thesis §4.7)."""

    episodes: int = 0
    """Training episodes completed."""
    env_steps: int = 0
    """Simulator ``step`` calls, including replays."""
    env_resets: int = 0
    """Simulator ``reset`` calls, including replays."""
    cache_hits: int = 0
    """TRQ steps served from T(s, a), R(s, a) without the simulator."""
    restores: int = 0
    """TRQ jumps of the simulator to the agent's state before a cache miss."""
    replay_steps: int = 0
    """Simulator steps spent replaying an episode because no restore hook exists."""
    q_updates: int = 0
    """Updates of eq. (4.3)/(4.4) from real or cached steps (planning excluded)."""
    planning_updates: int = 0
    """Dyna-Q planning updates (N per real step)."""
    wall_time_s: float = 0.0
    """Wall time spent inside training episodes, seconds."""

    @property
    def agent_steps(self) -> int:
        """Steps the agent took (real, excluding replays, plus cached)."""
        return self.env_steps - self.replay_steps + self.cache_hits

    @property
    def cache_fraction(self) -> float:
        """Fraction of the agent's steps served by the TRQ cache (0 for the other agents)."""
        return self.cache_hits / self.agent_steps if self.agent_steps else 0.0


@dataclass(frozen=True)
class Evaluation:
    """Result of greedy test episodes (no learning): one entry per episode."""

    returns: np.ndarray
    """Undiscounted sum of rewards of each test episode."""
    lengths: np.ndarray
    """Steps of each test episode."""
    terminated: np.ndarray
    """True where the episode ended in a terminal state (not by a step limit)."""
    initial_states: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    """Initial state of each test episode."""

    @property
    def mean_return(self) -> float:
        return float(np.mean(self.returns))

    @property
    def terminated_rate(self) -> float:
        return float(np.mean(self.terminated))


class TabularAgent:
    """A Q-table with an update rule; subclasses are the algorithms of thesis chapter 4.

    Parameters
    ----------
    n_states, n_actions
        Sizes of the ``Discrete`` observation and action spaces.
    settings
        :class:`AgentSettings`; defaults if omitted.
    rng
        ``numpy.random.Generator``, ``SeedSequence`` or int seed: the only source of randomness
        (action selection, planning draws, training reset seeds).
    """

    algorithm: ClassVar[str] = ""
    """Name stored in files."""

    def __init__(self, n_states: int, n_actions: int, settings: AgentSettings | None = None, *,
                 rng):
        validate.integer("n_states", n_states, 1)
        validate.integer("n_actions", n_actions, 1)
        settings = AgentSettings() if settings is None else settings
        if not isinstance(settings, AgentSettings):
            raise ValueError(f"settings must be an AgentSettings, got {type(settings).__name__}")
        self.settings = settings
        self.n_states = int(n_states)
        self.n_actions = int(n_actions)
        self.rng = _as_generator(rng)
        self.q = np.full((self.n_states, self.n_actions), float(settings.q_init))
        self.counters = AgentCounters()
        self._history = {name: [] for name in _HISTORY_COLUMNS}
        self._uniforms = np.empty(max(_MIN_UNIFORMS, 4 * settings.planning_steps + 64))
        self._cursor = np.zeros(1, dtype=np.int64)
        self._refill()
        self._allocate_model()

    @classmethod
    def for_env(cls, env, settings: AgentSettings | None = None, *, rng):
        """An agent sized for ``env``'s ``Discrete`` spaces."""
        n_states, n_actions = discrete_sizes(env)
        return cls(n_states, n_actions, settings, rng=rng)

    # ---- policies and values ------------------------------------------------------------
    def greedy_policy(self) -> np.ndarray:
        """argmax_a Q(s, a) for every state (first maximum), as int64."""
        policy = np.empty(self.n_states, dtype=np.int64)
        kernels.greedy_policy(self.q, policy)
        return policy

    def state_values(self) -> np.ndarray:
        """max_a Q(s, a) for every state."""
        return self.q.max(axis=1)

    def history(self) -> pd.DataFrame:
        """One row per training episode: return, length (agent steps), simulator steps, cache
        hits, planning updates, restores, wall time (s); plus cumulative columns."""
        frame = pd.DataFrame({name: np.asarray(values) for name, values in self._history.items()})
        frame.insert(0, "episode", np.arange(1, len(frame) + 1))
        frame["cum_env_steps"] = frame["env_steps"].cumsum()
        frame["cum_wall_time_s"] = frame["wall_time_s"].cumsum()
        return frame

    # ---- training -----------------------------------------------------------------------
    def train(self, env, n_episodes: int, *, deterministic: bool | None = None,
              restore_state=None, checkpoint_path=None, checkpoint_every: int = 100,
              progress: bool = True, keep_history: bool = True) -> pd.DataFrame:
        """Train for ``n_episodes`` more episodes on ``env``; return :meth:`history`.

        Parameters
        ----------
        env
            Gymnasium-style environment with ``Discrete`` spaces matching the Q-table.
        n_episodes
            Episodes to add to what this agent has done (≥ 0).
        deterministic, restore_state
            TRQ-learning only; see the module docstring.
        checkpoint_path
            If given, the agent is saved there every ``checkpoint_every`` episodes and at the
            end; if the file exists when ``train`` starts, the agent is first replaced by its
            content (same algorithm, sizes and settings required) and training resumes until the
            target episode count is reached.
        progress
            Show a ``tqdm`` progress bar.
        keep_history
            Record one row per episode in :meth:`history` (False for runs of millions of
            episodes: the counters still add up, the per-episode rows, about 200 bytes each in
            memory and in every checkpoint, are not kept).
        """
        validate.integer("n_episodes", n_episodes, 0)
        validate.integer("checkpoint_every", checkpoint_every, 1)
        _check_env(env, self.n_states, self.n_actions)
        target = self.counters.episodes + int(n_episodes)
        if checkpoint_path is not None:
            checkpoint_path = Path(checkpoint_path)
            if checkpoint_path.exists():
                self._resume_from(checkpoint_path, target)
        runner = self._episode_runner(env, deterministic, restore_state)
        start = self.counters.episodes
        bar = tqdm(total=target, initial=start, desc=self.algorithm, disable=not progress,
                   leave=False)
        for episode in range(start, target):
            tic = time.perf_counter()
            record = runner()
            record["wall_time_s"] = time.perf_counter() - tic
            self._log_episode(record, keep_history)
            bar.update(1)
            if checkpoint_path is not None and (episode + 1) % checkpoint_every == 0:
                self.save(checkpoint_path)
        bar.close()
        if checkpoint_path is not None:
            self.save(checkpoint_path)
        return self.history()

    def _episode_runner(self, env, deterministic, restore_state):
        """A zero-argument function that runs one training episode and returns its record."""
        return lambda: self._real_step_episode(env)

    def _real_step_episode(self, env) -> dict:
        """An episode in which every step calls the simulator (Algorithms 4.1 and 4.2)."""
        settings = self.settings
        policy = POLICIES[settings.policy]
        need = 2 + 2 * self._planning_per_step()
        state = self._reset(env)
        total_reward = 0.0
        steps = 0
        planned = 0
        while steps < settings.max_steps:
            if self._cursor[0] > self._uniforms.shape[0] - need:
                self._refill()
            action = kernels.select_action(self.q, state, policy, settings.epsilon,
                                           settings.tau, self._uniforms, self._cursor)
            next_state, reward, terminated, truncated = self._env_step(env, action)
            kernels.q_update(self.q, state, action, reward, next_state, terminated,
                             settings.alpha, settings.gamma)
            planned += self._after_real_step(state, action, reward, next_state, terminated)
            total_reward += reward
            steps += 1
            state = next_state
            if terminated or truncated:
                break
        self.counters.q_updates += steps
        return {"return": total_reward, "length": steps, "env_steps": steps, "cache_hits": 0,
                "planning_updates": planned, "restores": 0}

    def _planning_per_step(self) -> int:
        return 0

    def _after_real_step(self, state, action, reward, next_state, terminated) -> int:
        """Hook after each real step; returns the number of planning updates made."""
        return 0

    def _reset(self, env, seed=None) -> int:
        if seed is None:
            seed = self._episode_seed()
        observation, _ = env.reset(seed=seed)
        self.counters.env_resets += 1
        return int(observation)

    def _episode_seed(self) -> int:
        return int(self.rng.integers(0, 2**63 - 1))

    def _env_step(self, env, action):
        observation, reward, terminated, truncated, _ = env.step(int(action))
        self.counters.env_steps += 1
        return int(observation), float(reward), bool(terminated), bool(truncated)

    def _refill(self) -> None:
        self._uniforms[:] = self.rng.random(self._uniforms.shape[0])
        self._cursor[0] = 0

    def _log_episode(self, record: dict, keep: bool = True) -> None:
        if keep:
            for name in _HISTORY_COLUMNS:
                self._history[name].append(record[name])
        self.counters.episodes += 1
        self.counters.wall_time_s += record["wall_time_s"]
        self.counters.planning_updates += record["planning_updates"]

    # ---- evaluation ---------------------------------------------------------------------
    def evaluate(self, env, n_episodes: int, *, seed, max_steps: int | None = None,
                 progress: bool = False) -> Evaluation:
        """Greedy test episodes (argmax Q, no learning, no cache), counted nowhere.

        ``seed`` (int or ``SeedSequence``) seeds the test resets; give it a stream independent
        of the agent's (for instance ``SeedSequence(root).spawn(2)``), so that test initial
        states do not follow the training ones (thesis §5.3).
        """
        validate.integer("n_episodes", n_episodes, 1)
        _check_env(env, self.n_states, self.n_actions)
        max_steps = self.settings.max_steps if max_steps is None else max_steps
        validate.integer("max_steps", max_steps, 1)
        seeds = _as_generator(seed).integers(0, 2**63 - 1, size=n_episodes)
        policy = self.greedy_policy()
        returns = np.zeros(n_episodes)
        lengths = np.zeros(n_episodes, dtype=np.int64)
        terminated = np.zeros(n_episodes, dtype=bool)
        initial = np.zeros(n_episodes, dtype=np.int64)
        for i in tqdm(range(n_episodes), desc="evaluate", disable=not progress, leave=False):
            observation, _ = env.reset(seed=int(seeds[i]))
            state = initial[i] = int(observation)
            for _ in range(max_steps):
                observation, reward, term, trunc, _ = env.step(int(policy[state]))
                state = int(observation)
                returns[i] += float(reward)
                lengths[i] += 1
                if term or trunc:
                    terminated[i] = bool(term)
                    break
        return Evaluation(returns, lengths, terminated, initial)

    # ---- files --------------------------------------------------------------------------
    def save(self, path) -> Path:
        """Write the agent (tables, settings, counters, history, generator state) to ``.npz``.

        The file is replaced atomically, so an interrupted checkpoint never leaves a torn file.
        """
        path = Path(path)
        if path.suffix != ".npz":
            raise ValueError(f"path must end in .npz, got {str(path)!r}")
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {
            "format": np.array(FILE_FORMAT),
            "algorithm": np.array(self.algorithm),
            "settings": np.array(json.dumps(dataclasses.asdict(self.settings))),
            "counters": np.array(json.dumps(dataclasses.asdict(self.counters))),
            "rng_state": np.array(json.dumps(self.rng.bit_generator.state)),
            "rng_kind": np.array(type(self.rng.bit_generator).__name__),
            "q": self.q,
            "uniforms": self._uniforms,
            "cursor": self._cursor,
        }
        arrays.update({f"model_{name}": value for name, value in self._model_arrays().items()})
        arrays.update({f"history_{name}": np.asarray(values, dtype=float)
                       for name, values in self._history.items()})
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "wb") as handle:
            np.savez(handle, **arrays)
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path) -> TabularAgent:
        """Read an agent written by :meth:`save`; returns the stored algorithm's class.

        Called on a subclass, raises ``ValueError`` if the file holds another algorithm.
        """
        path = Path(path)
        if not path.exists():
            raise ValueError(f"path {str(path)!r} does not exist")
        with np.load(path, allow_pickle=False) as data:
            if "format" not in data or str(data["format"]) != FILE_FORMAT:
                raise ValueError(f"{path} is not a hosekit agent file ({FILE_FORMAT})")
            algorithm = str(data["algorithm"])
            if algorithm not in ALGORITHMS:
                raise ValueError(f"{path} holds unknown algorithm {algorithm!r}")
            kind = ALGORITHMS[algorithm]
            if cls is not TabularAgent and kind is not cls:
                raise ValueError(f"{path} holds a {algorithm} agent, not {cls.algorithm}")
            settings = AgentSettings(**json.loads(str(data["settings"])))
            bit_generator = getattr(np.random, str(data["rng_kind"]))()
            q = data["q"]
            agent = kind(q.shape[0], q.shape[1], settings, rng=np.random.Generator(bit_generator))
            # after construction, which draws the first uniform buffer from the generator
            bit_generator.state = json.loads(str(data["rng_state"]))
            agent.q[:] = q
            agent._uniforms[:] = data["uniforms"]
            agent._cursor[:] = data["cursor"]
            agent.counters = AgentCounters(**json.loads(str(data["counters"])))
            for name, value in agent._model_arrays().items():
                value[...] = data[f"model_{name}"]
            for name in _HISTORY_COLUMNS:
                values = data[f"history_{name}"]
                agent._history[name] = (values.astype(int) if name in _INTEGER_COLUMNS
                                        else values).tolist()
        return agent

    def _resume_from(self, path: Path, target: int) -> None:
        saved = TabularAgent.load(path)
        if type(saved) is not type(self) or saved.q.shape != self.q.shape:
            raise ValueError(f"checkpoint_path {str(path)!r} holds a {saved.algorithm} agent "
                             f"of shape {saved.q.shape}, not {self.algorithm} {self.q.shape}")
        if saved.settings != self.settings:
            raise ValueError(f"checkpoint_path {str(path)!r} was written with settings "
                             f"{saved.settings}, not {self.settings}")
        if saved.counters.episodes > target:
            raise ValueError(f"checkpoint_path {str(path)!r} holds {saved.counters.episodes} "
                             f"episodes, more than the {target} asked for")
        self.__dict__.update(saved.__dict__)

    def _allocate_model(self) -> None:
        """Allocate the model tables (none for Q-learning)."""

    def _model_arrays(self) -> dict:
        return {}


_INTEGER_COLUMNS = {"length", "env_steps", "cache_hits", "planning_updates", "restores"}


class QLearning(TabularAgent):
    """Q-learning, Algorithm 4.1 with the update of eq. (4.3): one simulator call per step."""

    algorithm = "q_learning"


class _ModelAgent(TabularAgent):
    """An agent holding the model tables next_state, reward, terminal of (s, a)."""

    def _allocate_model(self) -> None:
        shape = (self.n_states, self.n_actions)
        self.next_state = np.full(shape, -1, dtype=np.int64)
        self.reward = np.zeros(shape)
        self.terminal = np.zeros(shape, dtype=np.uint8)
        self.seen_states = np.zeros(self.n_states, dtype=np.int64)
        self.n_seen = np.zeros(1, dtype=np.int64)
        self.taken = np.zeros(shape, dtype=np.int64)
        self.n_taken = np.zeros(self.n_states, dtype=np.int64)

    def _model_arrays(self) -> dict:
        return {"next_state": self.next_state, "reward": self.reward, "terminal": self.terminal,
                "seen_states": self.seen_states, "n_seen": self.n_seen, "taken": self.taken,
                "n_taken": self.n_taken}

    def _record(self, state, action, reward, next_state, terminated) -> None:
        kernels.record_transition(self.next_state, self.reward, self.terminal,
                                  self.seen_states, self.n_seen, self.taken, self.n_taken,
                                  state, action, next_state, reward, int(terminated))

    @property
    def known_pairs(self) -> int:
        """Number of (s, a) pairs whose transition is stored."""
        return int(self.n_taken.sum())


class DynaQ(_ModelAgent):
    """Dyna-Q, Algorithm 4.2: Q-learning plus N = ``planning_steps`` model updates per real step.

    The model is Model(s, a) = (s', r) of the latest observation (deterministic-world
    assumption of the thesis); planning draws a previously observed state, then an action
    previously taken there, uniformly.
    """

    algorithm = "dyna_q"

    def _planning_per_step(self) -> int:
        return self.settings.planning_steps

    def _after_real_step(self, state, action, reward, next_state, terminated) -> int:
        self._record(state, action, reward, next_state, terminated)
        n = self.settings.planning_steps
        if n:
            kernels.planning_updates(self.q, self.next_state, self.reward, self.terminal,
                                     self.seen_states, self.n_seen, self.taken, self.n_taken,
                                     n, self.settings.alpha, self.settings.gamma,
                                     self._uniforms, self._cursor)
        return n


class TRQLearning(_ModelAgent):
    """TRQ-learning, Algorithm 4.3 with eq. (4.4): transitions and rewards served from tables.

    The simulator is called only for (s, a) pairs never executed before; steps whose
    transition is known run inside one numba kernel (tens of nanoseconds each). Needs a
    deterministic environment and a way to jump the simulator to a state: see the module
    docstring for ``deterministic`` and ``restore_state``.
    """

    algorithm = "trq"

    def _episode_runner(self, env, deterministic, restore_state):
        if not resolve_deterministic(env, deterministic):
            raise ValueError("deterministic: TRQ-learning assumes a deterministic environment "
                             "(thesis §4.6) but this one is stochastic or does not say; pass "
                             "deterministic=True to accept the assumption")
        restore = resolve_restore(env, restore_state)
        return lambda: self._trq_episode(env, restore)

    def _trq_episode(self, env, restore) -> dict:
        settings = self.settings
        policy = POLICIES[settings.policy]
        seed = self._episode_seed()
        state = self._reset(env, seed)
        simulator_state = state
        path = np.empty(settings.max_steps, dtype=np.int64)
        totals = np.zeros(2)
        tables = (self.next_state, self.reward, self.terminal)
        rule = (policy, settings.epsilon, settings.tau, settings.alpha, settings.gamma)
        steps = real_steps = restores = replayed = 0
        while True:
            state, action, steps, reason = kernels.trq_cached_steps(
                self.q, tables, state, steps, settings.max_steps, rule, self._uniforms,
                self._cursor, totals, path)
            if reason == kernels.STOP_REFILL:
                self._refill()
                continue
            if reason != kernels.STOP_MISS:
                break
            if simulator_state != state:
                if restore is not None:
                    restore(env, state)
                    restores += 1
                else:
                    replayed += self._replay(env, seed, path[:steps], state)
            next_state, reward, terminated, truncated = self._env_step(env, action)
            real_steps += 1
            path[steps] = action
            self._record(state, action, reward, next_state, terminated)
            kernels.q_update(self.q, state, action, reward, next_state, terminated,
                             settings.alpha, settings.gamma)
            totals[0] += reward
            steps += 1
            state = simulator_state = next_state
            if terminated or truncated or steps >= settings.max_steps:
                break
        hits = int(totals[1])
        self.counters.cache_hits += hits
        self.counters.restores += restores
        self.counters.q_updates += steps
        return {"return": float(totals[0]), "length": steps, "env_steps": real_steps + replayed,
                "cache_hits": hits, "planning_updates": 0, "restores": restores}

    def _replay(self, env, seed: int, actions: np.ndarray, state: int) -> int:
        """Bring the simulator to ``state`` by resetting with the episode's ``seed`` and
        re-executing the episode's ``actions``; returns the simulator steps spent."""
        observation = self._reset(env, seed)
        for action in actions:
            observation, _, _, _ = self._env_step(env, action)
        self.counters.replay_steps += len(actions)
        if observation != state:
            raise RuntimeError(f"replay reached state {observation}, not {state}: the "
                               "environment is not deterministic given its reset seed")
        return len(actions)


ALGORITHMS: dict[str, type[TabularAgent]] = {
    QLearning.algorithm: QLearning, DynaQ.algorithm: DynaQ, TRQLearning.algorithm: TRQLearning}
"""Algorithm name (as stored in files) to agent class."""


def make_agent(algorithm: str, env, settings: AgentSettings | None = None, *, rng,
               q=None) -> TabularAgent:
    """An agent of ``algorithm`` ("q_learning", "dyna_q" or "trq") sized for ``env``.

    ``q``: start from a copy of this Q-table (shape ``(n_states, n_actions)``, finite values)
    instead of ``settings.q_init``; the model tables (Dyna-Q's, TRQ's T and R) start empty and
    the counters at zero, so an agent refining a Q-table learnt elsewhere (another simulator of
    the same task) keeps its values and none of its transitions."""
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm must be one of {sorted(ALGORITHMS)}, got {algorithm!r}")
    agent = ALGORITHMS[algorithm].for_env(env, settings, rng=rng)
    if q is not None:
        values = np.asarray(q, dtype=float)
        if values.shape != agent.q.shape or not np.all(np.isfinite(values)):
            raise ValueError(f"q must be a finite Q-table of shape {agent.q.shape}, got shape "
                             f"{values.shape}")
        agent.q[:] = values
    return agent


# ---- environments ------------------------------------------------------------------------
def discrete_sizes(env) -> tuple[int, int]:
    """(n_states, n_actions) of an environment with ``Discrete`` spaces starting at 0."""
    from gymnasium.spaces import Discrete

    sizes = []
    for name in ("observation_space", "action_space"):
        space = getattr(env, name, None)
        if not isinstance(space, Discrete):
            raise ValueError(f"env.{name} must be gymnasium.spaces.Discrete, got "
                             f"{type(space).__name__}")
        if int(space.start) != 0:
            raise ValueError(f"env.{name} must start at 0, got start={int(space.start)}")
        sizes.append(int(space.n))
    return sizes[0], sizes[1]


def _check_env(env, n_states: int, n_actions: int) -> None:
    sizes = discrete_sizes(env)
    if sizes != (n_states, n_actions):
        raise ValueError(f"env has (n_states, n_actions) = {sizes}, the Q-table "
                         f"{(n_states, n_actions)}")


def _toy_text(env) -> bool:
    unwrapped = env.unwrapped
    return type(unwrapped).__module__.startswith("gymnasium.envs.toy_text") and hasattr(
        unwrapped, "P")


def resolve_deterministic(env, deterministic: bool | None = None) -> bool:
    """Whether TRQ may treat ``env`` as deterministic (see the module docstring)."""
    if deterministic is not None:
        if not isinstance(deterministic, bool):
            raise ValueError(f"deterministic must be True, False or None, got {deterministic!r}")
        return deterministic
    declared = getattr(env.unwrapped, "deterministic", None)
    if declared is not None:
        return bool(declared)
    if _toy_text(env):
        return all(len(outcomes) == 1 for row in env.unwrapped.P.values()
                   for outcomes in row.values())
    return False


def toy_text_restore(env, state: int) -> None:
    """Jump a Gymnasium toy-text environment to ``state`` (they keep it in ``unwrapped.s``)."""
    env.unwrapped.s = int(state)


def resolve_restore(env, restore_state=None):
    """The jump used by TRQ before a cache miss, as ``f(env, state)``, or None for replay."""
    if restore_state is not None:
        if not callable(restore_state):
            raise ValueError("restore_state must be callable as restore_state(env, state)")
        return restore_state
    method = getattr(env.unwrapped, "restore_state", None)
    if callable(method):
        return lambda env, state: method(state)
    if _toy_text(env):
        return toy_text_restore
    return None


# ---- exact solution -----------------------------------------------------------------------
def optimal_q_values(env, gamma: float, *, tol: float = 1e-12, max_iterations: int = 100_000):
    """Q* of a toy-text-style environment by value iteration over its table ``unwrapped.P``.

    ``P[s][a]`` is a list of ``(probability, next_state, reward, terminated)``; a terminated
    transition bootstraps nothing, as in eq. (4.3). Returns the ``(n_states, n_actions)`` array.
    """
    validate.number("gamma", gamma, 0.0, 1.0)
    table = getattr(env.unwrapped, "P", None)
    if table is None:
        raise ValueError("env must expose its transition table as env.unwrapped.P")
    n_states, n_actions = discrete_sizes(env)
    width = max(len(outcomes) for row in table.values() for outcomes in row.values())
    prob = np.zeros((n_states, n_actions, width))
    nxt = np.zeros((n_states, n_actions, width), dtype=np.int64)
    rew = np.zeros((n_states, n_actions, width))
    cont = np.zeros((n_states, n_actions, width))
    for s, row in table.items():
        for a, outcomes in row.items():
            for k, (p, s_next, r, done) in enumerate(outcomes):
                prob[s, a, k], nxt[s, a, k], rew[s, a, k] = p, s_next, r
                cont[s, a, k] = 0.0 if done else 1.0
    q = np.zeros((n_states, n_actions))
    for _ in range(max_iterations):
        value = q.max(axis=1)
        new = (prob * (rew + gamma * cont * value[nxt])).sum(axis=2)
        if np.max(np.abs(new - q)) < tol:
            return new
        q = new
    raise ValueError(f"max_iterations: value iteration did not converge in {max_iterations}")


# ---- validation helpers -------------------------------------------------------------------
def _is_real(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)




def _as_generator(rng) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, np.random.SeedSequence) or (
            isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0):
        return np.random.default_rng(rng)
    raise ValueError(f"rng must be a numpy Generator, SeedSequence or int seed >= 0, got {rng!r}")
