"""Every number of ours that a reader sees in prose is rendered from ``data/``.

Two checks: the commentaries (``hosekit.<chapter>.commentary``, README's generated headline
block) change when a data file changes; and no markdown cell of a notebook, nor README's
hand-written prose, types a number that equals, at its shown precision, a value of ours in
``data/`` (:data:`ALLOWED` lists the declared coincidences; :data:`PENDING_CONVERSION` the
notebooks whose commentary is still typed, reported on every run).
"""

import json
import math
import re
import shutil
import warnings

import pandas as pd
import pytest

from hosekit import REPO_ROOT
from hosekit.report import (
    HEADLINE_BEGIN,
    HEADLINE_END,
    README_BEGIN,
    README_END,
    headline_markdown,
)

DATA = REPO_ROOT / "data"
NOTEBOOKS = sorted((REPO_ROOT / "notebooks").glob("ch*.ipynb"))

PENDING_CONVERSION: dict[str, str] = {}
"""Notebooks whose markdown still types numbers of ours, with why. Each run reports how many
(a warning), and fails once one of them has none left, so that it leaves this list."""

ALLOWED = {
    "0.95": "γ of chapter 4 (our choice) and the message loss of §3.3.4",
    "1.1": "the light cable's length, m (ch2.robots.LIGHT_CABLE, our choice)",
    "1.5": "the electrical cable's length, m, and the robots' traction, N (our choices)",
    "2.5": "the weak robot's Fmax, N (thesis §3.4)",
    "3.5": "the light cable's mass per length, g/m (our choice)",
    "5.64": "the length of our s-curve path, m (control.Path.s_curve, our choice)",
    "1e-3": "the unit of e_pos and e_dis, 1e-3 m² (thesis Tables 3.1-3.2)",
    "12": "CliffWalking's 4 × 12 grid (Gymnasium)",
    "48": "CliffWalking's 48 states (Gymnasium)",
    "64": "the networks' hidden units (Stable-Baselines3's default)",
    "2012": "the thesis's year",
    "14": "the thesis's 14 million training episodes of X(2) (Table 5.3, ch5_single_robot)",
    "25": "the step limit at 0.2 m (ch5 single robot, our choice)",
    "76": "the thesis's 76 million training episodes of X(0) (Table 5.3, ch5_single_robot)",
    "0.33": "L/3, the longest hose between two of three robots, m (ch5_two_robots)",
    "256,000": "the two-robot long runs' training length (hosekit.ch5.team_scale, our choice)",
}
"""Numbers that equal a value of ours by coincidence, each with what it is: a declared choice,
a size of a task, a unit. The thesis's own numbers (any value of a ``thesis`` column) are
allowed without being listed."""

SETTING_COLUMNS = {
    "alpha", "cell_size", "count", "episode", "hose_length", "i", "Ks", "n_configurations",
    "n_control", "n_robots", "n_seeds", "off_resistance_N", "pairs", "replicate", "reward_code",
    "robot", "seed", "speed", "step_limit", "tolerance", "tracker_kp", "weak_fmax",
}
"""Columns of ``data/`` tables that hold a run's settings (our declared choices), not results."""

NUMBER = re.compile(r"(?<![\w.])(\d{1,3}(?:,\d{3})+|\d+)(\.\d+)?(?:e(-?\d+))?(?!\w)")
REFERENCE = re.compile(
    r"(Figs?\.|Tables?|§|[Ee]qs?\.|Algorithms?|[Cc]hapters?|ch\.|Exp\.|reward(?: systems?)?"
    r"|rewards|lines?|#)\s*\d+(?:\.\d+)*[a-z]?(?:\s*(?:–|-|,|and|or|/)\s*\d+(?:\.\d+)*[a-z]?)*")
