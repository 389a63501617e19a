"""Chapter 3's tables: Tables 3.1 and 3.2 beside the thesis's (:func:`performance_table`,
:func:`table_layout`, :func:`model_tables`), the hose's effect over seeds
(:func:`effect_summary`, :func:`growth_summary`, :func:`increase_table`), the replication rows
(:func:`replication_rows`), the closest model and setting (:func:`closest_model`,
:func:`closest_to_thesis`) and the thesis's tables checked against themselves
(:func:`thesis_consistency`)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from hosekit.ch3.jobs import growth_measures
from hosekit.ch3.loop import HoseEffect
from hosekit.ch3.settings import (
    EXPERIMENT_WEAK_ROBOT,
    MODELS,
    REPLICATION_ITEMS,
    THESIS_GROWTH_PERCENT,
    THESIS_TABLE_3_1,
    THESIS_TABLE_3_2,
    THESIS_TABLES,
    ControlParams,
)
from hosekit.stats import mean_ci, summarise


def parameter_table(params: ControlParams | None = None) -> pd.DataFrame:
    """The fields of :class:`ControlParams` with their values and one-line docstrings (unit and
    origin), for a notebook to show which values are the thesis's and which are ours."""
    import ast
    import inspect

    params = params or ControlParams()
    tree = ast.parse(inspect.getsource(ControlParams))
    body = tree.body[0].body
    docs = {}
    for node, after in zip(body, body[1:], strict=False):
        if isinstance(node, ast.AnnAssign) and isinstance(after, ast.Expr) and isinstance(
                getattr(after, "value", None), ast.Constant):
            docs[node.target.id] = " ".join(str(after.value.value).split())
    return pd.DataFrame([{"parameter": name, "value": getattr(params, name),
                          "meaning (unit; origin)": docs.get(name, "")}
                         for name in params.__dataclass_fields__])


def performance_table(effect: HoseEffect, thesis: dict, stiffness: float) -> pd.DataFrame:
    """Tables 3.1/3.2 in long form: one row per (Ks, measure, robot or pair, or total), our seed
    mean and standard deviation in units of 1e-3 m^2 beside the thesis's value (column
    ``thesis``, always the thesis's Ks = 0 and Ks = 40 rows, whatever ``stiffness`` is)."""
    rows = []
    for ks, hose in ((0, False), (stiffness, True)):
        key = 0 if not hose else 40
        for measure in ("e_dis", "e_pos"):
            values = (effect.e_dis if measure == "e_dis" else effect.e_pos)(hose) * 1e3
            mean = values.mean(axis=0)
            sd = values.std(axis=0, ddof=1) if len(values) > 1 else np.full(mean.shape, math.nan)
            for i in range(values.shape[1]):
                reference = thesis[measure][key]
                rows.append({"Ks": ks, "measure": f"{measure}_i (1e-3 m^2)", "i": i,
                             "ours": mean[i], "ours_sd": sd[i],
                             "thesis": reference[i] if i < len(reference) else math.nan})
            total = values.sum(axis=1)
            rows.append({"Ks": ks, "measure": f"{measure} total (1e-3 m^2)", "i": "sum",
                         "ours": total.mean(),
                         "ours_sd": total.std(ddof=1) if len(total) > 1 else math.nan,
                         "thesis": 1e3 * thesis[f"{measure}_total"][key]})
    return pd.DataFrame(rows)


def table_layout(frame: pd.DataFrame) -> pd.DataFrame:
    """Tables 3.1/3.2 as printed in the thesis: rows ``(Ks, measure, source)`` with source
    ``ours`` or ``thesis``, columns robot (or pair) ``0 .. 4`` and ``total``; 1e-3 m^2.

    ``frame`` is one reading of :func:`performance_table`'s output.
    """
    rows = {}
    for record in frame.itertuples(index=False):
        measure = record.measure.split()[0].removesuffix("_i")
        column = "total" if record.i == "sum" else int(record.i)
        for source in ("ours", "thesis"):
            rows.setdefault((record.Ks, measure, source), {})[column] = getattr(record, source)
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index = pd.MultiIndex.from_tuples(table.index, names=["Ks", "measure", "source"])
    return table[sorted(c for c in table.columns if c != "total") + ["total"]]


