import math

import pandas as pd
import pytest

from hosekit import check_profile
from hosekit.report import replication_row, update_readme, update_replication, write_table


def test_replication_rows_are_replaced_by_key(tmp_path):
    update_replication([replication_row("table_3_1", "epos_growth_pct", 95, 80.0, 70, 90, 5,
                                        "smoke")], tmp_path)
    update_replication([replication_row("table_3_1", "epos_growth_pct", 95, 81.0, 71, 91, 5,
                                        "smoke"),
                        replication_row("fig_2_12", "max_err_m", math.nan, 1e-3)], tmp_path)
    frame = pd.read_csv(tmp_path / "replication.csv")
    assert list(frame.columns) == ["item", "quantity", "thesis", "ours", "ci_low", "ci_high",
                                   "n_seeds", "profile"]
    assert len(frame) == 2
    assert frame.loc[frame["item"] == "table_3_1", "ours"].item() == 81.0


def test_readme_block_is_rewritten(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("a\n<!-- replication:begin -->\nold\n<!-- replication:end -->\nb\n")
    update_replication([replication_row("x", "y", 1, 2)], tmp_path)
    update_readme(readme, tmp_path)
    text = readme.read_text()
    assert "old" not in text and "| x | y | 1 | 2 |" in text and text.endswith("b\n")


def test_bad_names_and_profiles_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="profile"):
        check_profile("medium")
    with pytest.raises(ValueError, match="table name"):
        write_table([{"a": 1}], "../escape", tmp_path)
