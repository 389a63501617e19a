import math

import pandas as pd
import pytest

from hosekit import REPO_ROOT, check_profile
from hosekit.report import (
    EARLIER_EPOCH,
    RESULTS_EPOCH,
    build_html_report,
    check_output_folders,
    is_wall_time,
    replication_markdown,
    replication_row,
    savefig,
    show_progress,
    update_readme,
    update_replication,
    write_table,
)


def test_replication_rows_are_replaced_by_key(tmp_path):
    update_replication([replication_row("table_3_1", "epos_growth_pct", 95, 80.0, 70, 90, 5,
                                        "smoke")], tmp_path)
    update_replication([replication_row("table_3_1", "epos_growth_pct", 95, 81.0, 71, 91, 5,
                                        "smoke"),
                        replication_row("fig_2_12", "max_err_m", math.nan, 1e-3)], tmp_path)
    frame = pd.read_csv(tmp_path / "replication.csv")
    assert list(frame.columns) == ["item", "quantity", "thesis", "ours", "ci_low", "ci_high",
                                   "n_seeds", "profile", "epoch"]
    assert len(frame) == 2
    assert frame.loc[frame["item"] == "table_3_1", "ours"].item() == 81.0
    assert set(frame["epoch"]) == {RESULTS_EPOCH}


def test_a_row_not_run_again_keeps_its_earlier_epoch(tmp_path):
    """Rows stored before rows carried an epoch are of the first; a row computed now carries
    the current one, and replacing one row leaves the others' epochs."""
    pd.DataFrame([{"item": "a", "quantity": "q", "thesis": 1, "ours": 2, "ci_low": 1,
                   "ci_high": 3, "n_seeds": 3, "profile": "full"},
                  {"item": "b", "quantity": "q", "thesis": 1, "ours": 2, "ci_low": 1,
                   "ci_high": 3, "n_seeds": 3, "profile": "full"}]).to_csv(
        tmp_path / "replication.csv", index=False)
    update_replication([replication_row("b", "q", 1, 5.0, profile="full")], tmp_path)
    frame = pd.read_csv(tmp_path / "replication.csv").set_index("item")
    assert frame.loc["a", "epoch"] == EARLIER_EPOCH and frame.loc["a", "ours"] == 2
    assert frame.loc["b", "epoch"] == RESULTS_EPOCH and frame.loc["b", "ours"] == 5.0
    assert RESULTS_EPOCH > EARLIER_EPOCH


def test_readme_block_is_rewritten(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("a\n<!-- replication:begin -->\nold\n<!-- replication:end -->\nb\n")
    update_replication([replication_row("x", "y", 1, 2)], tmp_path)
    update_readme(readme, tmp_path, rows=None)
    text = readme.read_text()
    assert "old" not in text and "| x | y | 1 | 2 |" in text and text.endswith("b\n")


def test_readme_shows_the_headline_rows_and_docs_the_whole_table(tmp_path):
    block = "<!-- replication:begin -->\n<!-- replication:end -->\n"
    readme = tmp_path / "README.md"
    readme.write_text("a\n" + block)
    (tmp_path / "docs").mkdir()
    doc = tmp_path / "docs" / "replication.md"
    doc.write_text("full\n" + block)
    update_replication([replication_row("x", "y", 1, 2), replication_row("p", "q", 3, 4),
                        replication_row("p", "q", 3, 5, profile="full")], tmp_path)
    update_readme(readme, tmp_path, rows=[("p", "q"), ("absent", "row")])
    text, full = readme.read_text(), doc.read_text()
    assert "| p | q | 3 | 4 |" in text and "| x | y |" not in text
    assert text.index("| 4 |") < text.index("| 5 |")  # quick, then full
    assert "| x | y | 1 | 2 |" in full and "| p | q | 3 | 4 |" in full


def test_docs_headline_block_is_rendered_too(tmp_path):
    from hosekit.report import HEADLINE_BEGIN, HEADLINE_END, headline_markdown

    readme = tmp_path / "README.md"
    readme.write_text("a\n<!-- replication:begin -->\n<!-- replication:end -->\n")
    (tmp_path / "docs").mkdir()
    doc = tmp_path / "docs" / "replication.md"
    doc.write_text(f"in short\n{HEADLINE_BEGIN}\n- typed 55 %\n{HEADLINE_END}\n"
                   "<!-- replication:begin -->\n<!-- replication:end -->\n")
    update_readme(readme, tmp_path)
    text = doc.read_text()
    assert "typed 55 %" not in text and headline_markdown(tmp_path).strip() in text


def test_every_headline_row_is_in_the_committed_table():
    from hosekit import REPO_ROOT
    from hosekit.report import HEADLINE_ROWS

    frame = pd.read_csv(REPO_ROOT / "data" / "replication.csv")
    stored = set(zip(frame["item"], frame["quantity"], strict=True))
    missing = [row for row in HEADLINE_ROWS if row not in stored]
    assert not missing, f"README headline rows without a stored result: {missing}"


def test_bad_names_and_profiles_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="profile"):
        check_profile("medium")
    with pytest.raises(ValueError, match="table name"):
        write_table([{"a": 1}], "../escape", tmp_path)


