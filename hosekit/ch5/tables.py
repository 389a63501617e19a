"""The tables and replication rows of chapter 5, built from the sweeps' result frames (the
notebooks' cells call them). Thesis values come from
:data:`hosekit.ch5.single.THESIS_TABLE_5_3` and enter only the ``thesis`` columns."""

from __future__ import annotations

import numpy as np
import pandas as pd

from hosekit.ch5 import single as ex
from hosekit.ch5.team import best_reward_share
from hosekit.report import replication_row
from hosekit.stats import mean_ci

TABLE_5_3_ROWS = (("X0", "q_learning"), ("X1", "trq"), ("X2", "trq"), ("X0", "trq"))
"""(state model, algorithm) of the rows of Table 5.3: the thesis's three, and our like-for-like
X0 TRQ row (no thesis value)."""


def table_5_3(table_runs: pd.DataFrame) -> pd.DataFrame:
    """Table 5.3: for each row of :data:`TABLE_5_3_ROWS`, the thesis's episodes, time and rates
    (``thesis_*``) beside ours, with intervals over seeds."""
    summary_5_3 = ex.summarise(table_runs, ["state_model", "algorithm"],
                               columns=("success", "failure", "inconclusive", "train_time_s",
                                        "env_steps", "episodes", "cache_fraction"))
    rows = []
    no_thesis = {"episodes_k": np.nan, "time_ks": np.nan, "success": np.nan, "failure": np.nan,
                 "inconclusive": np.nan}
    for model, algorithm in TABLE_5_3_ROWS:
        thesis = ex.THESIS_TABLE_5_3[model]
        thesis = thesis if thesis["algorithm"] == algorithm else no_thesis
        ours = summary_5_3[(summary_5_3.state_model == model)
                           & (summary_5_3.algorithm == algorithm)].iloc[0]
        row = {"state_model": model, "algorithm": algorithm,
               "thesis_episodes_k": thesis["episodes_k"], "episodes_k": ours["episodes"] / 1000,
               "thesis_time_ks": thesis["time_ks"], "time_ks": ours["train_time_s"] / 1000,
               "time_ks_low": ours["train_time_s_low"] / 1000,
               "time_ks_high": ours["train_time_s_high"] / 1000,
               "simulator_steps": ours["env_steps"], "n_seeds": int(ours["n_seeds"])}
        for rate in ("success", "failure", "inconclusive"):
            row[f"thesis_{rate}"] = thesis[rate]
            row[rate], row[f"{rate}_low"], row[f"{rate}_high"] = (
                ours[rate], ours[f"{rate}_low"], ours[f"{rate}_high"])
        rows.append(row)
    return pd.DataFrame(rows)


def per_seed(frame: pd.DataFrame, model: str, algorithm: str, column: str) -> np.ndarray:
    """``column`` of the runs of one state model and algorithm, ordered by replicate."""
    part = frame[(frame.state_model == model) & (frame.algorithm == algorithm)]
    return part.sort_values("replicate")[column].to_numpy(dtype=float)


