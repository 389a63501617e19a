"""Through which dynamics a greedy test runs: the test harnesses of chapter 5's validation.

The thesis validates a learned Q-table by "applying the optimal action selection policy derived
from the learned Q" to 1000 test episodes from random initial configurations (thesis lines
4827-4829, §5.6), and never says through which dynamics those episodes ran. TRQ-learning
"assumes that the system is deterministic" (§4.6, lines 3835-3845) and keeps the transitions
T(s, a) and rewards R(s, a) it has seen. Three declared harnesses (:data:`HARNESSES`):

- ``simulator``: every test step calls the simulator (the suite's test; the default);
- ``model``: the policy is rolled through the agent's learned T and R from the state of each
  test configuration's reset; a pair the model lacks ends the episode as ``off_model``, an
  outcome of its own, counted apart from goal, failure and inconclusive;
- ``hybrid``: TRQ-learning's own step rule (Algorithm 4.3) at test: T and R where the pair is
  known, the simulator (put back into the state's training configuration first, as training
  does) where it is not, recording what it saw for the rest of the test.

What each harness means for each agent: Q-learning has no model, so it is tested in the
simulator only (:func:`check_harness` refuses ``model`` and ``hybrid`` for it); Dyna-Q's model
(Model(s, a) = the latest (s', r), Algorithm 4.2) and TRQ-learning's tables (the first
(s', r), Algorithm 4.3) serve both ``model`` and ``hybrid``.

:class:`TransitionCounter` counts the successors a training simulator produced for every
(s, a), for the Markov gap of the state X: how often a test step's simulated successor differs
from T(s, a), and from the most frequent successor seen in training.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from hosekit.deploy.base import REFUSED
from hosekit.deploy.rewards import OUTCOMES

OFF_MODEL = "off_model"
"""The outcome of a ``model`` test episode that reaches a pair the model lacks."""

HARNESS_OUTCOMES = (*OUTCOMES, OFF_MODEL)
"""Outcome classes of a test episode under any harness."""


@dataclass(frozen=True)
class Harness:
    """One declared way to run greedy test episodes."""

    name: str
    """The harness's key in :data:`HARNESSES`."""
    origin: str
    """Whose rule it is: the suite's, or the thesis's algorithm it applies at test."""
    thesis_lines: str
    """The lines of ``thesis.txt`` it rests on."""
    description: str
    """What a test step does under it."""


HARNESSES = {
    "simulator": Harness(
        "simulator", "ours (the suite's test; the thesis does not say)", "4827-4829",
        "every step calls the simulator from the test configuration's physical state"),
    "model": Harness(
        "model", "ours: a reading of 'the system is deterministic' (§4.6)", "3835-3845, 4827-4829",
        "every step reads the agent's learned T(s, a) and R(s, a); a pair the model lacks "
        "ends the episode as off_model"),
    "hybrid": Harness(
        "hybrid", "the thesis's TRQ step rule (Algorithm 4.3) applied at test", "3830-3845",
        "T and R where the pair is known, the simulator (restored to the state's training "
        "configuration) where it is not, recording what it saw"),
}
"""The test harnesses (:class:`Harness`) by name; ``simulator`` is the default."""


@dataclass(frozen=True)
class Model:
    """A learned deterministic model over the tabular states: ``next_state[s, a]`` (negative
    where unknown), ``reward[s, a]`` and ``terminal[s, a]`` (nonzero for a terminal step)."""

    next_state: np.ndarray
    reward: np.ndarray
    terminal: np.ndarray

    def copy(self) -> Model:
        """A copy whose tables can be written without touching the agent's."""
        return Model(self.next_state.copy(), self.reward.copy(), self.terminal.copy())


def agent_model(agent) -> Model | None:
    """The learned model of ``agent`` (TRQ-learning's T and R, Dyna-Q's Model), or None for an
    agent that keeps none (Q-learning)."""
    tables = [getattr(agent, name, None) for name in ("next_state", "reward", "terminal")]
    if any(table is None for table in tables):
        return None
    return Model(*tables)


