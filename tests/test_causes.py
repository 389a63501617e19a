"""The Table 5.3 counterfactuals (hosekit.ch5.causes) on tiny runs."""

import numpy as np
import pytest

from hosekit.agents import QLearning
from hosekit.ch5 import causes
from hosekit.ch5 import single as ex
from hosekit.experiment.protocol import OUTCOMES
from hosekit.sweeps import job_rng

TINY = {"n_episodes": 30, "test_every": 15, "n_curve_tests": 0, "n_validation": 8,
        "mismatch_samples": 0}


@pytest.fixture(scope="module")
def tiny_run():
    return ex.DeployRun.for_reading("thesis", state_model="X1", algorithm="trq", **TINY)


@pytest.fixture(scope="module")
def unchanged(tiny_run):
    return causes.train_unchanged(tiny_run, job_rng(0, tiny_run, 0))


def test_the_unchanged_job_repeats_train_and_test(tiny_run, unchanged):
    committed = ex.train_and_test(tiny_run, job_rng(0, tiny_run, 0))
    test = unchanged["tests"]["unchanged"]
    for outcome, rate in zip(OUTCOMES, ("success", "failure", "inconclusive"), strict=True):
        assert test[outcome] / test["n_validation"] == committed[rate]
    assert unchanged["training"]["episodes"] == committed["episodes"] == 30
    assert unchanged["training"]["env_steps"] == committed["env_steps"]


def test_every_test_of_the_job_has_consistent_counts(unchanged):
    tests = unchanged["tests"]
    assert set(tests) == {"unchanged", "random_ties", "unseen_random", "step_limit"}
    for counts in tests.values():
        assert counts["goal"] + counts["failure"] + counts["inconclusive"] == 8
        assert np.bincount(counts["outcomes"], minlength=3).tolist() == [
            counts["goal"], counts["failure"], counts["inconclusive"]]
        assert 0 <= counts["tied_steps"] <= counts["steps"]
        assert 0 <= counts["unseen_steps"] <= counts["steps"]
        for name in ("revisits", "cell_revisits", "tied_inconclusive", "positive_inconclusive"):
            assert 0 <= counts[name] <= counts["inconclusive"]
    # the first 10 steps of a 20-step test are those of the 10-step test
    ended = tests["unchanged"]["outcomes"] != OUTCOMES.index("inconclusive")
    assert np.array_equal(tests["step_limit"]["outcomes"][ended],
                          tests["unchanged"]["outcomes"][ended])
    assert tests["step_limit"]["steps"] >= tests["unchanged"]["steps"]


def test_a_training_change_trains_its_own_agent(tiny_run):
    result = causes.train_no_cache(tiny_run, job_rng(0, tiny_run, 0))
    assert list(result["tests"]) == ["no_cache"]
    assert result["training"]["algorithm"] == "q_learning"
    assert result["training"]["cache_fraction"] == 0.0
    more = causes.train_more(tiny_run, job_rng(0, tiny_run, 0))
    assert more["training"]["episodes"] == causes.TRAINING_FACTOR * 30


def test_random_ties_without_ties_is_the_first_maximum():
    q = np.random.default_rng(3).normal(size=(60, 4))
    agent = QLearning(60, 4, rng=0)
    agent.q[:] = q
    policy = causes.GreedyPolicy(q, "random_ties", rng=np.random.default_rng(4))
    assert not policy.tied.any()
    assert [policy(s) for s in range(60)] == agent.greedy_policy().tolist()


def test_random_ties_draw_among_the_maximal_actions_only():
    q = np.array([[0.0, 0.5, 0.5, -1.0], [0.0, 0.0, 0.0, 0.0]])
    policy = causes.GreedyPolicy(q, "random_ties", rng=np.random.default_rng(5))
    assert {policy(0) for _ in range(200)} == {1, 2}
    assert {policy(1) for _ in range(200)} == {0, 1, 2, 3}
    assert causes.GreedyPolicy(q)(0) == 1 and causes.GreedyPolicy(q)(1) == 0


def test_unseen_random_only_differs_in_unseen_states():
    rng = np.random.default_rng(6)
    q = rng.integers(-1, 2, size=(40, 4)).astype(float)  # many ties on purpose
    known = rng.random(40) < 0.5
    policy = causes.GreedyPolicy(q, "unseen_random", known, np.random.default_rng(7))
    first = np.argmax(q, axis=1)
    draws = np.array([[policy(s) for s in range(40)] for _ in range(50)])
    assert np.all(draws[:, known] == first[known])
    assert all(set(draws[:, s]) == {0, 1, 2, 3} for s in np.flatnonzero(~known))
    assert policy.unseen(int(np.flatnonzero(~known)[0]))


def test_the_table_of_a_tiny_sweep(tmp_path):
    table = causes.run_causes("smoke", 2, trainings=("unchanged", "q_init_optimistic"),
                              executor="serial", cache_dir=tmp_path / "cache",
                              data_dir=tmp_path, progress=False)
    assert len(table) == 3 * 5
    assert set(table.counterfactual) == {"unchanged", "random_ties", "unseen_random",
                                         "step_limit", "q_init_optimistic"}
    total = table.success + table.failure + table.inconclusive
    assert np.allclose(total, 1.0)
    assert (table.n_seeds == 2).all() and (table.n_validation == 10).all()
    base = table[table.counterfactual == "unchanged"]
    assert np.allclose(base.inconclusive_change, 0.0)
    assert np.allclose(base.inconclusive, base.unchanged_inconclusive)
    x2 = table[table.state_model == "X2"].iloc[0]
    assert x2.thesis_success == ex.THESIS_TABLE_5_3["X2"]["success"]
    assert table.loc[table.counterfactual == "step_limit", "test_step_limit"].eq(20).all()
    read = causes.causes_table(tmp_path)
    assert read is not None and len(read) == len(table)
    assert causes.causes_table(tmp_path / "empty") is None


def test_bad_arguments_raise_naming_them(tiny_run):
    q = np.zeros((3, 4))
    with pytest.raises(ValueError, match="rule"):
        causes.GreedyPolicy(q, "softmax")
    with pytest.raises(ValueError, match="known"):
        causes.GreedyPolicy(q, "unseen_random", np.ones(2, dtype=bool),
                            np.random.default_rng(0))
    with pytest.raises(ValueError, match="known"):
        causes.GreedyPolicy(q, "unseen_random", rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="rng"):
        causes.GreedyPolicy(q, "random_ties", rng=0)
    with pytest.raises(ValueError, match="q must"):
        causes.GreedyPolicy(np.full((2, 2), np.nan))
    with pytest.raises(ValueError, match="training"):
        causes.counterfactual_job(tiny_run, np.random.default_rng(0), "random_ties")
    with pytest.raises(ValueError, match="config"):
        causes.counterfactual_job("X1", np.random.default_rng(0))
    with pytest.raises(ValueError, match="n_seeds"):
        causes.causes_jobs([tiny_run], 0)
    with pytest.raises(ValueError, match="trainings"):
        causes.causes_jobs([tiny_run], 1, ("longer",))
    with pytest.raises(ValueError, match="profile"):
        causes.run_causes("huge")
    with pytest.raises(ValueError, match="workers"):
        causes.run_causes("smoke", workers=0)
    with pytest.raises(ValueError, match="reading"):
        causes.causes_table(reading="mine")
