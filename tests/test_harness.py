"""The test harnesses of chapter 5's validation (hosekit.experiment.harness): simulator, the
agent's learned model, and TRQ-learning's own step rule at test."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from hosekit.agents import AgentSettings, make_agent
from hosekit.experiment import greedy_outcomes
from hosekit.experiment.harness import (
    HARNESSES,
    OFF_MODEL,
    Model,
    TransitionCounter,
    agent_model,
    toy_restore,
)

ALL = ("simulator", "model", "hybrid")


def _trained_trq(env, episodes, seed=0):
    settings = AgentSettings(alpha=1.0, gamma=0.95, epsilon=0.3,
                             max_steps=env.spec.max_episode_steps)
    agent = make_agent("trq", env, settings, rng=np.random.default_rng(seed))
    agent.train(env, episodes, progress=False)
    return agent


def _every_harness(env, agent, n, seed):
    model = agent_model(agent)
    return {name: greedy_outcomes(env, agent.greedy_policy(), n, seed, harness=name,
                                  model=model, restore=toy_restore) for name in ALL}


@pytest.mark.parametrize("name, kwargs, episodes", [
    ("Taxi-v4", {}, 3000),
    ("FrozenLake-v1", {"is_slippery": False}, 400),
])
def test_deterministic_tasks_give_identical_outcomes_under_every_harness(name, kwargs, episodes):
    env = gym.make(name, **kwargs)
    agent = _trained_trq(env, episodes)
    results = _every_harness(env, agent, 200, seed=11)
    outcomes = {h: {k: results[h].get(k, 0) for k in ("goal", "failure", "inconclusive", OFF_MODEL)}
                for h in ALL}
    assert outcomes["simulator"] == outcomes["model"] == outcomes["hybrid"]
    assert outcomes["simulator"]["goal"] > 150  # a trained agent: the check is not vacuous
    assert results["hybrid"]["simulator_steps"] == 0  # every greedy pair is known
    assert results["simulator"]["initial_states"] == results["model"]["initial_states"]


class Aliased(gym.Env):
    """Two hidden starts A1, A2 look alike (observation 0). From A1 action 0 reaches the
    goal; from A2 it fails. Action 1 leads to B (observation 1), where action 0 reaches the
    goal and action 1 fails. Even reset seeds start in A1, odd ones in A2."""

    observation_space = spaces.Discrete(4)  # 0: A1 or A2, 1: B, 2: goal, 3: failure
    action_space = spaces.Discrete(2)
    spec = gym.envs.registration.EnvSpec("Aliased-v0", max_episode_steps=5)

    def reset(self, *, seed=None, options=None):
        self.hidden = "A1" if seed % 2 == 0 else "A2"
        self.calls = getattr(self, "calls", 0)
        return 0, {}

    def step(self, action):
        self.calls += 1
        if self.hidden in ("A1", "A2"):
            if action == 1:
                self.hidden = "B"
                return 1, 0.0, False, False, {}
            won = self.hidden == "A1"
        else:
            won = action == 0
        return (2, 1.0, True, False, {}) if won else (3, -1.0, True, False, {})

    @property
    def state(self):
        return {"A1": 0, "A2": 0, "B": 1}[self.hidden]


def _seeds_by_start(n, seed):
    from hosekit.experiment import validation_seeds

    starts = ["A1" if s % 2 == 0 else "A2" for s in validation_seeds(seed, n)]
    return starts.count("A1"), starts.count("A2")


def test_an_aliased_state_splits_the_harnesses_as_computed_by_hand():
    env = Aliased()
    # the model recorded from A1: (0, 0) -> goal; (0, 1) -> B; (1, *) never executed
    model = Model(np.array([[2, 1], [-1, -1], [-1, -1], [-1, -1]]),
                  np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]),
                  np.array([[1, 0], [0, 0], [0, 0], [0, 0]], dtype=np.uint8))
    n, seed = 40, 3
    a1, a2 = _seeds_by_start(n, seed)
    assert a1 and a2
    straight = np.array([0, 0, 0, 0])  # action 0 in the aliased state
    sim = greedy_outcomes(env, straight, n, seed, harness="simulator", model=model)
    mod = greedy_outcomes(env, straight, n, seed, harness="model", model=model)
    hyb = greedy_outcomes(env, straight, n, seed, harness="hybrid", model=model,
                          restore=lambda e, s: None)
    assert (sim["goal"], sim["failure"]) == (a1, a2)  # the simulator sees the hidden start
    assert (mod["goal"], mod["failure"]) == (n, 0)   # the model believes A1 everywhere
    assert (hyb["goal"], hyb["failure"], hyb["simulator_steps"]) == (n, 0, 0)
    # the Markov gap, in the simulator: every A2 episode leaves the model at its first step
    assert (sim["model_steps"], sim["model_mismatch"], sim["left_model"]) == (n, a2, a2)
    assert sim["on_model_goal"] == a1

    detour = np.array([1, 0, 0, 0])  # to B, then action 0, a pair the model lacks
    mod = greedy_outcomes(env, detour, n, seed, harness="model", model=model)

    def restore(e, state):  # the simulator to B, the one hidden state observation 1 has
        e.hidden = "B"

    hyb = greedy_outcomes(env, detour, n, seed, harness="hybrid", model=model,
                          restore=restore)
    assert mod[OFF_MODEL] == n and mod["goal"] == 0  # counted apart, never folded in
    assert hyb["goal"] == n
    assert hyb["simulator_steps"] == hyb["restores"] == 1  # once; then the pair is known
    assert model.next_state[1, 0] == -1  # the agent's own tables are untouched


def test_q_learning_has_no_model_and_impossible_combinations_are_refused():
    env = gym.make("FrozenLake-v1", is_slippery=False)
    agent = make_agent("q_learning", env, AgentSettings(max_steps=100),
                       rng=np.random.default_rng(0))
    assert agent_model(agent) is None
    policy = agent.greedy_policy()
    with pytest.raises(ValueError, match="harness='model' needs the agent's learned model"):
        greedy_outcomes(env, policy, 5, 0, harness="model", model=None)
    trq = _trained_trq(env, 10)
    with pytest.raises(ValueError, match="restore"):
        greedy_outcomes(env, trq.greedy_policy(), 5, 0, harness="hybrid",
                        model=agent_model(trq))
    with pytest.raises(ValueError, match="harness must be one of"):
        greedy_outcomes(env, policy, 5, 0, harness="dream")
    assert set(HARNESSES) == set(ALL)
    assert all(h.thesis_lines and h.origin for h in HARNESSES.values())


def test_the_transition_counter_is_transparent_and_counts_successors():
    plain = gym.make("FrozenLake-v1", is_slippery=True)
    counted = TransitionCounter(gym.make("FrozenLake-v1", is_slippery=True))
    settings = AgentSettings(max_steps=100)
    a = make_agent("q_learning", plain, settings, rng=np.random.default_rng(5))
    b = make_agent("q_learning", counted, settings, rng=np.random.default_rng(5))
    a.train(plain, 200, progress=False)
    b.train(counted, 200, progress=False)
    np.testing.assert_array_equal(a.q, b.q)
    assert sum(sum(c.values()) for c in counted.successors.values()) == b.counters.env_steps
    repeated, branching = counted.branching()
    assert 0 < branching <= repeated  # the slippery lake: one pair, several successors
    frequent = counted.most_frequent((16, 4))
    assert ((frequent >= -1) & (frequent < 16)).all() and (frequent >= 0).any()
