"""The runner: parameters from -p and YAML reach the notebook, bad input stops it before
anything runs, a failing notebook is named with its cell and the others still run."""

import csv

import nbformat
import pytest

from hosekit.run import execute, list_notebooks, load_parameters, main, parse_parameter

PARAMETERS = '''profile = "quick"  # str: smoke, quick or full
figures_dir = "../figures"  # str
data_dir = "../data"  # str
seed = 0  # int: root seed
scale = 1.0  # float
label = "a"  # str'''

WRITE_PARAMETERS = '''import csv, os, pathlib
folder = pathlib.Path(data_dir)
folder.mkdir(parents=True, exist_ok=True)
with open(folder / "seen.csv", "w", newline="") as file:
    csv.writer(file).writerows([["profile", "seed", "scale", "label", "scheduler"],
                                [profile, seed, scale, label,
                                 os.environ.get("HOSEKIT_SCHEDULER", "")]])'''


def _notebook(folder, name, body, parameters=PARAMETERS):
    notebook = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell(parameters)
    cell.metadata["tags"] = ["parameters"]
    notebook.cells = [cell, nbformat.v4.new_code_cell("x = 1"), nbformat.v4.new_code_cell(body)]
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                       "language": "python"}
    nbformat.write(notebook, folder / f"{name}.ipynb")


@pytest.fixture
def notebooks(tmp_path, monkeypatch):
    """Throwaway notebooks; the runner finds them through $HOSEKIT_NOTEBOOK_DIR."""
    folder = tmp_path / "notebooks"
    folder.mkdir()
    _notebook(folder, "ch0_broken", "raise RuntimeError('deliberate failure')")
    _notebook(folder, "ch1_writes", WRITE_PARAMETERS)
    _notebook(folder, "ch2_minimal", "pass", parameters='profile = "quick"\n'
              'figures_dir = "../figures"\ndata_dir = "../data"\nseed = 0')
    monkeypatch.setenv("HOSEKIT_NOTEBOOK_DIR", str(folder))
    monkeypatch.delenv("HOSEKIT_SCHEDULER", raising=False)
    monkeypatch.setenv("HOSEKIT_WARMUP", "0")  # these notebooks need no kernel
    return folder


def _run(tmp_path, *argv):
    return main([*argv, "--out", str(tmp_path / "out"), "--build", str(tmp_path / "build")])


def _seen(tmp_path):
    with open(tmp_path / "out" / "data" / "seen.csv") as file:
        return list(csv.DictReader(file))[0]


def test_notebook_folder_is_overridable(notebooks, tmp_path):
    assert list_notebooks() == ["ch0_broken", "ch1_writes", "ch2_minimal"]
    assert list_notebooks(tmp_path) == []


def test_parameter_text():
    assert parse_parameter("seed=3") == ("seed", 3)
    assert parse_parameter("label=hello world") == ("label", "hello world")
    assert parse_parameter("scales=[1.0, 2.5]") == ("scales", [1.0, 2.5])
    for bad in ("seed", "=3", "3x=1", "a b=1"):
        with pytest.raises(ValueError, match="name=value"):
            parse_parameter(bad)


@pytest.mark.parametrize("argv, message", [
    (["ch9_missing"], "unknown notebook"),
    (["ch1_writes", "--profile", "huge"], "profile must be one of"),
    (["ch1_writes", "-p", "undeclared=1"], "does not declare parameter"),
    (["ch1_writes", "ch2_minimal", "-p", "scale=2.0"], "'ch2_minimal' does not declare"),
    (["ch1_writes", "-p", "seed"], "name=value"),
    (["ch1_writes", "-p", "scale=big"], "expects float"),
    (["ch1_writes", "-p", "seed=1.5"], "expects int"),
    (["ch1_writes", "-p", "profile=full"], "--profile"),
    (["ch1_writes", "--workers", "0"], "--workers"),
])
def test_bad_input_stops_before_anything_runs(notebooks, tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as stopped:
        _run(tmp_path, *argv)
    assert stopped.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "build").exists() and not (tmp_path / "out").exists()