def effect_measures(effect: HoseEffect, weak_robot: int) -> pd.DataFrame:
    """:func:`growth_measures` for every seed of ``effect``, one row per seed."""
    rows = [growth_measures(without.e_pos, with_hose.e_pos, weak_robot)
            for without, with_hose in zip(effect.without, effect.with_hose, strict=True)]
    return pd.DataFrame(rows)


def increase_table(effect: HoseEffect, thesis: dict) -> pd.DataFrame:
    """Per robot, the e_pos increase with the hose (1e-3 m^2): seed mean, 95 % interval, and the
    thesis's ``e_pos(Ks=40) - e_pos(Ks=0)`` (column ``thesis``)."""
    increase = 1e3 * (effect.e_pos(True) - effect.e_pos(False))
    rows = []
    for i in range(increase.shape[1]):
        mean, low, high = mean_ci(increase[:, i])
        rows.append({"robot": i, "increase": mean, "increase_low": low, "increase_high": high,
                     "without": 1e3 * effect.e_pos(False)[:, i].mean(),
                     "with_hose": 1e3 * effect.e_pos(True)[:, i].mean(),
                     "thesis": thesis["e_pos"][40][i] - thesis["e_pos"][0][i],
                     "n_seeds": increase.shape[0]})
    return pd.DataFrame(rows)


GROWTH_MEASURES = ("growth_percent", "weak_change_percent", "healthy_increase", "damped",
                   "weak_without", "healthy_without")
"""The measures of :func:`hosekit.ch3.jobs.growth_measures`, in the tables' column order."""


def growth_summary(frame: pd.DataFrame, by, measures=GROWTH_MEASURES) -> pd.DataFrame:
    """Seed means of ``measures`` with Student-t 95 % intervals (``<measure>_low``/``_high``)
    per group of ``by`` columns (in the frame's order), and ``n_seeds`` last:
    :func:`hosekit.stats.summarise` with no rate columns, in the chapter's column order."""
    table = summarise(frame, by, measures, rates=(), sort=False)
    if table.empty:
        return table
    measure_columns = [c for m in measures for c in (m, f"{m}_low", f"{m}_high")]
    return table[[*by, *measure_columns, "n_seeds"]]


def thesis_measures(thesis: dict, weak_robot: int) -> dict:
    """:func:`growth_measures` computed from a thesis table (Ks = 0 and Ks = 40 rows; reference
    values only)."""
    return growth_measures(1e-3 * np.array(thesis["e_pos"][0]),
                           1e-3 * np.array(thesis["e_pos"][40]), weak_robot)