def single_robot_rows(table_5_3: pd.DataFrame, table_runs: pd.DataFrame,
                      sweep_runs: pd.DataFrame, diagnostic_runs: pd.DataFrame, size,
                      profile: str) -> list[dict]:
    """The replication rows of §5.3–5.7: Table 5.3, the reward systems, V, the cell size, the
    step-size diagnostic, TRQ's cost, cache and determinism."""
    n = size.table_seeds
    rows = _table_5_3_rows(table_5_3, table_runs, n, profile)
    ranks = ex.reward_ranks(sweep_runs, within=("cell_size", "state_model", "algorithm"))
    for code, verdict in ((50, "consistently good"), (80, "consistently good"),
                          (40, "consistently bad"), (90, "consistently bad")):
        rows.append(replication_row("§5.7 reward systems", f"reward {code}: mean success rank "
                                    "of 9 systems (1 = best), over state models and cell sizes",
                                    verdict, *mean_ci(ex.mean_rank_by_seed(ranks, code)),
                                    size.n_seeds, profile))
    for model, baseline in (("X1", "X0"), ("X2", "Xc")):
        difference = ex.paired_difference(sweep_runs, "success", "state_model", model, baseline)
        if difference.size:
            rows.append(replication_row("§5.5/§5.7 V improves success",
                                        f"success {model} minus {baseline}, same reward, 0.5 m, "
                                        "Q-learning (percentage points)",
                                        "> 0 (V gives the best results)",
                                        *(100 * np.array(mean_ci(difference))), len(difference),
                                        profile))
    for model in ("X1", "X2"):
        difference = per_seed(table_runs, model, "trq", "success") - \
            per_seed(table_runs, "X0", "trq", "success")
        rows.append(replication_row("§5.5/§5.7 V improves success",
                                    f"success {model} minus X0, TRQ-learning, reward 10, 0.5 m, "
                                    "Table 5.3 runs (percentage points)",
                                    "> 0 (Table 5.3: X1 +6, X2 +19 over X0 with Q-learning)",
                                    *(100 * np.array(mean_ci(difference))), n, profile))
    coarse_vs_fine = ex.paired_difference(sweep_runs, "success", "cell_size", 0.5, 0.2,
                                          match=("state_model", "reward_code", "algorithm",
                                                 "replicate"))
    if coarse_vs_fine.size:
        rows.append(replication_row("§5.4 discretisation step", "success 0.5 m minus 0.2 m, same "
                                    "state model and reward, Q-learning (percentage points)",
                                    "> 0 in 15 of 18 cases (Figs. 5.11-5.12)",
                                    *(100 * np.array(mean_ci(coarse_vs_fine))),
                                    len(coarse_vs_fine), profile))
    diagnostic = per_seed(diagnostic_runs, "X0", "q_learning", "success")
    # the diagnostic may run fewer seeds than Table 5.3: pair replicate k with replicate k
    alpha_gain = diagnostic - per_seed(table_runs, "X0", "q_learning", "success")[:diagnostic.size]
    rows.append(replication_row("our diagnostic: Q-learning step size", "success with alpha = "
                                f"{ex.DIAGNOSTIC_ALPHA:g} minus alpha = 1, X0, reward 10, 0.5 m "
                                "(percentage points)", "not studied (alpha = 1 assumed, §5.3)",
                                *(100 * np.array(mean_ci(alpha_gain))), alpha_gain.size,
                                profile))
    if "X1" in set(diagnostic_runs.state_model):  # the diagnostic on X1 runs in full only
        v_gain = per_seed(diagnostic_runs, "X1", "q_learning", "success") - \
            per_seed(diagnostic_runs, "X0", "q_learning", "success")
        rows.append(replication_row("§5.5/§5.7 V improves success", "success X1 minus X0, "
                                    f"Q-learning with alpha = {ex.DIAGNOSTIC_ALPHA:g}, reward "
                                    "10, 0.5 m (percentage points)",
                                    "> 0 (V gives the best results)",
                                    *(100 * np.array(mean_ci(v_gain))), v_gain.size,
                                    profile))
    rows += _trq_rows(table_runs, n, profile)
    return rows


def _table_5_3_rows(table_5_3: pd.DataFrame, table_runs: pd.DataFrame, n: int,
                    profile: str) -> list[dict]:
    """Table 5.3's rows: each state model's rates, training episodes and time per episode."""
    rows = []
    for model in ("X0", "X1", "X2"):
        algorithm = ex.THESIS_TABLE_5_3[model]["algorithm"]
        item = f"Table 5.3 ({model}, {ex.ALGORITHM_LABELS[algorithm]})"
        row = table_5_3[(table_5_3.state_model == model)
                        & (table_5_3.algorithm == algorithm)].iloc[0]
        for rate in ("success", "failure", "inconclusive"):
            rows.append(replication_row(item, f"{rate} rate (%)",
                                        100 * ex.THESIS_TABLE_5_3[model][rate], 100 * row[rate],
                                        100 * row[f"{rate}_low"], 100 * row[f"{rate}_high"], n,
                                        profile))
        rows.append(replication_row(item, "training episodes (thousands)",
                                    ex.THESIS_TABLE_5_3[model]["episodes_k"], row["episodes_k"],
                                    n_seeds=n, profile=profile))
        thesis_ms = 1e6 * ex.THESIS_TABLE_5_3[model]["time_ks"] / (
            1000 * ex.THESIS_TABLE_5_3[model]["episodes_k"])
        ms = 1000 * per_seed(table_runs, model, row["algorithm"], "train_time_s") / \
            per_seed(table_runs, model, row["algorithm"], "episodes")
        rows.append(replication_row(item, "training time per episode (ms)", round(thesis_ms, 3),
                                    *mean_ci(ms), n, profile))
    return rows


