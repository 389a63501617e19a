"""The harness study's tables: each thesis number beside ours under every test harness, which
harness fits it, the thesis's qualitative claims judged under each, the Markov gap of X, the
replication rows and the commentary rendered from them (:mod:`hosekit.ch5.harness`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hosekit.ch5.harness import ONE_CHANGES
from hosekit.ch5.single import THESIS_TABLE_5_3
from hosekit.experiment.harness import HARNESSES
from hosekit.report import replication_row
from hosekit.stats import mean_ci

ONE_CHANGE_NAMES = tuple(ONE_CHANGES)
"""The one-change readings of the Markov-gap study, in table order."""

SUCCESS_TOLERANCE = 0.05
"""A harness fits a thesis row if our success lies within 5 points of the thesis's (our
rule)..."""
SPLIT_TOLERANCE = 0.10
"""... and each of its failure and inconclusive rates within 10 points (where the thesis gives
them; our rule)."""

FIG_5_20_THESIS = 0.9
"""Fig. 5.20's best cell, TRQ-learning with #210 at 0.5 m: "almost 90 %" (thesis line 5111)."""


def _fits(row: dict, thesis: dict) -> bool:
    if abs(row["success"] - thesis["success"]) > SUCCESS_TOLERANCE:
        return False
    return all(abs(row[k] - thesis[k]) <= SPLIT_TOLERANCE
               for k in ("failure", "inconclusive") if thesis.get(k) is not None)


def _verdict_rows(item: str, table: pd.DataFrame, thesis: dict, extra: dict) -> dict:
    row = {"item": item, **extra, "thesis_success": thesis["success"],
           "thesis_failure": thesis.get("failure"),
           "thesis_inconclusive": thesis.get("inconclusive")}
    fitting = []
    for name in HARNESSES:
        part = table[table["harness"] == name]
        if part.empty:
            continue
        values = part.iloc[0]
        for rate in ("success", "failure", "inconclusive", "off_model", "decisive_success"):
            row[f"{name}_{rate}"] = float(values[rate])
        row[f"{name}_tested_in"] = values.get("tested_in", name)
        if _fits(values, thesis):
            fitting.append(name)
    row["fits"] = ", ".join(fitting) if fitting else "none"
    return row


def single_verdicts(table: pd.DataFrame) -> pd.DataFrame:
    """Table 5.3's rows (thesis | simulator | hybrid | model) from the single-robot harness
    table (:func:`hosekit.ch5.harness.harness_table` keyed by state model and algorithm), with
    the harnesses that fit each (:data:`SUCCESS_TOLERANCE`, :data:`SPLIT_TOLERANCE`)."""
    rows = []
    for model, thesis in THESIS_TABLE_5_3.items():
        part = table[(table["state_model"] == model)
                     & (table["algorithm"] == thesis["algorithm"])]
        rows.append(_verdict_rows(f"Table 5.3 ({model}, {_label(thesis['algorithm'])})", part,
                                  thesis, {"state_model": model,
                                           "algorithm": thesis["algorithm"]}))
    return pd.DataFrame(rows)


def team_verdicts(table: pd.DataFrame | None,
                  long_table: pd.DataFrame | None = None) -> pd.DataFrame:
    """Fig. 5.20's best cell (TRQ, #210, 0.5 m: "almost 90 %", success only) from the
    two-robot harness table, and each recorded long run (#10 and #210 under both signs of
    o(V); :func:`hosekit.ch5.harness_scale.long_harness_table`) against the same number."""
    thesis = {"success": FIG_5_20_THESIS}
    rows = []
    if table is not None:
        part = table[(table["algorithm"] == "trq") & (table["reward_code"] == 210)
                     & np.isclose(table["cell_size"], 0.5)]
        rows.append(_verdict_rows("fig_5_20", part, thesis,
                                  {"run": "TRQ #210, 0.5 m, the chapter's length",
                                   "episodes": np.nan, "n_seeds": int(part["n_seeds"].min())}))
    if long_table is not None:
        for key, part in long_table.groupby(["cell_size", "reward_code", "collision_sign",
                                             "episodes"]):
            cell, code, sign, episodes = key
            name = f"TRQ #{code}" + ("" if code < 200 else
                                      (", o(V) as printed" if sign > 0 else ", o(V) subtracted"))
            rows.append(_verdict_rows("fig_5_20", part, thesis,
                                      {"run": f"{name}, {cell:g} m, long", "episodes": episodes,
                                       "n_seeds": int(part["n_seeds"].min())}))
    return pd.DataFrame(rows)


