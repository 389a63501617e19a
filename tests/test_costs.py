"""``python -m hosekit.run --estimate``: the cost plans follow the profiles' sizes, the
scheduling arithmetic, argument errors, and the estimate runs none of the notebooks."""

import re

import pytest

from hosekit import PROFILES, REPO_ROOT, costs
from hosekit.ch2 import costs as ch2_costs
from hosekit.ch2.experiments import path_periods, proof_of_concept_setup
from hosekit.ch2.validation import CONVERGENCE_N_CONTROL, PRESTRAIN_HOSES
from hosekit.ch3 import costs as ch3_costs
from hosekit.ch3.experiments import (
    MODELS,
    ControlParams,
    profile_sizes,
    sensitivity_sweeps,
    weak_robot_config,
)
from hosekit.ch4 import costs as ch4_costs
from hosekit.ch4.comparison import notebook_configs
from hosekit.ch5 import costs as ch5_costs
from hosekit.ch5.single import STUDY_SIZES, DeployRun, table_5_3_configs
from hosekit.experiment import pricing
from hosekit.run import RunBar, list_notebooks, main, missing_requirements, plan_reference


def _probe(*_, budget):
    return costs.Sample(1.0, 2.0, "fake")


def test_makespan_is_bounded_by_the_longest_job_and_by_the_total():
    assert costs.makespan([4.0, 3.0, 3.0, 2.0], 2) == 6.0
    assert costs.makespan([3.0, 3.0, 2.0, 2.0, 2.0], 2) == 7.0  # longest first: not optimal
    assert costs.makespan([5.0, 1.0, 1.0], 10) == 5.0
    assert costs.makespan([1.0] * 8, 1) == 8.0
    with pytest.raises(ValueError, match="workers"):
        costs.makespan([1.0], 0)


def test_estimate_adds_counts_and_schedules_each_sweep():
    probe = costs.Probe(_probe)
    items = [costs.Work("a", ((probe, 3.0),), jobs=4, sweep="s", episodes=10, tests=2),
             costs.Work("b", ((probe, 1.0),), jobs=1, sweep=None, episodes=5)]
    result = costs.estimate(items, costs.measure(costs.probes_of(items), budget=1.0))
    assert result.episodes == 45 and result.tests == 8
    assert result.sim_steps == 4 * 6.0 + 2.0
    assert result.seconds_serial == 13.0
    assert result.wall_time(1) == 13.0
    assert result.wall_time(2) == 6.0 + 1.0  # the sweep halves, the serial part does not
    assert result.wall_time(100) == 3.0 + 1.0


def test_trq_calls_interpolate_the_records_and_stay_below_every_step():
    points = [(1, 4.0), (20_000, 2_855.0), (17_390_000, 5_072.0)]
    assert pricing.trq_calls(17_390_000, points, 10) == pytest.approx(5_072.0)
    values = [pricing.trq_calls(n, points, 10) for n in (10, 1000, 20_000, 10**6, 10**8)]
    assert values == sorted(values)
    assert pricing.trq_calls(10, points, 1) <= 10
    assert pricing.trq_calls(1000, [], 10) == 10_000  # no record: every step a call


@pytest.mark.parametrize("plan", [ch5_costs.single_robot_plan, ch5_costs.two_robots_plan])
@pytest.mark.parametrize("reading", ["thesis", "physical"])
def test_plans_grow_with_the_profile(plan, reading):
    counts = []
    for profile in PROFILES:
        items = plan(profile, reading=reading)
        assert items and all(isinstance(item, costs.Work) for item in items)
        counts.append((sum(i.jobs * i.episodes for i in items),
                       sum(i.jobs * i.tests for i in items)))
    assert counts[0] < counts[1] < counts[2]


def test_single_robot_plan_counts_the_notebooks_own_configurations():
    items = ch5_costs.single_robot_plan("full", reading="thesis")
    table = [item for item in items if item.sweep == "Table 5.3 runs"]
    configs = table_5_3_configs(STUDY_SIZES["full"])
    assert [item.episodes for item in table] == [c.n_episodes for c in configs]
    assert table[0].episodes == 76_000_000  # Table 5.3: X0, Q-learning
    assert all(item.jobs == STUDY_SIZES["full"].table_seeds for item in table)
    assert ch5_costs.single_robot_plan("quick", n_seeds=2)[0].jobs == 2