def test_one_profile_never_replaces_another(tmp_path):
    update_replication([replication_row("Table 5.3", "success", 73, 0.21, profile="quick")],
                       tmp_path)
    update_replication([replication_row("Table 5.3", "success", 73, 0.50, profile="full")],
                       tmp_path)
    update_replication([replication_row("Table 5.3", "success", 73, 0.22, profile="quick")],
                       tmp_path)
    frame = pd.read_csv(tmp_path / "replication.csv")
    assert dict(zip(frame["profile"], frame["ours"], strict=True)) == {"quick": 0.22, "full": 0.5}
    update_replication([replication_row("Table 5.3", "success", 73, 0.1, profile="smoke")],
                       tmp_path)
    table = replication_markdown(tmp_path)  # README: quick, then full where it exists
    assert "smoke" not in table
    assert table.index("| 0.22 |") < table.index("| 0.5 |")


def test_stale_quantities_are_dropped_only_when_asked(tmp_path):
    update_replication([replication_row("sec_4_7", "old_name", 1, 1.0),
                        replication_row("sec_4_7", "kept", 1, 2.0),
                        replication_row("sec_4_7", "old_name", 1, 1.0, profile="full"),
                        replication_row("other", "old_name", 1, 1.0)], tmp_path)
    update_replication([replication_row("sec_4_7", "new_name", 1, 3.0)], tmp_path)
    assert len(pd.read_csv(tmp_path / "replication.csv")) == 5
    update_replication([replication_row("sec_4_7", "new_name", 1, 3.0),
                        replication_row("sec_4_7", "kept", 1, 2.5)], tmp_path, drop_stale=True)
    frame = pd.read_csv(tmp_path / "replication.csv")
    left = set(zip(frame["item"], frame["quantity"], frame["profile"], strict=True))
    assert left == {("sec_4_7", "new_name", "quick"), ("sec_4_7", "kept", "quick"),
                    ("sec_4_7", "old_name", "full"), ("other", "old_name", "quick")}


def test_wall_times_go_to_their_own_file(tmp_path):
    assert is_wall_time("train_time_s_low") and is_wall_time("time_ks")
    assert is_wall_time("total_wall_time_s") and is_wall_time("training time per episode (ms)")
    assert is_wall_time("job_time_s") and is_wall_time("seconds_per_configuration")
    assert not is_wall_time("thesis_time_ks") and not is_wall_time("duration_s")
    assert not is_wall_time("env_steps") and not is_wall_time("success")
    table = pd.DataFrame({"algorithm": ["q", "trq"], "success": [0.5, 0.7],
                          "train_time_s": [1.25, 0.5]})
    write_table(table, "runs", tmp_path)
    assert list(pd.read_csv(tmp_path / "runs.csv").columns) == ["algorithm", "success"]
    assert "train_time_s" in table  # the caller's frame is untouched
    update_replication([replication_row("Table 5.3", "training time per episode (ms)", 8, 1.7),
                        replication_row("Table 5.3", "success", 73, 0.2)], tmp_path)
    assert list(pd.read_csv(tmp_path / "replication.csv")["quantity"]) == ["success"]
    write_table(table.assign(train_time_s=[2.0, 1.0]), "runs", tmp_path)  # rewritten, not added
    timings = pd.read_csv(tmp_path / "timings.csv")
    assert list(timings.columns) == ["table", "row", "column", "value"]
    runs = timings[timings["table"] == "runs"]
    assert dict(zip(runs["row"], runs["value"], strict=True)) == {"q": 2.0, "trq": 1.0}
    assert set(timings.loc[timings["table"] == "replication", "column"]) == {
        "ours", "ci_low", "ci_high"}


