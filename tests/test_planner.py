"""The task's ceiling (hosekit.experiment.planner): a search through the simulator finds known
solutions, proves hand-built goals unreachable, leaves the environment as it was, says unknown
when its budget runs out, and runs as a cached sweep job."""

import numpy as np
import pytest

from hosekit.ch5.single import lattice_reachable
from hosekit.deploy import HoseDeployEnv, HoseTeamEnv, TaskConfig, TeamConfig
from hosekit.experiment.planner import CeilingRun, ceiling, ceiling_job, plan, run_ceilings
from hosekit.geds import HoseParams
from hosekit.sweeps import jobs, run_sweep

L_SHAPE = np.array([[0, 0], [0.6, 0], [0.6, 0.4]])
"""East 0.6 m, then north: the tip rests near (0.6, 0.49), in cell 11 at 0.5 m."""
TWO_STEP_GOAL = (0.25, 0.75)
"""West then North (not North first: the hose is too short) brings the tip into this cell."""
CORNER_GOAL = (-0.75, -0.75)
"""Every lattice point of this cell the tip can move to lies more than 1 m from the source."""
WEST, NORTH, NONE = 3, 0, 4


U_SHAPE = np.array([[0, 0], [0.5, 0], [0.5, 0.3], [0.3, 0.3]])
"""For two robots at 0.2 m: the tip near (0.19, 0.30), robot 2 near (0.47, 0.07)."""
TEAM_GOAL = (0.3, 0.1)
"""One cell south and one east of the tip: two moves of the lead robot, which (two robots, round
robin) acts at steps 1 and 3, robot 2 in between."""


def replay(env, actions) -> str:
    outcome = "inconclusive"
    for action in actions:
        _, _, terminated, _, info = env.step(action)
        outcome = info["outcome"]
        if terminated:
            break
    return outcome


SINGLE = TaskConfig(cell_size=0.5, max_steps=10, robot_max_force=10.0)
"""The single-robot task with its force limit stated here, so the hand-built cases keep their
answers whatever the defaults become."""


@pytest.fixture(scope="module")
def env():
    return HoseDeployEnv(SINGLE)


@pytest.fixture(scope="module")
def team():
    # no force limit: the tiny case tests the turns, not how close a move comes to 10 N
    return HoseTeamEnv(TeamConfig(cell_size=0.2, robot_max_force=1e9))


def test_the_known_two_step_sequence_reaches_the_goal(env):
    env.set_configuration(L_SHAPE, goal=TWO_STEP_GOAL)
    assert replay(env, [WEST, NORTH]) == "goal"
    env.set_configuration(L_SHAPE, goal=TWO_STEP_GOAL)
    assert replay(env, [NORTH]) == "failure"


@pytest.mark.parametrize("resolution", [0.01, None])
def test_plan_finds_a_two_step_solution_that_replays_to_the_goal(env, resolution):
    env.set_configuration(L_SHAPE, goal=TWO_STEP_GOAL)
    found = plan(env, dedupe_resolution=resolution)
    assert found.reachable and found.complete and found.answer == "reachable"
    assert 1 <= len(found.actions) <= 2 and found.nodes >= len(found.actions)
    assert found.max_steps == env.config.step_limit == 10
    assert replay(env, found.actions) == "goal"


def test_a_goal_too_far_for_the_steps_left_is_unreachable_without_simulating(env):
    env.set_configuration(L_SHAPE, goal=TWO_STEP_GOAL)
    found = plan(env, max_steps=1)
    assert found.answer == "unreachable" and found.complete and not found.reachable
    assert found.actions == () and found.nodes == 0 and found.bounded == 1


@pytest.mark.parametrize("resolution", [0.01, None])
def test_a_goal_cell_the_tip_cannot_enter_is_unreachable_after_an_exhaustive_search(
        env, resolution):
    env.set_configuration(L_SHAPE, goal=CORNER_GOAL)
    assert not lattice_reachable(env)
    found = plan(env, dedupe_resolution=resolution)
    assert found.answer == "unreachable" and found.complete
    assert found.nodes > 0 and found.max_steps == 10