"""A reference to the thesis (Figs. 2.8–2.12, §5.3, eq. 3.3, reward systems 10 and 210, lines
4827–4829 of its text)."""
MEASURED = re.compile(r"(?<![\w.])\d[\d,.]*\s*(?:s|ms|min|minutes|h|hours|GiB|MB)\b")
"""A number with a unit of time or memory: a wall time or a machine's size, which ``data/``
never holds (wall times go to ``timings.csv``, :func:`hosekit.report.is_wall_time`)."""
NAMES = re.compile(r"`[^`]*`|\]\([^)]*\)|X\(\d\)|p_\d+|\b[A-Za-z_]+\d+\w*|Python \d+(?:\.\d+)*")
"""Code, link targets, names with digits (X(1), p_4, ch5, v4) and a Python version are not
numbers."""


# --- (a) a changed data file changes the rendered commentary -----------------------------------

@pytest.fixture
def data_copy(tmp_path):
    folder = tmp_path / "data"
    shutil.copytree(DATA, folder)
    return folder


def _set(folder, table, column, value, **where):
    path = folder / f"{table}.csv"
    frame = pd.read_csv(path, dtype=object)
    chosen = pd.Series(True, index=frame.index)
    for key, wanted in where.items():
        chosen &= frame[key].astype(str) == str(wanted)
    assert chosen.sum() == 1, (table, where)
    frame.loc[chosen, column] = str(value)
    frame.to_csv(path, index=False)


def _render(name: str, data_dir) -> str:
    """The text of the commentary ``module:function`` rendered from ``data_dir``."""
    import importlib

    module, _, function = name.partition(":")
    rendered = getattr(importlib.import_module(module), function)(data_dir)
    return rendered.data if hasattr(rendered, "data") else str(rendered)


CHANGES = {
    "hosekit.ch2.commentary:hose_model_commentary":
        (("ch2_interpolation_prestrain", "50%", 0.4321, {"selection": "uniform"}), "43.2 %"),
    "hosekit.ch2.commentary:proof_of_concept_commentary":
        (("replication", "ours", 3.21,
          {"quantity": "switched_off_travel_linked_m", "profile": "quick"}), "3.21 m"),
    "hosekit.ch3.commentary:consensus_control_commentary":
        (("ch3_summary", "growth_percent", -12.345, {"experiment": "A", "model": "literal"}),
         "−12.3 %"),
    "hosekit.ch4.commentary:rl_algorithms_commentary":
        (("table_4_7_taxi", "total_sim_steps", 2345.0, {"algorithm": "TRQ-learning"}),
         "2,345 calls"),
    "hosekit.ch5.commentary:single_robot_intro":
        (("ch5_inconclusive_causes", "positive_inconclusive_share", 0.4321,
          {"state_model": "X0", "counterfactual": "unchanged"}), "In 43.2 % of the looping"),
    "hosekit.ch5.commentary:single_robot_commentary":
        (("ch5_sensitivity_physical", "success", 0.8765,
          {"robot_max_force": "100.0", "youngs_modulus": "1000000.0"}), "The highest, 88 %"),
    "hosekit.ch5.commentary:two_robots_commentary":
        (("ch5_two_robots_strain_rule_thesis", "success", 0.4321,
          {"strain_rule": "no strain cap"}), "No cap at all gives 43.2 %"),
    "hosekit.ch6.commentary:future_work_commentary":
        (("ch6_transfer", "success", 0.4567,
          {"reading": "thesis", "cell_size": "0.5", "protocol": "geds"}), "45.7 %"),
    "hosekit.report:headline_markdown":
        (("replication", "ours", -41.234,
          {"item": "Table 3.1 (Exp. A, rear robot weak)", "profile": "quick",
           "quantity": "e_pos growth with hose (%), eq. 3.3 as printed (not replicated: the "
                       "printed model predicts the opposite sign)"}), "−41 %"),
    "hosekit.ch5.commentary:single_robot_headline":
        (("table_5_3_summary_thesis", "success", 0.912,
          {"state_model": "X0", "algorithm": "q_learning", "alpha": "0.1"}), "gives 91 %"),
}
"""Per commentary: one value changed in a copy of data/ (table, column, new value, row) and
the text it must then show."""


@pytest.mark.parametrize("name", list(CHANGES))
def test_a_changed_data_file_changes_the_commentary(name, data_copy):
    (table, column, value, where), shown = CHANGES[name]
    before = _render(name, data_copy)
    assert shown not in before
    _set(data_copy, table, column, value, **where)
    after = _render(name, data_copy)
    assert after != before and shown in after