def test_wall_time_figures_stay_out_of_figures(tmp_path):
    import matplotlib.figure

    fig = matplotlib.figure.Figure()
    fig.add_subplot().plot([0, 1])
    path = savefig(fig, "curves_wall_time", tmp_path / "figures", wall_time=True)
    assert path == (tmp_path / "build" / "figures" / "curves_wall_time.png").resolve()
    assert not (tmp_path / "figures").exists()


def test_a_smoke_run_cannot_write_into_the_repository(tmp_path):
    for figures, data in ((REPO_ROOT / "figures", tmp_path), (tmp_path, REPO_ROOT / "data"),
                          ("../figures", tmp_path)):
        if str(figures).startswith(".."):  # the notebooks' default, seen from notebooks/
            import os

            cwd = os.getcwd()
            os.chdir(REPO_ROOT / "notebooks")
        try:
            with pytest.raises(ValueError, match="smoke.*must write elsewhere"):
                check_output_folders("smoke", str(figures), str(data))
        finally:
            if str(figures).startswith(".."):
                os.chdir(cwd)
    assert check_output_folders("quick", REPO_ROOT / "figures", REPO_ROOT / "data")
    assert check_output_folders("smoke", str(tmp_path / "f"), str(tmp_path / "d"))
    with pytest.raises(ValueError, match="data_dir must be a non-empty path"):
        check_output_folders("quick", "figures", "")


