"""Fig. 5.20's variants (the readings of #210, the strain rules), the long two-robot runs and the
tabular-ceiling tables of chapter 5."""

import math

import numpy as np
import pandas as pd
import pytest

from hosekit.ch5 import single, tables, team, team_scale
from hosekit.deploy.settings import REWARD_DISTANCE_READINGS
from hosekit.experiment.protocol import notebook_base

SIZES = team.TEAM_SIZES["smoke"]


def _base(reading="thesis"):
    base, _ = notebook_base(team.TeamRun, reading, robot_max_force=0.0, youngs_modulus=0.0,
                            hose_length=0.0, max_strain=0.0, max_turn_deg=0.0)
    return team.sized_base(base, SIZES)


def test_reading_configs_cover_every_other_reading_of_210():
    base = _base()
    configs = team.reading_configs(base, SIZES)
    assert len(configs) == len(team.REWARD_210_READINGS) - 1 == 7
    seen = {(c.distance_reading, c.collision_sign) for c in configs}
    assert ("centimetres", 1.0) not in seen  # base's own reading: the main sweep runs it
    assert seen | {("centimetres", 1.0)} == set(team.REWARD_210_READINGS)
    for config in configs:
        assert (config.algorithm, config.reward_code, config.cell_size) == ("trq", 210, 0.5)
        assert config.task.reading == "thesis"


def test_strain_rules_are_named_exactly():
    base = _base()
    run = team._best_run(base, SIZES)
    configs = team.strain_rule_configs(base, SIZES)
    names = [team.strain_rule_name(c, run) for c in configs]
    assert names == [n for n, changes in team.STRAIN_RULES.items() if changes]
    assert team.strain_rule_name(run, run) == "refused, episode goes on"
    # a reading variant keeps its run's rule; other rules are "other", never a near match
    variant = run.replace(collision_sign=-1.0, **REWARD_DISTANCE_READINGS["cells"])
    assert team.strain_rule_name(variant, run) == "refused, episode goes on"
    assert team.strain_rule_name(run.replace(length=1.5), run) == "other"
    assert team.strain_rule_name(run.replace(max_strain=math.inf, strain_cap_fails=True),
                                 run) == "other"
    physical = team._best_run(_base("physical"), SIZES)
    assert team.strain_rule_name(physical, run) == "other"
    with pytest.raises(ValueError, match="thesis reading"):
        team.strain_rule_configs(_base("physical"), SIZES)


def test_reading_rows_refuse_mixed_rules_and_count_seeds():
    runs = pd.DataFrame({"distance_reading": ["cells"] * 4, "collision_sign": [1.0] * 4,
                         "strain_rule": ["a"] * 4, "replicate": [0, 0, 1, 1],
                         "success": [0.1, 0.3, 0.2, 0.2]})
    (row,) = tables.reading_rows(runs, "quick")
    assert row["n_seeds"] == 2 and row["ours"] == pytest.approx(0.2)
    assert "d in cells, o(V) added as printed" in row["quantity"]
    runs.loc[0, "strain_rule"] = "b"
    with pytest.raises(ValueError, match="one strain rule"):
        tables.reading_rows(runs, "quick")


def test_curve_points_double_up_to_the_length():
    assert team_scale.curve_points(256_000) == [1000 * 2**k for k in range(9)]
    assert team_scale.curve_points(3000) == [1000, 2000, 3000]
    assert team_scale.curve_points(500) == [500]
    with pytest.raises(ValueError, match="n_episodes"):
        team_scale.curve_points(0)


class _Stop(Exception):
    pass


