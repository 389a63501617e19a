"""The deep-RL comparison's library (``hosekit.ch6.deep``) without the optional extra: the
one-hot state, run settings, the comparison's configurations and text, the runner's skip of
a notebook whose extra is missing, and the message that says how to install it."""

import numpy as np
import pandas as pd
import pytest

from hosekit.ch6 import deep
from hosekit.deploy import HoseDeployEnv, HoseTeamEnv
from hosekit.deploy.states import decode


@pytest.mark.parametrize("cls, fields", [(HoseDeployEnv, {"state_model": "X1"}),
                                         (HoseTeamEnv, {"n_robots": 2})])
def test_one_hot_state_sets_one_bit_per_variable(cls, fields):
    env = cls(**fields)
    wrapped = deep.OneHotState(env)
    obs, _ = wrapped.reset(seed=2)
    radices = env.config.radices
    assert obs.shape == (sum(radices),) and obs.dtype == np.float32
    assert obs.sum() == len(radices)  # one bit per variable
    hot = np.flatnonzero(obs)
    values = decode(env.state, radices)
    offsets = np.concatenate(([0], np.cumsum(radices)[:-1]))
    np.testing.assert_array_equal(hot, offsets + np.array(values))
    assert wrapped.observation_space.contains(obs)


def test_one_hot_needs_the_tabular_observation():
    with pytest.raises(ValueError, match="OneHotState encodes tabular states"):
        deep.OneHotState(HoseDeployEnv(observation="hose"))


@pytest.mark.parametrize("field, value, message", [
    ("algorithm", "a2c", "algorithm must be one of"),
    ("observation", "pixels", "observation must be one of"),
    ("total_steps", 0, "total_steps"),
])
def test_bad_run_settings_are_named(field, value, message):
    with pytest.raises(ValueError, match=message):
        deep.DeepRun(**{field: value})


def test_the_comparison_covers_both_readings_and_the_team():
    configs = deep.deep_configs(deep.DEEP_SIZES["quick"])
    tasks = {(c.task.n_robots, c.task.reading) for c in configs}
    assert tasks == {(1, "thesis"), (1, "physical"), (2, "thesis")}
    assert len(configs) == 3 * len(deep.ALGORITHMS) * len(deep.OBSERVATIONS)
    assert {c.n_validation for c in configs} == {1000}


@pytest.mark.skipif(deep.deep_available(), reason="the extra is installed")
def test_without_the_extra_the_job_says_how_to_install_it():
    with pytest.raises(ImportError, match="make deep"):
        deep.deep_job(deep.DeepRun(), np.random.default_rng(0))


