"""The tabular ceiling's estimate (hosekit.experiment.tabular_ceiling): sampling, the empirical
MDP's dynamic programme, greedy testing and the aliasing share, on toy tasks whose answers are
known, and once on the single-robot hose task (thesis §5.3)."""

from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from hosekit.deploy import TaskConfig
from hosekit.experiment import tabular_ceiling as tc


class Corridor(gym.Env):
    """Cells 0..length, start at 0, goal at ``length``: 0 West (fails at cell 0), 1 East,
    2 stay. Deterministic and Markov; the episode ends after ``step_limit`` steps."""

    def __init__(self, length=4, step_limit=8):
        self.length = length
        self.config = SimpleNamespace(step_limit=step_limit)
        self.observation_space = spaces.Discrete(length + 1)
        self.action_space = spaces.Discrete(3)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.position, self.steps = 0, 0
        return 0, {"outcome": "inconclusive"}

    def step(self, action):
        self.steps += 1
        if action == 0 and self.position == 0:
            return 0, 0.0, True, False, {"outcome": "failure"}
        self.position += {0: -1, 1: 1, 2: 0}[int(action)]
        if self.position == self.length:
            return self.position, 1.0, True, False, {"outcome": "goal"}
        truncated = self.steps >= self.config.step_limit
        return self.position, 0.0, False, truncated, {"outcome": "inconclusive"}


class Coin(gym.Env):
    """One observation (0) hides a coin tossed at reset: action 0 reaches the goal on heads and
    fails on tails, action 1 the reverse. A planner that sees the coin always succeeds; any
    policy of the observation alone succeeds half the time."""

    def __init__(self):
        self.observation_space = spaces.Discrete(1)
        self.action_space = spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.heads = bool(self.np_random.integers(2))
        return 0, {"outcome": "inconclusive"}

    def step(self, action):
        won = (action == 0) == self.heads
        return 0, float(won), True, False, {"outcome": "goal" if won else "failure"}


class Memory(gym.Env):
    """Observation 0, then 1 after either action; at 1, the action equal to the first one
    reaches the goal if ``repeat``, the other one if not; anything else fails. Sampled at
    random, each action at 1 succeeds half the time, but the goal is reachable with
    certainty."""

    def __init__(self, repeat):
        self.repeat = repeat
        self.observation_space = spaces.Discrete(2)
        self.action_space = spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.first = None
        return 0, {"outcome": "inconclusive"}

    def step(self, action):
        if self.first is None:
            self.first = int(action)
            return 1, 0.0, False, False, {"outcome": "inconclusive"}
        won = (int(action) == self.first) == self.repeat
        return 1, float(won), True, False, {"outcome": "goal" if won else "failure"}


def test_corridor_reaches_the_exact_optimum():
    env = Corridor(length=4, step_limit=8)
    counts = tc.sample_transitions(env, 2000, np.random.default_rng(1))
    assert counts.episodes == 2000 and len(counts) == 4 * 3  # cells 0..3, three actions
    assert tc.aliasing_share(counts)["share"] == 0.0
    solution = tc.solve(counts, horizon=8)
    assert solution.value(0) == 1.0
    assert [solution.action(cell, 8) for cell in range(4)] == [1, 1, 1, 1]
    tested = tc.test_policy(env, solution, 20, seed=0)
    assert tested["goal"] == 20 and tested["steps"] == 20 * 4
    assert tested["unknown_decisions"] == 0
    # a deterministic, Markov task: the stationary policy of X alone is as good
    assert tc.test_policy(env, solution, 20, seed=0, stationary=True)["goal"] == 20


def test_corridor_with_too_short_a_horizon_is_worth_nothing():
    env = Corridor(length=4, step_limit=8)
    counts = tc.sample_transitions(env, 2000, np.random.default_rng(1), horizon=8)
    solution = tc.solve(counts, horizon=3)
    assert solution.value(0) == 0.0 and solution.value(1) == 1.0
    tested = tc.test_policy(env, solution, 10, seed=0)
    assert tested["goal"] == 0  # V_3(0) = 0: ties to West, which fails at cell 0


def test_aliased_coin_is_estimated_at_one_half():
    env = Coin()
    counts = tc.sample_transitions(env, 4000, np.random.default_rng(2), horizon=1)
    solution = tc.solve(counts, horizon=1)
    assert solution.value(0) == pytest.approx(0.5, abs=0.03)  # the true-state planner: 1
    tested = tc.test_policy(env, solution, 400, seed=3)
    assert 0.4 < tested["goal"] / 400 < 0.6
    assert tested["goal"] + tested["failure"] == 400
    aliasing = tc.aliasing_share(counts)
    assert aliasing == {"share": 1.0, "aliased": 2, "compared": 2}


@pytest.mark.parametrize("repeat", [True, False])
def test_estimate_is_not_a_bound(repeat):
    # the hidden first action makes observation 1 aliased: the empirical MDP gives it about
    # 1/2, while the greedy policy, deterministic, then always or never wins
    env = Memory(repeat)
    counts = tc.sample_transitions(env, 4000, np.random.default_rng(4), horizon=2)
    solution = tc.solve(counts, horizon=2)
    assert solution.value(0) == pytest.approx(0.5, abs=0.03)
    first, second = solution.action(0, 2), solution.action(1, 1)
    assert first == 0  # both actions lead to observation 1: a tie, to the lower action
    tested = tc.test_policy(env, solution, 50, seed=5)
    assert tested["goal"] / 50 == float((first == second) == repeat)