def _trq_rows(table_runs: pd.DataFrame, n: int, profile: str) -> list[dict]:
    """§5.6's rows: TRQ's simulator steps, time and success beside Q-learning's, its cache and
    the determinism of its cached transitions."""
    rows = []
    q_steps = per_seed(table_runs, "X0", "q_learning", "env_steps")
    trq_steps = per_seed(table_runs, "X0", "trq", "env_steps")
    q_time = per_seed(table_runs, "X0", "q_learning", "train_time_s")
    trq_time = per_seed(table_runs, "X0", "trq", "train_time_s")
    thesis_ratio = (21_000 / 17_390_000) / (623_000 / 76_000_000)
    rows += [
        replication_row("§5.6 TRQ cheaper than Q-learning", "simulator steps, TRQ / Q-learning, "
                        "X0, reward 10, same episodes", "< 1", *mean_ci(trq_steps / q_steps), n,
                        profile),
        replication_row("§5.6 TRQ cheaper than Q-learning", "training time per episode, TRQ / "
                        "Q-learning, X0, reward 10", round(thesis_ratio, 4),
                        *mean_ci(trq_time / q_time), n, profile),
        replication_row("§5.6 TRQ cheaper than Q-learning", "success, TRQ minus Q-learning, X0, "
                        "reward 10 (percentage points)", "not reported",
                        *(100 * np.array(mean_ci(per_seed(table_runs, "X0", "trq", "success")
                                                    - per_seed(table_runs, "X0", "q_learning",
                                                               "success")))), n, profile),
    ]
    for model in ("X1", "X2"):
        rows.append(replication_row(f"§5.6 TRQ determinism ({model})", "cached transitions "
                                    "differing from a fresh simulation (fraction)",
                                    "0 (assumed deterministic)",
                                    *mean_ci(per_seed(table_runs, model, "trq",
                                                         "mismatch_fraction")), n, profile))
        rows.append(replication_row(f"§5.6 TRQ cache ({model})", "steps served by the cache "
                                    "(fraction)", "grows with learning",
                                    *mean_ci(per_seed(table_runs, model, "trq",
                                                         "cache_fraction")), n, profile))
    return rows


def _rate(frame: pd.DataFrame, column: str, **where) -> np.ndarray:
    chosen = frame
    for key, value in where.items():
        chosen = chosen[chosen[key] == value]
    return chosen.groupby("replicate")[column].mean().to_numpy()


