"""Reporting: figures, tables and the rows of ``data/replication.csv``.

Every notebook writes through these helpers so that file names follow the thesis's numbering
(``figures/fig_2_12.png``, ``data/table_3_1.csv``) and the output folders stay a parameter.

Three rules keep the committed outputs meaningful (see docs/running.md, "Outputs"):

- **Profiles do not overwrite each other.** ``data/replication.csv`` is keyed by
  ``(item, quantity, profile)``; the repository's own ``figures/`` and ``data/`` hold the
  ``quick`` and ``full`` results only, and :func:`check_output_folders` refuses a ``smoke`` run
  into them.
- **Wall times live apart.** Columns and replication quantities that measure wall-clock time
  (:func:`is_wall_time`) are moved by :func:`write_table` and :func:`update_replication` into
  ``<data_dir>/timings.csv`` (table, row key, column, value), so a re-run that reproduces the
  results changes no other file. Figures of wall times go through
  ``savefig(..., wall_time=True)`` into ``build/figures/`` beside the data folder.
- **Progress bars are for people.** :func:`show_progress` turns them off in batch runs.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from hosekit import REPO_ROOT  # re-exported: the runner and notebooks import it from here

REPLICATION_COLUMNS = [
    "item", "quantity", "thesis", "ours", "ci_low", "ci_high", "n_seeds", "profile", "epoch",
]
RESULTS_EPOCH = 2
"""The results epoch the code computes: every committed output is regenerated when a change
moves every random stream or the simulator's path, and ``CHANGELOG.md`` names each epoch and
the commit that reproduces it. A row of ``data/replication.csv`` carries the epoch it was
computed in; a ``full`` row not yet run again keeps its value and its earlier epoch."""
EARLIER_EPOCH = 1
"""The epoch of the rows stored before rows carried one (the first)."""
README_BEGIN = "<!-- replication:begin -->"
README_END = "<!-- replication:end -->"
REPLICATION_KEY = ["item", "quantity", "profile"]
README_PROFILES = ("quick", "full")
"""The profiles README's replication block shows (a smoke row never reaches the repository)."""

_T, _P = " [thesis reading]", " [physical reading]"
HEADLINE_ROWS = (
    ("eq_2_6", "axial stretch at 5 N (mm), ours against our own formula"),
    ("fig_2_7", "switched_off_travel_linked_m"),
    ("Table 3.1 (Exp. A, rear robot weak)", "e_pos growth with hose (%), eq. 3.3 as printed (not "
     "replicated: the printed model predicts the opposite sign)"),
    ("Table 3.2 (Exp. B, third robot weak)", "e_pos growth with hose (%), eq. 3.3 as printed "
     "(not replicated: the printed model predicts the opposite sign)"),
    ("sec_4_7", "taxi_trq_over_q_sim_steps_to_optimal"),
    ("sec_4_7", "taxi_dyna_over_q_sim_steps_to_optimal"),
    *((f"Table 5.3 ({model})", f"success rate (%){reading}")
      for model in ("X0, Q-learning", "X1, TRQ-learning", "X2, TRQ-learning")
      for reading in (_T, _P)),
    ("Table 5.3 (X2, TRQ-learning)", "success rate at the thesis's length, greedy test with "
     "random_ties (%)" + _T),
    *((f"Table 5.3 ({model})", "empirical-MDP policy (not a bound): success of its stationary "
       "policy over X (a Q-table's kind), 0.5 m (%)" + _T)
      for model in ("X0, Q-learning", "X1, TRQ-learning", "X2, TRQ-learning")),
    ("fig_5_20", "success, TRQ, reward 210, 0.5 m, two robots" + _T),
    ("fig_5_20", "success, TRQ, reward 210, 0.5 m, two robots" + _P),
    ("fig_5_20", "success, TRQ, reward 210, 0.5 m, two robots, d in centimetres, o(V) added as "
     "printed, after 256,000 episodes" + _T),
    ("fig_5_20", "success, TRQ, reward 210, 0.5 m, two robots, d in centimetres, o(V) "
     "subtracted, after 256,000 episodes" + _T),
    ("fig_5_20", "success, TRQ, reward 10, 0.5 m, two robots, after 256,000 episodes" + _T),
    *((f"Table 5.3 ({model})", f"success rate (%), {harness} harness" + _T)
      for model in ("X1, TRQ-learning", "X2, TRQ-learning") for harness in ("hybrid", "model")),
    ("fig_5_20", "success, TRQ, reward 210, 0.5 m, two robots, hybrid harness" + _T),
    *(("fig_5_20", f"success, TRQ, reward {reward}, 0.5 m, two robots, after 1,000,000 "
       f"episodes, {harness} harness" + _T)
      for reward in ("10", "210, o(V) subtracted") for harness in ("simulator", "hybrid")),
    ("fig_5_20", "empirical-MDP policy (not a bound): success of its stationary policy over X "
     "(a Q-table's kind), 0.5 m, two robots (%)" + _T),
    ("ch6 layered learning", "GEDS validation success (%), (a) GEDS only, TRQ [thesis reading, "
     "0.5 m]"),
    ("ch6 layered learning", "GEDS validation success (%), (c) simple, then GEDS with TRQ "
     "[thesis reading, 0.5 m]"),
    *(("deep RL baseline", f"validation success (%), {agent}, {robots}, 0.5 m [thesis reading]")
      for robots in ("1 robot", "2 robots")
      for agent in ("PPO, hose observation", "DQN, X one-hot", "TRQ-learning, tabular X")),
)
"""The (item, quantity) rows of README's compact replication table, in its order; the full
table is ``docs/replication.md``'s (:func:`update_readme` writes both)."""
TIMING_COLUMNS = ["table", "row", "column", "value"]
TIMINGS_FILE = "timings.csv"
_WALL_TIME = re.compile(r"wall.?time|train.?time|job.?time|run.?time|compute.?time|time_ks"
                        r"|seconds|time per episode|time_s(_|$)")