def test_dynamic_programme_by_hand():
    s0, s1, s2, s3 = (2**62 + k for k in range(4))  # team-sized codes
    counts = tc.TransitionCounts(n_actions=2)
    for outcome, following in [("goal", None), ("failure", None), ("inconclusive", s1),
                               ("inconclusive", s1)]:
        counts.record(s0, 0, outcome, following)
    for outcome, following in [("inconclusive", s2)] * 3 + [("failure", None)]:
        counts.record(s0, 1, outcome, following)
    for outcome in ("goal", "goal", "goal", "failure"):
        counts.record(s1, 0, outcome)
    counts.record(s1, 1, "inconclusive", s2)
    counts.record(s1, 1, "inconclusive", s2)
    counts.record(s2, 0, "goal")
    counts.record(s2, 0, "inconclusive", s2)
    counts.record(s2, 1, "inconclusive", s3)  # s3 is never acted in: value 0
    assert counts.pair(s0, 0) == ({s1: 2}, 1, 1)
    solution = tc.solve(counts, horizon=4)
    # V_t(s0) = max(1/4 + 1/2 V(s1), 3/4 V(s2)); V_t(s1) = max(3/4, V(s2));
    # V_t(s2) = max(1/2 + 1/2 V(s2), 0 V(s3)), V_0 = 0 (all exact in binary)
    expected = {1: ((0.25, 0), (0.75, 0), (0.5, 0)),
                2: ((0.625, 0), (0.75, 0), (0.75, 0)),
                3: ((0.625, 0), (0.75, 0), (0.875, 0)),  # s1: a tie, to the goal sooner
                4: ((0.65625, 1), (0.875, 1), (0.9375, 0))}
    for t, rows in expected.items():
        for state, (value, action) in zip((s0, s1, s2), rows, strict=True):
            assert solution.value(state, t) == value
            assert solution.action(state, t) == action
    assert solution.value(s0, 0) == 0.0 and solution.value(s3) == 0.0
    assert solution.unknown_decisions == 0
    assert solution.action(s3, 2) == tc.DEFAULT_ACTION and solution.unknown_decisions == 1
    assert tc.aliasing_share(counts) == {"share": 0.8, "aliased": 4, "compared": 5}


def test_bad_input_names_the_argument():
    env, rng = Corridor(), np.random.default_rng(0)
    counts = tc.sample_transitions(env, 5, rng)
    solution = tc.solve(counts, 8)
    cases = [
        ("n_episodes", lambda: tc.sample_transitions(env, -1, rng)),
        ("n_episodes", lambda: tc.sample_transitions(env, 2.0, rng)),
        ("rng", lambda: tc.sample_transitions(env, 5, 42)),
        ("horizon", lambda: tc.sample_transitions(env, 5, rng, horizon=0)),
        ("counts", lambda: tc.sample_transitions(env, 5, rng, counts=tc.TransitionCounts(4))),
        ("env", lambda: tc.sample_transitions("corridor", 5, rng)),
        ("horizon", lambda: tc.solve(counts, 0)),
        ("horizon", lambda: tc.solve(counts, 2.5)),
        ("counts", lambda: tc.solve({}, 3)),
        ("n_episodes", lambda: tc.test_policy(env, solution, 0, seed=0)),
        ("solution", lambda: tc.test_policy(env, counts, 5, seed=0)),
        ("steps_to_go", lambda: solution.action(0, 9)),
        ("n_actions", lambda: tc.TransitionCounts(0)),
        ("action", lambda: counts.record(0, 3, "goal")),
        ("outcome", lambda: counts.record(0, 1, "won")),
        ("next_state", lambda: counts.record(0, 1, "inconclusive")),
        ("task", lambda: tc.estimate_tabular_ceiling("X0", None, 5, 5, rng)),
        ("n_sample_episodes", lambda: tc.estimate_tabular_ceiling(
            TaskConfig(), None, -5, 5, rng)),
        ("n_test", lambda: tc.estimate_tabular_ceiling(TaskConfig(), None, 5, 0, rng)),
        ("rng", lambda: tc.estimate_tabular_ceiling(TaskConfig(), None, 5, 5, 0)),
    ]
    for name, call in cases:
        with pytest.raises(ValueError, match=name):
            call()


def test_hose_task_smoke():
    task = TaskConfig.for_reading("thesis", state_model="X0")
    result = tc.estimate_tabular_ceiling(task, None, 40, 5, np.random.default_rng(0))
    assert set(result) == {
        "estimate", "success", "failure", "inconclusive", "n_test", "pairs", "states",
        "aliased_share", "aliased_pairs_compared", "sample_episodes", "sample_steps",
        "horizon", "unknown_decisions", "sample_time_s", "solve_time_s", "stationary_success",
        "stationary_failure", "stationary_inconclusive"}
    assert result["success"] + result["failure"] + result["inconclusive"] == pytest.approx(1.0)
    assert result["stationary_success"] + result["stationary_failure"] + \
        result["stationary_inconclusive"] == pytest.approx(1.0)
    assert result["n_test"] == 5 and result["sample_episodes"] == 40
    assert result["horizon"] == task.step_limit == 10
    assert 0.0 <= result["estimate"] <= 1.0
    assert 0 < result["states"] <= result["pairs"] <= result["sample_steps"]
