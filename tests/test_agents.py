"""Tabular agents of thesis chapter 4: convergence, TRQ's simulator economy, Dyna-Q's planning
count, files and checkpoints, Gymnasium toy-text environments, argument validation."""

from collections import Counter

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from hosekit.agents import (
    ALGORITHMS,
    AgentSettings,
    DynaQ,
    QLearning,
    TabularAgent,
    TRQLearning,
    kernels,
    make_agent,
    optimal_q_values,
    resolve_deterministic,
)


class Corridor(gym.Env):
    """States 0..n-1 on a line, actions 0 = left, 1 = right, reward -1 per step, state n-1
    terminal, random start in 0..n-2. Optimal: always right, V*(s) = -(1 - γ^(n-1-s))/(1 - γ).

    ``restore`` chooses whether the task offers the TRQ jump hook ``restore_state``.
    """

    deterministic = True

    def __init__(self, n=6, restore=True):
        self.n = n
        self.observation_space = spaces.Discrete(n)
        self.action_space = spaces.Discrete(2)
        self.position = 0
        if restore:
            self.restore_state = self._restore

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.position = int(self.np_random.integers(0, self.n - 1))
        return self.position, {}

    def step(self, action):
        self.position = min(max(self.position + (1 if action == 1 else -1), 0), self.n - 1)
        return self.position, -1.0, self.position == self.n - 1, False, {}

    def _restore(self, state):
        self.position = int(state)


class PairCounter(gym.Wrapper):
    """Counts simulator steps per (state, action) of a toy-text environment."""

    def __init__(self, env):
        super().__init__(env)
        self.calls = Counter()

    def step(self, action):
        self.calls[(int(self.env.unwrapped.s), int(action))] += 1
        return self.env.step(action)


def frozen_lake():
    return gym.make("FrozenLake-v1", is_slippery=False)


def reachable_nonterminal(env, start=0):
    """States reachable from ``start`` through non-terminal transitions of ``unwrapped.P``."""
    table = env.unwrapped.P
    seen, frontier = {start}, [start]
    while frontier:
        s = frontier.pop()
        for outcomes in table[s].values():
            for _, s_next, _, done in outcomes:
                if not done and s_next not in seen:
                    seen.add(s_next)
                    frontier.append(s_next)
    return sorted(seen)


@pytest.mark.parametrize("algorithm", sorted(ALGORITHMS))
def test_each_agent_reaches_the_optimal_greedy_policy(algorithm):
    env = frozen_lake()
    settings = AgentSettings(alpha=0.5, gamma=0.9, epsilon=0.5, max_steps=50, planning_steps=5)
    agent = make_agent(algorithm, env, settings, rng=np.random.SeedSequence(1))
    agent.train(env, 1000, progress=False)
    q_star = optimal_q_values(env, settings.gamma)
    policy = agent.greedy_policy()
    states = reachable_nonterminal(env)
    for s in states:
        assert q_star[s, policy[s]] >= q_star[s].max() - 1e-9, f"state {s}"
    np.testing.assert_allclose(agent.state_values()[states], q_star.max(axis=1)[states],
                               atol=1e-3)
    result = agent.evaluate(env, 3, seed=99)
    assert np.all(result.returns == 1.0) and np.all(result.lengths == 6)


@pytest.mark.parametrize("algorithm", sorted(ALGORITHMS))
def test_values_converge_to_the_analytic_optimum_of_a_corridor(algorithm):
    env = Corridor(n=6)
    # a non-zero initial table: the terminal state's row keeps it, so only a correct
    # "terminal transitions bootstrap nothing" rule gives V*
    settings = AgentSettings(alpha=0.5, gamma=0.9, epsilon=0.5, max_steps=30, q_init=-3.0)
    agent = make_agent(algorithm, env, settings, rng=3)
    agent.train(env, 300, progress=False)
    distance = 5 - np.arange(5)
    v_star = -(1 - 0.9 ** distance) / (1 - 0.9)
    np.testing.assert_allclose(agent.state_values()[:5], v_star, atol=1e-3)
    assert np.all(agent.greedy_policy()[:5] == 1)


def test_trq_calls_the_simulator_at_most_once_per_visited_pair():
    env = PairCounter(gym.make("Taxi-v4"))
    agent = TRQLearning.for_env(env, AgentSettings(max_steps=100), rng=5)
    agent.train(env, 300, progress=False)
    assert max(env.calls.values()) == 1
    assert agent.counters.env_steps == len(env.calls) == agent.known_pairs
    assert agent.counters.cache_hits > 5 * agent.counters.env_steps
    assert agent.counters.restores > 0 and agent.counters.replay_steps == 0