def _label(algorithm: str) -> str:
    return {"q_learning": "Q-learning", "trq": "TRQ-learning"}[algorithm]


def _paired(runs: pd.DataFrame, harness: str, rate: str, cells) -> np.ndarray:
    """Per seed, TRQ's ``rate`` under ``harness`` minus Q-learning's (in the simulator: it
    has no model), averaged over ``cells`` (cell size, reward)."""
    trq = runs[runs.algorithm == "trq"].set_index(["cell_size", "reward_code", "replicate"])
    q = runs[runs.algorithm == "q_learning"].set_index(["cell_size", "reward_code", "replicate"])
    diff = (trq[f"{harness}_{rate}"] - q[f"simulator_{rate}"]).dropna().rename("diff")
    diff = diff.reset_index()
    inside = [any(np.isclose(c, cell) and code == r for c, r in cells)
              for cell, code in zip(diff["cell_size"], diff["reward_code"], strict=True)]
    return diff[inside].groupby("replicate")["diff"].mean().to_numpy()


CLAIMS = (
    ("TRQ-learning improves greatly on Q-learning at 0.5 m (success)", "5105-5107", "success",
     0.5, ">"),
    ("TRQ-learning at 0.2 m fails more often than Q-learning (the 'blocking state')",
     "5112-5115", "failure", 0.2, ">"),
    ("TRQ-learning ends fewer episodes inconclusive than Q-learning", "5115-5118",
     "inconclusive", None, "<"),
)
"""The thesis's comparative claims of §5.9 (claim, thesis lines, rate, cell size or None for
all, the sign TRQ minus Q-learning should have)."""


def claims_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Each of :data:`CLAIMS` judged under each harness from the two-robot harness runs (one
    row per run): the mean over seeds of TRQ minus Q-learning (TRQ tested under the harness,
    Q-learning in the simulator), its Student-t interval and the verdict (``true`` if the
    interval lies on the claimed side of 0, ``false`` on the other, else ``not separated``);
    and the denominator sentence (lines 5321-5323): where Q-learning's success over decisive
    episodes beats TRQ's, Q-learning has the higher inconclusive rate."""
    cells_all = set(map(tuple, runs[["cell_size", "reward_code"]].drop_duplicates().to_numpy()))
    rows = []
    for claim, lines, rate, cell, sign in CLAIMS:
        cells = {c for c in cells_all if cell is None or np.isclose(c[0], cell)}
        for name in HARNESSES:
            mean, low, high = mean_ci(_paired(runs, name, rate, cells))
            claimed = low > 0 if sign == ">" else high < 0
            opposite = high < 0 if sign == ">" else low > 0
            rows.append({"claim": claim, "thesis_lines": lines, "harness": name,
                         "measure": f"{rate}, TRQ minus Q-learning", "ours": mean,
                         "ci_low": low, "ci_high": high,
                         "verdict": "true" if claimed else "false" if opposite
                         else "not separated"})
    for name in HARNESSES:
        rows.append(_denominator_row(runs, name))
    return pd.DataFrame(rows)


