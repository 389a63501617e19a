"""The commentary of ``notebooks/ch4_rl_algorithms.ipynb``, rendered from its tables in ``data/``.

:func:`rl_algorithms_commentary` reads ``table_4_7_taxi.csv``, ``table_4_7_cliffwalking.csv``,
``table_4_7_cliffwalking_values.csv``, the §4.6–4.7 rows of ``replication.csv`` and their wall
times in ``timings.csv`` (:func:`hosekit.report.write_table` keeps wall times there), so a run
at another seed or profile states its own numbers. The thesis's claims (§4.6, §4.7) are quoted
with their section.
"""

from __future__ import annotations

import math

import pandas as pd

from hosekit.report import (
    REPO_ROOT,
    TIMINGS_FILE,
    Result,
    Results,
    commentary,
    count,
    interval,
    number,
    read_table,
)

DATA = REPO_ROOT / "data"


def _timing(data_dir, profile: str, quantity: str) -> Result | None:
    """A wall-time replication row, stored in ``timings.csv`` (None if absent)."""
    path = pd.io.common.stringify_path(f"{data_dir}/{TIMINGS_FILE}")
    try:
        frame = pd.read_csv(path, dtype=object)
    except FileNotFoundError:
        return None
    frame = frame[(frame["table"] == "replication")
                  & (frame["row"] == f"sec_4_7|{quantity}|{profile}")]
    if frame.empty:
        return None
    value = dict(zip(frame["column"], frame["value"].astype(float), strict=True))
    return Result("", value.get("ours", math.nan), value.get("ci_low", math.nan),
                  value.get("ci_high", math.nan), 0)


def _table_timing(data_dir, table: str, algorithm: str, column: str) -> float:
    path = f"{data_dir}/{TIMINGS_FILE}"
    try:
        frame = pd.read_csv(path, dtype=object)
    except FileNotFoundError:
        return math.nan
    rows = frame[(frame["table"] == table) & (frame["column"] == column)
                 & frame["row"].str.startswith(f"{algorithm}|")]
    return float(rows["value"].iloc[0]) if len(rows) else math.nan


def _fewer(ratio: float) -> str:
    """A ratio below 1 as "about 21× fewer"."""
    return f"about {1 / ratio:.0f}× fewer" if ratio > 0 else "none"


def _int(value) -> str:
    return number(value, 0)