def team_rows(two: pd.DataFrame, team: pd.DataFrame, rewards_05, team_sizes,
              profile: str) -> list[dict]:
    """The replication rows of §5.9 (Figs. 5.20–5.22) and of our team-size study; ``two`` holds
    the two-robot runs, ``team`` the team-size runs."""

    def row(item, quantity, thesis, values, rate_bounds=False):
        mean, low, high = mean_ci(values)
        if rate_bounds:  # a rate's interval is clipped to [0, 1]
            low, high = max(0.0, low), min(1.0, high)
        return replication_row(item, quantity, thesis, mean, low, high, n_seeds=len(values),
                               profile=profile)

    rate = _rate
    rows = [row("fig_5_20", FIG_5_20_BEST, "almost 90 % (0.9)",
                rate(two, "success", algorithm="trq", reward_code=210, cell_size=0.5),
                rate_bounds=True)]
    rows.append(row("fig_5_20", "share of (cell, algorithm) combinations where 210 is best",
                    "210 gives the best results (1.0)", best_reward_share(two, 210),
                    rate_bounds=True))
    others = [c for c in rewards_05 if c != 220]
    rows.append(row("fig_5_20", "success, reward 220, mean over algorithms, 0.5 m",
                    "rather catastrophic", rate(two, "success", reward_code=220, cell_size=0.5),
                    rate_bounds=True))
    rows.append(row("fig_5_20", "success of 220 minus mean of the other rewards, 0.5 m",
                    "negative (220 catastrophic)",
                    rate(two[two["reward_code"] == 220], "success", cell_size=0.5)
                    - rate(two[two["reward_code"].isin(others)], "success", cell_size=0.5)))
    rows.append(row("fig_5_21", "blocked (infeasible move) rate, TRQ, 0.2 m",
                    "quite frequently a blocking state",
                    rate(two, "blocked", algorithm="trq", cell_size=0.2), rate_bounds=True))
    rows.append(row("fig_5_21", "blocked rate, TRQ minus Q-learning, 0.2 m",
                    "positive (Q-learning: similar, less pronounced)",
                    rate(two, "blocked", algorithm="trq", cell_size=0.2)
                    - rate(two, "blocked", algorithm="q_learning", cell_size=0.2)))
    rows.append(row("fig_5_22", "inconclusive rate, TRQ minus Q-learning, all cells and rewards",
                    "negative (TRQ below Q-learning)",
                    rate(two, "inconclusive", algorithm="trq")
                    - rate(two, "inconclusive", algorithm="q_learning")))
    for n in team_sizes:
        rows.append(row("sec_5_9_team_size", f"success, {n} robots, TRQ, reward 210, 0.2 m",
                        "not studied (future work)", rate(team, "success", n_robots=n),
                        rate_bounds=True))
        rows.append(row("sec_5_9_team_size", f"distinct states visited, {n} robots, 0.2 m",
                        "not studied (future work)",
                        rate(team, "states_visited", n_robots=n)))
    return rows


FIG_5_20_BEST = "success, TRQ, reward 210, 0.5 m, two robots"
"""The quantity of Fig. 5.20's headline replication row ("almost 90 %")."""


def reading_label(distance_reading: str, collision_sign: float) -> str:
    """How a replication row names a reading of reward 210: the distance and o(V)'s sign."""
    return f"d in {distance_reading.replace('_', ' ')}, o(V) " + \
        ("added as printed" if collision_sign > 0 else "subtracted")


def reading_rows(runs: pd.DataFrame, profile: str) -> list[dict]:
    """Fig. 5.20's headline row under every reading of reward 210 in ``runs`` (a frame of
    :func:`hosekit.ch5.team.results_frame` with reading columns, TRQ 210 at 0.5 m): success
    with its interval over seeds, the reading in the quantity."""
    rows = []
    for (distance, sign), group in runs.groupby(["distance_reading", "collision_sign"]):
        if group["strain_rule"].nunique() > 1:
            raise ValueError("runs must hold one strain rule per reading of reward 210")
        mean, low, high = mean_ci(group.groupby("replicate")["success"].mean().to_numpy())
        rows.append(replication_row("fig_5_20", f"{FIG_5_20_BEST}, "
                                    f"{reading_label(distance, sign)}", "almost 90 % (0.9)",
                                    mean, max(0.0, low), min(1.0, high),
                                    group["replicate"].nunique(), profile))
    return rows


def strain_rule_rows(runs: pd.DataFrame, profile: str) -> list[dict]:
    """Fig. 5.20's headline row under each candidate strain rule in ``runs`` (the
    ``strain_rule`` column of :func:`hosekit.ch5.team.results_frame`): success and the share of
    episodes ending in a strain-cap failure."""
    rows = []
    for rule, group in runs.groupby("strain_rule"):
        for column, thesis in (("success", "almost 90 % (0.9)"),
                               ("fail_strain_cap", "no strain failure in S_F (§5.3)")):
            values = group.groupby("replicate")[column].mean().to_numpy()
            mean, low, high = mean_ci(values)
            name = "success" if column == "success" else "strain-cap failure rate"
            rows.append(replication_row("sec_5_9_strain_rule",
                                        f"{name}, TRQ, reward 210, 0.5 m, two robots, {rule}",
                                        thesis, mean, max(0.0, low), min(1.0, high),
                                        len(values), profile))
    return rows


