"""Every notebook runs end to end at the smoke profile, writing to a temporary folder (figures,
data and its own empty sweep cache, so nothing of the repository is read or overwritten)."""

import math

import pandas as pd
import pytest

from hosekit.run import execute, list_notebooks


@pytest.mark.notebook
@pytest.mark.parametrize("name", list_notebooks())
def test_notebook_runs_at_smoke_profile(name, tmp_path):
    out = execute(name, "smoke", tmp_path / "figures", tmp_path / "data",
                  build_dir=tmp_path / "build", progress=False,
                  env={"HOSEKIT_CACHE": str(tmp_path / "cache")})
    assert out.exists()
    assert any((tmp_path / "figures").glob("*.png"))
    rows = pd.read_csv(tmp_path / "data" / "replication.csv", dtype=object)
    assert len(rows) > 0 and set(rows["profile"]) == {"smoke"}
    numeric = pd.to_numeric(rows["ours"], errors="coerce")
    # the notebook measured something; an empty value means "not reached at this size" (e.g.
    # episodes to the optimal policy in a run too short to reach it), never an infinity
    assert numeric.notna().any()
    assert all(math.isfinite(v) for v in numeric.dropna())