PROGRESS_ENV = "HOSEKIT_PROGRESS"
"""``0`` turns every notebook progress bar off, ``1`` on; unset: on in an interactive session
only (see :func:`show_progress`)."""
COMMITTED_PROFILES = ("quick", "full")
"""The profiles whose outputs the repository's ``figures/`` and ``data/`` hold."""


def is_wall_time(name: str) -> bool:
    """Whether a column or replication quantity named ``name`` measures wall-clock time
    (``train_time_s``, ``time_ks``, ``job_time_s``, ``total_wall_time_s``, "training time per
    episode (ms)"...); the thesis's own times (``thesis_...``) are not ours and stay."""
    name = str(name).lower()
    return not name.startswith("thesis") and bool(_WALL_TIME.search(name))


def _inside(path, folder: Path) -> bool:
    try:
        return Path(path).resolve() == folder.resolve()
    except OSError:
        return False


def check_output_folders(profile: str, figures_dir, data_dir) -> tuple[str, str]:
    """Refuse a run whose outputs would overwrite the committed results of another profile.

    The repository's ``figures/`` and ``data/`` hold the :data:`COMMITTED_PROFILES` results; a
    ``smoke`` run there raises ``ValueError`` naming the folder (write to another one, e.g.
    ``--out /tmp/smoke`` or ``-p data_dir /tmp/smoke/data``). Also checks that both folders are
    non-empty strings or paths. Returns them as strings.
    """
    folders = {}
    for name, value in (("figures_dir", figures_dir), ("data_dir", data_dir)):
        if not isinstance(value, str | Path) or not str(value).strip():
            raise ValueError(f"{name} must be a non-empty path, got {value!r}")
        folders[name] = str(value)
    if profile not in COMMITTED_PROFILES:
        for name, committed in (("figures_dir", REPO_ROOT / "figures"),
                                ("data_dir", REPO_ROOT / "data")):
            if _inside(folders[name], committed):
                raise ValueError(
                    f"{name} {folders[name]!r} is the repository's own {committed.name}/, which "
                    f"holds the {' and '.join(COMMITTED_PROFILES)} results: a {profile!r} run "
                    f"must write elsewhere (python -m hosekit.run --profile {profile} --out "
                    f"/tmp/{profile}, or papermill -p {name} /tmp/{profile}/{committed.name}; "
                    f"in JupyterLab set figures_dir = \"/tmp/{profile}/figures\" and data_dir "
                    f"= \"/tmp/{profile}/data\" in the parameters cell)")
    return folders["figures_dir"], folders["data_dir"]


def show_progress(requested: bool = True) -> bool:
    """Whether a notebook should draw progress bars: ``requested``, unless this is a batch run.

    ``$HOSEKIT_PROGRESS`` decides when set (``0`` off, ``1`` on; the runner sets ``0``).
    Otherwise bars are drawn only where someone watches: a kernel started by a Jupyter server
    (JupyterLab, Notebook: ``$JPY_SESSION_NAME``) or VS Code, or a terminal. A kernel started by
    plain papermill or nbconvert has none of these, so its executed copy and any export made
    from it carry no progress-bar text.
    """
    setting = os.environ.get(PROGRESS_ENV, "").strip().lower()
    if setting in ("0", "false", "no", "off"):
        return False
    if setting in ("1", "true", "yes", "on"):
        return bool(requested)
    interactive = ("JPY_SESSION_NAME" in os.environ or "VSCODE_PID" in os.environ
                   or (hasattr(sys.stderr, "isatty") and sys.stderr.isatty()))
    return bool(requested) and interactive


WIDGETS_ENV = "HOSEKIT_WIDGETS"
"""Environment variable that turns a notebook's live widgets on (``1``) or off (``0``)."""