def test_plan_function_reference_errors():
    with pytest.raises(ValueError, match="package.module:function"):
        costs.plan_function("hosekit.ch5.costs")
    with pytest.raises(ValueError, match="cannot be loaded"):
        costs.plan_function("hosekit.ch5.costs:nothing_here")


@pytest.mark.parametrize("profile", PROFILES)
def test_every_notebook_run_gets_an_estimate_with_a_time(profile, tmp_path, capsys, monkeypatch):
    """Fake probes (the real ones are timed below): the wiring, one line per notebook run with
    its wall times, and no output file written."""
    monkeypatch.setattr(costs.Probe, "run", lambda self, budget: costs.Sample(1e-3, 1.0, "x"))
    assert main(["--profile", profile, "--out", str(tmp_path), "--estimate",
                 "--dask-workers", "8"]) == 0
    printed = capsys.readouterr().out
    assert "8 Dask" in printed and "no estimate" not in printed
    time_column = re.compile(r"\d+(\.\d)? (s|min|h|d)$")
    for name in list_notebooks():
        if missing_requirements(REPO_ROOT / "notebooks" / f"{name}.ipynb"):
            assert name not in printed  # an optional extra's notebook is not planned
            continue
        lines = [line for line in printed.splitlines() if line.startswith(name)]
        assert lines, name
        assert plan_reference(REPO_ROOT / "notebooks" / f"{name}.ipynb") is not None, name
        assert all(time_column.search(line) for line in lines), lines
    assert sum(line.startswith("ch5_") for line in printed.splitlines()) == 6  # two readings
    assert not any(tmp_path.iterdir())  # nothing ran


@pytest.mark.parametrize("argv, message", [
    (["--estimate", "--dask-workers", "0"], "--dask-workers must be a positive integer"),
    (["--estimate", "--profile", "huge"], "profile must be one of"),
    (["--estimate", "--workers", "-1"], "--workers must be a positive integer"),
])
def test_bad_estimate_arguments_stop_with_a_message(argv, message, capsys):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    assert message in capsys.readouterr().err


def test_a_real_probe_times_a_positive_cost():
    config = pricing.probe_config(DeployRun(), "q_learning", "thesis")
    sample = pricing.q_episode_sample(config, budget=0.05)
    assert sample.seconds > 0 and sample.sim_steps > 0 and "Q-learning" in sample.note
    served, call = (pricing.trq_episode_sample(config, budget=0.05),
                    pricing.trq_call_sample(config, budget=0.05))
    assert served.seconds > 0 and call.seconds > 0 and call.sim_steps == 1.0


# --- chapters 2 to 4 --------------------------------------------------------------------------

CHAPTER_PLANS = {"ch2_hose_model": ch2_costs.hose_model_plan,
                 "ch2_proof_of_concept": ch2_costs.proof_of_concept_plan,
                 "ch3_consensus_control": ch3_costs.consensus_control_plan,
                 "ch4_rl_algorithms": ch4_costs.rl_algorithms_plan}


@pytest.mark.parametrize("name", sorted(CHAPTER_PLANS))
def test_chapter_plans_are_the_notebooks_and_grow_with_the_profile(name):
    """Named in the notebook's metadata; units (one fake second each), simulator steps and
    episodes grow from smoke to quick to full."""
    reference = plan_reference(REPO_ROOT / "notebooks" / f"{name}.ipynb")
    assert costs.plan_function(reference) is CHAPTER_PLANS[name]
    totals = []
    for profile in PROFILES:
        items = CHAPTER_PLANS[name](profile)
        assert items and all(isinstance(item, costs.Work) for item in items)
        samples = {probe: costs.Sample(1.0, 1.0) for probe in costs.probes_of(items)}
        result = costs.estimate(items, samples)
        totals.append((result.seconds_serial, result.sim_steps, result.episodes + result.tests))
    for smaller, larger in zip(totals, totals[1:], strict=False):
        assert smaller[0] < larger[0] and smaller[1] <= larger[1] and smaller[2] <= larger[2]