@pytest.mark.parametrize("text, message", [
    ("seed: [1, 2\n", "malformed YAML"),
    ("- seed\n- 3\n", "must hold a mapping"),
    ("ch1_writes: 3\n", "section for notebook 'ch1_writes'"),
    ("1: 2\n", "is not a parameter name"),
    ("label: 1e-3\n", None),  # YAML 1.1 reads 1e-3 as a string: fine for a str parameter
    ("scale: 1e-3\n", "expects float"),  # ...and refused for a float one
    (None, "cannot read parameter file"),
])
def test_bad_yaml_stops_before_anything_runs(notebooks, tmp_path, capsys, text, message):
    path = tmp_path / "params.yaml"
    if text is not None:
        path.write_text(text)
    if message is None:
        assert load_parameters(path, ["ch1_writes"]) == ({"label": "1e-3"}, {})
        return
    with pytest.raises(SystemExit) as stopped:
        _run(tmp_path, "ch1_writes", "--params", str(path))
    assert stopped.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "build").exists()


def test_yaml_and_command_line_parameters_reach_the_notebook(notebooks, tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("seed: 5\nlabel: common\nch1_writes:\n  scale: 2.5\n  label: own\n"
                      "ch2_minimal:\n  seed: 8\n")
    assert _run(tmp_path, "ch1_writes", "--profile", "smoke", "--params", str(params),
                "-p", "label=cli", "--scheduler", "tcp://127.0.0.1:9") == 0
    assert _seen(tmp_path) == {"profile": "smoke", "seed": "5", "scale": "2.5", "label": "cli",
                               "scheduler": "tcp://127.0.0.1:9"}
    assert (tmp_path / "build" / "ch1_writes.smoke.ipynb").exists()


def test_failing_notebook_is_named_and_the_others_still_run(notebooks, tmp_path, capsys):
    assert _run(tmp_path, "ch0_broken", "ch1_writes", "--profile", "smoke", "-p", "seed=3") == 1
    err = capsys.readouterr().err
    assert "FAILED ch0_broken" in err and "RuntimeError: deliberate failure" in err
    assert "cell 3 of the executed copy" in err and "raise RuntimeError" in err
    assert "'seed': 3" in err and "'profile': 'smoke'" in err
    assert "1 of 2 notebook(s) failed" in err and "FAILED ch1_writes" not in err
    assert _seen(tmp_path)["seed"] == "3"
    assert (tmp_path / "build" / "ch0_broken.smoke.ipynb").exists()  # with the traceback


LONG_FAILING_CELL = "\n".join(
    ["import math", "import os", "import sys", "import json", "import csv", "values = []"]
    + [f"values.append({k})" for k in range(8)]
    + ["total = sum(values)", "raise ValueError(f'deliberate, total {total}')", "done = True"])


def test_a_failing_cells_excerpt_shows_the_line_that_raised(notebooks, tmp_path, capsys):
    _notebook(notebooks, "ch3_deep_failure", LONG_FAILING_CELL)
    assert _run(tmp_path, "ch3_deep_failure", "--profile", "smoke", "--jobs", "1") == 1
    err = capsys.readouterr().err
    assert "ValueError: deliberate, total 28" in err
    assert ">  16 raise ValueError(f'deliberate, total {total}')" in err
    assert "import math" not in err  # the cell's first lines are not the excerpt


def test_a_single_run_draws_no_bar_into_a_log(notebooks, tmp_path, capfd, monkeypatch):
    monkeypatch.delenv("HOSEKIT_PROGRESS", raising=False)
    monkeypatch.delenv("JPY_SESSION_NAME", raising=False)
    monkeypatch.delenv("VSCODE_PID", raising=False)
    assert _run(tmp_path, "ch2_minimal", "--profile", "smoke") == 0
    captured = capfd.readouterr()
    assert "\r" not in captured.err and "Executing" not in captured.err, captured.err


def test_execute_checks_before_running(notebooks, tmp_path):
    with pytest.raises(ValueError, match="does not declare"):
        execute("ch2_minimal", "smoke", tmp_path / "f", tmp_path / "d", {"scale": 1.0},
                build_dir=tmp_path / "build", progress=False)
    with pytest.raises(ValueError, match="unknown notebook"):
        execute("ch1_writes", "smoke", tmp_path / "f", tmp_path / "d",
                build_dir=tmp_path / "build", notebook_dir=tmp_path)
    assert not (tmp_path / "build").exists()


def test_declared_variants_run_once_each_unless_the_command_line_chooses(notebooks, tmp_path):
    """A notebook whose metadata declares ``hosekit.variants`` (chapter 5: both readings) runs
    once per variant, each executed copy named by it; ``-p`` on a variant's key runs one."""
    path = notebooks / "ch1_writes.ipynb"
    notebook = nbformat.read(path, as_version=4)
    notebook.metadata["hosekit"] = {"variants": [{"label": "thesis"}, {"label": "physical"}]}
    nbformat.write(notebook, path)
    assert _run(tmp_path, "ch1_writes", "--profile", "smoke", "--jobs", "1") == 0
    built = sorted(p.name for p in (tmp_path / "build").iterdir())
    assert built == ["ch1_writes.physical.smoke.ipynb", "ch1_writes.thesis.smoke.ipynb"]
    assert _seen(tmp_path)["label"] == "physical"  # the last variant wrote last
    assert _run(tmp_path, "ch1_writes", "--profile", "smoke", "-p", "label=thesis") == 0
    assert _seen(tmp_path)["label"] == "thesis"
    notebook.metadata["hosekit"] = {"variants": {"label": "x"}}
    nbformat.write(notebook, path)
    with pytest.raises(SystemExit):
        _run(tmp_path, "ch1_writes", "--profile", "smoke")


def test_a_smoke_run_into_the_repository_is_refused(notebooks, tmp_path, capsys):
    with pytest.raises(SystemExit) as stopped:
        main(["ch1_writes", "--profile", "smoke", "--build", str(tmp_path / "build")])
    assert stopped.value.code == 2
    err = capsys.readouterr().err
    assert "repository's own figures/" in err and "--out" in err
    assert not (tmp_path / "build").exists()


def test_without_a_checkout_the_runner_says_where_the_notebooks_went(monkeypatch, capsys):
    import hosekit.run

    monkeypatch.setattr(hosekit.run, "CHECKOUT", None)
    monkeypatch.delenv("HOSEKIT_NOTEBOOK_DIR", raising=False)
    with pytest.raises(SystemExit) as stopped:
        main(["--list"])
    assert stopped.value.code == 2
    err = capsys.readouterr().err
    assert "installed package" in err and "--notebook-dir" in err


def test_batch_runs_turn_the_notebooks_progress_bars_off(notebooks, tmp_path, monkeypatch):
    monkeypatch.delenv("HOSEKIT_PROGRESS", raising=False)
    _notebook(notebooks, "ch3_progress", "import os, pathlib\n"
              "pathlib.Path(data_dir).mkdir(parents=True, exist_ok=True)\n"
              "pathlib.Path(data_dir, 'progress.txt').write_text("
              "os.environ.get('HOSEKIT_PROGRESS', 'unset'))")
    assert _run(tmp_path, "ch3_progress", "--profile", "smoke") == 0
    assert (tmp_path / "out" / "data" / "progress.txt").read_text() == "0"


def test_two_runs_at_once_each_finish_and_a_failure_is_still_named(notebooks, tmp_path,
                                                                  capsys):
    """``--jobs 2``: the runs execute in worker processes at once; every executed copy is
    written, the failing one is reported with its cell, and the exit status says so."""
    assert _run(tmp_path, "ch0_broken", "ch1_writes", "ch2_minimal", "--profile", "smoke",
                "--jobs", "2", "-p", "seed=4") == 1
    captured = capsys.readouterr()
    assert "3 notebook run(s), 2 at a time" in captured.out
    assert "FAILED ch0_broken" in captured.err and "cell 3 of the executed copy" in captured.err
    assert "ch1_writes done in" in captured.out and "ch2_minimal done in" in captured.out
    assert _seen(tmp_path)["seed"] == "4"
    built = sorted(p.name for p in (tmp_path / "build").iterdir())
    assert built == ["ch0_broken.smoke.ipynb", "ch1_writes.smoke.ipynb",
                     "ch2_minimal.smoke.ipynb"]


@pytest.mark.parametrize("argv, message", [(["--jobs", "0"], "--jobs must be a positive")])
def test_bad_jobs_stop_before_anything_runs(notebooks, tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit):
        _run(tmp_path, "ch1_writes", "--profile", "smoke", *argv)
    assert message in capsys.readouterr().err
    assert not (tmp_path / "build").exists()


def test_a_malformed_jobs_variable_is_named(notebooks, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("HOSEKIT_JOBS", "two")
    with pytest.raises(SystemExit):
        _run(tmp_path, "ch1_writes", "--profile", "smoke")
    assert "$HOSEKIT_JOBS must be a positive integer, got 'two'" in capsys.readouterr().err
