"""The chapter 5 protocol (hosekit.ch5.single) and its figures, on tiny runs."""

import math

import matplotlib
import numpy as np
import pandas as pd
import pytest

from hosekit import stats
from hosekit.ch5 import plots
from hosekit.ch5 import single as ex
from hosekit.deploy import HoseDeployEnv
from hosekit.geds import HoseParams
from hosekit.sweeps import jobs, run_sweep

matplotlib.use("Agg")

TINY = {"n_episodes": 30, "test_every": 10, "n_curve_tests": 4, "n_validation": 12}


@pytest.fixture(scope="module")
def q_run():
    return ex.train_and_test(ex.DeployRun.of(**TINY), np.random.default_rng(1))


@pytest.fixture(scope="module")
def trq_run():
    config = ex.DeployRun.of(state_model="X1", algorithm="trq", mismatch_samples=20, **TINY)
    return ex.train_and_test(config, np.random.default_rng(2))


def test_protocol_rates_sum_to_one_and_the_curve_has_a_point_per_block(q_run):
    assert q_run["episodes"] == 30
    assert q_run["success"] + q_run["failure"] + q_run["inconclusive"] == pytest.approx(1.0)
    assert q_run["n_validation"] == 12
    curve = q_run["curve"]
    assert curve["episodes"] == [0, 10, 20, 30]
    for k in range(4):
        total = curve["success"][k] + curve["failure"][k] + curve["inconclusive"][k]
        assert total == pytest.approx(1.0)
    assert np.all(np.diff(curve["env_steps"]) > 0)
    assert q_run["env_steps"] == curve["env_steps"][-1] > 0
    assert q_run["cache_hits"] == 0 and math.isnan(q_run["mismatch_fraction"])
    assert q_run["policy"].shape == (512,) and q_run["policy"].dtype == np.int8


def test_curve_blocks_need_not_divide_the_episodes():
    result = ex.train_and_test(ex.DeployRun.of(n_episodes=25, test_every=10, n_curve_tests=2,
                                            n_validation=2), np.random.default_rng(0))
    assert result["curve"]["episodes"] == [0, 10, 20, 25]


def test_a_call_budget_stops_training_within_a_few_episodes_of_it():
    """call_budget ends training once the simulator calls reach it (before n_episodes); the
    curve's last point is where it stopped, its agent steps equal the calls (Q-learning
    simulates every step), and the same run without a budget goes on to n_episodes."""
    config = ex.DeployRun.of(n_episodes=400, test_every=50, n_curve_tests=2, n_validation=2)
    budgeted = ex.train_and_test(config.replace(call_budget=300), np.random.default_rng(3))
    assert 300 <= budgeted["env_steps"] <= 300 + 3 * config.task.step_limit
    assert budgeted["episodes"] < 400
    curve = budgeted["curve"]
    assert curve["episodes"][-1] == budgeted["episodes"]
    assert curve["env_steps"][-1] == budgeted["env_steps"]
    assert curve["agent_steps"] == curve["env_steps"]
    assert ex.train_and_test(config, np.random.default_rng(3))["episodes"] == 400


def test_train_within_stops_a_fresh_agent_near_its_budget():
    """One call of train_within with many episodes and a small budget (the team job's use):
    the first episode measures the calls per episode, so the chunks cannot overshoot."""
    from hosekit.agents import make_agent
    from hosekit.experiment import train_within

    config = ex.DeployRun.of(n_episodes=1000)
    env = HoseDeployEnv(config.task, hose_params=config.hose, state_pool=True)
    agent = make_agent("q_learning", env, config.settings(), rng=np.random.default_rng(0))
    assert train_within(agent, env, 1000, 150, progress=False)
    assert 150 <= agent.counters.env_steps <= 150 + 3 * config.task.step_limit
    assert agent.counters.episodes < 1000


class _ScriptedAgent:
    """An agent whose episodes cost the simulator calls of a script (a short first episode,
    then long ones: the case that misleads an estimate from the first episode)."""

    def __init__(self, calls):
        from types import SimpleNamespace

        self.calls, self.counters = calls, SimpleNamespace(episodes=0, env_steps=0)

    def train(self, env, n_episodes, **_):
        for _ in range(n_episodes):
            self.counters.env_steps += self.calls(self.counters.episodes)
            self.counters.episodes += 1


def test_a_misleading_first_episode_does_not_overshoot_the_budget():
    from hosekit.experiment import train_within

    agent = _ScriptedAgent(lambda episode: 1 if episode == 0 else 10)
    assert train_within(agent, None, 10_000, 2_000)
    assert 2_000 <= agent.counters.env_steps <= 2_000 + 3 * 10