def ceiling_table(sweep) -> pd.DataFrame:
    """One row per ceiling job (:func:`hosekit.experiment.planner.ceiling_job`): the task, the
    ceiling with its Wilson interval, the unknown share and the planner's cost."""
    rows = []
    for job, result in sweep.done():
        task = job.config.task
        rows.append({"reading": task.reading, "n_robots": task.n_robots,
                     "cell_size": task.cell_size, "step_limit": result["step_limit"],
                     "hose_length": job.config.hose.length,
                     "n_configurations": result["n_configurations"],
                     "ceiling": result["ceiling"], "ceiling_low": result["ceiling_low"],
                     "ceiling_high": result["ceiling_high"],
                     "ceiling_at_most": result["ceiling_at_most"],
                     "unknown": result["unknown"] / result["n_configurations"],
                     "nodes_per_configuration": result["nodes_total"]
                     / result["n_configurations"],
                     "seconds_per_configuration": result["seconds_total"]
                     / result["n_configurations"]})
    return pd.DataFrame(rows)


def table_5_3_summary(table_5_3: pd.DataFrame, diagnostic: pd.DataFrame,
                      ceiling: pd.DataFrame, reference: pd.DataFrame) -> pd.DataFrame:
    """Table 5.3 with what explains it: each row's success beside the task's ceiling at 0.5 m
    (success as a fraction of it), the reference controller's success, and our α = 0.1
    Q-learning rows (from ``diagnostic``, :func:`~hosekit.stats.summarise` by state
    model, algorithm and α)."""
    coarse = ceiling[(ceiling.cell_size == 0.5) & (ceiling.n_robots == 1)].iloc[0]
    reference_success = float(reference.loc[
        reference.quantity == "reference controller: success", "rate"].iloc[0])
    rows = []
    for _, row in table_5_3.iterrows():
        rows.append({"state_model": row.state_model, "algorithm": row.algorithm, "alpha": 1.0,
                     "thesis_success": row.thesis_success, "success": row.success,
                     "success_low": row.success_low, "success_high": row.success_high,
                     "failure": row.failure, "inconclusive": row.inconclusive,
                     "episodes_k": row.episodes_k, "time_ks": row.time_ks})
    ours = diagnostic[diagnostic.alpha != 1.0]
    for _, row in ours.iterrows():
        rows.append({"state_model": row.state_model, "algorithm": row.algorithm,
                     "alpha": row.alpha, "thesis_success": np.nan, "success": row.success,
                     "success_low": row.success_low, "success_high": row.success_high,
                     "failure": row.failure, "inconclusive": row.inconclusive,
                     "episodes_k": np.nan, "time_ks": np.nan})
    frame = pd.DataFrame(rows)
    frame["ceiling"] = coarse.ceiling
    frame["ceiling_low"], frame["ceiling_high"] = coarse.ceiling_low, coarse.ceiling_high
    frame["success_over_ceiling"] = frame.success / coarse.ceiling if coarse.ceiling else np.nan
    frame["reference_success"] = reference_success
    return frame