def test_dedupe_merges_configurations_and_searches_fewer_nodes(env):
    env.set_configuration(L_SHAPE, goal=CORNER_GOAL)
    exact = plan(env, dedupe_resolution=None)
    merged = plan(env, dedupe_resolution=0.01)
    assert exact.merged == 0 and merged.merged > 0
    assert merged.nodes < exact.nodes


def test_an_exhausted_node_budget_is_unknown_not_unreachable(env):
    env.set_configuration(L_SHAPE, goal=CORNER_GOAL)
    found = plan(env, max_nodes=3)
    assert found.answer == "unknown" and not found.complete and not found.reachable
    assert found.nodes == 3 and found.actions == ()


def _everything(env) -> dict:
    hose = env.hose.get_state()
    return {"control_points": hose["control_points"], "velocities": hose["velocities"],
            "targets": hose["targets"], "time": hose["time"], "robots": env.robots.copy(),
            "goal": env.goal.copy(), "turn": env.turn, "steps": env.steps, "state": env.state,
            "variables": repr(env.variables), "trajectory": np.array(env.trajectory),
            "representatives": sorted(env.representatives), "sources": sorted(env.sources),
            "latest": sorted(env.latest), "pool": len(env.pool),
            "generator": repr(env.np_random.bit_generator.state)}


@pytest.mark.parametrize("max_nodes", [5, 400])
def test_the_environment_is_left_exactly_as_it_was(max_nodes):
    """Mid-episode, on a pooled training environment: configuration, step count, trajectory,
    state, TRQ bookkeeping, pool and generator all unchanged, whatever the answer."""
    env = HoseDeployEnv(SINGLE, state_pool=True)
    env.reset(seed=5)
    env.step(0)
    env.step(2)
    before = _everything(env)
    plan(env, max_nodes=max_nodes)
    after = _everything(env)
    for name, value in before.items():
        np.testing.assert_array_equal(after[name], value, err_msg=name)


def test_the_depth_counts_from_the_steps_already_taken():
    env = HoseDeployEnv(SINGLE)
    env.set_configuration(L_SHAPE, goal=TWO_STEP_GOAL)
    env.steps = 9  # one step left of the ten
    found = plan(env)
    assert found.max_steps == 1 and found.answer == "unreachable"
    assert env.steps == 9


def test_the_team_task_is_planned_turn_by_turn(team):
    team.set_configuration(U_SHAPE, goal=TEAM_GOAL)
    found = plan(team, max_steps=3)
    assert found.answer == "reachable" and len(found.actions) == 3
    assert found.actions[0] != NONE and found.actions[2] != NONE  # the lead's two moves
    assert team.turn == 0 and team.steps == 0
    assert replay(team, found.actions) == "goal"
    team.set_configuration(U_SHAPE, goal=TEAM_GOAL)
    short = plan(team, max_steps=2)  # the lead robot moves only once in two steps
    assert short.answer == "unreachable" and short.complete and short.nodes == 0


def test_ceiling_counts_every_configuration_and_its_sequences_replay():
    env = HoseDeployEnv(SINGLE)
    result = ceiling(env, 4, np.random.default_rng(0), max_nodes=300)
    assert result["reachable"] + result["unreachable"] + result["unknown"] == 4
    assert len(result["seeds"]) == len(result["answers"]) == len(result["nodes"]) == 4
    assert result["nodes_total"] == sum(result["nodes"]) <= 4 * 300
    for seed, answer in zip(result["seeds"], result["answers"], strict=True):
        env.reset(seed=seed)
        found = plan(env, max_nodes=300)
        assert found.answer == answer
        if found.reachable:
            assert replay(env, found.actions) == "goal"


def test_ceiling_job_is_a_cached_sweep_job(tmp_path):
    run = CeilingRun(task=SINGLE, n_configurations=3, max_nodes=200)
    first = run_sweep(jobs(ceiling_job, [run]), root_seed=1, executor="serial",
                      cache_dir=tmp_path, progress=False).raise_if_failed()
    again = run_sweep(jobs(ceiling_job, [run]), root_seed=1, executor="serial",
                      cache_dir=tmp_path, progress=False).raise_if_failed()
    (_, result), = first.done()
    (_, cached), = again.done()
    assert cached == result
    assert result["ceiling"] == result["reachable"] / 3
    assert result["ceiling_low"] <= result["ceiling"] <= result["ceiling_high"]
    assert result["ceiling"] <= result["ceiling_at_most"] <= result["ceiling_at_most_high"]
    assert result["step_limit"] == 10