def test_progress_bars_only_where_someone_watches(monkeypatch):
    for name in ("HOSEKIT_PROGRESS", "JPY_SESSION_NAME", "VSCODE_PID"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("HOSEKIT_PROGRESS", "0")
    assert not show_progress(True)
    monkeypatch.setenv("HOSEKIT_PROGRESS", "1")
    assert show_progress(True) and not show_progress(False)
    monkeypatch.delenv("HOSEKIT_PROGRESS")
    monkeypatch.setenv("JPY_SESSION_NAME", "notebooks/ch4_rl_algorithms.ipynb")  # JupyterLab
    assert show_progress(True)


def test_html_report_has_a_page_per_notebook_and_no_progress_bars(tmp_path):
    import nbformat

    executed = tmp_path / "notebooks"
    executed.mkdir()
    for stem in ("ch2_hose_model.quick", "ch5_single_robot.thesis.smoke"):
        notebook = nbformat.v4.new_notebook()
        cell = nbformat.v4.new_code_cell("run()")
        cell.outputs = [
            nbformat.v4.new_output("stream", name="stderr",
                                   text="sweep:  40%|████      | 4/10 [00:01<00:02, 3.1it/s]"),
            nbformat.v4.new_output("stream", name="stderr", text="TqdmWarning: IProgress not "
                                   "found. Please update jupyter and ipywidgets."),
            nbformat.v4.new_output("stream", name="stdout", text="success 0.42\n")]
        notebook.cells = [nbformat.v4.new_markdown_cell(f"# {stem} title"), cell]
        nbformat.write(notebook, executed / f"{stem}.ipynb")
    index = build_html_report(executed, tmp_path / "report")
    assert index == tmp_path / "report" / "index.html"
    text = index.read_text()
    assert 'href="ch2_hose_model.quick.html"' in text and "<td>thesis</td>" in text
    page = (tmp_path / "report" / "ch5_single_robot.thesis.smoke.html").read_text()
    assert "success 0.42" in page and "it/s" not in page and "TqdmWarning" not in page
    assert "<script src=" not in page and "cdnjs" not in page  # reads offline
    with pytest.raises(ValueError, match="no executed notebooks"):
        build_html_report(tmp_path / "empty", tmp_path / "report")


def test_wall_time_rows_of_an_older_file_move_to_timings(tmp_path):
    pd.DataFrame([replication_row("Table 5.3", "training time per episode (ms)", 8, 1.7),
                  replication_row("Table 5.3", "success", 73, 0.2)]).to_csv(
        tmp_path / "replication.csv", index=False)
    update_replication([replication_row("sec_4_7", "ratio", 1, 0.5)], tmp_path)
    assert "training time per episode (ms)" not in set(
        pd.read_csv(tmp_path / "replication.csv")["quantity"])
    timings = pd.read_csv(tmp_path / "timings.csv")
    moved = timings[timings["row"] == "Table 5.3|training time per episode (ms)|quick"]
    assert dict(zip(moved["column"], moved["value"], strict=True))["ours"] == 1.7


def _write_rows(folder: str, writer: int, count: int) -> None:
    for k in range(count):
        update_replication([replication_row(f"item {writer}-{k}", "x", 1, float(k)),
                            replication_row(f"item {writer}-{k}", "run time (s)", "", 0.5)],
                           folder)
        write_table([{"name": f"{writer}-{k}", "wall_time_s": 1.0}], f"table_{writer}", folder)


def test_two_processes_writing_one_data_folder_lose_no_row(tmp_path):
    """Two notebooks run at once (``hosekit.run --jobs 2``) read, change and write the shared
    ``replication.csv`` and ``timings.csv`` whole: the folder lock keeps every row of both."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    writers = [context.Process(target=_write_rows, args=(str(tmp_path), w, 25))
               for w in range(2)]
    for process in writers:
        process.start()
    for process in writers:
        process.join(timeout=120)
        assert process.exitcode == 0
    frame = pd.read_csv(tmp_path / "replication.csv")
    assert sorted(frame["item"]) == sorted(f"item {w}-{k}" for w in range(2) for k in range(25))
    timings = pd.read_csv(tmp_path / "timings.csv")
    assert (timings["table"] == "replication").sum() == 50 * 3
    assert set(timings["table"]) == {"replication", "table_0", "table_1"}
    assert not [p.name for p in tmp_path.iterdir() if p.suffix not in (".csv",)]


def test_tables_written_at_six_digits_do_not_change_with_the_last_digits(tmp_path):
    """Chapter 2 writes at 6 significant digits: results that differ between CPUs by 1e-11
    relative (compiled floating point) give the same file; ints, text and flags stay."""
    from hosekit.report import significant

    first = [{"case": "cantilever", "n": 10, "simulated": 0.009751186486101585,
              "rel_error": 9.788975708100761e-05, "passed": True}]
    second = [{**first[0], "simulated": 0.009751186486037743, "rel_error": 9.788976362739497e-05}]
    write_table(first, "a", tmp_path, digits=6)
    write_table(second, "b", tmp_path, digits=6)
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()
    assert "0.00975119" in (tmp_path / "a.csv").read_text()
    assert "10,0.00975119,9.78898e-05,True" in (tmp_path / "a.csv").read_text()
    write_table(first, "exact", tmp_path)
    assert "0.009751186486101585" in (tmp_path / "exact.csv").read_text()
    assert significant(12, 3) == 12 and significant(True, 3) is True
    assert significant(float("nan"), 3) != significant(float("nan"), 3)  # NaN stays NaN
    update_replication([replication_row("fig_2_12", "max_err_m", "", 1.23456789e-3, 1e-3,
                                        1.5e-3)], tmp_path, digits=3)
    assert pd.read_csv(tmp_path / "replication.csv")["ours"].item() == 1.23e-3


def test_report_index_reads_a_jupyterlab_notebooks_parameters_cell(tmp_path):
    import nbformat

    executed = tmp_path / "notebooks"
    executed.mkdir()
    notebook = nbformat.v4.new_notebook()  # saved from JupyterLab: no papermill metadata
    parameters = nbformat.v4.new_code_cell('profile: str = "quick"  # run size\n'
                                           'seed: int = 3  # root seed\n'
                                           'reading: str = "physical"  # rules\n'
                                           'figures_dir: str = "../figures"')
    parameters.metadata["tags"] = ["parameters"]
    notebook.cells = [nbformat.v4.new_markdown_cell("# Chapter 3"), parameters]
    nbformat.write(notebook, executed / "ch3_consensus_control.ipynb")
    text = build_html_report(executed, tmp_path / "report").read_text()
    assert "<td>quick</td>" in text and "<td>physical</td>" in text
    assert "seed=3" in text and "figures_dir" not in text
