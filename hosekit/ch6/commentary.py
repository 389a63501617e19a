"""The commentaries of the chapter 6 notebooks, rendered from their tables in ``data/``.

:func:`future_work_commentary` (``ch6_future_work``: learn on the simple hose, refine on GEDS)
reads ``ch6_agreement``, ``ch6_ceiling``, ``ch6_transfer``, ``ch6_reach`` and their two-robot
tables, with the wall times of ``timings.csv``; :func:`deep_rl_commentary` (``ch6_deep_rl``)
joins :func:`hosekit.ch6.deep.comparison_text` and :func:`~hosekit.ch6.deep.long_team_text`
with the two-robot verdict. :func:`layered_headline` and :func:`deep_headline` are README's
sentences.
"""

from __future__ import annotations

import math

import pandas as pd

from hosekit.report import (
    REPO_ROOT,
    TIMINGS_FILE,
    commentary,
    count,
    interval,
    number,
    read_table,
)

DATA = REPO_ROOT / "data"
PROTOCOLS = ("geds", "simple_only", "simple_then_trq", "simple_then_q")
"""The four transfer protocols (a)–(d), in the order the commentary names them."""
TABLES = ("ch6_agreement", "ch6_ceiling", "ch6_transfer", "ch6_reach",
          "ch6_transfer_two_robots", "ch6_reach_two_robots")


def _success(row) -> str:
    return interval(row.success, row.success_low, row.success_high, 1, 100, "%")


def _steps(row) -> str:
    return f"{number(row.geds_steps, 0)} GEDS training steps"


def _runs(frame: pd.DataFrame, reading: str, cell: float) -> dict:
    part = frame[(frame.reading == reading) & (frame.cell_size == cell)]
    return {row.protocol: row for row in part.itertuples()}


def _above(layered, baseline) -> str:
    """Where a layered run's success lies against the baseline (a)'s interval, and whether
    the two intervals are separated."""
    if layered.success > baseline.success_high:
        where = "its mean above (a)'s interval"
    elif layered.success < baseline.success_low:
        where = "its mean below (a)'s interval"
    else:
        where = "its mean inside (a)'s interval"
    overlap = layered.success_low <= baseline.success_high and \
        baseline.success_low <= layered.success_high
    return where + (", the intervals overlapping: not separated" if overlap else
                    ", the intervals apart: separated")


def _protocols(runs: dict) -> str:
    letters = dict(zip(PROTOCOLS, "abcd", strict=True))
    parts = []
    for protocol in PROTOCOLS:
        row = runs.get(protocol)
        if row is None:
            continue
        steps = "no GEDS step" if row.geds_steps == 0 else _steps(row)
        parts.append(f"({letters[protocol]}) {_success(row)} with {steps}")
    return "; ".join(parts)


def _transfer(summary: pd.DataFrame, reading: str, cell: float) -> str:
    runs = _runs(summary, reading, cell)
    if "geds" not in runs or "simple_then_trq" not in runs:
        return ""
    a, c = runs["geds"], runs["simple_then_trq"]
    points = 100 * (c.success - a.success)
    fewer = "less" if c.geds_steps < a.geds_steps else "more"
    return (f"**Transfer, {reading} reading, {cell:g} m** (GEDS validation success): "
            f"{_protocols(runs)}. The layered protocol (c) ends "
            f"{number(abs(points), 0)} points {'above' if points >= 0 else 'below'} the "
            f"baseline, {_above(c, a)}, calling GEDS {fewer} often.")


def _agreement(agreement: pd.DataFrame, ceilings: pd.DataFrame) -> str:
    def span(column):
        low, high = agreement[column].min(), agreement[column].max()
        return f"{number(low, 0, 100)}–{number(high, 0, 100)} %"

    parts = []
    for reading, part in ceilings.groupby("reading"):
        models = {r.hose_model: r for r in part.itertuples()}
        text = ", ".join(f"{number(r.ceiling.min(), 1, 100)}"
                         + (f"–{number(r.ceiling.max(), 1, 100)}"
                            if r.ceiling.max() != r.ceiling.min() else "")
                         + f" % ({model})" for model, r in
                         ((m, part[part.hose_model == m]) for m in models))
        parts.append(f"{text} under the {reading} reading")
    return (f"**Model agreement** (table above, {agreement.n_configurations.iloc[0]:.0f} "
            "configurations per reading and cell size): the same next tabular state on "
            f"{span('same_state')} of the steps of random walks, the same outcome class on "
            f"{span('same_outcome')}; the table of disagreements above says which. Ceilings "
            f"({ceilings.n_configurations.iloc[0]:.0f} configurations): " + "; ".join(parts)
            + ".")


def _timing(data_dir, table: str, row: str, column: str = "train_time_s") -> float:
    try:
        frame = pd.read_csv(f"{data_dir}/{TIMINGS_FILE}", dtype=object)
    except FileNotFoundError:
        return math.nan
    hit = frame[(frame.table == table) & (frame.row == row) & (frame.column == column)]
    return float(hit.value.iloc[0]) if len(hit) and pd.notna(hit.value.iloc[0]) else math.nan


