"""Chapter 6: starting an agent from a Q-table, the transfer protocols, the model agreement."""

import numpy as np
import pytest

from hosekit.agents import make_agent
from hosekit.ch6 import layered
from hosekit.deploy import HoseDeployEnv, TaskConfig


def test_an_agent_starts_from_a_q_table_with_an_empty_model():
    env = HoseDeployEnv(state_model="X0", hose_model="simple")
    learnt = make_agent("trq", env, rng=0)
    learnt.train(env, 5, deterministic=True, progress=False)
    assert learnt.known_pairs > 0
    refined = make_agent("trq", env, rng=1, q=learnt.q)
    assert np.array_equal(refined.q, learnt.q) and refined.q is not learnt.q
    assert refined.known_pairs == 0 and refined.counters.episodes == 0
    with pytest.raises(ValueError, match="q must"):
        make_agent("q_learning", env, rng=0, q=np.zeros((3, 4)))


def test_invalid_transfer_runs_name_the_field():
    with pytest.raises(ValueError, match="protocol"):
        layered.TransferRun(protocol="brute")
    with pytest.raises(ValueError, match="algorithm"):
        layered.TransferRun(protocol="simple_then_q", algorithm="trq", pretrain_episodes=5)
    with pytest.raises(ValueError, match="pretrain_episodes"):
        layered.TransferRun(protocol="simple_then_trq")
    with pytest.raises(ValueError, match="hose_model"):
        layered.TransferRun(task=TaskConfig(hose_model="simple"))


def test_every_protocol_at_every_reading_and_cell_size():
    configs = layered.transfer_configs(layered.LAYERED_SIZES["smoke"])
    keys = {(c.task.reading, c.cell_size, c.protocol) for c in configs}
    assert len(keys) == len(configs) == 2 * 2 * 4
    assert all(c.task.hose_model == "geds" for c in configs)


def test_a_layered_run_refines_on_geds_and_counts_only_geds_steps():
    run = layered.TransferRun.of(state_model="X0", protocol="simple_then_q",
                                 algorithm="q_learning", pretrain_episodes=6, n_episodes=4,
                                 test_every=2, pretrain_test_every=3, n_curve_tests=2,
                                 n_validation=3)
    result = layered.transfer_job(run, np.random.default_rng(0))
    curve = result["curve"]
    assert curve["phase"] == ["simple"] * 3 + ["geds"] * 2
    assert curve["geds_steps"][:3] == [0, 0, 0] and curve["geds_steps"][-1] == result["geds_steps"]
    assert result["simple_steps"] > 0 and result["geds_episodes"] == 4
    assert result["success"] + result["failure"] + result["inconclusive"] == pytest.approx(1)


def test_the_models_agree_on_most_steps_of_a_walk():
    run = layered.AgreementRun(task=TaskConfig(state_model="X0"), n_configurations=4)
    result = layered.agreement_job(run, np.random.default_rng(0))
    assert 0 < result["pairs"] == sum(result["confusion"].values())
    assert 0 <= result["same_state"] <= result["pairs"]
    assert result["same_outcome"] >= result["pairs"] // 2


def test_outcome_classes_group_every_refused_move():
    assert layered.outcome_class("failure", "infeasible move (robot force above its limit)") == \
        layered.outcome_class("failure", "simulator error (not_converged)") == layered.INFEASIBLE
    assert layered.outcome_class("goal", "tip in the goal cell") == "goal"
    assert layered.outcome_class("failure", "hose crosses itself") == "hose crosses itself"