def ceiling_rows(summary: pd.DataFrame, ceiling: pd.DataFrame, size, profile: str) -> list:
    """Replication rows of the ceiling (per cell size) and of each Table 5.3 row's success as a
    fraction of it (ours: the thesis measures no ceiling)."""
    rows = []
    for _, row in ceiling.iterrows():
        rows.append(replication_row("§5.3 task ceiling", f"configurations some action sequence "
                                    f"solves in the simulator, {row.cell_size:g} m, "
                                    f"{row.step_limit} steps (%)",
                                    "not measured", 100 * row.ceiling, 100 * row.ceiling_low,
                                    100 * row.ceiling_high, 1, profile))
    for _, row in summary.iterrows():
        if row.alpha != 1.0:
            continue
        algorithm = ex.ALGORITHM_LABELS[row.algorithm]
        rows.append(replication_row(f"Table 5.3 ({row.state_model}, {algorithm})",
                                    "success as a share of the task's ceiling (%)",
                                    "not measured", 100 * row.success_over_ceiling,
                                    n_seeds=size.table_seeds, profile=profile))
    return rows


def readings_side_by_side(data_dir) -> pd.DataFrame | None:
    """Table 5.3 under both readings, from the two runs' ``table_5_3_summary_<reading>.csv`` in
    ``data_dir`` (None until both exist): per row the thesis's success, ours under each reading,
    the task's ceiling under each, and the reference controller under each."""
    from pathlib import Path

    frames = {}
    for reading in ("thesis", "physical"):
        path = Path(data_dir) / f"table_5_3_summary_{reading}.csv"
        if not path.exists():
            return None
        frames[reading] = pd.read_csv(path)
    keys = ["state_model", "algorithm", "alpha"]
    both = frames["thesis"][keys + ["thesis_success"]].copy()
    for reading, frame in frames.items():
        part = frame[keys + ["success", "success_low", "success_high", "ceiling",
                             "success_over_ceiling", "reference_success"]]
        part = part.rename(columns={c: f"{c}_{reading}" for c in part.columns if c not in keys})
        both = both.merge(part, on=keys, how="outer")
    return both


def _percent(value, low=None, high=None, bold=False) -> str:
    if value is None or pd.isna(value):
        return "–"
    text = f"**{100 * value:.1f}**" if bold else f"{100 * value:.1f}"
    if low is not None and pd.notna(low) and pd.notna(high):
        text += f" [{100 * low:.1f}, {100 * high:.1f}]"
    return text


