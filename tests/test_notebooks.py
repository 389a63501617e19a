"""Every notebook runs end to end at the smoke profile, writing to a temporary folder (figures,
data and its own empty sweep cache, so nothing of the repository is read or overwritten), and
its executed copy reads as it would in JupyterLab: every cell that draws a figure shows it (an
``image/png`` output), and no output carries progress-bar text or a ``TqdmWarning``.

A notebook's variants (chapter 5: both readings) are not all run here: the first one is, which
covers every cell (the cells that depend on the reading print why they draw nothing)."""

import ast
import math
import re

import nbformat
import pandas as pd
import pytest

from hosekit.report import is_wall_time
from hosekit.run import (
    INSTALL_EXTRA,
    execute,
    list_notebooks,
    missing_requirements,
    notebook_folder,
    variants,
)

DRAWS = ("savefig", "show")
"""Calls that draw a figure in a cell: ``savefig(fig, ...)`` and ``plt.show()``."""
PROGRESS_PENDING: set[str] = set()
"""Notebooks whose sweeps still draw bars in a batch run (no ``show_progress`` parameter yet):
their progress check is an expected failure until they take one."""
PROGRESS_TEXT = re.compile(r"\d+%\|.*\||it/s\]|s/it\]|TqdmWarning|IProgress not found")


def _drawing_calls(source: str) -> tuple[int, int]:
    """``(unconditional, conditional)`` drawing calls in a cell's source; a call inside an
    ``if`` (a study that only one reading runs, say) is conditional, one in a loop is not."""
    try:
        tree = ast.parse(source)
    except SyntaxError:  # IPython magics: fall back to the text
        hits = sum(source.count(f"{name}(") for name in DRAWS)
        return hits, 0
    counts = [0, 0]

    def visit(node, conditional):
        if isinstance(node, ast.Call):
            name = getattr(node.func, "attr", None) or getattr(node.func, "id", None)
            if name in DRAWS:
                counts[conditional] += 1
        inside = conditional or isinstance(node, ast.If | ast.IfExp | ast.Try)
        for child in ast.iter_child_nodes(node):
            visit(child, inside)

    visit(tree, False)
    return counts[0], counts[1]


def _output_text(output) -> str:
    return output.get("text", "") + str(output.get("data", {}).get("text/plain", ""))


def check_reads_as_in_jupyterlab(path, progress_pending: bool = False) -> None:
    """Fail unless every cell of the executed notebook ``path`` that draws a figure
    unconditionally has an image among its outputs, and no output shows a progress bar
    (``progress_pending``: an expected failure instead)."""
    notebook = nbformat.read(str(path), as_version=4)
    missing, cluttered = [], []
    for index, cell in enumerate(notebook.cells):
        if cell.cell_type != "code":
            continue
        unconditional, _ = _drawing_calls(cell.source)
        images = sum("image/png" in output.get("data", {}) for output in cell.outputs)
        if unconditional and not images:
            missing.append(f"cell {index}: {cell.source.splitlines()[0][:70]!r}")
        if any(PROGRESS_TEXT.search(_output_text(output))
               or "application/vnd.jupyter.widget-view+json" in output.get("data", {})
               for output in cell.outputs):
            cluttered.append(f"cell {index}")
    assert not missing, f"{path.name}: cells that draw but show no figure: {missing}"
    if cluttered and progress_pending:
        pytest.xfail(f"{path.name}: progress bars in {cluttered} (no show_progress parameter)")
    assert not cluttered, f"{path.name}: progress bars in the outputs of {cluttered}"


@pytest.mark.notebook
@pytest.mark.parametrize("name", list_notebooks())
def test_notebook_runs_at_smoke_profile(name, tmp_path, monkeypatch):
    missing = missing_requirements(notebook_folder() / f"{name}.ipynb")
    if missing:
        pytest.skip(f"{name} needs {', '.join(missing)}: {INSTALL_EXTRA}")
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's own inline backend
    variant = variants(notebook_folder() / f"{name}.ipynb")[0]
    out = execute(name, "smoke", tmp_path / "figures", tmp_path / "data", variant,
                  build_dir=tmp_path / "build", progress=False,
                  env={"HOSEKIT_CACHE": str(tmp_path / "cache")},
                  label=".".join(str(v) for v in variant.values()))
    assert out.exists()
    assert any((tmp_path / "figures").glob("*.png"))
    rows = pd.read_csv(tmp_path / "data" / "replication.csv", dtype=object)
    assert len(rows) > 0 and set(rows["profile"]) == {"smoke"}
    numeric = pd.to_numeric(rows["ours"], errors="coerce")
    # the notebook measured something; an empty value means "not reached at this size" (e.g.
    # episodes to the optimal policy in a run too short to reach it), never an infinity
    assert numeric.notna().any()
    assert all(math.isfinite(v) for v in numeric.dropna())
    for table in (tmp_path / "data").glob("*.csv"):  # wall times only in timings.csv
        if table.name != "timings.csv":
            timed = [c for c in pd.read_csv(table, nrows=0).columns if is_wall_time(c)]
            assert not timed, f"{table.name} holds wall-time columns {timed}"
    check_reads_as_in_jupyterlab(out, progress_pending=name in PROGRESS_PENDING)