def test_commentary_waits_for_its_tables(tmp_path):
    from hosekit.ch3.commentary import consensus_control_commentary
    from hosekit.ch4.commentary import rl_algorithms_commentary

    for render in (consensus_control_commentary, rl_algorithms_commentary):
        assert "appears once" in render(tmp_path).data
    assert "No results yet" in headline_markdown(tmp_path)


def test_the_readme_block_is_the_committed_data():
    text = (REPO_ROOT / "README.md").read_text()
    block = text.split(HEADLINE_BEGIN, 1)[1].split(HEADLINE_END, 1)[0].strip()
    assert block == headline_markdown(DATA).strip()


def test_verdicts():
    from hosekit.report import interval, verdict

    assert verdict(80, 100, 95) == "replicated" and verdict(-34, -29, 95) == "contradicts"
    assert verdict(-34, -29, side=1) == "contradicts"
    assert verdict(0.9, 1.1, 1.0, side=1) == "not separated"
    assert verdict(1.1, 1.3, 1.0, side=1) == "replicated"
    assert interval(-31.55, -33.85, -29.25, unit="%") == "−31.6 % [−33.9, −29.2]"


# --- (b) no number of ours typed in prose -------------------------------------------------------

def _values():
    """Our values in ``data/`` (results: not the thesis's columns, the settings, or the wall
    times of ``timings.csv``), and the thesis's values."""
    ours, thesis = set(), set()
    for path in sorted(DATA.glob("*.csv")):
        if path.name == "timings.csv":
            continue
        frame = pd.read_csv(path)
        if path.name == "replication.csv":
            columns, thesis_columns = ["ours", "ci_low", "ci_high"], ["thesis"]
        else:
            thesis_columns = [c for c in frame.columns if "thesis" in str(c)]
            columns = [c for c in frame.columns
                       if c not in thesis_columns and c not in SETTING_COLUMNS]
        for target, names in ((ours, columns), (thesis, thesis_columns)):
            for column in names:
                numbers = pd.to_numeric(frame[column], errors="coerce").dropna()
                target.update(float(v) for v in numbers if math.isfinite(v))
    return ours, thesis


def _numbers(text: str):
    """The numbers of a prose text with their shown decimals (references, code and names
    left out), as (shown, value, decimals, exponent)."""
    text = NAMES.sub(" ", MEASURED.sub(" ", REFERENCE.sub(" ", text)))
    for match in NUMBER.finditer(text):
        whole, fraction, exponent = match.group(1), match.group(2) or "", match.group(3)
        digits = whole.replace(",", "")
        significant = (digits + fraction[1:]).lstrip("0") if fraction else \
            digits.strip("0")
        if len(significant) < 2 and exponent is None:
            continue  # one significant digit (5, 40, 1,000) tells no result from a count
        value = float(f"{digits}{fraction}" + (f"e{exponent}" if exponent else ""))
        yield match.group(0), value, max(len(fraction) - 1, 0), exponent


def _equal(value: float, decimals: int, exponent, candidates) -> bool:
    if exponent is not None:
        shown = f"{value:.{decimals}e}"
        return any(v != 0 and f"{v:.{decimals}e}" == shown for v in candidates)
    return any(round(v, decimals) == value or round(100 * v, decimals) == value
               for v in candidates)


def _typed(text: str, ours, thesis) -> list[str]:
    return [shown for shown, value, decimals, exponent in _numbers(text)
            if shown not in ALLOWED and _equal(value, decimals, exponent, ours)
            and not _equal(value, decimals, exponent, thesis)]


def _readme_prose() -> str:
    text = (REPO_ROOT / "README.md").read_text()
    for begin, end in ((HEADLINE_BEGIN, HEADLINE_END), (README_BEGIN, README_END)):
        head, rest = text.split(begin, 1)
        text = head + rest.split(end, 1)[1]
    return re.sub(r"```.*?```", " ", text, flags=re.S)


@pytest.fixture(scope="module")
def values():
    return _values()