def show_widgets() -> bool:
    """Whether a notebook should show its interactive widgets live (:mod:`hosekit.interactive`)
    rather than a static frame of them.

    ``$HOSEKIT_WIDGETS`` decides when set (``0`` off, ``1`` on; the runner sets ``0``).
    Otherwise widgets are live only where a browser renders them: a kernel started by a Jupyter
    server (JupyterLab, Notebook: ``$JPY_SESSION_NAME``) or VS Code. A kernel started by plain
    papermill or nbconvert, or a terminal, gets the static frame, so an executed copy holds a
    PNG and no widget view.
    """
    setting = os.environ.get(WIDGETS_ENV, "").strip().lower()
    if setting in ("0", "false", "no", "off"):
        return False
    if setting in ("1", "true", "yes", "on"):
        return True
    return "JPY_SESSION_NAME" in os.environ or "VSCODE_PID" in os.environ


@contextlib.contextmanager
def folder_lock(folder):
    """Hold an exclusive lock on the folder ``folder`` for the block (``flock`` on the folder
    itself, so no lock file is left behind): the shared tables of a data folder
    (``replication.csv``, ``timings.csv``) are read, changed and written whole, and two
    notebooks run at once (``python -m hosekit.run --jobs 2``) must not lose each other's rows.
    Where ``fcntl`` is missing (Windows) the block runs unlocked."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not on POSIX
        yield
        return
    handle = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX)
        yield
    finally:
        os.close(handle)  # closing releases the lock


def output_dir(path) -> Path:
    """Create (if needed) and return the output folder ``path``."""
    if path is None or str(path).strip() == "":
        raise ValueError("output folder must be a non-empty path")
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def wall_time_figures_dir(figures_dir) -> Path:
    """Where figures of wall times go: ``build/figures/`` beside ``figures_dir`` (outside
    version control in the repository), so that they never dirty ``figures/``."""
    return Path(figures_dir).resolve().parent / "build" / "figures"


def savefig(fig, name: str, figures_dir, wall_time: bool = False) -> Path:
    """Save ``fig`` as ``<figures_dir>/<name>.png`` (150 dpi, tight) and return the path.

    ``wall_time=True`` marks a figure that plots wall-clock times (different on every run): it
    goes to :func:`wall_time_figures_dir` instead.
    """
    if not name or "/" in name:
        raise ValueError(f"figure name must be a plain file stem like 'fig_2_12', got {name!r}")
    folder = wall_time_figures_dir(figures_dir) if wall_time else figures_dir
    path = output_dir(folder) / f"{name}.png"
    fig.savefig(path, dpi=150, bbox_inches="tight")
    return path


def significant(value, digits: int | None):
    """``value`` rounded to ``digits`` significant digits if it is a float (``None``: as is).

    For results that agree to the last digits only on one CPU: chapter 2's simulated
    deflections differ by about 1e-11 relative between processors (the compiled kernels' floating
    point), and relative errors computed from them by about 1e-7, so a re-run on another
    machine would rewrite every digit after the sixth; written at 6 digits, it leaves the file
    as it was."""
    if digits is None or isinstance(value, bool) or not isinstance(value, float | np.floating):
        return value
    if not math.isfinite(value) or value == 0.0:
        return float(value)
    return float(f"{float(value):.{int(digits)}g}")


def _rounded(frame: pd.DataFrame, digits: int | None) -> pd.DataFrame:
    if digits is None:
        return frame
    frame = frame.copy()
    for column in frame.columns:
        if pd.api.types.is_float_dtype(frame[column]) or frame[column].dtype == object:
            frame[column] = frame[column].map(lambda v: significant(v, digits))
    return frame


def write_table(table, name: str, data_dir, key=None, digits: int | None = None) -> Path:
    """Write a DataFrame (or a list of dict rows) as ``<data_dir>/<name>.csv``; return the path.

    ``digits``: write floats at that many significant digits (see :func:`significant`);
    ``None`` writes them exactly.

    Wall-time columns (:func:`is_wall_time`) are not written there but to
    ``<data_dir>/timings.csv``, each value under ``(name, row key, column)``; the row key joins
    the values of the ``key`` columns (default: every column that is not a float, e.g.
    ``state_model|algorithm``; the row number if there is none). The table in memory keeps
    them all.
    """
    if not name or "/" in name:
        raise ValueError(f"table name must be a plain file stem like 'table_3_1', got {name!r}")
    frame = table if isinstance(table, pd.DataFrame) else pd.DataFrame(list(table))
    timed = [c for c in frame.columns if is_wall_time(c)]
    folder = output_dir(data_dir)
    path = folder / f"{name}.csv"
    _rounded(frame.drop(columns=timed), digits).to_csv(path, index=False)
    if timed:
        keys = _row_keys(frame.drop(columns=timed), key)
        records = [{"table": name, "row": row, "column": column, "value": value}
                   for column in timed for row, value in zip(keys, frame[column], strict=True)]
        _update_timings(folder, name, records)
    return path


def _row_keys(frame: pd.DataFrame, key) -> list[str]:
    columns = list(key) if key is not None else [
        c for c in frame.columns if not pd.api.types.is_float_dtype(frame[c])]
    if not columns:
        return [str(k) for k in range(len(frame))]
    return ["|".join(str(v) for v in values)
            for values in frame[columns].itertuples(index=False, name=None)]


def _update_timings(folder: Path, table: str, records: list[dict]) -> Path:
    """Replace ``table``'s rows of ``<folder>/timings.csv`` with ``records``."""
    with folder_lock(folder):
        return _replace_timings(folder, table, records)