def gap_table(data_dir) -> str | None:
    """Table 5.3 row by row with where its gap goes, as Markdown, from the committed tables
    of ``data_dir`` (None until both readings have run): per row the thesis's success, ours
    under each reading with its 95 % interval over seeds (in bold where the thesis's value
    lies inside the thesis reading's interval), the task's ceiling in the simulator, the
    empirical MDP's stationary policy (an estimate, not a bound;
    ``ch5_tabular_ceiling_<reading>.csv``) and the reference controller under each reading,
    all in %."""
    from pathlib import Path

    both = readings_side_by_side(data_dir)
    if both is None:
        return None
    order = pd.read_csv(Path(data_dir) / "table_5_3_summary_thesis.csv")[
        ["state_model", "algorithm", "alpha"]]
    both = order.merge(both, on=["state_model", "algorithm", "alpha"], how="left")
    tabular = {}
    for reading in ("thesis", "physical"):
        path = Path(data_dir) / f"ch5_tabular_ceiling_{reading}.csv"
        if path.exists():
            frame = pd.read_csv(path)
            tabular[reading] = dict(zip(frame["state_model"], frame["stationary_success"],
                                        strict=True))
    lines = ["| row | thesis | thesis reading | physical reading | ceiling in the simulator "
             "thesis / physical | empirical-MDP policy (stationary, not a bound) thesis / "
             "physical | reference thesis / physical |",
             "|---|---|---|---|---|---|---|"]
    for row in both.itertuples():
        algorithm = ex.ALGORITHM_LABELS[row.algorithm]
        label = f"{row.state_model}, {algorithm}"
        if row.algorithm == "q_learning":
            label += f", α = {row.alpha:g}"
        if pd.isna(row.thesis_success):
            label += " (ours)"
        inside = pd.notna(row.thesis_success) and \
            row.success_low_thesis <= row.thesis_success <= row.success_high_thesis
        cells = [label, _percent(row.thesis_success),
                 _percent(row.success_thesis, row.success_low_thesis, row.success_high_thesis,
                          bold=inside),
                 _percent(row.success_physical, row.success_low_physical,
                          row.success_high_physical),
                 f"{_percent(row.ceiling_thesis)} / {_percent(row.ceiling_physical)}",
                 " / ".join(_percent(tabular.get(r, {}).get(row.state_model))
                            for r in ("thesis", "physical")),
                 f"{_percent(row.reference_success_thesis)} / "
                 f"{_percent(row.reference_success_physical)}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def thesis_scale_table(data_dir) -> pd.DataFrame | None:
    """The runs of :mod:`hosekit.ch5.thesis_scale` (profile ``full``) recorded in ``data_dir``:
    our success beside the thesis's at the thesis's own episode counts, with wall times; None if
    none was recorded."""
    from pathlib import Path

    path = Path(data_dir) / "ch5_thesis_scale.csv"
    if not path.exists():
        return None
    frame = pd.read_csv(path)
    columns = ["reading", "state_model", "algorithm", "seed", "status", "episodes",
               "thesis_episodes", "thesis_success", "success", "success_low", "success_high",
               "failure", "inconclusive", "train_time_s", "thesis_time_s", "n_validation",
               "solver"]
    return frame[[c for c in columns if c in frame.columns]]


def tabular_ceiling_table(sweep) -> pd.DataFrame:
    """One row per empirical-MDP job
    (:func:`hosekit.experiment.tabular_ceiling.tabular_ceiling_job`): the task, the tested
    success of the empirical MDP's greedy policy (time-indexed and stationary) with Wilson
    intervals, its DP value and the aliasing share."""
    from hosekit.stats import wilson_interval

    rows = []
    for job, result in sweep.done():
        task = job.config.task
        n = result["n_test"]
        row = {"state_model": getattr(task, "state_model", "team"), "n_robots": task.n_robots,
               "cell_size": task.cell_size, "reward_code": task.reward_code,
               "sample_episodes": result["sample_episodes"], "n_test": n}
        for prefix in ("", "stationary_"):
            for rate in ("success", "failure", "inconclusive"):
                row[prefix + rate] = result[prefix + rate]
            row[f"{prefix}success_low"], row[f"{prefix}success_high"] = wilson_interval(
                round(result[prefix + "success"] * n), n)
        row.update({key: result[key] for key in ("estimate", "pairs", "states",
                                                   "aliased_share", "aliased_pairs_compared",
                                                   "unknown_decisions", "sample_time_s")})
        rows.append(row)
    return pd.DataFrame(rows)


def tabular_ceiling_rows(table: pd.DataFrame, items: dict, profile: str) -> list[dict]:
    """Replication rows of the empirical MDP's policy (an estimate, not a bound: learned agents
    can beat it): for each row of ``table`` whose ``state_model`` is a key of ``items`` (its
    replication item, e.g. ``"Table 5.3 (X0, Q-learning)"``), the tested success of the
    time-indexed and of the stationary policy and the share of aliased (state, action) pairs
    (ours: the thesis estimates none)."""
    rows = []
    for _, row in table.iterrows():
        item = items.get(row.state_model)
        if item is None:
            continue
        where = f"{row.cell_size:g} m" + ("" if row.n_robots == 1 else ", two robots")
        rows.append(replication_row(item, "empirical-MDP policy (not a bound): success of the "
                                    "empirical MDP's policy over X, steps-to-go indexed, "
                                    f"{where} (%)",
                                    "not measured", 100 * row.success, 100 * row.success_low,
                                    100 * row.success_high, 1, profile))
        rows.append(replication_row(item, "empirical-MDP policy (not a bound): success of its "
                                    f"stationary policy over X (a Q-table's kind), {where} (%)",
                                    "not measured", 100 * row.stationary_success,
                                    100 * row.stationary_success_low,
                                    100 * row.stationary_success_high, 1, profile))
        rows.append(replication_row(item, f"aliased (state, action) pairs of X (empirical-MDP "
                                    f"sample), {where} (%)", "not measured",
                                    100 * row.aliased_share, n_seeds=1, profile=profile))
    return rows
