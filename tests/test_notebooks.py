"""Every notebook runs end to end at the smoke profile, writing to a temporary folder."""

import pytest

from hosekit.run import execute, list_notebooks


@pytest.mark.notebook
@pytest.mark.parametrize("name", list_notebooks())
def test_notebook_runs_at_smoke_profile(name, tmp_path):
    out = execute(name, "smoke", tmp_path / "figures", tmp_path / "data",
                  build_dir=tmp_path / "build", progress=False)
    assert out.exists()
    assert any((tmp_path / "figures").glob("*.png")) or any((tmp_path / "data").glob("*.csv"))