def _replace_timings(folder: Path, table: str, records: list[dict]) -> Path:
    path = folder / TIMINGS_FILE
    new = pd.DataFrame(records, columns=TIMING_COLUMNS).astype(object)
    if path.exists():
        old = pd.read_csv(path, dtype=object)
        new = pd.concat([old[old["table"] != table], new], ignore_index=True)
    new.sort_values(["table"], kind="stable").to_csv(path, index=False)
    return path


def replication_row(item, quantity, thesis, ours, ci_low=math.nan, ci_high=math.nan,
                    n_seeds=1, profile="quick") -> dict:
    """One row of ``data/replication.csv``: a thesis number beside ours.

    ``thesis`` may be a number or a short text (for a qualitative claim); ``ours`` likewise.
    """
    if not item or not quantity:
        raise ValueError("replication rows need a non-empty item and quantity")
    return {"item": item, "quantity": quantity, "thesis": thesis, "ours": ours,
            "ci_low": ci_low, "ci_high": ci_high, "n_seeds": int(n_seeds), "profile": profile,
            "epoch": RESULTS_EPOCH}


def update_replication(rows, data_dir, drop_stale: bool = False,
                       digits: int | None = None) -> Path:
    """Insert or replace ``rows`` in ``data_dir/replication.csv``; return its path.

    ``digits``: store the rows' ``ours``, ``ci_low`` and ``ci_high`` at that many significant
    digits (see :func:`significant`); ``None`` stores them exactly.

    Rows are keyed by ``(item, quantity, profile)``: a run of one profile never replaces
    another profile's rows. ``drop_stale=True`` also removes, for every ``(item, profile)`` in
    ``rows``, the stored quantities that ``rows`` no longer has (a renamed quantity, say).
    Rows whose quantity is a wall time (:func:`is_wall_time`) go to ``timings.csv`` (table
    ``replication``, row ``item|quantity|profile``, columns ``ours``, ``ci_low``, ``ci_high``)
    instead.
    """
    folder = output_dir(data_dir)
    rows = [{k: significant(v, digits) if k in ("ours", "ci_low", "ci_high") else v
             for k, v in row.items()} for row in rows]
    with folder_lock(folder):
        return _update_replication(rows, folder, drop_stale)


def _update_replication(rows, folder: Path, drop_stale: bool) -> Path:
    path = folder / "replication.csv"
    new = pd.DataFrame(list(rows), columns=REPLICATION_COLUMNS).astype(object)
    timed = new["quantity"].map(is_wall_time).astype(bool)
    if timed.any():
        _update_replication_timings(folder, new[timed], drop_stale)
    new = new[~timed]
    if path.exists():
        old = pd.read_csv(path, dtype=object)
        if "epoch" not in old:
            old["epoch"] = str(EARLIER_EPOCH)
        stored_timings = old["quantity"].map(is_wall_time).astype(bool)
        if stored_timings.any():  # written before timings had their own file: move them
            _update_replication_timings(folder, old[stored_timings], drop_stale=False,
                                        keep_newer=True)
        old = old[~stored_timings]
        old_keys = list(zip(*(old[c] for c in REPLICATION_KEY), strict=True))
        replaced = set(zip(*(new[c] for c in REPLICATION_KEY), strict=True))
        keep = [k not in replaced for k in old_keys]
        if drop_stale:
            runs = set(zip(new["item"], new["profile"].astype(str), strict=True))
            keep = [k and (i, str(p)) not in runs
                    for k, (i, _, p) in zip(keep, old_keys, strict=True)]
        new = pd.concat([old[keep], new], ignore_index=True)
    new = new.sort_values(["item", "quantity", "profile"], kind="stable")
    new.to_csv(path, index=False)
    return path


def _update_replication_timings(folder: Path, rows: pd.DataFrame, drop_stale: bool,
                                keep_newer: bool = False) -> None:
    """Store the wall-time replication ``rows`` in ``timings.csv``; ``keep_newer``: rows
    already there win (moving old rows must not overwrite the values just written)."""
    path = folder / TIMINGS_FILE
    records = [{"table": "replication", "row": f"{r.item}|{r.quantity}|{r.profile}",
                "column": column, "value": getattr(r, column)}
               for r in rows.itertuples(index=False) for column in ("ours", "ci_low", "ci_high")]
    new = pd.DataFrame(records, columns=TIMING_COLUMNS).astype(object)
    if path.exists():
        old = pd.read_csv(path, dtype=object)
        if keep_newer:
            new = new[~new["row"].isin(set(old.loc[old["table"] == "replication", "row"]))]
        replaced = set(new["row"])
        keep = ~old["row"].isin(replaced) | (old["table"] != "replication")
        if drop_stale:
            runs = {(str(r.item), str(r.profile)) for r in rows.itertuples(index=False)}
            stale = [t == "replication"
                     and (str(w).split("|", 1)[0], str(w).rsplit("|", 1)[-1]) in runs
                     for t, w in zip(old["table"], old["row"], strict=True)]
            keep &= ~pd.Series(stale, index=old.index, dtype=bool)
        new = pd.concat([old[keep], new], ignore_index=True)
    new.sort_values(["table"], kind="stable").to_csv(path, index=False)


