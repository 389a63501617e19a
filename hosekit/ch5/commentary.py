"""Chapter 5's headline sentences, rendered from ``data/`` for README's "What replicates" block.

:func:`single_robot_headline` (Table 5.3, §5.3–5.7) and :func:`two_robots_headline` (Fig. 5.20,
§5.8–5.9) read the rows of ``replication.csv`` and the notebooks' tables, so a rerun at another
seed or profile restates them. The thesis's numbers (Table 5.3's 73 / 79 / 92 %, Fig. 5.20's
"almost 90 %") come from the rows' ``thesis`` column.
"""

from __future__ import annotations

from hosekit.report import REPO_ROOT, Results, number, read_table

DATA = REPO_ROOT / "data"
ROWS = (("X0", "Q-learning"), ("X1", "TRQ-learning"), ("X2", "TRQ-learning"))
"""Table 5.3's three rows: state model and the thesis's algorithm for it."""
_T = " [thesis reading]"


def _item(model: str, algorithm: str) -> str:
    return f"Table 5.3 ({model}, {algorithm})"


def _rates(results: Results, quantity: str, digits: int = 0) -> str | None:
    """The three rows' ``quantity`` as "55 / 77 / 75" (None if one is missing)."""
    found = [results.get(_item(*row), quantity) for row in ROWS]
    if any(r is None for r in found):
        return None
    return " / ".join(number(r.ours, digits) for r in found)


def _thesis_rates(results: Results, quantity: str) -> str:
    return " / ".join(number(results[_item(*row), quantity].thesis, 0) for row in ROWS)


def single_robot_headline(data_dir=DATA) -> str | None:
    """Table 5.3 in one bullet: our success per state model under the thesis reading at the
    quick length and at the thesis's own (the ``full`` rows), the thesis's, what the misses
    are, the two one-change runs (Q-learning's step size on X(0), random ties on X(2)) and the
    tabular ceiling estimate."""
    quick, full = Results(data_dir, "quick"), Results(data_dir, "full")
    success = "success rate (%)" + _T
    ours = _rates(quick, success)
    if ours is None:
        return None
    text = (f"**Chapter 5, one robot (Table 5.3).** Under the thesis reading {ours} % success "
            "for X(0) / X(1) / X(2) at our quick length")
    at_length = _rates(full, success)
    if at_length is not None:
        text += f", {at_length} % at the thesis's own length"
    text += f", against {_thesis_rates(quick, success)} %."
    failure, loops = _rates(quick, "failure rate (%)" + _T), \
        _rates(quick, "inconclusive rate (%)" + _T)
    if failure is not None and loops is not None:
        text += (f" Our misses are loops (inconclusive {loops} %) more than failures "
                 f"({failure} %), and one-change runs say why:")
    summary = read_table(data_dir, "table_5_3_summary_thesis")
    if summary is not None:
        small = summary[(summary.state_model == "X0") & (summary.alpha != 1.0)]
        if len(small):
            row = small.iloc[0]
            text += (f" on X(0) Q-learning's α = 1 update (α = {row.alpha:g} gives "
                     f"{number(row.success, 0, 100)} %)")
    ties = [full.get(_item("X2", "TRQ-learning"), f"{rate} rate at the thesis's length, greedy "
                     "test with random_ties (%)" + _T)
            for rate in ("success", "failure", "inconclusive")]
    if all(r is not None for r in ties):
        text += (", on X(2) the greedy test's first-maximum tie rule (random ties give the "
                 f"thesis-length X(2) agent {' / '.join(number(r.ours, 0) for r in ties)} % "
                 "success / failure / inconclusive against the thesis's "
                 f"{' / '.join(number(r.thesis, 0) for r in ties)})")
    text += "."
    ceiling = _rates(quick, "tabular ceiling estimate: success of its stationary policy over X "
                     "(a Q-table's kind), 0.5 m (%)" + _T)
    if ceiling is not None:
        text += (f" A policy over the tabular state can reach {ceiling} % (an empirical-MDP "
                 "estimate, not a bound).")
    return text


def _ceiling(data_dir, reading: str) -> float | None:
    table = read_table(data_dir, f"ch5_two_robots_ceiling_{reading}")
    if table is None:
        return None
    row = table[(table.cell_size == 0.5) & (table.hose_length == table.hose_length.min())]
    return float(row.ceiling.iloc[0]) if len(row) else None


def _rising(data_dir, reward_code: int) -> bool:
    """Whether the long runs' seed-mean success of ``reward_code`` (``ch5_two_robots_long_curves``)
    still rises at its last point."""
    curves = read_table(data_dir, "ch5_two_robots_long_curves")
    if curves is None:
        return False
    mean = curves[curves.reward_code == reward_code].groupby("episodes").success.mean()
    return len(mean) >= 2 and mean.iloc[-1] > mean.iloc[-2]


def two_robots_headline(data_dir=DATA) -> str | None:
    """Fig. 5.20 in one bullet: the two-robot success under each reading against the thesis's
    "almost 90 %", the planner's ceiling under each reading, and the long runs under the
    readings of reward 210 (the ``full`` rows)."""
    quick, full = Results(data_dir, "quick"), Results(data_dir, "full")
    best = "success, TRQ, reward 210, 0.5 m, two robots"
    thesis, physical = quick.get("fig_5_20", best + _T), \
        quick.get("fig_5_20", best + " [physical reading]")
    if thesis is None or physical is None:
        return None
    text = (f"**Chapter 5, two robots (Fig. 5.20).** {number(thesis.ours, 0, 100)} % (thesis "
            f"reading) and {number(physical.ours, 0, 100)} % (physical) against \"almost "
            "90 %\".")
    physical_ceiling, thesis_ceiling = _ceiling(data_dir, "physical"), \
        _ceiling(data_dir, "thesis")
    if physical_ceiling is not None:
        text += (" Under the physical reading no policy can do better than "
                 f"{number(physical_ceiling, 1, 100)} % (the middle robot cannot move a taut "
                 "half-hose).")
    long_runs = [full.get("fig_5_20", f"{best}, d in centimetres, o(V) {sign}, after 256,000 "
                          "episodes" + _T) for sign in ("added as printed", "subtracted")]
    reward_10 = full.get("fig_5_20", "success, TRQ, reward 10, 0.5 m, two robots, after 256,000 "
                         "episodes" + _T)
    if thesis_ceiling is not None:
        text += (f" Under the thesis reading a planner that sees the hose solves "
                 f"{number(thesis_ceiling, 1, 100)} % of the configurations")
        if all(r is not None for r in long_runs) and reward_10 is not None:
            text += (", but reward #210 as printed adds o(V) to the reward and makes stalling "
                     f"pay: it falls to {number(long_runs[0].ours, 0, 100)} % after 256,000 "
                     f"episodes, {number(long_runs[1].ours, 0, 100)} % with o(V) subtracted, "
                     f"{number(reward_10.ours, 0, 100)} %"
                     f"{' (and rising)' if _rising(data_dir, 10) else ''} with reward #10")
        text += "."
    return text + " What holds the tabular agents below 90 % is not established."


__all__ = ["ROWS", "single_robot_headline", "two_robots_headline"]
