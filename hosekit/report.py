"""Reporting: figures, tables and the rows of ``data/replication.csv``.

Every notebook writes through these helpers so that file names follow the thesis's numbering
(``figures/fig_2_12.png``, ``data/table_3_1.csv``) and the output folders stay a parameter.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from hosekit import REPO_ROOT  # re-exported: the runner and notebooks import it from here

REPLICATION_COLUMNS = [
    "item", "quantity", "thesis", "ours", "ci_low", "ci_high", "n_seeds", "profile",
]
README_BEGIN = "<!-- replication:begin -->"
README_END = "<!-- replication:end -->"


def output_dir(path) -> Path:
    """Create (if needed) and return the output folder ``path``."""
    if path is None or str(path).strip() == "":
        raise ValueError("output folder must be a non-empty path")
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def savefig(fig, name: str, figures_dir) -> Path:
    """Save ``fig`` as ``<figures_dir>/<name>.png`` (150 dpi, tight) and return the path."""
    if not name or "/" in name:
        raise ValueError(f"figure name must be a plain file stem like 'fig_2_12', got {name!r}")
    path = output_dir(figures_dir) / f"{name}.png"
    fig.savefig(path, dpi=150, bbox_inches="tight")
    return path


def write_table(table, name: str, data_dir) -> Path:
    """Write a DataFrame (or a list of dict rows) as ``<data_dir>/<name>.csv``; return the path."""
    if not name or "/" in name:
        raise ValueError(f"table name must be a plain file stem like 'table_3_1', got {name!r}")
    frame = table if isinstance(table, pd.DataFrame) else pd.DataFrame(list(table))
    path = output_dir(data_dir) / f"{name}.csv"
    frame.to_csv(path, index=False)
    return path


def replication_row(item, quantity, thesis, ours, ci_low=math.nan, ci_high=math.nan,
                    n_seeds=1, profile="quick") -> dict:
    """One row of ``data/replication.csv``: a thesis number beside ours.

    ``thesis`` may be a number or a short text (for a qualitative claim); ``ours`` likewise.
    """
    if not item or not quantity:
        raise ValueError("replication rows need a non-empty item and quantity")
    return {"item": item, "quantity": quantity, "thesis": thesis, "ours": ours,
            "ci_low": ci_low, "ci_high": ci_high, "n_seeds": int(n_seeds), "profile": profile}


def update_replication(rows, data_dir) -> Path:
    """Insert or replace ``rows`` (keyed by item and quantity) in ``data_dir/replication.csv``."""
    path = output_dir(data_dir) / "replication.csv"
    new = pd.DataFrame(list(rows), columns=REPLICATION_COLUMNS)
    if path.exists():
        old = pd.read_csv(path, dtype=object)
        keys = set(zip(new["item"], new["quantity"], strict=True))
        keep = [(i, q) not in keys for i, q in zip(old["item"], old["quantity"], strict=True)]
        new = pd.concat([old[keep], new.astype(object)], ignore_index=True)
    new = new.sort_values(["item", "quantity"], kind="stable")
    new.to_csv(path, index=False)
    return path


def replication_markdown(data_dir=REPO_ROOT / "data") -> str:
    """The replication table rendered as Markdown (thesis beside ours)."""
    path = Path(data_dir) / "replication.csv"
    if not path.exists():
        return "_No results yet: run `make figures`._"
    frame = pd.read_csv(path, dtype=object).fillna("")
    lines = ["| " + " | ".join(REPLICATION_COLUMNS) + " |",
             "|" + "---|" * len(REPLICATION_COLUMNS)]
    for _, row in frame.iterrows():
        lines.append("| " + " | ".join(_short(row[c]) for c in REPLICATION_COLUMNS) + " |")
    return "\n".join(lines)


def _short(value) -> str:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    if math.isnan(number):
        return ""
    return f"{number:.4g}"


def update_readme(readme=REPO_ROOT / "README.md", data_dir=REPO_ROOT / "data") -> None:
    """Rewrite the block between the replication markers of README.md from the CSV."""
    readme = Path(readme)
    text = readme.read_text()
    if README_BEGIN not in text or README_END not in text:
        raise ValueError(f"{readme} lacks the markers {README_BEGIN} ... {README_END}")
    head, rest = text.split(README_BEGIN, 1)
    _, tail = rest.split(README_END, 1)
    readme.write_text(f"{head}{README_BEGIN}\n{replication_markdown(data_dir)}\n{README_END}{tail}")