def _reach(reach: pd.DataFrame, data_dir) -> str:
    parts = []
    for (reading, cell), part in reach.groupby(["reading", "cell_size"], sort=False):
        rows = {r.protocol: r for r in part.itertuples()}
        a = rows.get("geds")
        if a is None:
            continue
        chain = [p for p in PROTOCOLS[1:] if p in rows and rows[p].geds_steps == 0
                 and rows[p].seeds_reaching == rows[p].n_seeds]
        text = (f"{reading} reading at {cell:g} m: the baseline needs "
                f"{interval(a.geds_steps, a.geds_steps_low, a.geds_steps_high, 0)} GEDS steps "
                f"to reach {number(a.level, 1, 100)} %")
        others = [f"{interval(rows[p].geds_steps, rows[p].geds_steps_low, rows[p].geds_steps_high, 0)} for {p}"  # noqa: E501
                  for p in ("simple_then_trq", "simple_then_q") if p in rows and p not in chain]
        if others:
            text += " against " + ", ".join(others)
        if chain:
            text += (f"; {', '.join(chain)} are above it before their first GEDS step in every "
                     "seed")
        parts.append(text)
    a_time = _timing(data_dir, "ch6_reach", "thesis|0.5|geds")
    c_time = _timing(data_dir, "ch6_reach", "thesis|0.5|simple_then_trq")
    wall = "" if math.isnan(a_time) or math.isnan(c_time) else (
        f" In wall time the saving is not established: in this run the baseline reached the "
        f"level after {number(a_time, 2)} s of training at 0.5 m (thesis reading, "
        f"`data/timings.csv`) and (c) after {number(c_time, 2)} s, a second or less on a "
        "shared machine, while TRQ-learning on GEDS is served by its cache on most steps "
        "anyway.")
    return ("**How much faster?** The level compared is 90 % of the baseline's final success "
            "(table `ch6_reach`). " + "; ".join(parts) + "." + wall)


def _team(team: pd.DataFrame, team_reach: pd.DataFrame) -> str:
    runs = _runs(team, "thesis", 0.5)
    if "geds" not in runs:
        return ""
    a = runs["geds"]
    layered = [runs[p] for p in ("simple_then_trq", "simple_then_q") if p in runs]
    reach = {r.protocol: r for r in team_reach.itertuples()}
    base = reach.get("geds")
    reach_text = "" if base is None else (
        f"; the level (90 % of (a)'s success, {number(base.level, 1, 100)} %) is reached by "
        f"{base.seeds_reaching:.0f} of (a)'s {base.n_seeds:.0f} seeds")
    return (f"**Two robots, thesis reading, 0.5 m** (table `ch6_transfer_two_robots`, "
            f"{a.n_seeds:.0f} seeds): {_protocols(runs)}. The layered runs end "
            + " and ".join(f"{number(100 * (r.success - a.success), 0, signed=True)} points "
                           f"from the baseline ({_above(r, a)})" for r in layered)
            + f"{reach_text}. All of it is far below the thesis's \"almost 90 %\" (#210, TRQ).")


def future_work_commentary(data_dir=DATA, profile: str = "quick"):
    """The ``ch6_future_work`` commentary from ``data_dir``'s tables: the two models'
    agreement and ceilings, the four transfer protocols per reading and cell size with their
    intervals, the two-robot transfer, and what each protocol spent to reach 90 % of the
    baseline's success."""
    frames = {name: read_table(data_dir, name) for name in TABLES}
    if any(frame is None for frame in frames.values()):
        return commentary("_The commentary appears once the notebook has written its tables._")
    summary = frames["ch6_transfer"]
    n = int(summary.n_seeds.iloc[0])
    bullets = [_agreement(frames["ch6_agreement"], frames["ch6_ceiling"])]
    for reading in ("thesis", "physical"):
        for cell in sorted(summary.cell_size.unique(), reverse=True):
            bullets.append(_transfer(summary, reading, cell))
    bullets += [_team(frames["ch6_transfer_two_robots"], frames["ch6_reach_two_robots"]),
                _reach(frames["ch6_reach"], data_dir)]
    return commentary(f"Intervals are 95 % over the {count(n, 'seed')} of each protocol, "
                      f"reading and cell size (profile `{profile}`).", bullets)


# --- deep RL and README's sentences --------------------------------------------------------------

def deep_rl_commentary(summary: pd.DataFrame, refs: dict | None, curves: pd.DataFrame | None,
                       data_dir=DATA):
    """The ``ch6_deep_rl`` commentary: :func:`~hosekit.ch6.deep.comparison_text` and the long
    run's sentence, then whether any agent learns the two-robot task (success above 90 % of
    the thesis's "almost 90 %")."""
    from hosekit.ch6 import deep  # the deep-RL module only where its text is wanted

    team = summary[summary.n_robots == 2]
    best = team.loc[team.success.idxmax()] if len(team) else None
    verdict = None if best is None else (
        f"The two-robot task is {'not ' if best.success_high < 0.5 else ''}learnt by the "
        f"agents at this budget: the best, {deep.LABELS[best.algorithm]} on "
        f"{deep.LABELS[best.observation]}, reaches {_success(best)}.")
    return commentary(deep.comparison_text(summary, refs, curves),
                      deep.long_team_text(data_dir, summary), verdict)