def rl_algorithms_commentary(data_dir=DATA, profile: str = "quick"):
    """The chapter 4 commentary: TRQ-learning's and Dyna-Q's simulator calls and wall times
    against Q-learning's on Taxi, TRQ's cache, episodes to the optimal policy, and the
    convergence on CliffWalking, with 95 % intervals over seeds and the verdict on each claim
    of §4.6–4.7."""
    taxi = read_table(data_dir, "table_4_7_taxi")
    cliff = read_table(data_dir, "table_4_7_cliffwalking")
    values = read_table(data_dir, "table_4_7_cliffwalking_values")
    results = Results(data_dir, profile)
    if taxi is None or cliff is None or values is None or \
            ("sec_4_7", "taxi_trq_over_q_sim_steps_to_optimal") not in results:
        return commentary("_The commentary appears once the notebook has written its tables._")
    taxi, cliff, values = (t.set_index("algorithm") for t in (taxi, cliff, values))
    q, dyna, trq = (taxi.loc[a] for a in ("Q-learning", "Dyna-Q", "TRQ-learning"))
    trq_calls = results["sec_4_7", "taxi_trq_over_q_sim_steps_to_optimal"]
    dyna_calls = results["sec_4_7", "taxi_dyna_over_q_sim_steps_to_optimal"]
    first = results["sec_4_7", "taxi_trq_cache_fraction_first_1pct_episodes"]
    last = results["sec_4_7", "taxi_trq_cache_fraction_last_10pct_episodes"]
    same = results["sec_4_6", "taxi_trq_over_q_episodes_to_optimal"]
    trq_time = _timing(data_dir, profile, "taxi_trq_over_q_wall_time_to_optimal")
    dyna_step = _timing(data_dir, profile, "taxi_dyna_over_q_wall_time_per_sim_step")
    dyna_total = _timing(data_dir, profile, "taxi_dyna_over_q_total_wall_time")
    n = trq_calls.n_seeds
    time_text = "" if trq_time is None else (
        f", and {trq_time.text(2)} times its training wall time, even though a toy-text step "
        "costs only microseconds; with a GEDS step (milliseconds or more) the wall-time ratio "
        "would approach the ratio of calls")
    trq_verdict = trq_calls.verdict(1.0, side=-1)
    dyna_verdict = dyna_calls.verdict(1.0)  # §4.7: about 1, no reduction
    bullets = [
        f"**TRQ-learning saves simulator calls: {trq_verdict}.** On a deterministic task TRQ "
        "calls the simulator exactly once per (s, a) it ever tries: "
        f"{_int(trq.total_sim_steps)} calls in all on Taxi, against "
        f"{_int(q.total_sim_steps)} for Q-learning over the same episodes. Up to the point "
        f"where the greedy policy becomes optimal it needs {trq_calls.text(3)} times "
        f"Q-learning's simulator steps ({_fewer(trq_calls.ours)}){time_text}. The fraction of "
        f"TRQ's steps served by its tables grows with learning, as §4.7 predicts: "
        f"{first.text(2)} over the first 1 % of the episodes, {last.text(2)} over the last "
        f"10 % ({number(trq.cache_fraction, 2)} over the whole run). On CliffWalking: "
        f"{_int(cliff.loc['TRQ-learning'].total_sim_steps)} simulator calls in all against "
        f"{_int(cliff.loc['Q-learning'].total_sim_steps)}.",
        "**…but TRQ does not learn faster per episode (§4.6's \"same convergence conditions\": "
        f"{same.verdict(1.0)}).** Given the same random stream, TRQ's Q-table is bit-for-bit "
        "Q-learning's (a test checks this): on a deterministic task it *is* Q-learning with a "
        "memoised simulator, and its curve against episodes (dashed) lies on Q-learning's "
        f"({_episodes(trq)} episodes to the optimal policy on Taxi against "
        f"{_episodes(q)} for Q-learning; ratio {same.text(2)}). What TRQ buys is cost per "
        "step, not fewer episodes. On the discretised hose task of chapter 5 the transition is "
        "not really deterministic (one discrete state covers many hose shapes): there the "
        "cache replaces the outcome by the first one observed, an approximation that can make "
        "TRQ differ from Q-learning.",
        _dyna_text(q, dyna, trq, dyna_calls, dyna_verdict, dyna_step, dyna_total, data_dir),
        _cliff_text(cliff, values),
        f"Intervals are Student-t 95 % over the {count(n, 'seed')} of this run (profile "
        f"`{profile}`); "
        "counts of simulator calls and episodes are exactly reproducible, wall times "
        "(`data/timings.csv`) are not.",
    ]
    return commentary(bullets)


def _episodes(row) -> str:
    return interval(row.episodes_to_optimal, row.episodes_to_optimal_ci_low,
                    row.episodes_to_optimal_ci_high, 0)