def thesis_consistency(thesis: dict, name: str) -> pd.DataFrame:
    """Whether a thesis table's e_dis can hold together with its e_pos.

    With the references ``L`` apart (``|H(s_i) - H(s_{i+1})| = L``) the triangle inequality gives
    ``| |P_i - P_{i+1}| - L | <= |E_i| + |E_{i+1}|`` for any errors ``E_i = P_i - H(s_i)``, and
    Minkowski's inequality turns it into ``e_dis_i <= (sqrt(e_pos_i) + sqrt(e_pos_{i+1}))^2``.
    If moreover the errors lie along the path (signed lags ``a_i``, as on a straight path), then
    ``|P_i - P_{i+1}| - L = a_i - a_{i+1}`` and ``e_dis_i >= (sqrt(e_pos_i) -
    sqrt(e_pos_{i+1}))^2``.

    Returns one row per Ks and pair with the printed e_dis, both bounds (1e-3 m^2), whether the
    printed value (one decimal, so +- 0.05) lies within them, and for Ks > 0 the largest rms hose
    force the printed e_dis allows, ``Ks sqrt(e_dis + 0.05e-3)`` (N): the spring pulls only as
    much as it is stretched.
    """
    rows = []
    for ks in (0, 40):
        e_pos = np.array(thesis["e_pos"][ks])
        for i, printed in enumerate(thesis["e_dis"][ks]):
            low = (math.sqrt(e_pos[i]) - math.sqrt(e_pos[i + 1])) ** 2
            high = (math.sqrt(e_pos[i]) + math.sqrt(e_pos[i + 1])) ** 2
            rows.append({"table": name, "Ks": ks, "pair": f"{i}-{i + 1}", "e_dis printed": printed,
                         "e_pos_i": e_pos[i], "e_pos_i+1": e_pos[i + 1],
                         "lower bound (errors along the path)": low,
                         "upper bound (any errors)": high,
                         "within lower bound": bool(printed + 0.05 >= low),
                         "within upper bound": bool(printed - 0.05 <= high),
                         "largest rms hose force (N)":
                             ks * math.sqrt(1e-3 * (printed + 0.05)) if ks else math.nan})
    return pd.DataFrame(rows)


def closest_to_thesis(summary: pd.DataFrame, by) -> pd.DataFrame:
    """Per model, the row of a :func:`growth_summary` table over experiments A and B and the ``by``
    columns whose growths lie closest to the thesis's (smallest ``|growth_A - 95| +
    |growth_B - 96.7|``, percentage points), with both growths, the gap and, without the hose,
    the weak and the healthy robots' e_pos (1e-3 m^2) beside the thesis's."""
    by = list(by)
    wide = summary.pivot_table(index=["model", *by], columns="experiment",
                               values=["growth_percent", "weak_without", "healthy_without"])
    if not {"A", "B"} <= set(wide.columns.get_level_values(1)):
        raise ValueError("summary must hold experiments A and B")
    gap = sum((wide["growth_percent", name] - THESIS_GROWTH_PERCENT[name]).abs()
              for name in ("A", "B"))
    rows = []
    for _, model_gap in gap.groupby(level="model", sort=False):
        key = model_gap.idxmin()
        row = dict(zip(["model", *by], key, strict=True))
        for name, thesis in (("A", THESIS_TABLE_3_1), ("B", THESIS_TABLE_3_2)):
            weak = EXPERIMENT_WEAK_ROBOT[name]
            row[f"growth {name} (%)"] = wide.loc[key, ("growth_percent", name)]
            row[f"growth {name} thesis (%)"] = THESIS_GROWTH_PERCENT[name]
            row[f"weak e_pos {name} without hose (1e-3 m^2)"] = 1e3 * wide.loc[
                key, ("weak_without", name)]
            row[f"weak e_pos {name} thesis"] = thesis["e_pos"][0][weak]
        row["healthy e_pos without hose (1e-3 m^2)"] = 1e3 * wide.loc[
            key, ("healthy_without", "A")]
        row["healthy e_pos thesis"] = float(np.mean(np.delete(THESIS_TABLE_3_1["e_pos"][0], 0)))
        row["gap (percentage points)"] = model_gap.loc[key]
        rows.append(row)
    return pd.DataFrame(rows)


_QUANTITIES = {"growth_percent": "e_pos growth with hose (%)",
               "weak_change_percent": "weak robot's own e_pos change with hose (%)",
               "healthy_increase": "healthy robots' summed e_pos increase with hose (1e-3 m^2)",
               "damped": "share of seeds with increase damped away from weak robot"}


def model_tables(effects: dict, stiffness: float) -> dict:
    """Tables 3.1 and 3.2 (:func:`performance_table`) of every model, one long table per
    experiment with a ``model`` column: ``{experiment: DataFrame}``."""
    tables = {}
    for (model, name), effect in effects.items():
        frame = performance_table(effect, THESIS_TABLES[name], stiffness)
        frame.insert(0, "model", model)
        frame["n_seeds"] = len(effect.without)
        tables.setdefault(name, []).append(frame)
    return {name: pd.concat(frames, ignore_index=True) for name, frames in tables.items()}