def test_a_long_run_resumes_to_the_same_agent(tmp_path, monkeypatch):
    config = _base().replace(cell_size=0.5, reward_code=10, algorithm="trq", n_episodes=1500,
                             n_validation=5, state_capacity=5000)
    whole = team_scale.run_long(config, 3, n_curve_tests=4, checkpoint_dir=tmp_path / "a",
                                progress=False)
    calls = []
    real = team_scale.greedy_outcomes

    def stop_at_the_second_point(*args):
        calls.append(1)
        if len(calls) == 2:  # the run dies after its first checkpoint
            raise _Stop
        return real(*args)

    monkeypatch.setattr(team_scale, "greedy_outcomes", stop_at_the_second_point)
    with pytest.raises(_Stop):
        team_scale.run_long(config, 3, n_curve_tests=4, checkpoint_dir=tmp_path / "b",
                            progress=False)
    tests = []
    monkeypatch.setattr(team_scale, "greedy_outcomes",
                        lambda *args: tests.append(1) or real(*args))
    resumed = team_scale.run_long(config, 3, n_curve_tests=4, checkpoint_dir=tmp_path / "b",
                                  progress=False)
    for key in ("episodes", "success", "failure", "inconclusive", "env_steps",
                "states_visited"):
        assert resumed[key] == whole[key], key
    pd.testing.assert_frame_equal(resumed["curve"].drop(columns="wall_time_s"),
                                  whole["curve"].drop(columns="wall_time_s"))
    assert len(tests) == 2  # the second curve point and the validation: the first was loaded
    assert len(list((tmp_path / "b").glob("*.agent.npz"))) == 1  # the earlier agent removed


def test_checkpoint_names_tell_runs_apart():
    config = _base().replace(cell_size=0.5, reward_code=210, algorithm="trq", n_episodes=1000)
    names = {team_scale.checkpoint_name(c, 0) for c in
             (config, config.replace(cell_size=0.2), config.replace(strain_cap_fails=True),
              config.replace(collision_sign=-1.0), config.replace(state_capacity=7))}
    assert len(names) == 5


def test_tabular_ceiling_rows_name_the_item_and_the_policy():
    table = pd.DataFrame([{"state_model": "X1", "n_robots": 1, "cell_size": 0.5,
                           "success": 0.9, "success_low": 0.88, "success_high": 0.92,
                           "stationary_success": 0.8, "stationary_success_low": 0.77,
                           "stationary_success_high": 0.83, "aliased_share": 0.4},
                          {"state_model": "X7", "n_robots": 1, "cell_size": 0.5,
                           "success": 0.1, "success_low": 0.0, "success_high": 0.2,
                           "stationary_success": 0.1, "stationary_success_low": 0.0,
                           "stationary_success_high": 0.2, "aliased_share": 0.1}])
    rows = tables.tabular_ceiling_rows(table, {"X1": "Table 5.3 (X1, TRQ-learning)"}, "quick")
    assert [r["item"] for r in rows] == ["Table 5.3 (X1, TRQ-learning)"] * 3
    assert all("empirical-MDP" in r["quantity"] for r in rows)
    assert not any("ceiling" in r["quantity"] for r in rows)  # an estimate, not a bound
    assert sum("not a bound" in r["quantity"] for r in rows) == 2
    assert [r["ours"] for r in rows] == pytest.approx([90.0, 80.0, 40.0])


def test_reading_ranks_share_the_distance_free_runs():
    sweep = pd.DataFrame({"cell_size": 0.5, "state_model": "X0", "algorithm": "q_learning",
                          "replicate": [0, 0, 0, 1, 1, 1], "reward_code": [10, 30, 40] * 2,
                          "success": [0.5, 0.4, 0.1, 0.6, 0.3, 0.2]})
    cells = sweep[sweep.reward_code != 10].assign(success=[0.7, 0.0, 0.7, 0.0])
    ranks = single.reading_ranks(sweep, cells)
    by = ranks.set_index(["distance_reading", "reward_code"])
    assert by.loc[("centimetres", 10), "mean_rank"] == 1.0
    assert by.loc[("cells", 10), "success"] == pytest.approx(0.55)  # the same runs
    assert by.loc[("cells", 30), "mean_rank"] == 1.0 and by.loc[("cells", 10), "mean_rank"] == 2
    assert np.all((ranks.success_low >= 0) & (ranks.success_high <= 1))
