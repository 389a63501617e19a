"""Chapter 5 under the two readings: the runs a notebook builds from its parameters, the tags
of its replication rows, the ceiling and Table 5.3 summaries, the hose-length study."""

import math

import numpy as np
import pandas as pd
import pytest

from hosekit.ch5 import tables
from hosekit.ch5.single import DeployRun
from hosekit.ch5.team import TeamRun, length_study
from hosekit.deploy import TaskConfig, TeamConfig
from hosekit.experiment.planner import CeilingRun, ceiling_job
from hosekit.experiment.protocol import notebook_base, tag_rows
from hosekit.geds import HoseParams

NO_CHANGE = {"robot_max_force": 0.0, "youngs_modulus": 0.0, "hose_length": 0.0,
             "max_strain": 0.0, "max_turn_deg": 0.0}


def test_a_reading_alone_labels_the_outputs_with_its_name():
    thesis, label = notebook_base(DeployRun, "thesis", **NO_CHANGE)
    assert label == "thesis" and thesis.robot_max_force == math.inf
    assert thesis.task == TaskConfig.for_reading("thesis") and thesis.hose == HoseParams()
    physical, label = notebook_base(TeamRun, "physical", **NO_CHANGE)
    assert label == "physical" and physical.task == TeamConfig()  # the library's defaults


def test_physical_values_from_the_notebook_reach_the_task_and_the_hose():
    run, label = notebook_base(DeployRun, "physical", **{**NO_CHANGE, "robot_max_force": 25.0,
                                                         "hose_length": 1.5,
                                                         "max_turn_deg": 45.0})
    assert label == "physical_custom"  # never overwrites the reading's own outputs
    assert run.robot_max_force == 25.0 and run.hose.length == 1.5 and run.max_turn_deg == 45.0
    assert run.max_strain == TaskConfig().max_strain  # untouched: the reading's


@pytest.mark.parametrize("name, value", [("robot_max_force", -1.0), ("youngs_modulus", -5.0),
                                         ("hose_length", float("nan")), ("max_strain", -0.5),
                                         ("reading", "literal")])
def test_bad_notebook_parameters_name_themselves(name, value):
    values = {**NO_CHANGE, "reading": "thesis", name: value}
    reading = values.pop("reading")
    with pytest.raises(ValueError, match=name):
        notebook_base(DeployRun, reading, **values)


def test_rows_carry_their_reading():
    rows = [{"item": "Table 5.3 (X1, TRQ-learning)", "quantity": "success rate (%)"}]
    assert tag_rows(rows, "thesis")[0]["quantity"] == "success rate (%) [thesis reading]"
    assert tag_rows(rows, "physical_custom")[0]["quantity"].endswith("[physical custom reading]")
    assert rows[0]["quantity"] == "success rate (%)"  # the input is left alone


class _Sweep:
    def __init__(self, done):
        self._done = done

    def done(self):
        return iter(self._done)


class _Job:
    def __init__(self, config):
        self.config = config


def test_the_ceiling_table_and_the_table_5_3_summary():
    config = CeilingRun(task=TaskConfig.for_reading("thesis"), n_configurations=3,
                        max_nodes=500)
    result = ceiling_job(config, np.random.default_rng(0))
    assert result["reachable"] + result["unreachable"] + result["unknown"] == 3
    ceiling = tables.ceiling_table(_Sweep([(_Job(config), result)]))
    assert ceiling.loc[0, "reading"] == "thesis" and ceiling.loc[0, "step_limit"] == 10
    assert ceiling.loc[0, "ceiling_low"] <= ceiling.loc[0, "ceiling"] <= ceiling.loc[0,
                                                                                   "ceiling_high"]
    table_5_3 = pd.DataFrame([{"state_model": "X1", "algorithm": "trq", "thesis_success": 0.79,
                               "success": 0.5, "success_low": 0.4, "success_high": 0.6,
                               "failure": 0.3, "inconclusive": 0.2, "episodes_k": 40.0,
                               "time_ks": 0.01}])
    diagnostic = pd.DataFrame([{"state_model": "X0", "algorithm": "q_learning", "alpha": 0.1,
                                "success": 0.3, "success_low": 0.2, "success_high": 0.4,
                                "failure": 0.5, "inconclusive": 0.2}])
    reference = pd.DataFrame([{"quantity": "reference controller: success", "rate": 0.55}])
    summary = tables.table_5_3_summary(table_5_3, diagnostic, ceiling, reference)
    assert list(summary.alpha) == [1.0, 0.1] and (summary.reference_success == 0.55).all()
    expected = 0.5 / ceiling.loc[0, "ceiling"] if ceiling.loc[0, "ceiling"] else math.nan
    assert summary.loc[0, "success_over_ceiling"] == pytest.approx(expected, nan_ok=True)
    rows = tables.ceiling_rows(summary, ceiling, type("Size", (), {"table_seeds": 5}), "quick")
    assert [r["item"] for r in rows] == ["§5.3 task ceiling", "Table 5.3 (X1, TRQ-learning)"]