def _dyna_text(q, dyna, trq, dyna_calls, dyna_verdict, dyna_step, dyna_total, data_dir) -> str:
    updates = (dyna.total_planning_updates + dyna.total_sim_steps) / dyna.total_sim_steps
    claim = {"replicated": "holds", "not separated": "is not separated",
             "contradicts": "is contradicted"}
    step_text = "" if dyna_step is None else (
        f"; its wall time per simulator step is {dyna_step.text(2)} times Q-learning's "
        f"({claim[dyna_step.verdict(1.0, side=1)]} per step: planning is an extra burden)")
    total_text = "" if dyna_total is None else (
        f" For the same number of episodes its total wall time is {dyna_total.text(2)} times "
        "Q-learning's: its episodes become short sooner.")
    trq_seconds = _table_timing(data_dir, "table_4_7_taxi", "TRQ-learning",
                                "wall_time_to_optimal_s")
    dyna_seconds = _table_timing(data_dir, "table_4_7_taxi", "Dyna-Q", "wall_time_to_optimal_s")
    seconds = "" if math.isnan(trq_seconds) or math.isnan(dyna_seconds) else \
        f" and {number(trq_seconds, 2)} s of wall time against {number(dyna_seconds, 2)} s"
    fewer = dyna.sim_steps_to_optimal / trq.sim_steps_to_optimal
    return (
        f"**Dyna-Q: \"no reduction of system calls\" (§4.7): {dyna_verdict}.** Dyna-Q calls "
        f"the simulator at every step and does {number(updates, 0)}× more Q-table updates per "
        f"step{step_text}. Planning makes it reach the optimal policy in {_episodes(dyna)} "
        f"episodes instead of {_episodes(q)}, so up to that point it needs "
        f"{dyna_calls.text(2)} times Q-learning's simulator calls ({_fewer(dyna_calls.ours)}), "
        "against \"does not reduce the computational cost relative to Q-learning\" (§4.7)."
        f"{total_text} TRQ still needs {number(fewer, 0)}× fewer simulator calls than Dyna-Q "
        f"to reach the optimal policy ({_int(trq.sim_steps_to_optimal)} against "
        f"{_int(dyna.sim_steps_to_optimal)}){seconds}; the more expensive the simulator, the "
        "larger TRQ's advantage.")


def _cliff_text(cliff: pd.DataFrame, values: pd.DataFrame) -> str:
    reached = all(cliff.seeds_reaching_optimal == cliff.n_seeds)
    episodes = ", ".join(f"{name} after {number(row.episodes_to_optimal, 0)}"
                         for name, row in cliff.iterrows())
    states = ", ".join(f"{name} {interval(row.greedy_optimal_state_fraction, row.greedy_optimal_state_fraction_ci_low, row.greedy_optimal_state_fraction_ci_high, 1, 100, '%')}"  # noqa: E501
                       for name, row in values.iterrows())
    errors = ", ".join(f"{name} {row.max_abs_value_error:.2g}"
                       for name, row in values.iterrows())
    return (f"**Convergence (CliffWalking).** {'All three reach' if reached else 'Not every seed reaches'} "  # noqa: E501
            f"the optimal greedy policy from the start state (mean episodes: {episodes}). The "
            f"share of the states that can be occupied where the greedy action is optimal: "
            f"{states}. The largest gap between the learned values and V*: {errors}; where "
            "it is large it lies in the rarely visited top-left corner, where ε-greedy "
            "exploration has not propagated the values yet, while Dyna-Q's planning keeps "
            "replaying stored transitions.")


def headline(data_dir=DATA, profile: str = "quick") -> str | None:
    """README's chapter 4 sentence: TRQ-learning's and Dyna-Q's simulator calls to the optimal
    policy on Taxi as shares of Q-learning's, with the verdict on §4.7's Dyna-Q claim."""
    results = Results(data_dir, profile)
    trq = results.get("sec_4_7", "taxi_trq_over_q_sim_steps_to_optimal")
    dyna = results.get("sec_4_7", "taxi_dyna_over_q_sim_steps_to_optimal")
    if trq is None or dyna is None:
        return None
    claim = "unlike" if dyna.verdict(1.0) == "contradicts" else "as"
    return (f"**Chapter 4.** TRQ-learning needs about {number(trq.ours, 0, 100)} % of "
            "Q-learning's simulator calls to reach the optimal policy on Taxi; Dyna-Q cuts "
            f"them too (to {number(dyna.ours, 0, 100)} %), {claim} the thesis's claim.")


__all__ = ["headline", "rl_algorithms_commentary"]