def test_a_split_ceiling_plans_the_same_configurations_with_the_same_answers(tmp_path):
    """:func:`run_ceilings` splits a run over several cached jobs; merged, they give what the
    unsplit job gives (seeds, answers, rates), and the split is not part of the seed."""
    run = CeilingRun(task=SINGLE, n_configurations=5, max_nodes=150)
    whole = run_sweep(jobs(ceiling_job, [run]), root_seed=2, executor="serial",
                      use_cache=False, progress=False).raise_if_failed()
    split = run_ceilings([run], 2, parts=3, executor="serial", cache_dir=tmp_path,
                         progress=False).raise_if_failed()
    (job, merged), = split.done()
    (_, expected), = whole.done()
    assert job.config == run and split.computed == 3
    for name in ("seeds", "answers", "nodes", "plan_lengths", "reachable", "unknown",
                 "n_configurations", "ceiling", "ceiling_low", "ceiling_high",
                 "ceiling_at_most", "nodes_total"):
        assert merged[name] == expected[name], name
    assert [len(p.indices) for p in run.split(3)] == [1, 2, 2]
    assert len(run.split(9)) == 5  # never more parts than configurations
    again = run_ceilings([run], 2, parts=3, executor="serial", cache_dir=tmp_path,
                         progress=False)
    assert again.cached == 3 and next(again.done())[1] == merged
    for fields, name in [({"parts": 6}, "parts"), ({"parts": 2, "part": 2}, "part"),
                         ({"part": -1}, "part")]:
        with pytest.raises(ValueError, match=name):
            CeilingRun(n_configurations=5, **fields)


def test_ceiling_run_routes_task_and_hose_fields():
    run = CeilingRun().replace(cell_size=0.2, youngs_modulus=1e6, max_nodes=10)
    assert run.task.cell_size == 0.2 and run.hose.youngs_modulus == 1e6
    assert run.max_nodes == 10 and run.cell_size == 0.2
    assert isinstance(CeilingRun(task=TeamConfig()).make_env(), HoseTeamEnv)
    assert isinstance(run.make_env(), HoseDeployEnv)
    with pytest.raises(ValueError, match="no_such_field"):
        run.replace(no_such_field=1)


@pytest.mark.parametrize("kwargs, name", [
    ({"max_steps": 0}, "max_steps"), ({"max_steps": 2.0}, "max_steps"),
    ({"max_nodes": 0}, "max_nodes"), ({"max_nodes": True}, "max_nodes"),
    ({"dedupe_resolution": 0.0}, "dedupe_resolution"),
    ({"dedupe_resolution": "1 cm"}, "dedupe_resolution"),
])
def test_plan_rejects_bad_arguments_by_name(env, kwargs, name):
    env.set_configuration(L_SHAPE, goal=TWO_STEP_GOAL)
    with pytest.raises(ValueError, match=name):
        plan(env, **kwargs)


def test_the_other_entry_points_reject_bad_arguments_by_name(env):
    with pytest.raises(ValueError, match="env"):
        plan(object())
    with pytest.raises(ValueError, match="n_configurations"):
        ceiling(env, 0, np.random.default_rng(0))
    with pytest.raises(ValueError, match="rng"):
        ceiling(env, 1, 0)
    with pytest.raises(ValueError, match="state_pool"):
        ceiling(HoseDeployEnv(state_pool=True), 1, np.random.default_rng(0))
    for fields, name in [({"task": "X1"}, "task"), ({"hose": None}, "hose"),
                         ({"n_configurations": 0}, "n_configurations"),
                         ({"max_nodes": -1}, "max_nodes"),
                         ({"dedupe_resolution": -0.01}, "dedupe_resolution")]:
        with pytest.raises(ValueError, match=name):
            CeilingRun(**fields)
    with pytest.raises(ValueError, match="config"):
        ceiling_job({"n_configurations": 1}, np.random.default_rng(0))
    assert CeilingRun(hose=HoseParams(length=1.5)).length == 1.5