def _denominator_row(runs: pd.DataFrame, harness: str) -> dict:
    keys = ["cell_size", "reward_code"]
    columns = ("decisive_success", "inconclusive")
    trq = runs[runs.algorithm == "trq"].groupby(keys)[
        [f"{harness}_{c}" for c in columns]].mean().set_axis([f"trq_{c}" for c in columns],
                                                             axis=1)
    q = runs[runs.algorithm == "q_learning"].groupby(keys)[
        [f"simulator_{c}" for c in columns]].mean().set_axis([f"q_{c}" for c in columns], axis=1)
    both = trq.join(q, how="inner")
    ahead = both[both["q_decisive_success"] > both["trq_decisive_success"]]
    share = float((ahead["q_inconclusive"] > ahead["trq_inconclusive"]).mean()) \
        if len(ahead) else np.nan
    verdict = "not testable" if not len(ahead) else "true" if share > 0.5 else "false"
    return {"claim": "Q-learning's higher inconclusive rate biases the success statistics "
                     "towards it (success over decisive episodes)",
            "thesis_lines": "5321-5323", "harness": harness,
            "measure": f"share of the {len(ahead)} cells where Q-learning's decisive success "
                       "beats TRQ's with Q-learning the more inconclusive",
            "ours": share, "ci_low": np.nan, "ci_high": np.nan, "verdict": verdict}


def markov_table(single_runs: pd.DataFrame, team_runs: pd.DataFrame) -> pd.DataFrame:
    """The Markov gap of X per task, state model (or reward) and reading of the task, over
    seeds: the share of the simulator's known test steps whose successor differs from T(s, a)
    and from the most frequent training successor, the test episodes that leave the model and
    the success of those that stay, and each harness's success."""
    frames = []
    for task, runs, keys in (("one robot", single_runs, ["state_model", "algorithm"]),
                             ("two robots", team_runs, ["reward_code", "algorithm"])):
        if runs is None or runs.empty:
            continue
        for key, group in runs.groupby(["task_reading", "cell_size", *keys], sort=True):
            row = {"task": task, **dict(zip(["task_reading", "cell_size", *keys], key,
                                            strict=True)), "n_seeds": len(group)}
            for column in ("model_gap", "frequent_gap", "left_model", "on_model_success",
                           "known_steps", *(f"{h}_success" for h in HARNESSES),
                           "model_off_model"):
                mean, low, high = mean_ci(group[column].dropna().to_numpy())
                row[column], row[f"{column}_low"], row[f"{column}_high"] = mean, low, high
            frames.append(row)
    return pd.DataFrame(frames)


def replication_rows(single_verdict: pd.DataFrame, team_verdict: pd.DataFrame,
                     single_table: pd.DataFrame, team_table: pd.DataFrame,
                     profile: str) -> list[dict]:
    """Replication rows of the harness study: Table 5.3's items and ``fig_5_20`` with the
    harness in the quantity (``"... [model harness]"``); the reading is added by
    :func:`hosekit.experiment.protocol.tag_rows`."""
    rows = []
    for _, verdict in single_verdict.iterrows():
        part = single_table[(single_table.state_model == verdict.state_model)
                            & (single_table.algorithm == verdict.algorithm)]
        for _, r in part.iterrows():
            rows.append(replication_row(
                verdict["item"], f"success rate (%), {r.harness} harness",
                round(100 * verdict.thesis_success, 1), round(100 * r.success, 2),
                round(100 * r.success_low, 2), round(100 * r.success_high, 2),
                int(r.n_seeds), profile))
    part = team_table[(team_table.algorithm == "trq") & (team_table.reward_code == 210)
                      & np.isclose(team_table.cell_size, 0.5)]
    for _, r in part.iterrows():
        rows.append(replication_row(
            "fig_5_20", f"success, TRQ, reward 210, 0.5 m, two robots, {r.harness} harness",
            "almost 90 % (0.9)", r.success, r.success_low, r.success_high, int(r.n_seeds),
            profile))
    return rows


def read(data_dir, name: str) -> pd.DataFrame | None:
    """A table of ``data_dir`` by name, or None if it has not been written."""
    path = Path(data_dir) / f"{name}.csv"
    return pd.read_csv(path) if path.exists() else None


def _pct(value) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{100 * value:.1f} %"


def _fit_sentence(row) -> str:
    parts = ", ".join(f"{name} {_pct(row[f'{name}_success'])}" for name in HARNESSES
                      if f"{name}_success" in row and np.isfinite(row[f"{name}_success"]))
    return f"thesis {_pct(row['thesis_success'])}; ours: {parts}; fits: **{row['fits']}**"