def test_trq_curve_counts_agent_steps_beyond_its_simulator_calls(trq_run):
    curve = trq_run["curve"]
    assert curve["agent_steps"][-1] == trq_run["agent_steps"]
    assert np.all(np.asarray(curve["agent_steps"]) >= np.asarray(curve["env_steps"]))
    assert curve["agent_steps"][-1] > curve["env_steps"][-1]


def test_validation_does_not_follow_training():
    """The validation stream is its own SeedSequence child: training longer, or not at all,
    leaves the validation initial states unchanged (the same job seed)."""
    runs = [ex.train_and_test(ex.DeployRun.of(n_episodes=n, test_every=10, n_curve_tests=1,
                                           n_validation=8), np.random.default_rng(7))
            for n in (0, 20)]
    assert runs[0]["validation_starts"] == runs[1]["validation_starts"]
    assert len(runs[0]["validation_starts"]) == 8
    other = ex.train_and_test(ex.DeployRun.of(n_episodes=0, n_validation=8),
                              np.random.default_rng(8))
    assert other["validation_starts"] != runs[0]["validation_starts"]


def test_greedy_outcomes_count_every_episode_and_are_reproducible():
    env = HoseDeployEnv(state_model="X0")
    policy = np.zeros(env.observation_space.n, dtype=np.int64)
    first = ex.greedy_outcomes(env, policy, 15, 3)
    second = ex.greedy_outcomes(env, policy, 15, 3)
    assert first == second
    assert first["goal"] + first["failure"] + first["inconclusive"] == 15
    assert len(first["initial_states"]) == 15
    with pytest.raises(ValueError, match="n_episodes"):
        ex.greedy_outcomes(env, policy, 0, 3)


def test_trq_job_reports_cache_and_determinism(trq_run):
    assert trq_run["cache_hits"] > 0
    assert 0 < trq_run["cache_fraction"] < 1
    assert trq_run["agent_steps"] == trq_run["env_steps"] + trq_run["cache_hits"]
    assert 0 < trq_run["mismatch_compared"] <= 20
    assert 0.0 <= trq_run["mismatch_fraction"] <= 1.0


def test_wilson_interval_known_values():
    low, high = stats.wilson_interval(0, 10)
    assert low == 0.0 and high == pytest.approx(0.2775, abs=1e-4)
    low, high = stats.wilson_interval(5, 10)
    assert (low, high) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    low, high = stats.wilson_interval(73, 100)
    assert low < 0.73 < high and high - low < 0.2
    for args in ((11, 10), (-1, 10), (0, 0)):
        with pytest.raises(ValueError):
            stats.wilson_interval(*args)


def test_mean_ci_is_student_t_over_seeds():
    mean, low, high = stats.mean_ci([1.0, 2.0, 3.0])
    assert mean == 2.0
    assert (low, high) == pytest.approx((2 - 2.4841, 2 + 2.4841), abs=1e-3)
    assert math.isnan(stats.mean_ci([4.0])[1])
    assert math.isnan(stats.mean_ci([])[0])


def test_rate_ci_uses_wilson_for_one_seed_and_clipped_t_for_several():
    assert stats.rate_ci([0.5], 10) == pytest.approx((0.5, 0.2366, 0.7634), abs=1e-4)
    mean, low, high = stats.mean_ci([0.2, 0.4])
    assert stats.rate_ci([0.2, 0.4], 10) == pytest.approx((mean, max(0.0, low), min(1.0, high)))
    assert stats.rate_ci([0.0, 0.1], 10)[1] == 0.0  # a rate's interval stays in [0, 1]


def _frame():
    rows = []
    for replicate in (0, 1):
        for model, shift in (("X0", 0.0), ("X1", 0.1)):
            for code, success in ((10, 0.5), (50, 0.7), (90, 0.1)):
                rows.append({"cell_size": 0.5, "state_model": model, "algorithm": "q_learning",
                             "reward_code": code, "replicate": replicate,
                             "success": success + shift + 0.01 * replicate,
                             "failure": 0.0, "inconclusive": 0.0, "n_validation": 100})
    return pd.DataFrame(rows)


def test_reward_ranks_and_paired_differences():
    frame = _frame()
    ranks = ex.reward_ranks(frame)
    assert set(ranks[ranks.reward_code == 50]["rank"]) == {1.0}
    assert set(ranks[ranks.reward_code == 90]["rank"]) == {3.0}
    assert np.allclose(ex.mean_rank_by_seed(ranks, 10), [2.0, 2.0])
    difference = ex.paired_difference(frame, "success", "state_model", "X1", "X0")
    assert np.allclose(difference, [0.1, 0.1])
    assert ex.paired_difference(frame, "success", "state_model", "X2", "X0").size == 0


