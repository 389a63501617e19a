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


# --- the transfer protocols on the two-robot team task -----------------------------------------

def test_the_single_robot_transfer_seed_is_unchanged():
    """The seeds of results epoch 2 (``hosekit.report.RESULTS_EPOCH``): a change that moves
    them starts a new epoch, with every committed output regenerated."""
    from hosekit.sweeps import job_seed

    seed = job_seed(0, layered.TransferRun())
    assert seed.entropy == 0
    assert seed.spawn_key == (110404402, 3310371790, 1638272892, 1761379856, 0)
    quick = layered.transfer_configs(layered.LAYERED_SIZES["quick"])[6]
    assert (quick.protocol, quick.cell_size, quick.task.reading) == \
        ("simple_then_trq", 0.2, "thesis")
    assert quick.n_validation == 1000
    assert job_seed(0, quick).spawn_key == (2725960404, 749711581, 1277090745, 1129472394, 0)
    team = layered.team_transfer_configs(layered.LAYERED_SIZES["smoke"])[0]
    assert job_seed(0, team).spawn_key != seed.spawn_key


def test_a_transfer_run_refuses_the_other_task():
    from hosekit.deploy.settings import TeamConfig

    with pytest.raises(ValueError, match="task must be a TeamConfig"):
        layered.TeamTransferRun(task=TaskConfig())
    with pytest.raises(ValueError, match="task must be a TaskConfig"):
        layered.TransferRun(task=TeamConfig())
    with pytest.raises(ValueError, match="hose_model"):
        layered.TeamTransferRun(task=TeamConfig(hose_model="simple"))
    with pytest.raises(ValueError, match="state_capacity"):
        layered.TeamTransferRun(state_capacity=0)


def test_the_team_protocols_are_the_two_robot_runs():
    configs = layered.team_transfer_configs(layered.LAYERED_SIZES["smoke"], cell_size=0.2)
    assert [c.protocol for c in configs] == list(layered.PROTOCOLS)
    assert all(isinstance(c, layered.TeamTransferRun) and c.task.n_robots == 2
               and c.reward_code == 210 and c.cell_size == 0.2 and c.task.hose_model == "geds"
               and c.task.reading == "thesis" for c in configs)


@pytest.mark.parametrize("protocol", layered.PROTOCOLS)
def test_every_protocol_runs_on_the_team_task(protocol):
    size = layered.LAYERED_SIZES["smoke"]
    config = next(c for c in layered.team_transfer_configs(size) if c.protocol == protocol)
    result = layered.transfer_job(config, np.random.default_rng(0))
    rates = [result[r] for r in ("success", "failure", "inconclusive")]
    assert all(0 <= r <= 1 for r in rates) and sum(rates) == pytest.approx(1)
    assert result["n_validation"] == size.team_n_validation
    assert result["geds_episodes"] == config.n_episodes
    assert result["simple_episodes"] == config.pretrain_episodes
    assert (result["simple_steps"] > 0) == (protocol != "geds")
    assert (result["geds_steps"] > 0) == (protocol != "simple_only")
    assert 0 < result["states_numbered"] <= config.state_capacity


def test_the_pretrained_team_q_table_fits_the_geds_team_env(monkeypatch):
    config = layered.team_transfer_configs(layered.LAYERED_SIZES["smoke"])[2]
    assert config.protocol == "simple_then_trq"
    made = []
    original = layered.make_agent

    def spy(algorithm, env, settings=None, *, rng, q=None):
        agent = original(algorithm, env, settings, rng=rng, q=q)
        made.append((env, q, agent))
        return agent

    monkeypatch.setattr(layered, "make_agent", spy)
    layered.transfer_job(config, np.random.default_rng(1))
    (simple_env, _, simple), (geds_env, q, _) = made
    assert simple_env.unwrapped.config.hose_model == "simple"
    assert geds_env.unwrapped.config.hose_model == "geds"
    assert simple_env.index is geds_env.index  # one state numbering for both models
    assert q is not None and np.array_equal(q, simple.q)
    assert q.shape == (geds_env.observation_space.n, geds_env.action_space.n) == \
        (config.state_capacity, geds_env.action_space.n)


def test_reach_table_never_gives_negative_steps():
    """Two seeds reaching the level at 0 and 4,000 GEDS steps: the t-interval's lower end
    (about -25,000) is clipped at 0, the upper end is kept."""
    import pandas as pd

    curves = pd.DataFrame({
        "reading": ["thesis"] * 4, "cell_size": [0.5] * 4, "protocol": ["geds"] * 4,
        "replicate": [0, 0, 1, 1], "success": [0.9, 0.9, 0.1, 0.9],
        "geds_steps": [0.0, 100.0, 0.0, 4000.0], "train_time_s": [0.0, 0.1, 0.0, 3.0]})
    summary = pd.DataFrame({"reading": ["thesis"], "cell_size": [0.5], "protocol": ["geds"],
                            "success": [0.9]})
    row = layered.reach_table(curves, summary).iloc[0]
    assert row["seeds_reaching"] == 2 and row["geds_steps"] == 2000.0
    assert row["geds_steps_low"] == 0.0 and row["train_time_s_low"] == 0.0
    assert row["geds_steps_high"] > 4000.0