def layered_headline(data_dir=DATA) -> str | None:
    """README's chapter 6 sentence: layered learning against GEDS alone (one robot, thesis
    reading, 0.5 m) and its GEDS calls."""
    summary = read_table(data_dir, "ch6_transfer")
    if summary is None:
        return None
    runs = _runs(summary, "thesis", 0.5)
    if "geds" not in runs or "simple_then_trq" not in runs:
        return None
    a, c = runs["geds"], runs["simple_then_trq"]
    calls = "fewer" if c.geds_steps < a.geds_steps else "more"
    overlap = c.success_low <= a.success_high and a.success_low <= c.success_high
    return (f"**Chapter 6 (future work, ours).** Learning on a simple hose, then on GEDS, "
            f"reaches {number(c.success, 0, 100)} % against {number(a.success, 0, 100)} % on "
            f"GEDS alone (one robot, thesis reading, 0.5 m; "
            f"{'not separated: the intervals overlap' if overlap else 'the intervals apart'}) "
            "with {calls} GEDS calls; a wall-time saving is not established.".replace(
                "{calls}", calls))


def _still_rising(curves: pd.DataFrame) -> bool:
    """Whether a seed-mean learning curve (success against ``env_steps``) rises at its end."""
    mean = curves.groupby("env_steps").success.mean()
    return len(mean) >= 2 and mean.iloc[-1] > mean.iloc[-2]


def deep_headline(data_dir=DATA) -> str | None:
    """README's deep-RL sentence, from ``ch6_deep_rl.csv`` (and its curves and long run)."""
    from hosekit.ch6 import deep

    summary = read_table(data_dir, "ch6_deep_rl")
    if summary is None:
        return None
    rows = {(r.n_robots, r.reading, r.algorithm, r.observation): r
            for r in summary.itertuples()}

    def get(robots, reading, algorithm, observation):
        return rows.get((robots, reading, algorithm, observation))

    ppo, dqn = get(1, "thesis", "ppo", "hose"), get(1, "thesis", "dqn", "onehot")
    trq = get(1, "thesis", "trq", "tabular")
    if ppo is None or dqn is None or trq is None:
        return None
    text = (f"**Beyond the thesis: deep RL (ours, optional extra).** With "
            f"{number(dqn.env_steps, 0)} environment steps (each a simulator call), PPO on the "
            f"hose observation reaches {number(ppo.success, 0, 100)} % and DQN on X(1) one-hot "
            f"{number(dqn.success, 0, 100)} % (one robot, thesis reading). TRQ-learning, "
            f"allowed as many calls, reaches {number(trq.success, 0, 100)} % after "
            f"{number(trq.episodes, 0)} episodes but only {number(trq.env_steps, 0)} calls (its "
            f"cache answers the rest of its {number(trq.agent_steps, 0)} steps).")
    ppo_p, trq_p = get(1, "physical", "ppo", "hose"), get(1, "physical", "trq", "tabular")
    if ppo_p is not None and trq_p is not None:
        text += (f" Under the physical reading PPO on the hose reaches "
                 f"{number(ppo_p.success, 0, 100)} % against TRQ's "
                 f"{number(trq_p.success, 0, 100)} %.")
    team = summary[summary.n_robots == 2]
    if len(team):
        ppo_t, trq_t = get(2, "thesis", "ppo", "hose"), get(2, "thesis", "trq", "tabular")
        if ppo_t is not None and trq_t is not None:
            learns = "Some agent learns" if team.success.max() >= 0.5 else "No agent learns"
            text += (f" {learns} the two-robot task at this budget (best "
                     f"{number(team.success.max(), 0, 100)} %; PPO on the hose "
                     f"{number(ppo_t.success, 0, 100)} %, TRQ {number(trq_t.success, 0, 100)} %)")
        long = read_table(data_dir, deep.LONG_TABLE)
        if long is not None and len(long):
            row = long.iloc[0]
            curve = read_table(data_dir, f"{deep.LONG_TABLE}_curves")
            rising = curve is not None and _still_rising(curve)
            text += (f"; at {number(row.env_steps / ppo.env_steps, 0)} times the steps PPO on "
                     f"the hose reaches {interval(row.success, row.success_low, row.success_high, 0, 100, '%')}"  # noqa: E501
                     f"{', its curve still rising' if rising else ''}")
        text += "."
    return text


__all__ = ["PROTOCOLS", "TABLES", "deep_headline", "deep_rl_commentary",
           "future_work_commentary", "layered_headline"]