def replication_markdown(data_dir=REPO_ROOT / "data", profiles=README_PROFILES,
                         rows=None) -> str:
    """The replication table rendered as Markdown (thesis beside ours): the rows of
    ``profiles`` (default: quick, and full where a full run has stored them), each quantity's
    quick row followed by its full row; with ``rows`` (a sequence of (item, quantity)) only
    those, in that order."""
    path = Path(data_dir) / "replication.csv"
    if not path.exists():
        return "_No results yet: run `make figures`._"
    frame = pd.read_csv(path, dtype=object).fillna("")
    frame = frame[frame["profile"].isin(list(profiles))]
    order = {p: k for k, p in enumerate(profiles)}
    frame = frame.assign(_order=frame["profile"].map(order))
    if rows is None:
        frame = frame.sort_values(["item", "quantity", "_order"], kind="stable")
    else:
        rank = {tuple(key): k for k, key in enumerate(rows)}
        frame = frame.assign(_rank=[rank.get((i, q)) for i, q in
                                    zip(frame["item"], frame["quantity"], strict=True)])
        frame = frame[frame["_rank"].notna()].sort_values(["_rank", "_order"], kind="stable")
    lines = ["| " + " | ".join(REPLICATION_COLUMNS) + " |",
             "|" + "---|" * len(REPLICATION_COLUMNS)]
    for _, row in frame.iterrows():
        lines.append("| " + " | ".join(_short(row[c]) for c in REPLICATION_COLUMNS) + " |")
    return "\n".join(lines)


def replication_summary(rows, data_dir=REPO_ROOT / "data"):
    """The thesis-against-ours table of a notebook, rendered from ``data_dir/replication.csv``
    (not from the notebook's memory): the stored rows with the ``(item, quantity, profile)`` of
    ``rows`` (:func:`replication_row` dicts, as given to :func:`update_replication`), in their
    order, as Markdown that Jupyter displays (an ``IPython.display.Markdown``)."""
    from IPython.display import Markdown

    rows = list(rows)
    if not rows:
        raise ValueError("replication_summary needs the rows the notebook stored")
    profiles = tuple(dict.fromkeys(row["profile"] for row in rows))
    keys = [(row["item"], row["quantity"]) for row in rows]
    return Markdown(replication_markdown(data_dir, profiles=profiles, rows=keys))


def _short(value) -> str:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    if math.isnan(number):
        return ""
    return f"{number:.4g}"


def _rewrite_block(path: Path, table: str, begin: str = README_BEGIN,
                   end: str = README_END) -> None:
    text = path.read_text()
    if begin not in text or end not in text:
        raise ValueError(f"{path} lacks the markers {begin} ... {end}")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    path.write_text(f"{head}{begin}\n{table}\n{end}{tail}")


HEADLINE_BEGIN = "<!-- headline:begin -->"
HEADLINE_END = "<!-- headline:end -->"
HEADLINE_PROSE = (
    "hosekit.ch2.commentary:headline",
    "hosekit.ch3.commentary:headline",
    "hosekit.ch4.commentary:headline",
    "hosekit.ch5.commentary:single_robot_headline",
    "hosekit.ch5.commentary:two_robots_headline",
    "hosekit.ch5.harness_tables:headline",
    "hosekit.ch6.commentary:layered_headline",
    "hosekit.ch6.commentary:deep_headline",
)
"""The functions (``module:function``, each taking ``data_dir``) that the chapters declare for
README's "What replicates" prose, in its order: each returns one Markdown bullet rendered from
the tables, or None until its notebook has run. Resolved by name, as the runner resolves a
notebook's declared plan, so this layer imports no chapter."""


def headline_markdown(data_dir=REPO_ROOT / "data", names=HEADLINE_PROSE) -> str:
    """README's headline prose: the bullets of the functions ``names`` (:data:`HEADLINE_PROSE`)
    rendered from ``data_dir``, those without their tables left out."""
    import importlib

    bullets = []
    for name in names:
        module, _, attribute = str(name).partition(":")
        if not module or not attribute:
            raise ValueError(f"headline names are 'module:function', got {name!r}")
        text = getattr(importlib.import_module(module), attribute)(data_dir)
        if text:
            bullets.append(text)
    if not bullets:
        return "_No results yet: run `make figures`._"
    import textwrap

    glued = "\u00a0"  # a unit stays on its number's line
    return "\n".join(textwrap.fill(text.replace(" %", glued + "%"), width=100,
                                   initial_indent="- ", subsequent_indent="  ",
                                   break_long_words=False, break_on_hyphens=False)
                     .replace(glued, " ") for text in bullets)