def test_trq_learns_exactly_what_q_learning_learns_on_a_deterministic_task():
    # Same generator, same deterministic task: TRQ only replaces simulator calls by table reads.
    env = gym.make("CliffWalking-v1")
    settings = AgentSettings(max_steps=200)
    q_agent = QLearning.for_env(env, settings, rng=11)
    trq_agent = TRQLearning.for_env(env, settings, rng=11)
    q_agent.train(env, 100, progress=False)
    trq_agent.train(env, 100, progress=False)
    np.testing.assert_array_equal(q_agent.q, trq_agent.q)
    assert trq_agent.counters.agent_steps == q_agent.counters.env_steps
    assert trq_agent.counters.env_steps < q_agent.counters.env_steps / 10


def test_trq_without_a_restore_hook_replays_the_episode():
    hooked, replaying = Corridor(n=8), Corridor(n=8, restore=False)
    settings = AgentSettings(epsilon=0.5, max_steps=40)
    with_hook = TRQLearning.for_env(hooked, settings, rng=2)
    with_replay = TRQLearning.for_env(replaying, settings, rng=2)
    with_hook.train(hooked, 60, progress=False)
    with_replay.train(replaying, 60, progress=False)
    np.testing.assert_array_equal(with_hook.q, with_replay.q)
    assert with_hook.counters.restores > 0 and with_hook.counters.replay_steps == 0
    assert with_replay.counters.restores == 0 and with_replay.counters.replay_steps > 0
    assert (with_replay.counters.env_steps - with_replay.counters.replay_steps
            == with_hook.counters.env_steps)


def test_dyna_q_planning_updates_are_counted_and_use_only_observed_pairs():
    env = gym.make("CliffWalking-v1")
    settings = AgentSettings(planning_steps=7, max_steps=100, q_init=0.25)
    agent = DynaQ.for_env(env, settings, rng=4)
    history = agent.train(env, 20, progress=False)
    assert agent.counters.planning_updates == 7 * agent.counters.env_steps
    assert history["planning_updates"].sum() == agent.counters.planning_updates
    never_taken = agent.next_state < 0
    assert never_taken.any()
    assert np.all(agent.q[never_taken] == 0.25)

    no_planning = DynaQ.for_env(env, AgentSettings(planning_steps=0, max_steps=100), rng=4)
    plain = QLearning.for_env(env, AgentSettings(planning_steps=0, max_steps=100), rng=4)
    no_planning.train(env, 20, progress=False)
    plain.train(env, 20, progress=False)
    np.testing.assert_array_equal(no_planning.q, plain.q)
    assert no_planning.counters.planning_updates == 0


@pytest.mark.parametrize("algorithm", sorted(ALGORITHMS))
def test_save_load_round_trip_is_identical_and_resumes_identically(algorithm, tmp_path):
    env = gym.make("Taxi-v4")
    settings = AgentSettings(policy="softmax", tau=2.0, max_steps=50, planning_steps=3)
    agent = make_agent(algorithm, env, settings, rng=8)
    agent.train(env, 30, progress=False)
    path = agent.save(tmp_path / "agent.npz")
    loaded = TabularAgent.load(path)
    assert type(loaded) is type(agent) and loaded.settings == agent.settings
    np.testing.assert_array_equal(loaded.q, agent.q)
    for name, value in agent._model_arrays().items():
        np.testing.assert_array_equal(loaded._model_arrays()[name], value)
    assert loaded.counters == agent.counters
    assert loaded.history().equals(agent.history())
    agent.train(env, 10, progress=False)
    loaded.train(env, 10, progress=False)
    np.testing.assert_array_equal(loaded.q, agent.q)