def test_the_scan_sees_a_typed_number(values):
    ours, thesis = values
    assert _typed("the literal model lowers e_pos by 31.5 % [−33.8, −29.2]", ours, thesis)
    assert not _typed("Figs. 2.8–2.12, §5.3, eq. 3.3, X(1), reward systems 10 and 210", ours,
                      thesis)
    assert not _typed("a machine with Python 3.11", ours, thesis)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_no_number_of_ours_is_typed_in_markdown(path, values):
    ours, thesis = values
    cells = json.loads(path.read_text())["cells"]
    typed = {index: _typed("".join(cell["source"]), ours, thesis)
             for index, cell in enumerate(cells) if cell["cell_type"] == "markdown"}
    typed = {index: numbers for index, numbers in typed.items() if numbers}
    count = sum(len(numbers) for numbers in typed.values())
    if path.stem in PENDING_CONVERSION:
        assert count, (f"{path.stem} types no number of ours any more: remove it from "
                       "PENDING_CONVERSION")
        warnings.warn(f"{path.stem}: {count} numbers of ours typed in {len(typed)} markdown "
                      f"cells, pending conversion ({PENDING_CONVERSION[path.stem]})",
                      stacklevel=1)
        return
    assert not typed, f"{path.stem}: numbers of ours typed in markdown cells {typed}"


def test_no_number_of_ours_is_typed_in_the_readme(values):
    ours, thesis = values
    assert not _typed(_readme_prose(), ours, thesis)


CH5_COMMENTARY = ("hosekit.ch5.commentary:single_robot_intro",
                  "hosekit.ch5.commentary:single_robot_commentary",
                  "hosekit.ch5.commentary:two_robots_commentary",
                  "hosekit.ch5.commentary:single_robot_headline")


def _policy_named(folder, name: str) -> None:
    """Give every replication row of the empirical MDP's policy in ``folder`` the prefix
    ``name`` (one of ``hosekit.ch5.commentary.POLICY_PREFIXES``)."""
    from hosekit.ch5.commentary import POLICY_PREFIXES

    path = folder / "replication.csv"
    frame = pd.read_csv(path, dtype=object)
    for prefix in POLICY_PREFIXES:
        frame["quantity"] = frame["quantity"].str.replace(prefix, name, regex=False)
    frame.to_csv(path, index=False)


def test_ch5_commentary_reads_either_name_of_the_empirical_mdp_policy(data_copy, tmp_path):
    from hosekit.ch5.commentary import POLICY_PREFIXES

    other = tmp_path / "other"
    shutil.copytree(data_copy, other)
    _policy_named(data_copy, POLICY_PREFIXES[0])
    _policy_named(other, POLICY_PREFIXES[1])
    for name in CH5_COMMENTARY:
        text = _render(name, data_copy)
        assert text == _render(name, other)
    stationary = pd.read_csv(other / "ch5_two_robots_tabular_ceiling_full.csv") \
        .stationary_success.iloc[0]
    shown = f"**{100 * stationary:.1f} %"
    assert shown in _render("hosekit.ch5.commentary:two_robots_commentary", other)


def test_ch5_commentary_calls_no_tabular_policy_a_ceiling():
    for name in CH5_COMMENTARY[:3]:
        text = _render(name, DATA)
        assert "tabular ceiling" not in text and "ceiling estimate" not in text
        assert "can reach" not in text.replace("no policy can reach 90 % on this task in the "
                                               "simulator", "")


def test_fig_2_5_names_the_thesis_picture_only_when_both_ratios_reproduce_it(data_copy):
    name = "hosekit.ch2.commentary:proof_of_concept_commentary"
    row = {"quantity": "leader_error_linked_over_unlinked_weak_robots", "profile": "quick"}
    assert "the thesis's picture of errors" in _render(name, DATA)
    for column, value in (("ours", 0.8), ("ci_low", 0.7), ("ci_high", 0.9)):
        _set(data_copy, "replication", column, value, **row)
    text = _render(name, data_copy)
    assert "reproduced for the followers, contradicted for the leader with weak ones" in text
    assert "the thesis's picture of errors" not in text
