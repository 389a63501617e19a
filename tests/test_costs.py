"""``python -m hosekit.run --estimate``: the cost plans follow the profiles' sizes, the
scheduling arithmetic, argument errors, and the estimate runs none of the notebooks."""

import pytest

from hosekit import PROFILES, REPO_ROOT, costs
from hosekit.ch5 import costs as ch5_costs
from hosekit.ch5.single import STUDY_SIZES, table_5_3_configs
from hosekit.run import list_notebooks, main, plan_reference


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
    assert ch5_costs.trq_calls(17_390_000, points, 10) == pytest.approx(5_072.0)
    values = [ch5_costs.trq_calls(n, points, 10) for n in (10, 1000, 20_000, 10**6, 10**8)]
    assert values == sorted(values)
    assert ch5_costs.trq_calls(10, points, 1) <= 10
    assert ch5_costs.trq_calls(1000, [], 10) == 10_000  # no record: every step a call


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


def test_every_notebook_gets_an_estimate_or_a_no_estimate_line(tmp_path, capsys, monkeypatch):
    """Fake probes (the real ones are timed below): the wiring, one line per notebook run,
    and no output file written."""
    monkeypatch.setattr(costs.Probe, "run", lambda self, budget: costs.Sample(1e-3, 1.0, "x"))
    assert main(["--profile", "smoke", "--out", str(tmp_path), "--estimate",
                 "--dask-workers", "8"]) == 0
    printed = capsys.readouterr().out
    assert "8 Dask" in printed
    for name in list_notebooks():
        lines = [line for line in printed.splitlines() if line.startswith(name)]
        assert lines, name
        if plan_reference(REPO_ROOT / "notebooks" / f"{name}.ipynb") is None:
            assert all("no estimate" in line for line in lines)
        else:
            assert all("no estimate" not in line for line in lines)
    assert sum(line.startswith("ch5_") for line in printed.splitlines()) == 4  # two readings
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
    config = ch5_costs._probe_config(ch5_costs.single.DeployRun(), "q_learning", "thesis")
    sample = ch5_costs.q_episode_sample(config, budget=0.05)
    assert sample.seconds > 0 and sample.sim_steps > 0 and "Q-learning" in sample.note
    served, call = (ch5_costs.trq_episode_sample(config, budget=0.05),
                    ch5_costs.trq_call_sample(config, budget=0.05))
    assert served.seconds > 0 and call.seconds > 0 and call.sim_steps == 1.0