def test_summarise_gives_means_and_bounds_per_group():
    summary = ex.summarise(_frame(), ["state_model", "reward_code"])
    assert len(summary) == 6 and set(summary["n_seeds"]) == {2}
    row = summary[(summary.state_model == "X1") & (summary.reward_code == 50)].iloc[0]
    assert row["success"] == pytest.approx(0.805)
    assert row["success_low"] < row["success"] < row["success_high"]


def test_study_plans():
    quick = ex.STUDY_SIZES["quick"]
    configs = ex.sweep_configs(quick)
    assert len(configs) == 9 * len(quick.models_coarse) + \
        len(quick.models_fine) * len(quick.rewards_fine)
    assert all(c.algorithm == "q_learning" for c in configs)
    full = ex.sweep_configs(ex.STUDY_SIZES["full"])
    x0 = next(c for c in full if (c.state_model, c.cell_size, c.reward_code) == ("X0", 0.5, 90))
    assert x0.n_episodes == 37_970_000  # Table 5.2
    table = ex.table_5_3_configs(ex.STUDY_SIZES["full"])
    assert [(c.state_model, c.algorithm, c.n_episodes) for c in table[:3]] == [
        ("X0", "q_learning", 76_000_000), ("X1", "trq", 17_390_000),
        ("X2", "trq", 14_260_000)]
    tree = ex.design_tree(configs)
    assert tree["X0 (Q-learning)"]["0.5 m"] == list(ex.REWARD_CODES)


@pytest.mark.parametrize("fields, message", [
    ({"algorithm": "sarsa"}, "algorithm"), ({"n_episodes": -1}, "n_episodes"),
    ({"test_every": 0}, "test_every"), ({"reward_code": 11}, "reward_code"),
])
def test_invalid_runs_name_the_field(fields, message):
    with pytest.raises(ValueError, match=message):
        ex.DeployRun.of(**fields)


def test_train_and_test_runs_as_a_cached_sweep_job(tmp_path):
    config = ex.DeployRun.of(n_episodes=5, test_every=5, n_curve_tests=1, n_validation=2)
    first = run_sweep(jobs(ex.train_and_test, [config], 2), root_seed=0, executor="serial",
                      cache_dir=tmp_path, progress=False).raise_if_failed()
    again = run_sweep(jobs(ex.train_and_test, [config], 2), root_seed=0, executor="serial",
                      cache_dir=tmp_path, progress=False)
    assert again.cached == 2
    frame = ex.results_frame(first)
    assert list(frame["replicate"]) == [0, 1] and set(frame["episodes"]) == {5}
    curves = ex.curves_frame(first)
    assert len(curves) == 4


def test_figures_draw(q_run, tmp_path):
    env = HoseDeployEnv(state_model="X0")
    env.reset(seed=0)
    fig, _ = plots.initial_configuration_figure(env)
    episode = ex.greedy_episode(env, q_run["policy"], 5)
    assert episode["hoses"].shape[0] == len(episode["actions"]) + 1
    plots.episode_figure(episode, env.config)
    plots.hose_evolution_figure(episode, env.config)
    gif = plots.episode_gif(episode, env.config, tmp_path / "episode.gif")
    assert gif.stat().st_size > 0
    plots.reward_distance_figure()
    tree = ex.design_tree(ex.sweep_configs(ex.STUDY_SIZES["smoke"]))
    plots.design_hierarchy_figure(tree)
    plots.design_tree_figure(tree)
    matplotlib.pyplot.close("all")


def test_failure_reasons_add_up_to_the_failure_rate(q_run):
    assert sum(q_run["failure_reasons"].values()) == pytest.approx(q_run["failure"])
    assert all(isinstance(reason, str) and reason for reason in q_run["failure_reasons"])


def test_lattice_reachability_on_hand_built_configurations():
    env = HoseDeployEnv(state_model="X0")
    hose = np.array([[0, 0], [0.6, 0], [0.6, 0.4]])  # tip (0.6, 0.4)
    env.set_configuration(hose, goal=(0.2, 0.3))  # one cell west: reachable
    assert ex.lattice_reachable(env)
    env.set_configuration(hose, goal=(-0.9, -0.9))  # its cell's lattice points are > 1 m out
    assert not ex.lattice_reachable(env)


def test_reference_controller_counts_every_episode():
    env = HoseDeployEnv(state_model="X0")
    counts = ex.reference_outcomes(env, 10, 0)
    assert counts["goal"] + counts["failure"] + counts["inconclusive"] == 10
    assert 0 <= counts["reachable"] <= 10
    assert sum(counts["reasons"].values()) == counts["failure"]