def fitting_harnesses(single_verdict: pd.DataFrame, team_verdict: pd.DataFrame) -> dict:
    """Per harness, whether it fits every Table 5.3 row and whether it fits Fig. 5.20's best
    cell in some recorded run (the chapter's length or a long run)."""
    def fits(frame: pd.DataFrame, name: str) -> pd.Series:
        return frame["fits"].str.split(", ").apply(lambda names: name in names)

    return {name: {"table_5_3": bool(fits(single_verdict, name).all()),
                   "table_5_3_rows": int(fits(single_verdict, name).sum()),
                   "fig_5_20": bool(fits(team_verdict, name).any())} for name in HARNESSES}


def _markov_lines(markov: pd.DataFrame) -> list[str]:
    keys = ["task", "cell_size", "state_model", "reward_code", "algorithm"]
    keys = [k for k in keys if k in markov.columns]
    lines = []
    for key, group in markov.groupby(keys, sort=False, dropna=False):
        row = dict(zip(keys, key, strict=True))
        what = row["state_model"] if row["task"] == "one robot" else \
            f"#{int(row['reward_code'])}"
        readings = group.set_index("task_reading")
        parts, best, smallest = [], "as declared", np.inf
        for reading in ("as declared", *ONE_CHANGE_NAMES):
            if reading in readings.index:
                r = readings.loc[reading]
                parts.append(f"{reading}: gap {_pct(r['model_gap'])}, success "
                             f"{_pct(r['simulator_success'])} / {_pct(r['model_success'])}")
                if r["model_gap"] < smallest:  # ties keep the earlier reading
                    best, smallest = reading, r["model_gap"]
        lines.append(f"- {row['task']}, {row['cell_size']:g} m, {what}, "
                     f"{_label(row['algorithm'])}: " + "; ".join(parts)
                     + (f" (smallest gap: {best})." if len(parts) > 1 else "."))
    return lines


def commentary(data_dir, label: str) -> str:
    """The harness study's conclusion as Markdown, rendered from the tables this notebook
    wrote for ``label`` (and the long runs' table under the thesis reading)."""
    single_verdict = read(data_dir, f"ch5_harness_verdicts_single_{label}")
    team_verdict = read(data_dir, f"ch5_harness_verdicts_team_{label}")
    long_verdict = read(data_dir, "ch5_harness_verdicts_long") if label == "thesis" else None
    if team_verdict is not None and long_verdict is not None:
        team_verdict = pd.concat([team_verdict, long_verdict], ignore_index=True)
    claims = read(data_dir, f"ch5_harness_claims_{label}")
    markov = read(data_dir, f"ch5_markov_gap_{label}")
    if single_verdict is None or team_verdict is None:
        return "_The harness tables of this reading have not been written yet._"
    lines = [f"**{label.replace('_', ' ').capitalize()} reading.** Which harness fits each "
             f"thesis number (success within {100 * SUCCESS_TOLERANCE:g} points, failure and "
             f"inconclusive within {100 * SPLIT_TOLERANCE:g}):", ""]
    for _, row in single_verdict.iterrows():
        lines.append(f"- {row['item']}: {_fit_sentence(row)}.")
    for _, row in team_verdict.iterrows():
        seeds = int(row["n_seeds"]) if np.isfinite(row.get("n_seeds", np.nan)) else 0
        episodes = "" if not np.isfinite(row.get("episodes", np.nan)) else \
            f" ({int(row['episodes']):,} episodes, {seeds} seed{'s' if seeds != 1 else ''})"
        lines.append(f"- Fig. 5.20, {row['run']}{episodes}: {_fit_sentence(row)}.")
    fits = fitting_harnesses(single_verdict, team_verdict)
    both = [name for name, f in fits.items() if f["table_5_3"] and f["fig_5_20"]]
    lines += ["", "**Verdict.** " + (
        f"The {', '.join(both)} harness fits both chapters." if both else
        "No harness fits both chapters: " + "; ".join(
            f"{name} fits {f['table_5_3_rows']} of {len(single_verdict)} Table 5.3 rows and "
            f"{'fits' if f['fig_5_20'] else 'misses'} Fig. 5.20's best cell"
            for name, f in fits.items()) + ".")]
    if claims is not None:
        lines += ["", "**The thesis's claims of §5.9, by harness** (TRQ-learning tested under "
                  "the harness, Q-learning in the simulator):", ""]
        for claim, part in claims.groupby("claim", sort=False):
            verdicts = "; ".join(
                f"{r.harness}: {r.verdict}" + (
                    f" ({100 * r.ours:+.1f} points [{100 * r.ci_low:+.1f}, "
                    f"{100 * r.ci_high:+.1f}])" if np.isfinite(r.ci_low) else
                    (f" ({_pct(r.ours)} of the cells)" if np.isfinite(r.ours) else ""))
                for r in part.itertuples())
            lines.append(f"- {claim} (lines {part['thesis_lines'].iloc[0]}): {verdicts}.")
    if markov is not None:
        lines += ["", "**The Markov gap of X**: the share of simulator test steps whose pair T "
                  "knows and whose simulated successor is another state, and the success in "
                  "the simulator / the model, under our reading and each one-change reading "
                  "(same seeds):", ""]
        lines += _markov_lines(markov)
    return "\n".join(lines)


