"""A quantity named a ceiling bounds the learned agents it is compared with: every committed
success of a learned agent tested in the simulator stays at or under the task's ceiling of the
same task and reading (the planner's, which searches the action sequences through the
simulator), and the empirical MDP's policy, which is no bound, is not called one."""

import re

import pandas as pd
import pytest

from hosekit import REPO_ROOT

ROWS = REPO_ROOT / "data" / "replication.csv"


def _reading(quantity: str) -> str:
    found = re.search(r"\[(\w+) reading", quantity)
    return found.group(1) if found else ""


@pytest.fixture(scope="module")
def rows():
    return pd.read_csv(ROWS)


def test_only_bounds_are_named_ceilings(rows):
    named = rows[rows.quantity.str.contains("ceiling") | rows["item"].str.contains("ceiling")]
    assert not named.quantity.str.contains("tabular ceiling").any()
    for quantity in named.quantity:
        assert "share of the task's ceiling" in quantity or "in the simulator" in quantity, \
            quantity


def test_no_learned_agent_beats_the_ceiling_of_its_task_and_reading(rows):
    ceilings = rows[(rows["item"] == "§5.3 task ceiling")
                    & rows.quantity.str.contains(r"0\.5 m")]
    assert len(ceilings) >= 2  # both readings
    learned = rows[rows["item"].str.startswith("Table 5.3")
                   & rows.quantity.str.startswith("success rate (%)")
                   & ~rows.quantity.str.contains("model harness|hybrid harness")]
    assert len(learned) >= 6
    for _, ceiling in ceilings.iterrows():
        reading = _reading(ceiling.quantity)
        same = learned[learned.quantity.map(_reading) == reading]
        assert len(same), reading
        assert (same.ours.astype(float) <= float(ceiling.ours) + 1e-9).all(), \
            same[["item", "quantity", "ours"]]