def test_unseen_decisions_are_counted_against_the_known_states():
    env = HoseDeployEnv(state_model="X0")
    policy = np.zeros(env.observation_space.n, dtype=np.int64)
    none = ex.greedy_outcomes(env, policy, 6, 1, known=np.zeros(512, dtype=bool))
    every = ex.greedy_outcomes(env, policy, 6, 1, known=np.ones(512, dtype=bool))
    assert none["unseen_decisions"] == none["steps"] > 0 and every["unseen_decisions"] == 0


def test_states_visited_counts_what_training_observed(q_run):
    assert 0 < q_run["states_visited"] <= 512
    assert 0.0 <= q_run["unseen_decision_fraction"] <= 1.0


def test_training_env_pools_states_and_the_test_env_does_not(monkeypatch):
    made = []

    class Recording(HoseDeployEnv):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self)

    monkeypatch.setattr(ex, "HoseDeployEnv", Recording)
    ex.train_and_test(ex.DeployRun.of(n_episodes=10, test_every=10, n_curve_tests=2,
                                   n_validation=3), np.random.default_rng(0))
    train, test = made
    assert train.state_pool and train.pool  # states met while learning joined the pool
    assert not test.state_pool and not test.pool


def test_diagnostic_runs_change_only_the_step_size():
    quick = ex.STUDY_SIZES["quick"]
    table = ex.table_5_3_configs(quick)[0]
    diagnostic = ex.diagnostic_configs(quick)[0]
    assert diagnostic.alpha == ex.DIAGNOSTIC_ALPHA < 1 == table.alpha
    assert diagnostic.n_curve_tests == 0  # validation only: no figure draws its curve
    assert diagnostic.replace(alpha=1.0, n_curve_tests=table.n_curve_tests) == table


def test_runs_without_a_curve_validate_as_runs_with_one():
    """A run's curve tests draw from their own stream: dropping them (n_curve_tests = 0) or
    spacing them out leaves training and validation exactly as they were."""
    base = ex.DeployRun.of(state_model="X1", algorithm="trq", n_episodes=60, test_every=20,
                           n_curve_tests=3, n_validation=20, mismatch_samples=0)
    results = [ex.train_and_test(config, np.random.default_rng(4))
               for config in (base, base.replace(n_curve_tests=0),
                              base.replace(test_every=60, n_curve_tests=1))]
    assert [len(r["curve"]["episodes"]) for r in results] == [4, 0, 2]
    for other in results[1:]:
        for key in ("success", "failure", "inconclusive", "env_steps", "states_visited"):
            assert other[key] == results[0][key], key
        assert np.array_equal(other["policy"], results[0]["policy"])
    with pytest.raises(ValueError, match="n_curve_tests"):
        base.replace(n_curve_tests=-1)


def test_study_size_seeds_override_every_kind_of_run():
    quick = ex.STUDY_SIZES["quick"]
    assert quick.n_diagnostic_seeds == quick.diagnostic_seeds < quick.table_seeds
    assert quick.with_seeds(0) is quick
    seven = quick.with_seeds(7)
    assert (seven.n_seeds, seven.table_seeds, seven.n_diagnostic_seeds,
            seven.sensitivity_seeds) == (7, 7, 7, 7)
    trq = [c for c in ex.table_5_3_configs(quick) if c.algorithm == "trq"]
    assert {c.test_every for c in trq} == {quick.trq_test_every}


def test_sensitivity_runs_reach_the_task_and_the_hose():
    base = ex.DeployRun.of(state_model="X1", algorithm="trq", n_episodes=0, test_every=1,
                           n_curve_tests=1, n_validation=20, mismatch_samples=0)
    weak, soft = ex.sensitivity_configs(base, [0.01, 10.0], [1.0e6])
    assert weak.task.robot_max_force == 0.01 and soft.hose.youngs_modulus == 1.0e6
    assert weak.robot_max_force == 0.01 and soft.youngs_modulus == 1.0e6  # read through
    assert base.hose == HoseParams()  # plain runs keep the library's hose
    assert weak.replace(robot_max_force=10.0, youngs_modulus=base.youngs_modulus,
                        n_curve_tests=base.n_curve_tests) == base
    assert weak.n_curve_tests == 0  # the study reports validation only
    with pytest.raises(ValueError, match="no field"):
        base.replace(robot_max_forces=1.0)
    result = ex.train_and_test(weak, np.random.default_rng(0))
    # a robot that can exert 0.01 N cannot move a hose lying on the floor: no episode succeeds
    assert result["success"] == 0.0
    assert sum(v for k, v in result["failure_reasons"].items() if k.startswith("infeasible")) > 0.5