def test_checkpointed_training_resumes_where_it_stopped(tmp_path):
    env = gym.make("CliffWalking-v1")
    settings = AgentSettings(max_steps=100)
    path = tmp_path / "ckpt" / "trq.npz"
    interrupted = TRQLearning.for_env(env, settings, rng=6)
    interrupted.train(env, 20, checkpoint_path=path, checkpoint_every=10, progress=False)
    resumed = TRQLearning.for_env(env, settings, rng=6)
    resumed.train(env, 50, checkpoint_path=path, checkpoint_every=10, progress=False)
    straight = TRQLearning.for_env(env, settings, rng=6)
    straight.train(env, 50, progress=False)
    np.testing.assert_array_equal(resumed.q, straight.q)
    assert resumed.counters.episodes == 50 and len(resumed.history()) == 50
    assert TabularAgent.load(path).counters.episodes == 50
    other = TRQLearning.for_env(env, AgentSettings(max_steps=99), rng=6)
    with pytest.raises(ValueError, match="checkpoint_path"):
        other.train(env, 50, checkpoint_path=path, progress=False)
    with pytest.raises(ValueError, match="not q_learning"):
        QLearning.load(path)


def test_evaluation_is_greedy_reproducible_and_does_not_learn():
    env = gym.make("Taxi-v4")
    agent = QLearning.for_env(env, AgentSettings(max_steps=100), rng=1)
    agent.train(env, 200, progress=False)
    q, counters, state = agent.q.copy(), agent.counters, agent.rng.bit_generator.state
    first = agent.evaluate(env, 20, seed=np.random.SeedSequence(7))
    second = agent.evaluate(env, 20, seed=np.random.SeedSequence(7))
    other = agent.evaluate(env, 20, seed=np.random.SeedSequence(8))
    np.testing.assert_array_equal(first.returns, second.returns)
    assert not np.array_equal(first.initial_states, other.initial_states)
    np.testing.assert_array_equal(agent.q, q)
    assert agent.counters == counters and agent.rng.bit_generator.state == state


def test_softmax_selection_follows_eq_4_2():
    q = np.array([[1.0, 0.0, -1.0, 2.0]])
    tau = 0.7
    uniforms = np.random.default_rng(0).random(200_001)
    cursor = np.zeros(1, dtype=np.int64)
    picks = [kernels.select_action(q, 0, kernels.SOFTMAX, 0.0, tau, uniforms, cursor)
             for _ in range(200_000)]
    expected = np.exp(q[0] / tau) / np.exp(q[0] / tau).sum()
    np.testing.assert_allclose(np.bincount(picks, minlength=4) / 200_000, expected, atol=0.005)


def test_epsilon_greedy_explores_with_probability_epsilon_and_breaks_ties_uniformly():
    q = np.array([[0.0, 3.0, 3.0, 1.0]])
    uniforms = np.random.default_rng(1).random(400_002)
    cursor = np.zeros(1, dtype=np.int64)
    picks = [kernels.select_action(q, 0, kernels.EPSILON_GREEDY, 0.2, 1.0, uniforms, cursor)
             for _ in range(200_000)]
    frequency = np.bincount(picks, minlength=4) / 200_000
    np.testing.assert_allclose(frequency, [0.05, 0.45, 0.45, 0.05], atol=0.005)


@pytest.mark.parametrize(("field", "value"), [
    ("alpha", 0.0), ("alpha", 1.5), ("gamma", -0.1), ("gamma", 1.01), ("epsilon", 2.0),
    ("tau", 0.0), ("planning_steps", -1), ("planning_steps", 2.5), ("max_steps", 0),
    ("policy", "greedy"), ("q_init", float("nan"))])
def test_bad_settings_are_rejected_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        AgentSettings(**{field: value})


def test_bad_environments_and_arguments_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="observation_space"):
        QLearning.for_env(gym.make("CartPole-v1"), rng=0)
    with pytest.raises(ValueError, match="algorithm"):
        make_agent("sarsa", frozen_lake(), rng=0)
    with pytest.raises(ValueError, match="rng"):
        QLearning(4, 2, rng=None)
    agent = QLearning(4, 2, rng=0)
    with pytest.raises(ValueError, match="Q-table"):
        agent.train(frozen_lake(), 1, progress=False)
    with pytest.raises(ValueError, match="n_episodes"):
        agent.train(Corridor(n=4), -1, progress=False)
    with pytest.raises(ValueError, match=r"\.npz"):
        agent.save(tmp_path / "agent.txt")
    slippery = gym.make("FrozenLake-v1", is_slippery=True)
    assert not resolve_deterministic(slippery) and resolve_deterministic(frozen_lake())
    trq = TRQLearning.for_env(slippery, rng=0)
    with pytest.raises(ValueError, match="deterministic"):
        trq.train(slippery, 1, progress=False)
    trq.train(slippery, 2, deterministic=True, progress=False)
    assert trq.counters.episodes == 2