def check_harness(harness: str, model: Model | None, restore=None) -> str:
    """Validate a harness name against what the test has: ``model`` and ``hybrid`` need a
    learned model (an agent without one, Q-learning, is tested in the simulator only), and
    ``hybrid`` a way to put the simulator into a state (``restore``)."""
    if harness not in HARNESSES:
        raise ValueError(f"harness must be one of {sorted(HARNESSES)}, got {harness!r}")
    if harness != "simulator" and model is None:
        raise ValueError(f"harness={harness!r} needs the agent's learned model (model=); an "
                         "agent without one (Q-learning) is tested with harness='simulator'")
    if harness == "hybrid" and restore is None:
        raise ValueError("harness='hybrid' needs restore=(env, state) -> None to put the "
                         "simulator into a state before a call")
    return harness


def terminal_outcome(env, reward: float) -> str:
    """``"goal"`` or ``"failure"`` for a terminal step of reward ``reward``: the task's own
    classification (``env.unwrapped.terminal_outcome``) where it has one, else ``"goal"`` for
    a positive reward (the toy-text tasks)."""
    classify = getattr(env.unwrapped, "terminal_outcome", None)
    if classify is not None:
        return classify(reward)
    return "goal" if reward > 0 else "failure"


def representative_restore(source):
    """``restore(env, state)`` for the ``hybrid`` harness: load into ``env``'s task the
    configuration ``source`` (the training environment) first observed in ``state``, the
    point TRQ-learning's training restores to (for a state training never met, the test's
    own first configuration of it). Both environments are hose tasks, or
    :class:`~hosekit.deploy.team.TabularIndex` wrappers of one sharing their index."""
    def restore(env, state: int) -> None:
        code = env.index.code(state) if hasattr(env, "index") else int(state)
        task = env.unwrapped
        # a state the test met first (recorded by the hybrid test itself) has no training
        # configuration: the test's own first one stands in for it
        snapshot = source.unwrapped.representatives.get(code) or task.representatives[code]
        task.load_snapshot(snapshot)
        task.observe()
    return restore


def toy_restore(env, state: int) -> None:
    """``restore(env, state)`` for a Gymnasium toy-text environment (its state is ``s``)."""
    env.unwrapped.s = int(state)


def _new_counts() -> dict:
    counts = dict.fromkeys(HARNESS_OUTCOMES, 0)
    counts.update(steps=0, model_steps=0, simulator_steps=0, restores=0, refused=0,
                  refused_episodes=0, reasons=Counter(), initial_states=[])
    return counts


def model_outcomes(env, policy: np.ndarray, episode_seeds, model: Model, limit: int) -> dict:
    """The ``model`` harness: reset ``env`` with each seed (the test configuration), then
    follow ``policy`` through ``model`` alone for at most ``limit`` steps."""
    counts = _new_counts()
    for episode_seed in episode_seeds:
        state, _ = env.reset(seed=int(episode_seed))
        counts["initial_states"].append(int(state))
        outcome = "inconclusive"
        for _ in range(limit):
            action = int(policy[state])
            following = int(model.next_state[state, action])
            if following < 0:
                outcome = OFF_MODEL
                break
            counts["steps"] += 1
            counts["model_steps"] += 1
            if model.terminal[state, action]:
                outcome = terminal_outcome(env, float(model.reward[state, action]))
                break
            state = following
        counts[outcome] += 1
    return counts