def update_readme(readme=REPO_ROOT / "README.md", data_dir=REPO_ROOT / "data",
                  rows=HEADLINE_ROWS, prose=HEADLINE_PROSE) -> None:
    """Rewrite the generated blocks of README.md from ``data_dir``: the headline prose between
    the markers :data:`HEADLINE_BEGIN` ... :data:`HEADLINE_END` (where README has them) from
    the functions ``prose`` (:func:`headline_markdown`), and the table between the replication
    markers from the CSV: the headline ``rows`` (:data:`HEADLINE_ROWS`; None: every row); and,
    where it exists beside README, the blocks of ``docs/replication.md``: the whole table, and
    the headline prose where it has the headline markers."""
    readme = Path(readme)
    if HEADLINE_BEGIN in readme.read_text():
        _rewrite_block(readme, headline_markdown(data_dir, prose), HEADLINE_BEGIN,
                       HEADLINE_END)
    _rewrite_block(readme, replication_markdown(data_dir, rows=rows))
    doc = readme.parent / "docs" / "replication.md"
    if doc.exists():
        _rewrite_block(doc, replication_markdown(data_dir))
        if HEADLINE_BEGIN in doc.read_text():
            _rewrite_block(doc, headline_markdown(data_dir, prose), HEADLINE_BEGIN,
                           HEADLINE_END)


# --- commentary rendered from the tables ------------------------------------------------------

VERDICTS = ("replicated", "not separated", "contradicts")
"""What a commentary says of a thesis claim against our interval: the interval holds the
thesis's value or lies on the claimed side (``replicated``), holds both sides (``not
separated``), or lies wholly on the other side (``contradicts``)."""


def number(value, digits: int = 1, scale: float = 1.0, signed: bool = False) -> str:
    """``value * scale`` at ``digits`` decimals, thousands separated by commas, with a true
    minus sign (−) and, if ``signed``, a plus sign on a positive value; "–" for a missing one."""
    try:
        value = float(value) * scale
    except (TypeError, ValueError):
        return str(value)
    if math.isnan(value):
        return "–"
    text = f"{value:+,.{int(digits)}f}" if signed else f"{value:,.{int(digits)}f}"
    if float(text.replace(",", "")) == 0.0:
        text = text.lstrip("+-")
    return text.replace("-", "\u2212")


def count(n, noun: str) -> str:
    """``n`` and ``noun``, plural unless ``n`` is 1: ``1 seed``, ``5 seeds``."""
    n = int(n)
    return f"{n:,} {noun}" + ("" if n == 1 else "s")


def scientific(value, digits: int = 0) -> str:
    """A small number as prose shows it: ``7e-14``, ``1.8e-5`` (``digits`` after the point)."""
    mantissa, exponent = f"{float(value):.{int(digits)}e}".split("e")
    return mantissa.replace("-", "\u2212") + f"e{int(exponent)}"


def interval(value, low=math.nan, high=math.nan, digits: int = 1, scale: float = 1.0,
             unit: str = "", signed: bool = False) -> str:
    """``value`` and its interval, as prose shows them: ``−31.6 % [−33.9, −29.3]`` (``unit``
    after the value; the interval left out where a bound is missing)."""
    text = number(value, digits, scale, signed) + (f" {unit}" if unit else "")
    if not (pd.isna(low) or pd.isna(high)):
        text += f" [{number(low, digits, scale, signed)}, {number(high, digits, scale, signed)}]"
    return text


def verdict(low, high, thesis=None, side: int = 0) -> str:
    """One of :data:`VERDICTS` for the interval ``[low, high]``: against the thesis's value
    ``thesis`` (inside: replicated; outside: contradicts), or, with ``side`` (+1 or −1), against
    a claim that the quantity lies above (below) ``thesis`` (default 0): replicated when the
    whole interval lies there, contradicts when it lies wholly on the other side, else not
    separated."""
    if side not in (-1, 0, 1):
        raise ValueError(f"side must be -1, 0 or 1, got {side!r}")
    if side == 0:
        if thesis is None:
            raise ValueError("verdict needs the thesis's value or a side")
        return VERDICTS[0] if low <= float(thesis) <= high else VERDICTS[2]
    reference = 0.0 if thesis is None else float(thesis)
    low, high = side * low, side * high
    low, high = min(low, high), max(low, high)
    reference *= side
    if low > reference:
        return VERDICTS[0]
    if high < reference:
        return VERDICTS[2]
    return VERDICTS[1]