def effect_summary(effects: dict) -> pd.DataFrame:
    """Per experiment and model, the seed means and 95 % intervals of :func:`growth_measures`
    (the e_pos measures in 1e-3 m^2) beside the thesis's values (columns ``<measure> (thesis)``;
    the growth is the one §3.4.1 and §3.4.2 quote, from the printed totals, not the 96.4 % and
    98.9 % the rounded per-robot values give)."""
    frames = []
    for (model, name), effect in effects.items():
        frame = effect_measures(effect, EXPERIMENT_WEAK_ROBOT[name])
        frame.insert(0, "model", model)
        frame.insert(0, "experiment", name)
        frames.append(frame)
    summary = growth_summary(pd.concat(frames, ignore_index=True), ["experiment", "model"])
    for measure in ("healthy_increase", "weak_without", "healthy_without"):
        for column in (measure, f"{measure}_low", f"{measure}_high"):
            summary[column] *= 1e3
    theirs = {name: thesis_measures(THESIS_TABLES[name], weak)
              for name, weak in EXPERIMENT_WEAK_ROBOT.items()}
    for measure in ("weak_change_percent", "healthy_increase", "damped"):
        scale = 1e3 if measure == "healthy_increase" else 1.0
        summary[f"{measure} (thesis)"] = [scale * theirs[e][measure] for e in summary.experiment]
    summary["growth_percent (thesis)"] = summary.experiment.map(THESIS_GROWTH_PERCENT)
    return summary


def replication_rows(summary: pd.DataFrame, profile: str) -> list[dict]:
    """The chapter's rows of data/replication.csv from :func:`effect_summary`: per experiment and
    model the growth, the weak robot's own change, the healthy robots' increase and the damped
    share, the model named in the quantity. A literal-model growth whose whole interval has the
    sign opposite to the thesis's is marked "not replicated"."""
    from hosekit.report import replication_row

    rows = []
    for record in summary.to_dict("records"):
        label = MODELS[record["model"]].label
        for measure, quantity in _QUANTITIES.items():
            low, high = ((math.nan, math.nan) if measure == "damped" else
                         (record[f"{measure}_low"], record[f"{measure}_high"]))
            thesis = record[f"{measure} (thesis)"]
            verdict = ""
            if measure == "growth_percent" and record["model"] == "literal" and (
                    high < 0 < thesis or low > 0 > thesis):
                verdict = " (not replicated: the printed model predicts the opposite sign)"
            rows.append(replication_row(REPLICATION_ITEMS[record["experiment"]],
                                        f"{quantity}, {label}{verdict}", thesis,
                                        record[measure], low, high, record["n_seeds"], profile))
    return rows


def closest_model(summary: pd.DataFrame, exclude=("literal",)) -> tuple[str, pd.Series]:
    """The model of :func:`effect_summary` (other than ``exclude``) whose growth is closest to
    the thesis's, by the mean over experiments of ``|growth - thesis|`` (percentage points); and
    that mean for every model."""
    gap = (summary.growth_percent - summary["growth_percent (thesis)"]).abs()
    distance = gap.groupby(summary.model, sort=False).mean()
    candidates = distance.drop(list(exclude), errors="ignore")
    if candidates.empty:
        raise ValueError("exclude must leave at least one model")
    return str(candidates.idxmin()), distance


__all__ = ["GROWTH_MEASURES", "closest_model", "closest_to_thesis", "effect_measures",
           "effect_summary", "growth_summary", "increase_table", "model_tables",
           "parameter_table", "performance_table", "replication_rows", "table_layout",
           "thesis_consistency", "thesis_measures"]