def headline(data_dir) -> str | None:
    """README's bullet on the test harnesses (thesis reading), from the verdict tables; None
    until they exist."""
    single_verdict = read(data_dir, "ch5_harness_verdicts_single_thesis")
    team_verdict = read(data_dir, "ch5_harness_verdicts_team_thesis")
    if single_verdict is None or team_verdict is None:
        return None
    long_verdict = read(data_dir, "ch5_harness_verdicts_long")
    if long_verdict is not None:
        team_verdict = pd.concat([team_verdict, long_verdict], ignore_index=True)
    trq = single_verdict[single_verdict.algorithm == "trq"]

    def rates(harness: str, rate: str) -> str:
        return " / ".join(f"{100 * v:.0f}" for v in trq[f"{harness}_{rate}"])

    text = ("**Chapter 5: which test did the thesis run?** The thesis never says through which "
            "dynamics its test episodes ran. Scored with TRQ-learning's own step rule at test "
            f"(the hybrid harness), X(1) / X(2) reach {rates('hybrid', 'success')} % with "
            f"{rates('hybrid', 'failure')} % failures, and in its learned model "
            f"{rates('model', 'success')} %, against the thesis's "
            + " / ".join(f"{100 * v:.0f}" for v in trq["thesis_success"]) + " % with "
            + " / ".join(f"{100 * v:.0f}" for v in trq["thesis_failure"])
            + f" % failures; in the simulator {rates('simulator', 'success')} %.")
    long_runs = team_verdict[team_verdict["run"].str.contains("long")]
    for _, row in long_runs.iterrows():
        text += (f" Two robots, {row['run'].replace(', long', '')} after "
                 f"{int(row['episodes']):,} episodes ({int(row['n_seeds'])} "
                 f"seed{'s' if row['n_seeds'] != 1 else ''}): {_pct(row['simulator_success'])} "
                 f"in the simulator, {_pct(row['hybrid_success'])} hybrid.")
    fits = fitting_harnesses(single_verdict, team_verdict)
    both = [name for name, f in fits.items() if f["table_5_3"] and f["fig_5_20"]]
    rule = (f"success within {100 * SUCCESS_TOLERANCE:g} points, failures and loops within "
            f"{100 * SPLIT_TOLERANCE:g}")
    text += (f" The {', '.join(both)} harness fits both chapters ({rule})." if both else
             f" No harness fits both chapters ({rule}; `notebooks/ch5_test_harness.ipynb`).")
    return text


__all__ = ["CLAIMS", "FIG_5_20_THESIS", "SPLIT_TOLERANCE", "SUCCESS_TOLERANCE", "claims_table",
           "commentary", "fitting_harnesses", "headline", "markov_table", "read",
           "replication_rows", "single_verdicts", "team_verdicts"]