RENDER_THEN_PLOT = [
    "import gymnasium\nimport matplotlib\nimport matplotlib.pyplot as plt\nimport hosekit\n"
    "env = gymnasium.make('hosekit/HoseDeploy-v0', render_mode='rgb_array')\n"
    "env.reset(seed=0)\nframe = env.render()\nframe.shape",
    "fig, ax = plt.subplots()\nax.imshow(frame)\nplt.show()",
    "fig, ax = plt.subplots()\nax.plot([0, 1], [1, 0])\nmatplotlib.get_backend()",
]


@pytest.mark.notebook
def test_a_plot_after_env_render_still_shows_in_a_kernel(tmp_path, monkeypatch):
    """``env.render()`` draws on its own canvas: the kernel keeps its inline backend, and the
    figures drawn after it show (explicitly with ``plt.show()`` and at the end of a cell)."""
    from nbclient import NotebookClient

    monkeypatch.delenv("MPLBACKEND", raising=False)
    notebook = nbformat.v4.new_notebook()
    notebook.cells = [nbformat.v4.new_code_cell(source) for source in RENDER_THEN_PLOT]
    NotebookClient(notebook, kernel_name="python3", timeout=300,
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    _, shown, at_end = notebook.cells
    assert any("image/png" in output.get("data", {}) for output in shown.outputs)
    assert any("image/png" in output.get("data", {}) for output in at_end.outputs)
    backend = [o["data"]["text/plain"] for o in at_end.outputs if "text/plain" in o.get("data", {})]
    assert backend and "inline" in backend[0]


def test_drawing_calls_are_found_and_conditions_told_apart():
    assert _drawing_calls("fig, ax = f()\nsavefig(fig, 'a', d)\nplt.show()") == (2, 0)
    assert _drawing_calls("for k in ks:\n    savefig(f(k), str(k), d)") == (1, 0)
    assert _drawing_calls("if x:\n    plt.show()\nelse:\n    print('no')") == (0, 1)
    assert _drawing_calls("%matplotlib inline\nplt.show()") == (1, 0)


@pytest.mark.parametrize("name", list_notebooks())
def test_every_parameter_is_typed_and_explained(name):
    """papermill's parser drops a parameter's type and help silently (a comment holding ``=``,
    quotes or apostrophes): ``--help-notebook`` must list each one with both."""
    import papermill

    declared = papermill.inspect_notebook(str(notebook_folder() / f"{name}.ipynb"))
    assert {"profile", "figures_dir", "data_dir", "seed"} <= set(declared)
    untyped = [k for k, v in declared.items() if v["inferred_type_name"] in ("None", "")]
    unexplained = [k for k, v in declared.items() if not v["help"].strip()]
    assert not untyped and not unexplained, (untyped, unexplained)


BAD_PARAMETERS = [
    ("ch2_hose_model", {"seed": -3}, "seed must be an integer >= 0"),
    ("ch2_hose_model", {"n_control": 2}, "n_control must be an integer >= 4"),
    ("ch2_proof_of_concept", {"n_seeds": -2}, "n_seeds must be an integer >= 0"),
    ("ch2_proof_of_concept", {"heading_noise": -0.1}, "heading_noise"),
    ("ch4_rl_algorithms", {"n_seeds": -2}, "n_seeds must be an integer >= 0"),
    ("ch4_rl_algorithms", {"seed": -1}, "seed must be an integer >= 0"),
]


@pytest.mark.notebook
@pytest.mark.parametrize("name, bad, message", BAD_PARAMETERS)
def test_plain_papermill_names_the_bad_parameter(name, bad, message, tmp_path):
    """papermill passes parameters unchecked; the notebook's check names the bad one (the
    runner's type checks come on top of this, see tests/test_run.py)."""
    import papermill
    from papermill.exceptions import PapermillExecutionError

    notebook = notebook_folder() / f"{name}.ipynb"
    with pytest.raises(PapermillExecutionError) as failed:
        papermill.execute_notebook(
            str(notebook), str(tmp_path / "out.ipynb"), cwd=str(notebook.parent),
            parameters={"profile": "smoke", "figures_dir": str(tmp_path / "figures"),
                        "data_dir": str(tmp_path / "data"), **bad}, progress_bar=False)
    assert failed.value.ename == "ValueError" and message in failed.value.evalue
    assert not (tmp_path / "data").exists()  # stopped before writing anything


@pytest.mark.notebook
def test_plain_papermill_refuses_a_smoke_run_into_the_repository(tmp_path):
    import papermill
    from papermill.exceptions import PapermillExecutionError

    notebook = notebook_folder() / "ch4_rl_algorithms.ipynb"
    with pytest.raises(PapermillExecutionError) as failed:
        papermill.execute_notebook(str(notebook), str(tmp_path / "out.ipynb"),
                                   cwd=str(notebook.parent), parameters={"profile": "smoke"},
                                   progress_bar=False)
    assert "figures_dir '../figures' is the repository's own figures/" in failed.value.evalue