def hybrid_outcomes(env, policy: np.ndarray, episode_seeds, model: Model, limit: int,
                    restore) -> dict:
    """The ``hybrid`` harness: TRQ-learning's step rule at test on a copy of ``model`` that
    records every simulated pair for the rest of the test (the agent's tables are not
    touched); ``restore(env, state)`` puts the simulator into ``state`` before a call when it
    is elsewhere."""
    tables = model.copy()
    counts = _new_counts()
    for episode_seed in episode_seeds:
        state, info = env.reset(seed=int(episode_seed))
        counts["initial_states"].append(int(state))
        simulator_state, outcome, refused = state, "inconclusive", 0
        for _ in range(limit):
            action = int(policy[state])
            counts["steps"] += 1
            following = int(tables.next_state[state, action])
            if following >= 0:
                counts["model_steps"] += 1
                if tables.terminal[state, action]:
                    outcome = terminal_outcome(env, float(tables.reward[state, action]))
                    break
                state = following
                continue
            if simulator_state != state:
                restore(env, state)
                counts["restores"] += 1
            following, reward, terminated, _, info = env.step(action)
            counts["simulator_steps"] += 1
            refused += info.get("reason") in REFUSED
            tables.next_state[state, action] = following
            tables.reward[state, action] = reward
            tables.terminal[state, action] = terminated
            if terminated:
                outcome = info.get("outcome") or terminal_outcome(env, float(reward))
                if outcome == "failure":
                    counts["reasons"][info.get("reason", "failure")] += 1
                break
            state = simulator_state = int(following)
        counts[outcome] += 1
        counts["refused"] += refused
        counts["refused_episodes"] += refused > 0
    return counts


class TransitionCounter(gym.Wrapper):
    """Counts, for every (s, a) a training simulator executes, the successors it produced.

    ``s`` is read from the task before each step (``env.unwrapped.state``, or ``s`` of a
    toy-text task, numbered through
    the wrapper's ``index`` when the environment is a
    :class:`~hosekit.deploy.team.TabularIndex`), so a jump of the simulator by
    ``unwrapped.restore_state`` between steps is seen. Transparent otherwise: observations,
    rewards and the random streams of training are unchanged. ``restore_state`` is passed on.
    """

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.successors: dict[tuple[int, int], Counter] = {}

    def _current(self) -> int:
        task = self.env.unwrapped
        code = task.state if hasattr(task, "state") else task.s  # a hose task, or toy text
        index = getattr(self.env, "index", None)
        return index.index(code) if index is not None else int(code)

    def step(self, action):
        state = self._current()
        result = self.env.step(action)
        key = (state, int(action))
        self.successors.setdefault(key, Counter())[int(result[0])] += 1
        return result

    def restore_state(self, state: int) -> None:
        """Put the simulator into ``state`` (the wrapped environment's ``restore_state``)."""
        self.env.restore_state(state)

    def most_frequent(self, shape: tuple[int, int]) -> np.ndarray:
        """``(n_states, n_actions)`` array of each pair's most frequent successor (the first
        met among equals), -1 where the pair was never executed."""
        table = np.full(shape, -1, dtype=np.int64)
        for (state, action), successors in self.successors.items():
            table[state, action] = successors.most_common(1)[0][0]
        return table

    def first_seen(self, shape: tuple[int, int]) -> np.ndarray:
        """``(n_states, n_actions)`` array of each pair's first successor (what TRQ-learning's
        T(s, a) keeps), -1 where the pair was never executed."""
        table = np.full(shape, -1, dtype=np.int64)
        for (state, action), successors in self.successors.items():
            table[state, action] = next(iter(successors))
        return table

    def branching(self) -> tuple[int, int]:
        """``(pairs executed more than once, those of them with more than one successor)``."""
        repeated = [c for c in self.successors.values() if sum(c.values()) > 1]
        return len(repeated), sum(len(c) > 1 for c in repeated)


__all__ = ["HARNESSES", "HARNESS_OUTCOMES", "OFF_MODEL", "Harness", "Model", "TransitionCounter",
           "agent_model", "check_harness", "hybrid_outcomes", "model_outcomes",
           "representative_restore", "terminal_outcome", "toy_restore"]