def _summary(network, tabular):
    rows = []
    for algorithm, observation, (mean, low, high), calls, steps in (
            ("ppo", "hose", network, 20_000, 20_000),
            ("ppo", "onehot", (0.5, 0.45, 0.55), 20_000, 20_000),
            ("trq", "tabular", tabular, 2_800, 70_000)):
        rows.append({"n_robots": 1, "reading": "thesis", "algorithm": algorithm,
                     "observation": observation, "n_seeds": 3, "success": mean,
                     "success_low": low, "success_high": high, "env_steps": calls,
                     "agent_steps": steps, "episodes": steps // 4})
    return pd.DataFrame(rows)


def _curve(algorithm, observation, replicate, calls, steps, success):
    return pd.DataFrame({"n_robots": 1, "reading": "thesis", "algorithm": algorithm,
                         "observation": observation, "replicate": replicate,
                         "env_steps": calls, "agent_steps": steps, "success": success})


def test_the_comparison_reads_each_curve_at_the_others_budget():
    """At equal calls the network's curve is read at the tabular agent's calls; at equal steps
    the tabular agent's curve at the network's steps; both averaged over seeds."""
    curves = pd.concat([
        _curve("ppo", "hose", 0, [0, 10_000, 20_000], [0, 10_000, 20_000], [0.0, 0.4, 0.9]),
        _curve("ppo", "hose", 1, [0, 10_000, 20_000], [0, 10_000, 20_000], [0.0, 0.2, 0.9]),
        # TRQ: its calls lag its steps; two seeds with points at different places
        _curve("trq", "tabular", 0, [0, 2_000, 2_800], [0, 10_000, 70_000], [0.0, 0.5, 0.8]),
        _curve("trq", "tabular", 1, [0, 1_000, 2_800], [0, 40_000, 70_000], [0.0, 0.6, 0.8]),
    ])
    text = deep.comparison_text(_summary((0.9, 0.88, 0.92), (0.77, 0.74, 0.80)), {}, curves)
    # network at 2,800 calls: seeds read 0.112 and 0.056
    assert "at the tabular agent's 2,800 calls its learning curve reads 8.4 %" in text
    # TRQ at 20,000 steps: seed 0 reads 0.5 + 0.3 * 10/60 = 0.55, seed 1 0.6 * 20/40 = 0.3
    assert "at its 20,000 environment steps the tabular agent's curve reads 42.5 %" in text
    assert "(70,000 environment steps, 17,500 episodes)" in text


def test_a_curve_is_not_read_beyond_the_range_its_seeds_cover():
    curves = _curve("trq", "tabular", 0, [0, 100], [0, 1_000], [0.0, 1.0])
    assert np.isnan(deep._curve_at(curves, 2_000, "agent_steps"))
    assert deep._curve_at(curves, 500, "agent_steps") == pytest.approx(0.5)
    single = _curve("trq", "tabular", 0, [100], [1_000], [0.3])
    assert np.isnan(deep._curve_at(single, 100))


def test_the_tabular_agents_may_call_the_simulator_as_often_as_the_networks_step():
    size = deep.DEEP_SIZES["quick"]
    runs = deep.tabular_runs(size)
    assert {(robots, reading, fields["algorithm"]) for robots, reading, fields in runs} == {
        (1, "thesis", "q_learning"), (1, "thesis", "trq"), (1, "physical", "q_learning"),
        (1, "physical", "trq"), (2, "thesis", "q_learning"), (2, "thesis", "trq")}
    for robots, _, fields in runs:
        budget = size.total_steps if robots == 1 else size.team_total_steps
        assert fields["call_budget"] == budget and fields["n_validation"] == 1000


def test_the_comparison_text_says_what_the_intervals_say():
    text = deep.comparison_text(_summary((0.9, 0.88, 0.92), (0.77, 0.74, 0.80)),
                                {(1, "thesis"): {"planner's ceiling": 1.0}})
    assert "On the hose observation: PPO, 90.0 % [88.0, 92.0]" in text
    assert "above it (the intervals do not overlap), +13.0 points" in text
    assert "The planner's ceiling is 100.0 %, 10.0 points above it" in text
    assert "On the X one-hot: PPO, 50.0 % [45.0, 55.0] after 20,000 calls, below it" in text
    overlap = deep.comparison_text(_summary((0.78, 0.7, 0.86), (0.77, 0.74, 0.80)))
    assert "not separated" in overlap


def test_references_come_from_the_recorded_tables(tmp_path):
    assert deep.references(tmp_path) == {}
    pd.DataFrame({"reading": ["thesis"], "n_robots": [1], "cell_size": [0.5],
                  "hose_length": [1.0], "ceiling": [0.97]}).to_csv(
        tmp_path / "ch5_ceiling_thesis.csv", index=False)
    assert deep.references(tmp_path) == {(1, "thesis"): {"planner's ceiling": 0.97}}


def test_the_runner_skips_a_notebook_whose_extra_is_missing(tmp_path):
    import nbformat

    from hosekit.run import missing_requirements

    notebook = nbformat.v4.new_notebook()
    notebook.metadata["hosekit"] = {"requires": ["numpy", "no_such_module_here"]}
    path = tmp_path / "ch9_x.ipynb"
    nbformat.write(notebook, str(path))
    assert missing_requirements(path) == ["no_such_module_here"]


def test_the_long_run_sentence_is_read_from_its_table(tmp_path):
    assert deep.long_team_text(tmp_path) == ""
    pd.DataFrame([{"n_robots": 2, "reading": "thesis", "algorithm": "ppo",
                   "observation": "hose", "n_seeds": 3, "success": 0.2, "success_low": 0.1,
                   "success_high": 0.3, "env_steps": 200_000}]).to_csv(
        tmp_path / f"{deep.LONG_TABLE}.csv", index=False)
    short = pd.DataFrame([{"n_robots": 2, "reading": "thesis", "algorithm": "ppo",
                           "observation": "hose", "success": 0.05, "success_low": 0.0,
                           "success_high": 0.08, "env_steps": 20_000}])
    text = deep.long_team_text(tmp_path, short)
    assert "PPO on the hose observation for 200,000 steps" in text
    assert "20.0 % [10.0, 30.0], against 5.0 % [0.0, 8.0] after 20,000 steps" in text
    assert "+15.0 points for 10 times the budget (the intervals do not overlap)" in text


def test_the_long_run_is_the_full_profiles_team_budget():
    full = deep.DEEP_SIZES["full"]
    assert deep.LONG_TEAM.total_steps == full.team_total_steps == 10 * deep.DEEP_SIZES[
        "quick"].team_total_steps
    assert deep.LONG_TEAM.task.n_robots == 2 and deep.LONG_TEAM.task.reading == "thesis"


@pytest.mark.skipif(deep.deep_available(), reason="the extra is installed")
def test_the_long_run_command_says_how_to_install_the_extra(capsys):
    with pytest.raises(SystemExit) as stop:
        deep.main(["--data", "unused"])
    assert stop.value.code == 2 and "make deep" in capsys.readouterr().err