class Result(NamedTuple):
    """One stored row of ``replication.csv``: ``thesis`` (text), ``ours`` (a float, or the text
    of a qualitative result), ``low``, ``high`` (floats, NaN where missing) and ``n_seeds``;
    :meth:`text` renders it."""

    thesis: object
    ours: object
    low: float
    high: float
    n_seeds: int

    def text(self, digits: int = 1, scale: float = 1.0, unit: str = "",
             signed: bool = False) -> str:
        """The value with its interval (:func:`interval`)."""
        return interval(self.ours, self.low, self.high, digits, scale, unit, signed)

    def verdict(self, thesis=None, side: int = 0) -> str:
        """:func:`verdict` of this row's interval (the value itself where it has none)."""
        low, high = (self.ours, self.ours) if pd.isna(self.low) else (self.low, self.high)
        return verdict(low, high, thesis, side)


def _float(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _value(value):
    """A stored ``ours``: a float where it reads as one, else its text."""
    number = _float(value)
    return value if math.isnan(number) and isinstance(value, str) and value != "nan" else number


class Results:
    """The rows of ``data_dir/replication.csv`` at one profile, for a commentary to read:
    ``Results(data_dir, "quick")[item, quantity]`` is a :class:`Result`; a missing row raises
    ``KeyError`` naming it, and ``get`` returns ``None`` instead."""

    def __init__(self, data_dir=REPO_ROOT / "data", profile: str = "quick"):
        path = Path(data_dir) / "replication.csv"
        frame = pd.read_csv(path, dtype=object) if path.exists() else \
            pd.DataFrame(columns=REPLICATION_COLUMNS)
        frame = frame[frame["profile"] == str(profile)]
        self.profile = str(profile)
        self._rows = {(r.item, r.quantity): Result(r.thesis, _value(r.ours), _float(r.ci_low),
                                                   _float(r.ci_high), int(_float(r.n_seeds)))
                      for r in frame.itertuples(index=False)}

    def __getitem__(self, key) -> Result:
        try:
            return self._rows[tuple(key)]
        except KeyError:
            raise KeyError(f"replication.csv has no row {tuple(key)!r} at profile "
                           f"{self.profile!r}") from None

    def get(self, item, quantity) -> Result | None:
        """The row of ``(item, quantity)``, or ``None``."""
        return self._rows.get((item, quantity))

    def __contains__(self, key) -> bool:
        return tuple(key) in self._rows


def read_table(data_dir, name: str) -> pd.DataFrame | None:
    """``data_dir/<name>.csv`` as written by :func:`write_table` (None if it does not exist)."""
    path = Path(data_dir) / f"{name}.csv"
    return pd.read_csv(path) if path.exists() else None


def commentary(*paragraphs):
    """A commentary cell's output: the non-empty ``paragraphs`` (Markdown strings, or sequences
    of bullet strings) joined by blank lines, as an ``IPython.display.Markdown``."""
    from IPython.display import Markdown

    return Markdown(commentary_text(*paragraphs))


def commentary_text(*paragraphs) -> str:
    """The Markdown text of :func:`commentary`."""
    parts = []
    for paragraph in paragraphs:
        if not paragraph:
            continue
        if isinstance(paragraph, str):
            parts.append(paragraph.strip())
        else:
            parts.append("\n".join(f"- {line.strip()}" for line in paragraph if line))
    return "\n\n".join(parts)


# --- the HTML report of the executed notebooks ---------------------------------------------------

PROGRESS_OUTPUT = re.compile(r"\d+%\|[^\n]*\||\bit/s\]|\bs/it\]|TqdmWarning|IProgress not found")
"""Text of a tqdm bar (``40%|████      | 4/10 [00:01<00:02, 3.1it/s]``) or tqdm's warning."""
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"


def _is_progress_output(output) -> bool:
    data = output.get("data", {})
    text = output.get("text", "") + str(data.get("text/plain", ""))
    return WIDGET_VIEW in data or bool(PROGRESS_OUTPUT.search(text))


def build_html_report(notebooks_dir=REPO_ROOT / "build" / "notebooks",
                      report_dir=REPO_ROOT / "build" / "report") -> Path:
    """Render every executed notebook of ``notebooks_dir`` as a self-contained HTML page in
    ``report_dir`` (figures embedded, no script loaded from the network: no Python or network
    needed to read it) and write
    ``report_dir/index.html`` listing them by chapter with their profile and variant; return
    the index's path. Progress bars and tqdm's warnings are left out of the pages (a notebook
    executed by hosekit's runner has none; one run interactively may). Raises ``ValueError``
    when there is no executed notebook.
    """
    import html

    import nbformat
    from nbconvert import HTMLExporter

    notebooks = sorted(Path(notebooks_dir).glob("ch*.ipynb"))
    if not notebooks:
        raise ValueError(f"no executed notebooks in {notebooks_dir}: run `make figures` "
                         "(or python -m hosekit.run) first")
    folder = output_dir(report_dir)
    exporter = HTMLExporter(template_name="offline", extra_template_basedirs=[
        str(Path(__file__).resolve().parent / "report_template")])  # lab, no CDN scripts
    entries = []
    for path in notebooks:
        notebook = nbformat.read(str(path), as_version=4)
        for cell in notebook.cells:
            if cell.cell_type == "code":
                cell.outputs = [o for o in cell.outputs if not _is_progress_output(o)]
        notebook.metadata.pop("widgets", None)
        body, _ = exporter.from_notebook_node(notebook)
        page = folder / f"{path.stem}.html"
        page.write_text(body, encoding="utf-8")
        name, *labels = path.stem.split(".")
        profile = labels[-1] if labels else ""
        variant = ".".join(labels[:-1])
        failed = any("papermill-error-cell-tag" in c.metadata.get("tags", [])
                     for c in notebook.cells)
        title = next((c.source.splitlines()[0].lstrip("# ") for c in notebook.cells
                      if c.cell_type == "markdown" and c.source.strip()
                      and "papermill-error-cell-tag" not in c.metadata.get("tags", [])), name)
        if failed:
            title += " (FAILED: see the error cell)"
        run = notebook.metadata.get("papermill", {})
        parameters = run.get("parameters") or _cell_parameters(notebook)
        if not labels and "profile" in parameters:  # executed in JupyterLab, not by papermill
            profile = str(parameters["profile"])
            variant = str(parameters.get("reading", ""))
        executed = str(run.get("end_time") or "")[:16].replace("T", " ")
        entries.append((name, variant, profile, title, page.name, parameters, executed))
    rows = "\n".join(
        f"<tr><td><a href=\"{html.escape(page)}\">{html.escape(title)}</a></td>"
        f"<td><code>{html.escape(name)}</code></td><td>{html.escape(variant)}</td>"
        f"<td>{html.escape(profile)}</td><td>{html.escape(executed)}</td>"
        f"<td><code>{html.escape(_parameter_text(params))}</code></td></tr>"
        for name, variant, profile, title, page, params, executed in entries)
    index = folder / "index.html"
    index.write_text(INDEX_TEMPLATE.format(rows=rows, count=len(entries)), encoding="utf-8")
    return index


def _cell_parameters(notebook) -> dict:
    """The literal values of the cell tagged ``parameters`` (``name: type = value  # ...``
    lines), for a notebook that papermill did not execute (so its metadata holds none)."""
    import ast

    for cell in notebook.cells:
        if cell.cell_type == "code" and "parameters" in cell.metadata.get("tags", []):
            try:
                tree = ast.parse(cell.source)
            except SyntaxError:
                return {}
            values = {}
            for node in tree.body:
                if isinstance(node, ast.AnnAssign | ast.Assign) and node.value is not None:
                    target = node.target if isinstance(node, ast.AnnAssign) else node.targets[0]
                    if isinstance(target, ast.Name):
                        try:
                            values[target.id] = ast.literal_eval(node.value)
                        except ValueError:
                            continue
            return values
    return {}


def _parameter_text(parameters: dict) -> str:
    shown = {k: v for k, v in parameters.items() if k not in ("figures_dir", "data_dir")}
    return ", ".join(f"{k}={v!r}" for k, v in shown.items())


INDEX_TEMPLATE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>hosekit: the executed notebooks</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 70em; margin: 2em auto; padding: 0 1em; }}
table {{ border-collapse: collapse; width: 100%; }}
td, th {{ border-bottom: 1px solid #ddd; padding: 0.4em 0.6em; text-align: left; }}
code {{ font-size: 0.85em; }}
</style></head>
<body>
<h1>hosekit: the executed notebooks</h1>
<p>A replication of J. M. L&oacute;pez Guede, <em>Reinforcement learning for linked
multicomponent robotic systems</em> (PhD thesis, UPV/EHU, 2012). Each page is a notebook as
executed by <code>make figures</code> (or <code>python -m hosekit.run</code>), with its figures
embedded: no Python is needed to read it. {count} page(s); profile <code>quick</code> is the
default run, <code>full</code> the thesis's scale, <code>smoke</code> the tests' tiny one.</p>
<table>
<tr><th>notebook</th><th>file</th><th>variant</th><th>profile</th><th>executed (UTC)</th>
<th>parameters</th></tr>
{rows}
</table>
</body></html>
"""


def main(argv=None) -> int:
    """``python -m hosekit.report [NOTEBOOKS_DIR [REPORT_DIR]]``: the HTML report
    (:func:`build_html_report`); ``make report`` runs it."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) > 2 or any(a.startswith("-") for a in args):
        print(main.__doc__, file=sys.stderr)
        return 2
    folders = [Path(a) for a in args]
    try:
        index = build_html_report(*folders)
    except ValueError as error:
        print(f"[hosekit.report] {error}", file=sys.stderr)
        return 1
    pages = len(list(index.parent.glob("*.html"))) - 1
    size = sum(p.stat().st_size for p in index.parent.glob("*.html"))
    print(f"[hosekit.report] {pages} page(s), {size / 1e6:.1f} MB -> {index}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