def test_the_hose_length_study_reports_a_hose_algorithm_5_1_cannot_lay():
    study = length_study(TeamConfig.for_reading("thesis"), [1.0, 2.0], [0.5], 2,
                         np.random.default_rng(1))
    laid = study.groupby("hose_length")["laid"].all()
    assert laid[1.0] and not laid[2.0]  # 2 m does not fit the 2 x 2 m workspace
    one_metre = study[study.hose_length == 1.0]
    assert len(one_metre) == 2  # lead and middle robot
    assert np.allclose(one_metre[["executed", "blocked", "strain_cap", "collision",
                                  "other"]].sum(axis=1), 1.0)


def test_a_complete_thesis_scale_run_becomes_full_profile_rows(tmp_path):
    from hosekit.ch5.thesis_scale import record_replication

    run = {"reading": "thesis", "state_model": "X1", "algorithm": "trq", "seed": 0,
           "episodes": 17_390_000, "thesis_episodes": 17_390_000, "status": "complete",
           "success": 0.8, "success_low": 0.77, "success_high": 0.82, "thesis_success": 0.79,
           "failure": 0.1, "failure_low": 0.08, "failure_high": 0.12, "thesis_failure": 0.19,
           "inconclusive": 0.1, "inconclusive_low": 0.08, "inconclusive_high": 0.12,
           "thesis_inconclusive": 0.02}
    partial = {**run, "state_model": "X2", "status": "partial"}
    pd.DataFrame([run, partial]).to_csv(tmp_path / "ch5_thesis_scale.csv", index=False)
    rows = record_replication(tmp_path)
    assert len(rows) == 4 and {r["profile"] for r in rows} == {"full"}
    assert {r["item"] for r in rows} == {"Table 5.3 (X1, TRQ-learning)"}  # partial left out
    written = pd.read_csv(tmp_path / "replication.csv")
    success = written[written.quantity == "success rate (%) [thesis reading]"].iloc[0]
    assert success.ours == pytest.approx(80.0) and success.thesis == pytest.approx(79.0)


def test_the_gap_table_is_read_from_the_committed_tables(tmp_path):
    """The commentary's Table 5.3 gap table comes from the data files: a changed number in
    ``table_5_3_summary_<reading>.csv`` shows in it, and the thesis value inside our interval
    is set in bold."""
    import pandas as pd

    from hosekit.ch5.tables import gap_table

    assert gap_table(tmp_path) is None  # nothing run yet
    keys = {"state_model": ["X1", "X0"], "algorithm": ["trq", "trq"], "alpha": [1.0, 1.0]}
    for reading, success in (("thesis", [0.775, 0.5]), ("physical", [0.536, 0.4])):
        pd.DataFrame({**keys, "thesis_success": [0.79, None], "success": success,
                      "success_low": [s - 0.03 for s in success],
                      "success_high": [s + 0.03 for s in success], "ceiling": [1.0, 1.0],
                      "success_over_ceiling": success, "reference_success": [0.792, 0.792]}
                     ).to_csv(tmp_path / f"table_5_3_summary_{reading}.csv", index=False)
    lines = gap_table(tmp_path).splitlines()
    assert lines[2].startswith("| X1, TRQ-learning | 79.0 | **77.5** [74.5, 80.5] | 53.6")
    assert lines[3].startswith("| X0, TRQ-learning (ours) | – | 50.0 [47.0, 53.0]")
    assert lines[3].endswith("| 100.0 / 100.0 | – / – | 79.2 / 79.2 |")