def test_hose_model_plan_counts_the_notebooks_sizes():
    items = ch2_costs.hose_model_plan("full")
    convergence = [item for item in items if item.label.startswith("convergence")]
    assert len(convergence) == len(CONVERGENCE_N_CONTROL["full"]) == 7
    prestrain = next(item for item in items if item.label.startswith("prestrain"))
    assert prestrain.parts[0][1] == PRESTRAIN_HOSES["full"] == 1000


def test_proof_of_concept_plan_counts_the_notebooks_runs():
    setup = proof_of_concept_setup("quick")
    assert len(setup.seeds) == 5 and setup.slacks == [0.03, 0.1]
    runs = ch2_costs.path_runs(setup)
    assert runs["path following: four cases and two counterfactuals"] == (15, 15)
    assert runs["noise sensitivity"] == (3 * 2 * 3,) * 2
    assert runs["off-resistance sensitivity"] == (4 * 5, 0)
    periods = path_periods(setup.path_params) + 1
    items = ch2_costs.proof_of_concept_plan("quick")
    linked = sum(units for item in items for probe, units in item.parts
                 if probe.function is ch2_costs.path_period_sample and probe.arguments[0])
    assert linked == periods * sum(pair[0] for pair in runs.values())
    assert proof_of_concept_setup("quick", n_seeds=2).seeds == setup.seeds[:2]


def test_consensus_plan_counts_every_sweep_job_and_simulator_step():
    sizes = profile_sizes("quick")
    sweeps = sensitivity_sweeps(sizes, list(MODELS), 40.0, ControlParams(), 2.5, 5.0)
    items = ch3_costs.consensus_control_plan("quick")
    for name, (configs, n_seeds) in sweeps.items():
        mine = [item for item in items if item.sweep == name]
        assert len(mine) == len(configs) and all(item.jobs == n_seeds for item in mine)
    tables = [item for item in items if item.sweep is None]
    assert len(tables) == 2 * len(MODELS) and all(t.jobs == sizes["n_seeds"] for t in tables)
    speed = next(item for item in items if item.sweep == "speed")
    steps = weak_robot_config(0, 0.0, params=sweeps["speed"][0][0].params).steps
    assert speed.sim_steps == (1 + len(MODELS)) * steps
    assert all(item.sweep is None for item in ch3_costs.consensus_control_plan("smoke"))


def test_rl_plan_counts_the_notebooks_runs():
    taxi, cliff = notebook_configs("full")
    items = ch4_costs.rl_algorithms_plan("full")
    assert [item.label for item in items] == [
        f"{env} {name}" for env in ("Taxi-v4", "CliffWalking-v1")
        for name in ("Q-learning", "Dyna-Q", "TRQ-learning")]
    assert all(item.jobs == 20 for item in items)
    assert items[0].episodes == taxi.n_episodes == 20_000
    assert items[0].tests == (20_000 // 100 + 1) * 100
    assert items[3].episodes == cliff.n_episodes == 4000
    assert ch4_costs.rl_algorithms_plan("quick", n_seeds=2)[0].jobs == 2


def test_run_bar_eta_holds_from_the_start_and_learns_the_start_up():
    bar = RunBar([10.0, 30.0, None], description="test")
    assert bar.left() == pytest.approx(60.0)  # the run without an estimate counts as the mean
    bar.finished(16.0)  # 6 s beyond its estimate: start-up the estimate leaves out
    assert bar.left() == pytest.approx(50.0 + 2 * 6.0)
    bar.finished(20.0)  # faster than estimated: the mean excess is 0 now
    assert bar.left() == pytest.approx(20.0)
    bar.close()
    blind = RunBar([None, None])
    assert blind.left() is None
    blind.finished(5.0)
    assert blind.left() == pytest.approx(5.0)
    blind.close()


def test_run_bar_shares_the_time_left_among_parallel_runs():
    bar = RunBar([10.0, 30.0, 20.0], description="test", parallel=2)
    assert bar.left() == pytest.approx(30.0)
    bar.finished(30.0, 1)  # the long one ended first, on time
    assert bar.left() == pytest.approx(15.0)
    bar.finished(14.0, 0)  # 4 s late: the last run alone gets the excess
    assert bar.left() == pytest.approx(20.0 + 2.0)
    bar.close()
