"""Chapter 5's headline sentences, rendered from ``data/`` for README's "What replicates" block.

:func:`single_robot_headline` (Table 5.3, §5.3–5.7) and :func:`two_robots_headline` (Fig. 5.20,
§5.8–5.9) read the rows of ``replication.csv`` and the notebooks' tables, so a rerun at another
seed or profile restates them. The thesis's numbers (Table 5.3's 73 / 79 / 92 %, Fig. 5.20's
"almost 90 %") come from the rows' ``thesis`` column.
"""

from __future__ import annotations

import math

import pandas as pd

from hosekit.report import (
    REPO_ROOT,
    Results,
    commentary,
    commentary_text,
    count,
    interval,
    number,
    read_table,
    scientific,
)

DATA = REPO_ROOT / "data"
ROWS = (("X0", "Q-learning"), ("X1", "TRQ-learning"), ("X2", "TRQ-learning"))
"""Table 5.3's three rows: state model and the thesis's algorithm for it."""
_T = " [thesis reading]"


def _item(model: str, algorithm: str) -> str:
    return f"Table 5.3 ({model}, {algorithm})"


def _rates(results: Results, quantity: str, digits: int = 0, find=None) -> str | None:
    """The three rows' ``quantity`` as "55 / 77 / 75" (None if one is missing); ``find``
    (default ``Results.get``) looks a row up from ``(results, item, quantity)``."""
    find = find or (lambda found_in, item, name: found_in.get(item, name))
    found = [find(results, _item(*row), quantity) for row in ROWS]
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
    ceiling = _rates(quick, f"{STATIONARY}, 0.5 m (%){_T}", find=policy_row)
    if ceiling is not None:
        text += (f" The empirical MDP's stationary policy over X (an estimate, not a bound) "
                 f"succeeds in {ceiling} %.")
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
        text += (" Under the physical reading no policy can do better in the simulator than "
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


# --- the single-robot notebook's commentary (ch5_single_robot) ------------------------------

POLICY_PREFIXES = ("empirical-MDP policy (not a bound):", "tabular ceiling estimate:")
"""The two names a replication row of the empirical MDP's policy may carry before its
quantity: the tables call it an estimate, never a bound (learned agents beat it)."""
STATIONARY = "success of its stationary policy over X (a Q-table's kind)"
STEPS_TO_GO = "success of the empirical MDP's policy over X, steps-to-go indexed"


def policy_row(results: Results, item: str, tail: str):
    """The replication row of the empirical MDP's policy whose quantity is ``<prefix> <tail>``
    under either of :data:`POLICY_PREFIXES` (None if neither is stored)."""
    for prefix in POLICY_PREFIXES:
        row = results.get(item, f"{prefix} {tail}")
        if row is not None:
            return row
    return None


CHANGES = {
    "random_ties": "ties broken at random", "unseen_random": "a random action in unseen states",
    "step_limit": "a 20-step test limit", "q_init_pessimistic": "Q initialised at −1",
    "q_init_optimistic": "Q initialised at +1", "no_cache": "the other algorithm on the same "
    "episodes", "alpha": "α = 0.1", "more_training": "four times the training",
}
"""The one-change runs of ``ch5_inconclusive_causes.csv`` in words."""


def _pct(value, digits: int = 1) -> str:
    return number(value, digits, 100)


def _span(values, digits: int = 0, scale: float = 100) -> str:
    """``low–high`` of ``values`` (one number where they agree at ``digits``)."""
    low, high = number(min(values), digits, scale), number(max(values), digits, scale)
    return low if low == high else f"{low}–{high}"


def _rate_split(row, prefix: str = "", digits: int = 1) -> str:
    """success / failure / inconclusive of a table row, in %."""
    return " / ".join(_pct(getattr(row, f"{prefix}{rate}"), digits)
                      for rate in ("success", "failure", "inconclusive"))


def _ci(row, column: str = "success", digits: int = 1, scale: float = 100,
        signed: bool = False, unit: str = "") -> str:
    return interval(getattr(row, column), getattr(row, f"{column}_low"),
                    getattr(row, f"{column}_high"), digits, scale, unit, signed)


def _rows(frame, **where):
    for key, value in where.items():
        frame = frame[frame[key] == value]
    return frame


def _one(frame, **where):
    part = _rows(frame, **where)
    return next(part.itertuples()) if len(part) else None


def _thesis_split(row) -> str:
    return " / ".join(number(100 * getattr(row, f"thesis_{rate}"), 1).removesuffix(".0")
                      for rate in ("success", "failure", "inconclusive"))


def _split_distance(row) -> float:
    """How far a run's success / failure / inconclusive split lies from the thesis's."""
    return sum(abs(getattr(row, rate) - getattr(row, f"thesis_{rate}"))
               for rate in ("success", "failure", "inconclusive"))


def _state_verdict(policy, base) -> str:
    """Whether the empirical MDP's stationary policy over X comes within 5 points of the
    thesis's success (then the state is not what holds the learner back)."""
    near = policy.stationary_success_high >= base.thesis_success - 0.05
    return "Not the state" if near else "The state may be the limit"


def _causes_intro(causes) -> str:
    unchanged = causes[causes.counterfactual == "unchanged"]
    limit = causes[causes.counterfactual == "step_limit"]
    return (f"**The two misses of Table 5.3, cause by cause** (thesis reading; success / "
            "failure / inconclusive in %; each cause is a run with that one thing changed, "
            f"`ch5_inconclusive_causes.csv`, {count(unchanged.n_seeds.iloc[0], 'seed')} paired "
            "with the unchanged run; the empirical MDP's policy (an estimate, not a bound) is "
            "`ch5_tabular_ceiling_thesis.csv`). Our episodes do not fail where the thesis's "
            "fail; they loop: doubling the test's step limit resolves "
            f"{_span(-limit.inconclusive_change, 1)} points of the inconclusive episodes, and "
            f"{_span(unchanged.revisit_share, 0)} % of them revisit a state.")


def _change(causes, model: str, name: str, column: str = "inconclusive_change",
            signed: bool = True) -> str:
    row = _one(causes, state_model=model, counterfactual=name)
    return number(getattr(row, column), 1, 100, signed) if row is not None else "–"


def _x0_causes(causes, tabular, scale) -> str | None:
    c = {r.counterfactual: r for r in _rows(causes, state_model="X0").itertuples()}
    policy = _one(tabular, state_model="X0")
    if "unchanged" not in c or policy is None:
        return None
    base, more, alpha, model = c["unchanged"], c.get("more_training"), c.get("alpha"), \
        c.get("no_cache")
    text = (f"*X(0), Q-learning: {_rate_split(base)} against {_thesis_split(base)}.* "
            f"**{_state_verdict(policy, base)}:** a stationary policy over X(0) from the "
            "empirical MDP (an "
            f"estimate, not a bound) succeeds in {_ci(policy, 'stationary_success', unit='%')} of "
            f"{number(policy.n_test, 0)} fresh configurations (its steps-to-go version "
            f"{_pct(policy.success)} %), "
            f"{'above' if policy.stationary_success > base.thesis_success else 'below'} "
            f"the thesis's {number(100 * base.thesis_success, 0)} %.")
    if more is not None:
        text += (f" **Not training length:** four times the episodes give "
                 f"{number(more.success_change, 1, 100, True)} points ({_pct(more.success)} %, "
                 "the inconclusive change "
                 f"{_ci(more, 'inconclusive_change', signed=True)})")
        x0 = _one(scale, state_model="X0")
        if x0 is not None:
            text += (f", and {number(x0.episodes / 1e6, 0)} million episodes give "
                     f"{_pct(x0.success)} % (thesis-scale run below)")
        text += "."
    small = [f"{_change(causes, 'X0', k)}" for k in ("random_ties", "unseen_random")]
    inits = " / ".join(_change(causes, "X0", k) for k in ("q_init_pessimistic",
                                                          "q_init_optimistic"))
    text += (f" **Not ties, unseen states, the Q-table's start or the step limit** "
             f"({small[0]}, {small[1]}, {inits} and {_change(causes, 'X0', 'step_limit')} "
             "points of inconclusive).")
    if alpha is not None and model is not None:
        text += (f" **The update α = 1 is the cause:** α = 0.1 gives {_rate_split(alpha)} "
                 f"({number(alpha.success_change, 1, 100, True)} points of success), and TRQ's "
                 f"frozen model on the same episodes {_rate_split(model)}")
        closest = min(c.values(), key=_split_distance)
        if closest is model:
            text += ", the closest of all our X(0) runs to the thesis's split"
        text += "."
    text += (f" In {_pct(base.positive_inconclusive_share)} % of the looping episodes every "
             "state on the loop has a positive best Q value: with α = 1 each Q(s, a) is the "
             "latest sample from some hose shape, so the table promises a way to the goal the "
             "present hose does not give.")
    best = max(c.values(), key=lambda r: r.success)
    if best.success >= base.thesis_success:
        text += (" Under the thesis's rules the thesis's "
                 f"{number(100 * base.thesis_success, 0)} % is reached by a tabular learner "
                 f"({CHANGES.get(best.counterfactual, best.counterfactual)}: "
                 f"{_pct(best.success)} %), just not by α = 1 "
                 "Q-learning on our simulator at any length we ran.")
    return text


def _x2_causes(causes, tabular, long_causes, scale) -> str | None:
    c = {r.counterfactual: r for r in _rows(causes, state_model="X2").itertuples()}
    policy = _one(tabular, state_model="X2")
    if "unchanged" not in c or policy is None:
        return None
    base, ties = c["unchanged"], c["random_ties"]
    text = f"*X(2), TRQ: {_rate_split(base)} (quick)"
    first = _one(long_causes, rule="first_max") if long_causes is not None else None
    if first is not None:
        text += (f", {_rate_split(first)} at the thesis's "
                 f"{number(first.episodes / 1e6, 2)} million episodes")
    text += (f", against {_thesis_split(base)}.* **{_state_verdict(policy, base)}:** the "
             "stationary policy of "
             "the empirical MDP succeeds in "
             f"{_ci(policy, 'stationary_success', unit='%')} (steps-to-go "
             f"version {_pct(policy.success)} %). **Ties:** the greedy test takes the first "
             f"maximum (North first) in the {_pct(base.tied_step_share, 0)} % of its steps "
             "where several actions share the best Q value, a rule training (ε-greedy, random "
             "ties) never used; breaking ties at random changes the inconclusive episodes by "
             f"{_ci(ties, 'inconclusive_change', signed=True)} "
             f"points ({number(ties.success_change, 1, 100, True)} success, "
             f"{number(ties.failure_change, 1, 100, True)} failure).")
    others = ", ".join(f"{label} {_change(causes, 'X2', k)}" for k, label in (
        ("unseen_random", "a random action in never-seen states (it overlaps: an unseen row "
                          "is all ties)"),
        ("q_init_optimistic", "optimistic initialisation"),
        ("more_training", "four times the training (success "
                          f"{_change(causes, 'X2', 'more_training', 'success_change')})"),
        ("step_limit", "the step limit"),
        ("q_init_pessimistic", "pessimistic initialisation"), ("alpha", "α = 0.1")))
    text += f" The other changes of the inconclusive share: {others} points."
    largest = min((r for k, r in c.items() if k != "unchanged"),
                  key=lambda r: r.inconclusive_change)
    text += (" The largest single change of the inconclusive share: "
             f"{CHANGES.get(largest.counterfactual, largest.counterfactual)}.")
    model = c.get("no_cache")
    if model is not None:
        text += (" TRQ's cached transitions are where its *failures* come from (Q-learning on "
                 f"the same episodes fails {_pct(model.failure)} % against "
                 f"{_pct(base.failure)} %) but not its loops "
                 f"({_ci(model, 'inconclusive_change', signed=True)}).")
    least = min(r.inconclusive for r in c.values())
    if least > base.thesis_inconclusive + 0.05:
        text += (" At the quick size no single change reaches the thesis's split (the best "
                 f"leaves {_pct(least)} % inconclusive; the changes were not combined).")
    if long_causes is not None and first is not None:
        random = _one(long_causes, rule="random_ties")
        unseen = _one(long_causes, rule="unseen_random")
        if random is not None:
            text += (" **At the thesis's length, the tie rule:** the thesis-scale X(2) agent "
                     f"({number(first.episodes / 1e6, 2)} million episodes, "
                     f"{count(len(long_causes.seed.unique()), 'seed')}, "
                     "`ch5_inconclusive_causes_thesis_scale.csv`) gives "
                     f"{_rate_split(first)} with the first maximum and "
                     f"**{_rate_split(random)}** [{_pct(random.success_low)}, "
                     f"{_pct(random.success_high)}] with random ties on the same "
                     f"{number(random.n_validation, 0)} configurations, against the thesis's "
                     f"{_thesis_split(random)}: the loops go from {_pct(first.inconclusive)} to "
                     f"{_pct(random.inconclusive)} %, the failures to {_pct(random.failure)} % "
                     f"(the thesis's {number(100 * random.thesis_failure, 0)} %), and "
                     f"{number(100 * (random.thesis_success - random.success), 0)} points of "
                     "success remain")
            if unseen is not None:
                text += f" (a random action in unseen states: {_rate_split(unseen)})"
            text += "."
    return text


def _x1_causes(causes, measured) -> str | None:
    base = _one(causes, state_model="X1", counterfactual="unchanged")
    ties = _one(causes, state_model="X1", counterfactual="random_ties")
    if base is None:
        return None
    row = measured.get(_item("X1", "TRQ-learning"), "success rate (%)" + _T)
    shown = row.text(1) if row is not None else _pct(base.success)
    fits = row.verdict(float(row.thesis)) if row is not None else ""
    text = (f"*X(1), TRQ: {shown} against {number(100 * base.thesis_success, 0)}* — "
            f"{fits}, with a different split ({_pct(base.inconclusive)} % inconclusive against "
            f"{number(100 * base.thesis_inconclusive, 0)} %, {_pct(base.failure)} % failures "
            f"against {number(100 * base.thesis_failure, 0)} %)")
    if ties is not None:
        text += f"; random ties take it to {_rate_split(ties)}"
    return text + "."


def single_robot_causes(data_dir=DATA, profile: str = "quick") -> str | None:
    """The cause-by-cause bullets of Table 5.3's misses (thesis reading), from
    ``ch5_inconclusive_causes*.csv``, ``ch5_tabular_ceiling_thesis`` and ``ch5_thesis_scale``."""
    causes = read_table(data_dir, "ch5_inconclusive_causes")
    tabular = read_table(data_dir, "ch5_tabular_ceiling_thesis")
    if causes is None or tabular is None:
        return None
    scale = read_table(data_dir, "ch5_thesis_scale")
    scale = scale if scale is not None else causes.iloc[0:0].assign(state_model=[])
    long_causes = read_table(data_dir, "ch5_inconclusive_causes_thesis_scale")
    bullets = [_x0_causes(causes, tabular, scale), _x2_causes(causes, tabular, long_causes,
                                                              scale),
               _x1_causes(causes, Results(data_dir, profile)),
               "*The strain rule plays no part here:* the single robot drags its whole hose "
               "and never meets the strain guard in random steps under the thesis reading, "
               "and the quick Table 5.3 came out identical byte for byte when the thesis "
               "reading's strain failures became refusals."]
    return commentary_text(_causes_intro(causes), [b for b in bullets if b])


def _single_intro(data_dir, measured: Results) -> str | None:
    runs = read_table(data_dir, "table_5_3_thesis")
    sweep = read_table(data_dir, "ch5_reward_sweep_thesis")
    if runs is None:
        return None
    q, trq = _one(runs, algorithm="q_learning"), _one(runs, state_model="X1", algorithm="trq")
    text = (f"Numbers below are read from the tables in `data/` (the `{measured.profile}` runs "
            "of both readings unless a profile is named)")
    if q is not None and trq is not None:
        text += (f": {count(q.n_seeds, 'seed')} per Table 5.3 configuration, "
                 f"{number(1000 * q.episodes_k, 0)} training episodes for Q-learning "
                 f"and {number(1000 * trq.episodes_k, 0)} for TRQ-learning")
    design = read_table(data_dir, "table_5_2_thesis")
    if sweep is not None:
        text += f"; {count(sweep.n_seeds.max(), 'seed')} per sweep configuration"
        if design is not None:
            text += f" with {number(1000 * design.our_episodes_k.max(), 0)} episodes"
    text += "; 95 % intervals over seeds."
    ratios = (runs.thesis_episodes_k / runs.episodes_k).dropna()
    if len(ratios):
        text += (f" Table 5.3's runs are {_span(ratios, 0, 1)} times shorter than the "
                 "thesis's. Thesis values appear only in the `thesis` columns and in "
                 "`data/replication.csv`, where every chapter-5 quantity names its reading. "
                 "The quick profile draws the TRQ learning curves more sparsely than the thesis "
                 "and no curve where no figure shows one.")
    return text


def _policy_paragraph(data_dir, measured: Results) -> str | None:
    tables = {label: read_table(data_dir, f"ch5_tabular_ceiling_{label}")
              for label in ("thesis", "physical")}
    alpha = read_table(data_dir, "ch5_alpha_diagnostic_thesis")
    if any(t is None for t in tables.values()):
        return None
    thesis = tables["thesis"]
    x0 = _one(thesis, state_model="X0")
    text = ("The empirical MDP's policy (an estimate, not a bound: aliasing makes the process "
            "over X non-Markov)")
    small = _one(alpha, alpha=0.1) if alpha is not None else None
    if small is not None:
        beats = small.success > x0.stationary_success
        text += (f": α = 0.1 Q-learning on X(0) {'beats' if beats else 'stays under'} its "
                 f"stationary estimate ({_pct(small.success)} against "
                 f"{_pct(x0.stationary_success)} %), and")
    else:
        text += ":"
    split = {label: " / ".join(_pct(r.success) for r in t.sort_values("state_model")
                               .itertuples()) for label, t in tables.items()}
    aliased = {label: _span(t.aliased_share) for label, t in tables.items()}
    return text + (f" the steps-to-go version of that policy succeeds in {split['thesis']} % "
                   f"(thesis reading) and {split['physical']} % (physical) on X(0) / X(1) / "
                   f"X(2). {aliased['thesis']} % of the (state, action) pairs sampled twice or "
                   f"more led to different outcomes ({aliased['physical']} % under the "
                   "physical reading).")


def _reading_bullet(data_dir, measured: Results) -> str | None:
    thesis = measured.get(_item("X1", "TRQ-learning"), "success rate (%)" + _T)
    physical = measured.get(_item("X1", "TRQ-learning"), "success rate (%) [physical reading]")
    full = Results(data_dir, "full").get(_item("X1", "TRQ-learning"),
                                         "training episodes (thousands)" + _T)
    episodes = measured.get(_item("X1", "TRQ-learning"), "training episodes (thousands)" + _T)
    if thesis is None or physical is None or episodes is None:
        return None
    gaps = [abs(float(r.thesis) - r.ours) for r in (thesis, physical)]
    lead = "The reading explains most of the gap." if gaps[0] < gaps[1] / 2 else \
        "The reading moves the success."
    text = (f"**{lead}** Under the thesis's own rules (S_F of "
            "§5.3 only, no force limit) TRQ-learning on X(1) succeeds in "
            f"{thesis.text(1, unit='%')} against the thesis's {number(float(thesis.thesis), 0)} % "
            f"({thesis.verdict(float(thesis.thesis))}) after "
            f"{number(1000 * episodes.ours, 0)} episodes")
    if full is not None:
        text += f" (the thesis: {number(float(full.thesis) / 1000, 1)} million)"
    text += f". Under our physical reading the same run succeeds in {physical.text(0, unit='%')}"
    reasons = read_table(data_dir, "ch5_failure_reasons_physical")
    row = _one(reasons, state_model="X1", algorithm="trq") if reasons is not None else None
    if row is not None:
        force = reasons.loc[(reasons.state_model == "X1") & (reasons.algorithm == "trq")]
        force_limit = float(force["infeasible move (robot force above its limit)"].iloc[0])
        strain = float(force["infeasible move (hose strain above the solver's cap)"].iloc[0])
        text += (": the 10 N limit and the 20 % strain cap refuse moves in "
                 f"{_pct(force_limit + strain)} % of the validation episodes "
                 f"(`ch5_failure_reasons_physical.csv`: {_pct(force_limit)} % force limit, "
                 f"{_pct(strain)} % strain cap)")
    ceilings = read_table(data_dir, "ch5_ceiling_physical")
    if ceilings is not None:
        big, small = _one(ceilings, cell_size=0.5), _one(ceilings, cell_size=0.2)
        if big is not None and small is not None:
            text += (", and they lower the task's ceiling in the simulator itself to "
                     f"{_ci(big, 'ceiling', unit='%')} at 0.5 m ({_pct(small.ceiling)} % at 0.2 m, "
                     f"{_pct(small.unknown, 0)} % of those searches unsettled)")
    q_thesis = measured.get(_item("X0", "Q-learning"), "success rate (%)" + _T)
    q_physical = measured.get(_item("X0", "Q-learning"), "success rate (%) [physical reading]")
    text += "."
    if q_thesis is not None and q_physical is not None:
        text += (f" Our α = 1 Q-learning row moves from {number(q_physical.ours, 0)} % to "
                 f"{number(q_thesis.ours, 0)} % with the reading alone.")
    return text


def _share_values(measured: Results, reading: str) -> list[float]:
    found = [measured.get(_item(m, a), "success as a share of the task's ceiling (%) "
                          f"[{reading} reading]") for m, a in ROWS + (("X0", "TRQ-learning"),)]
    return [r.ours for r in found if r is not None]


def _share_span(measured: Results, reading: str) -> str | None:
    found = _share_values(measured, reading)
    return _span(found, 0, 1) if found else None


def _ceiling_bullet(data_dir, measured: Results) -> str | None:
    ceilings = read_table(data_dir, "ch5_ceiling_thesis")
    if ceilings is None:
        return None
    big = _one(ceilings, cell_size=0.5)
    spans = {r: _share_span(measured, r) for r in ("thesis", "physical")}
    solved_all = (ceilings.ceiling == 1.0).all()
    best_row = max(_share_values(measured, "thesis"), default=math.nan)
    limit = "is not the limit" if big.ceiling - best_row / 100 > 0.1 else "is close to the rows"
    text = (f"**The task's ceiling in the simulator {limit} under the thesis "
            f"reading**: some action sequence solves {_ci(big, 'ceiling', unit='%')} of "
            f"{number(big.n_configurations, 0)} configurations at 0.5 m"
            + (" and every one at both cell sizes" if solved_all else "")
            + ", because without a force limit the robot may stretch the hose as far as the "
            "physics gives.")
    if spans["thesis"] and spans["physical"]:
        text += (f" Table 5.3's rows reach {spans['thesis']} % of that ceiling, "
                 f"{spans['physical']} % "
                 "of the physical one.")
    return text


def _halves(curve) -> tuple[float, float]:
    half = len(curve) // 2
    return curve.success.iloc[:half].mean(), curve.success.iloc[half:].mean()


def _scale_run(scale, curves, model: str, algorithm: str) -> str | None:
    run = _one(scale, state_model=model, algorithm=algorithm)
    if run is None:
        return None
    curve = _rows(curves, state_model=model, algorithm=algorithm).sort_values("episodes") \
        if curves is not None else None
    text = (f"{number(run.episodes / 1e6, 2)} million episodes: {_ci(run, unit='%')} on "
            f"{number(run.n_validation, 0)} fresh episodes (thesis "
            f"{number(100 * run.thesis_success, 0)} %), in {number(run.train_time_s, 0)} s of "
            f"one core (thesis: {number(run.thesis_time_s, 0)} s) and "
            f"{number(run.env_steps, 0)} simulator calls")
    if curve is not None and len(curve) >= 2:
        first, second = _halves(curve)
        text += (f"; its curve stays at {_span(curve.success, 1)} % from "
                 f"{number(curve.episodes.iloc[0], 0)} episodes on "
                 f"({_pct(first)} % over the first half, {_pct(second)} % over the second)")
    return text


def _curve_rise(curves, model: str) -> float:
    """The second half's mean success minus the first half's on a thesis-scale curve."""
    if curves is None:
        return math.nan
    curve = _rows(curves, state_model=model).sort_values("episodes")
    first, second = _halves(curve) if len(curve) >= 2 else (math.nan, math.nan)
    return second - first


def _thesis_scale_text(data_dir, summary) -> str:
    """The thesis-scale runs of Table 5.3 (``ch5_thesis_scale*.csv``) in a few sentences."""
    text = ""
    scale = read_table(data_dir, "ch5_thesis_scale")
    curves = read_table(data_dir, "ch5_thesis_scale_curves")
    if scale is not None:
        parts = [(label, _scale_run(scale, curves, m, a)) for label, m, a in (
            ("TRQ on X(1)", "X1", "trq"), ("TRQ on X(2)", "X2", "trq"),
            ("Q-learning (α = 1) on X(0)", "X0", "q_learning"))]
        text += (" The thesis-scale runs (`ch5_thesis_scale*.csv`, profile `full`, thesis "
                 "reading, one seed each): " + "; ".join(f"{label} at {part}" for label, part
                                                         in parts if part) + ".")
        x1, x2 = _one(scale, state_model="X1"), _one(scale, state_model="X2")
        x0 = _one(scale, state_model="X0")
        x1_measured = _one(summary, state_model="X1", algorithm="trq")
        rise = {m: _curve_rise(curves, m) for m in ("X1", "X2")}
        if x1 is not None and x1_measured is not None:
            points = 100 * (x1.success - x1_measured.success)
            text += (f" X(1) ends {number(abs(points), 0)} points "
                     f"{'above' if points >= 0 else 'below'} its Table 5.3 run above, and its "
                     "curve moves "
                     f"{number(100 * rise['X1'], 1, signed=True)} points from its first half to "
                     "its second.")
        if x2 is not None:
            gap = 100 * (x2.thesis_success - x2.success)
            within = abs(100 * rise["X2"]) < gap / 4
            text += (f" X(2) stays {number(gap, 0)} points under the thesis, its curve moving "
                     f"{number(100 * rise['X2'], 1, signed=True)} points between its halves: "
                     + ("not a matter of training length within reach of this run; the "
                        "cause-by-cause runs above measure what the gap is made of." if within
                        else "longer training may close part of it."))
        if x1 is not None and x2 is not None:
            inside = x2.success_low <= x1.success <= x2.success_high and \
                x1.success_low <= x2.success <= x1.success_high
            apart = number(100 * abs(x2.success - x1.success), 1)
            text += (f" At the thesis's lengths X(2) ends {apart}"
                     f" points {'above' if x2.success >= x1.success else 'below'} X(1)"
                     f"{', inside both intervals' if inside else ''}; the thesis has "
                     f"{number(100 * (x2.thesis_success - x1.thesis_success), 0, signed=True)}."
                     " Q-learning's α = 1 update follows the latest noisy sample of an aliased "
                     "state, which longer training does not average out.")
        if x0 is not None:
            per_episode = x0.train_time_s / x0.episodes
            text += (f" Q-learning takes {number(1000 * per_episode, 2)} ms per training "
                     f"episode, so the thesis's {number(x0.thesis_episodes / 1e6, 0)} million "
                     f"would take about {number(per_episode * x0.thesis_episodes / 3600, 0)} "
                     "hours of one core.")
    return text


def _training_bullet(data_dir, measured: Results) -> str | None:
    q = measured.get(_item("X0", "Q-learning"), "success rate (%)" + _T)
    episodes = measured.get(_item("X0", "Q-learning"), "training episodes (thousands)" + _T)
    summary = read_table(data_dir, "table_5_3_summary_thesis")
    if q is None or episodes is None or summary is None:
        return None
    gap = float(q.thesis) - q.ours
    text = (f"**Training length and α**: X(0) with Q-learning stays {number(gap, 0)} points "
            f"under the thesis ({number(q.ours, 0)} against {number(float(q.thesis), 0)} %) "
            f"after {number(1000 * episodes.ours, 0)} of its "
            f"{number(float(episodes.thesis) / 1000, 0)} million episodes.")
    small = _one(summary, state_model="X0", algorithm="q_learning", alpha=0.1)
    if small is not None:
        text += (" With α = 0.1 (ours; the thesis assumes α = 1 because it assumes a "
                 f"deterministic world, §5.3) the same episodes give {_pct(small.success, 0)} %"
                 f", {'above' if small.success > float(q.thesis) / 100 else 'below'} the "
                 f"thesis's {number(float(q.thesis), 0)} % and "
                 f"{'above' if small.success > small.reference_success else 'below'} our "
                 f"reference controller ({_pct(small.reference_success, 0)} %)")
        points = []
        for label in ("thesis", "physical"):
            row = measured.get("our diagnostic: Q-learning step size", "success with alpha = 0.1 "
                            "minus alpha = 1, X0, reward 10, 0.5 m (percentage points) "
                            f"[{label} reading]")
            if row is not None:
                points.append(f"{row.text(1, signed=True)} points under the {label} reading "
                              f"({count(row.n_seeds, 'paired seed')})")
        text += (": " + ", ".join(points) if points else "") + "."
    return text + _thesis_scale_text(data_dir, summary)


def _aliasing_bullet(data_dir) -> str | None:
    tables = {label: read_table(data_dir, f"ch5_trq_determinism_{label}")
              for label in ("thesis", "physical")}
    summary = read_table(data_dir, "table_5_3_summary_thesis")
    reasons = read_table(data_dir, "ch5_failure_reasons_thesis")
    if any(t is None for t in tables.values()) or summary is None:
        return None
    mismatch = {label: _span(t.mismatch_fraction.dropna()) for label, t in tables.items()}
    thesis = tables["thesis"]
    x1, x2 = _one(thesis, state_model="X1"), _one(thesis, state_model="X2")
    s1 = _one(summary, state_model="X1", algorithm="trq")
    s2 = _one(summary, state_model="X2", algorithm="trq")
    text = ("**State aliasing**: the tabular state does not determine the hose, so TRQ's "
            "cached transitions disagree with a fresh simulation from another configuration of "
            f"the same state in {mismatch['thesis']} % of the re-simulated pairs under the "
            f"thesis reading and {mismatch['physical']} % under the physical one "
            "(`ch5_trq_determinism_*.csv`).")
    if None not in (x1, x2, s1, s2):
        beats = s2.success_low > s1.success_high
        text += (f" X(2) {'beats' if beats else 'does not beat'} X(1) here "
                 f"({_pct(s2.success, 0)} against {_pct(s1.success, 0)} %; the thesis: "
                 f"{_pct(s2.thesis_success, 0)} against {_pct(s1.thesis_success, 0)} %): "
                 f"{_pct(x2.unseen_decision_fraction)} % of its validation decisions fall in "
                 f"states training never saw (X(1): {_pct(x1.unseen_decision_fraction)} %) and "
                 "its cached transitions disagree "
                 f"{'more' if x2.mismatch_fraction > x1.mismatch_fraction else 'less'} often "
                 f"({_pct(x2.mismatch_fraction, 0)} against {_pct(x1.mismatch_fraction, 0)} %).")
    if reasons is not None:
        hit = reasons.set_index(["state_model", "algorithm"])["robot runs into the hose"]
        with_v = [hit.get((m, "trq")) for m in ("X1", "X2") if (m, "trq") in hit.index]
        if ("X0", "trq") in hit.index and with_v and hit[("X0", "trq")] > max(with_v):
            text += (" V by itself does its job (collisions with the hose: "
                     f"{_pct(hit[('X0', 'trq')], 0)} % of the X(0) TRQ validation episodes, "
                     f"{_span(with_v)} % with X(1)/X(2), thesis reading), but the saved "
                     "episodes end in the step limit "
                     f"({_span([s1.inconclusive, s2.inconclusive])} %) rather than at the goal.")
    return text


def _rank(measured: Results, code: int, reading: str):
    return measured.get("§5.7 reward systems", f"reward {code}: mean success rank of 9 systems "
                     f"(1 = best), over state models and cell sizes [{reading} reading]")


def _sweep_bullets(data_dir, measured: Results) -> list[str]:
    bullets = []
    ranks = {(code, r): _rank(measured, code, r) for code in (40, 50, 80, 90)
             for r in ("thesis", "physical")}
    if all(ranks.values()):
        def shown(code, reading):
            row = ranks[code, reading]
            return row.text(1)

        good = ranks[80, "thesis"].verdict(5.0, side=-1)
        bad = ranks[40, "thesis"].verdict(5.0, side=1)
        bullets.append(
            f"*Reward 90* (it pays +1000 for failing): mean success rank {shown(90, 'thesis')}"
            f" of 9 (thesis reading), {shown(90, 'physical')} (physical). *Reward 80*, the "
            f"thesis's best: {shown(80, 'thesis')} under the thesis reading (better than the "
            f"middle rank 5: {good}), {shown(80, 'physical')} under the physical one "
            f"({ranks[80, 'physical'].verdict(5.0, side=-1)}); *reward 50* "
            f"{shown(50, 'thesis')} and {shown(50, 'physical')}. *Reward 40*, bad in the "
            f"thesis: {shown(40, 'thesis')} under the thesis reading (worse than the middle: "
            f"{bad}), {shown(40, 'physical')} under the physical one "
            f"({ranks[40, 'physical'].verdict(5.0, side=1)}).")
    readings = read_table(data_dir, "ch5_reward_sweep_readings_thesis")
    returns = read_table(data_dir, "ch5_reward_returns")
    if readings is not None:
        rank = readings.set_index(["distance_reading", "reward_code"]).mean_rank
        best = {r: rank[r].nsmallest(2) for r in ("cells", "centimetres")}
        worst = [40, 60, 70, 90]
        text = (f"*With d in cells* (§5.6's discrete coordinates; "
                "`ch5_reward_sweep_readings_thesis.csv`) the two best systems are "
                f"{' and '.join(str(c) for c in best['cells'].index)} (mean rank "
                f"{' and '.join(number(v, 1) for v in best['cells'])}), with d in "
                f"centimetres {' and '.join(str(c) for c in best['centimetres'].index)} "
                f"({' and '.join(number(v, 1) for v in best['centimetres'])}); 40, 60, 70 and "
                f"90 rank {_span([rank['cells', c] for c in worst], 1, 1)} (cells) against "
                f"{_span([rank['centimetres', c] for c in worst], 1, 1)} (centimetres).")
        if returns is not None:
            single = returns[(returns.task == "single robot")
                             & returns.reward_code.isin([40, 60, 70])]
            top = single.groupby("distance_reading").inconclusive_max.max()
            text += (" The returns table (two-robot notebook, `ch5_reward_returns.csv`) says "
                     "why 40, 60 and 70 lose under every reading: their inconclusive reward "
                     f"is large (up to {number(top.get('centimetres'), 1)} in centimetres, "
                     f"{number(top.get('cells'), 1)} in cells), so cycling beats reaching the "
                     f"goal from {_span(single.stall_optimal)} % of the states.")
        bullets.append(text)
    step = [measured.get("§5.4 discretisation step", "success 0.5 m minus 0.2 m, same state model "
                      f"and reward, Q-learning (percentage points) [{r} reading]")
            for r in ("thesis", "physical")]
    if all(step):
        bullets.append(f"*0.5 m against 0.2 m*: {step[0].text(1, signed=True)} points (thesis "
                       f"reading, {step[0].verdict(side=1)}) and {step[1].text(1, signed=True)}"
                       f" (physical, {step[1].verdict(side=1)}), against the thesis's 15 of "
                       "18 cases; a short sweep cannot cover the 781,250 states of X(0) at "
                       "0.2 m.")
    q = [measured.get("§5.5/§5.7 V improves success", "success X1 minus X0, same reward, 0.5 m, "
                   f"Q-learning (percentage points) [{r} reading]") for r in ("thesis", "physical")]
    t = [measured.get("§5.5/§5.7 V improves success", "success X1 minus X0, TRQ-learning, reward "
                   f"10, 0.5 m, Table 5.3 runs (percentage points) [{r} reading]")
         for r in ("thesis", "physical")]
    if all(q) and all(t):
        bullets.append(
            f"*\"V improves success\"* with Q-learning over the nine rewards: X(1) − X(0) = "
            f"{q[0].text(1, signed=True)} points (thesis reading, {q[0].verdict(side=1)}) and "
            f"{q[1].text(1, signed=True)} (physical, {q[1].verdict(side=1)}); with TRQ and "
            f"Table 5.3's runs, {t[0].text(1, signed=True)} (thesis, {t[0].verdict(side=1)}) "
            f"and {t[1].text(1, signed=True)} (physical, {t[1].verdict(side=1)}). V multiplies "
            "the state space by 16, which short runs do not cover.")
    return bullets


def _trq_paragraph(data_dir, measured: Results) -> str | None:
    item, both = "§5.6 TRQ cheaper than Q-learning", ("thesis", "physical")
    cost = [measured.get(item, "simulator steps, TRQ / Q-learning, X0, reward 10, same episodes "
                      f"[{r} reading]") for r in both]
    gain = [measured.get(item, "success, TRQ minus Q-learning, X0, reward 10 (percentage points) "
                      f"[{r} reading]") for r in both]
    if not all(cost) or not all(gain):
        return None
    served = []
    for label in ("thesis", "physical"):
        table = read_table(data_dir, f"ch5_trq_determinism_{label}")
        if table is not None:
            served += list(table[table.algorithm == "trq"].cache_fraction)
    text = ("**TRQ-learning against Q-learning** (same X(0) task, same reading). TRQ calls the "
            f"simulator {number(cost[0].ours, 3)} (thesis reading) and {number(cost[1].ours, 3)}"
            " (physical) times as often")
    if served:
        text += f"; its cache serves {_span(served)} % of the steps"
    return text + (f"; and its success differs by {gain[0].text(1, signed=True)} points "
                   f"(thesis reading, {gain[0].verdict(side=1)}), {gain[1].text(1, signed=True)}"
                   f" (physical, {gain[1].verdict(side=1)}), a comparison the thesis does not "
                   "report. The α = 0.1 runs show why: Q-learning's α = 1 update on a state "
                   "that does not determine the hose follows the latest noisy sample, while "
                   "TRQ's frozen deterministic model settles.")


def _sensitivity_paragraph(data_dir) -> str | None:
    table = read_table(data_dir, "ch5_sensitivity_physical")
    if table is None:
        return None
    default = _one(table, robot_max_force=10.0, youngs_modulus=5e6)
    if default is None:
        return None
    others = [f"{_pct(r.success, 0)} % at {number(r.robot_max_force, 0)} N with "
              f"E = {number(r.youngs_modulus / 1e6, 0)} MPa" for r in table.itertuples()
              if r is not default and not (r.robot_max_force == 10.0
                                           and r.youngs_modulus == 5e6)]
    best = table.loc[table.success.idxmax()]
    closer = best.robot_max_force == table.robot_max_force.max() and \
        best.youngs_modulus == table.youngs_modulus.min()
    return ("**Our physical study** (physical reading only, TRQ on X(1), "
            f"{count(default.n_seeds, 'seed')}, `ch5_sensitivity_physical.csv`): "
            f"{interval(default.success, default.success_low, default.success_high, 0, 100, '%')} "
            f"with our defaults (10 N, E = 5 MPa); {'; '.join(others)}. The highest, "
            f"{_pct(best.success, 0)} %, is at {number(best.robot_max_force, 0)} N and "
            f"E = {number(best.youngs_modulus / 1e6, 0)} MPa"
            + (": the closer the physical task gets to the thesis reading (stronger robot, "
               "softer hose), the closer the success to the thesis's." if closer else "."))


CHOICES = (
    "**Our choices, again.** Fig. 5.10 shows the best Table 5.3 run. The `quick` sweep has "
    "three state models at 0.5 m (X(0), Xc, X(1)) and two at 0.2 m on three rewards (10, 50, "
    "90); XP, X(2), all nine rewards at 0.2 m and the α = 0.1 run on X(1) are in `full` only. "
    "Wall times are in `data/timings.csv` (they vary from run to run). `python -m hosekit.run "
    "--profile full --estimate` says what `full` would cost on this machine (docs/speed.md).")


def single_robot_intro(data_dir=DATA, profile: str = "quick"):
    """The commentary's opening: what the numbers below are, and Table 5.3's misses cause by
    cause (:func:`single_robot_causes`), as Markdown."""
    measured = Results(data_dir, profile)
    intro = _single_intro(data_dir, measured)
    if intro is None:
        return commentary("_The commentary appears once Table 5.3 has run._")
    return commentary(intro, single_robot_causes(data_dir, profile),
                      "**Table 5.3, row by row: where the gap goes** (success, %; ceiling = "
                      "configurations some action sequence solves in the simulator; reference "
                      "= our hand-written controller; read from "
                      "`data/table_5_3_summary_<reading>.csv` and "
                      "`data/ch5_tabular_ceiling_<reading>.csv`):")


def single_robot_commentary(data_dir=DATA, profile: str = "quick"):
    """The rest of the single-robot commentary (after the gap table), as Markdown: the
    empirical MDP's policy, the readings, the task's ceiling, training length and α, aliasing,
    the sweep, TRQ against Q-learning and the physical study."""
    measured = Results(data_dir, profile)
    if _single_intro(data_dir, measured) is None:
        return commentary("_The commentary appears once Table 5.3 has run._")
    bullets = [_reading_bullet(data_dir, measured), _ceiling_bullet(data_dir, measured),
               _training_bullet(data_dir, measured), _aliasing_bullet(data_dir)]
    return commentary(
        _policy_paragraph(data_dir, measured), [b for b in bullets if b],
        "**The sweep (Figs. 5.8–5.19, Q-learning).**", _sweep_bullets(data_dir, measured),
        _trq_paragraph(data_dir, measured), _sensitivity_paragraph(data_dir), CHOICES)


# --- the two-robot notebook's commentary (ch5_two_robots) ----------------------------------

_LONG = "success, TRQ, reward 210, 0.5 m, two robots"


def _fig(results: Results, quantity: str, reading: str = "thesis"):
    return results.get("fig_5_20", f"{quantity} [{reading} reading]")


def _team_intro(data_dir, profile: str) -> str | None:
    runs = read_table(data_dir, "ch5_two_robots_runs_thesis")
    if runs is None:
        return None
    two = runs[runs.n_robots == 2]
    episodes = two.groupby("cell_size").n_episodes.max()
    text = ("*(Numbers below are read from the tables in `data/`: the "
            f"`{profile}` runs of both "
            f"readings — {count(two.replicate.nunique(), 'seed')}, "
            f"{number(episodes.get(0.5), 0)} training episodes at 0.5 m and "
            f"{number(episodes.get(0.2), 0)} at 0.2 m, {number(two.n_validation.max(), 0)} "
            "fresh test episodes per run")
    ceiling = read_table(data_dir, "ch5_two_robots_ceiling_thesis")
    if ceiling is not None:
        n = ceiling[ceiling.hose_length == ceiling.hose_length.min()] \
            .set_index("cell_size").n_configurations
        text += (f"; the planner's ceilings from {number(n.get(0.5), 0)} (0.5 m) and "
                 f"{number(n.get(0.2), 0)} (0.2 m) fresh configurations")
    long_runs = read_table(data_dir, "ch5_two_robots_long")
    if long_runs is not None:
        text += (f" — and of the `full` records: the long runs, "
                 f"{number(long_runs.episodes.max(), 0)} episodes, "
                 f"{count(long_runs.seed.nunique(), 'seed')}, "
                 f"{number(long_runs.n_validation.max(), 0)} validation episodes each")
    full = read_table(data_dir, "ch5_two_robots_tabular_ceiling_full")
    if full is not None:
        text += (", and the empirical MDP's policy from "
                 f"{number(full.sample_episodes.iloc[0], 0)} random episodes")
    return text + ".)*"


def _headline_paragraph(data_dir, measured: Results) -> str | None:
    found = {reading: _fig(measured, _LONG, reading) for reading in ("thesis", "physical")}
    found = {reading: row for reading, row in found.items() if row is not None}
    if not found:
        return None
    shown = " and ".join(f"**{row.text(1, 100, '%')}** under the {reading} reading"
                         for reading, row in found.items())
    verdicts = ", ".join(f"{row.verdict(0.9, side=1)} under the {reading} reading"
                         for reading, row in found.items())
    text = ("**The headline against the thesis.** With TRQ-learning, #210 and 0.5 m cells the "
            f"thesis reaches almost 90 % success; we measure {shown} (against a claim of about "
            f"90 %: {verdicts}).")
    spans = []
    for reading in ("thesis", "physical"):
        table = read_table(data_dir, f"ch5_two_robots_{reading}")
        if table is not None and {0.2, 0.5} <= set(table.cell_size):
            by_cell = table.groupby("cell_size").success
            spans.append(f"{_span(by_cell.min()[[0.5]].tolist() + by_cell.max()[[0.5]].tolist())}"
                         f" % at 0.5 m and {_span([by_cell.min()[0.2], by_cell.max()[0.2]])} % "
                         f"at 0.2 m ({reading} reading)")
    if spans:
        text += (" Every reward system and both algorithms stay at " + "; ".join(spans)
                 + ", so the ranking claims can hardly be tested at this size")
    best = _fig(measured, "share of (cell, algorithm) combinations where 210 is best")
    worse = _fig(measured, "success of 220 minus mean of the other rewards, 0.5 m")
    if best is not None and worse is not None:
        text += (f"; #210 is the best system in {best.text(0, 100, '%')} of the (cell, "
                 "algorithm) combinations, and #220 minus the others is "
                 f"{worse.text(1, 100, signed=True)} points ({worse.verdict(side=-1)} as "
                 "worse)")
    return text + "."


def _long(full: Results, reading: str):
    return full.get("fig_5_20", f"{_LONG}, {reading}, after 256,000 episodes" + _T)


def _long_bullets(data_dir, measured: Results, full: Results) -> list[str]:
    long_runs = read_table(data_dir, "ch5_two_robots_long")
    curves = read_table(data_dir, "ch5_two_robots_long_curves")
    printed = _long(full, "d in centimetres, o(V) added as printed")
    centres = _long(full, "d in cell centres, o(V) added as printed")
    minus = _long(full, "d in centimetres, o(V) subtracted")
    minus_centres = _long(full, "d in cell centres, o(V) subtracted")
    reward_10 = full.get("fig_5_20", "success, TRQ, reward 10, 0.5 m, two robots, after "
                         "256,000 episodes" + _T)
    bullets = []
    if long_runs is None or printed is None or centres is None:
        return bullets
    runs = long_runs[(long_runs.reward_code == 210) & (long_runs.collision_sign > 0)
                     & (long_runs.distance_reading == "centimetres")]
    measured_runs = read_table(data_dir, "ch5_two_robots_runs_thesis")
    measured_episodes = measured_runs[(measured_runs.n_robots == 2)
                                & (measured_runs.cell_size == 0.5)].n_episodes.max() \
        if measured_runs is not None else math.nan
    longest = long_runs.episodes.max()
    measured_rate = _fig(measured, _LONG)
    direction = "worse" if measured_rate is not None and printed.ours < measured_rate.ours else \
        "better"
    text = (f"*Training length makes it {direction}: it is not coverage.* At "
            f"{number(longest, 0)} episodes ({number(longest / measured_episodes, 0)} times "
            f"the {measured.profile} run) #210 as printed gives "
            f"**{printed.text(1, 100, '%')}** with d in "
            f"centimetres and {centres.text(1, 100, '%')} with d between cell centres (§5.6's "
            "discrete coordinates)")
    if curves is not None:
        first = curves[(curves.reward_code == 210) & (curves.collision_sign > 0)
                       & (curves.distance_reading == "centimetres")]
        start = first[first.episodes == first.episodes.min()]
        text += (f", while the states met rise from about "
                 f"{number(round(start.states_visited.mean(), -2), 0)} to "
                 f"{number(round(runs.states_visited.mean(), -2), 0)} and the inconclusive test "
                 "episodes "
                 f"from {_span(start.inconclusive)} % to {_span(runs.inconclusive)} % "
                 "(the curve above)")
    bullets.append(text + ".")
    returns = read_table(data_dir, "ch5_reward_returns")
    if returns is not None and minus is not None and minus_centres is not None:
        team = returns[(returns.task == "two robots") & (returns.reward_code == 210)] \
            .set_index(["distance_reading", "collision_sign"]).stall_optimal
        text = ("*The reward as printed makes stalling pay.* From the formulas alone "
                "(`ch5_reward_returns.csv`, γ = 0.9): #210 with o(V) **added** as printed makes "
                "holding still until the step limit the best of stalling, walking to the goal "
                f"and failing from {_pct(team['centimetres', 1.0], 0)} % of the states with d "
                f"in centimetres and {_span([team['cells', 1.0], team['metres', 1.0]])} % with "
                "d in cells or metres; with o(V) **subtracted** (the penalty its name suggests) "
                f"{_pct(team['centimetres', -1.0], 1)} % and "
                f"{_span([team['cells', -1.0], team['metres', -1.0]])} %. The long runs: "
                f"subtracting o(V) gives **{minus.text(1, 100, '%')}** (centimetres) and "
                f"{minus_centres.text(1, 100, '%')} (cell centres) at "
                f"{number(longest, 0)} episodes, "
                f"{_span([minus.ours - printed.ours, minus_centres.ours - centres.ours])} "
                "points above the printed sign")
        if reward_10 is not None:
            text += (f"; reward #10 (±1 only, no inconclusive reward) "
                     f"**{reward_10.text(1, 100, '%')}**")
            if curves is not None:
                mean = curves[curves.reward_code == 10].groupby("episodes").success.mean()
                steps = [number(100 * d, 1, signed=True) for d in mean.diff().iloc[-3:]]
                text += (f" ({'still rising' if _rising(data_dir, 10) else 'levelled'}: "
                         f"{', '.join(steps)} points over the last three doublings)")
        readings = read_table(data_dir, "ch5_two_robots_reward_readings_thesis")
        if readings is not None:
            overlap = readings.success_low.max() <= readings.success_high.min()
            text += (f". At the {measured.profile} size the readings of #210 give "
                     f"{_span(readings.success)} %"
                     + (" with overlapping intervals" if overlap else "")
                     + ": the reading matters once training is long enough to learn what the "
                     "reward pays for. The cells reading of the distance alone "
                     f"{'does not help' if centres.ours <= printed.ours else 'helps'} "
                     f"({number(centres.ours, 1, 100)} % against "
                     f"{number(printed.ours, 1, 100)} %)")
        bullets.append(text + ".")
    return bullets


def _strain_bullet(data_dir) -> str | None:
    rules = read_table(data_dir, "ch5_two_robots_strain_rule_thesis")
    if rules is None:
        return None
    rule = {r.strain_rule: r for r in rules.itertuples()}
    failing, going, none, longer = (rule.get(k) for k in (
        "refused, episode fails", "refused, episode goes on", "no strain cap",
        "1.5 m hose, cap fails"))
    if None in (failing, going, none, longer):
        return None
    text = ("*Strain: the thesis's S_F has no strain failure.* When a move beyond the "
            "solver's 0.9 strain guard fails the episode, "
            f"{_ci(failing, 'fail_strain_cap', unit='%')} of the test episodes end on it; "
            "refusing the move and going on (the thesis reading) leaves "
            f"{_pct(going.fail_strain_cap, 0)} % strain failures, simulator errors at "
            f"{_pct(going.fail_simulator_error)} % ({_pct(failing.fail_simulator_error)} % "
            f"when it fails), and success at {_pct(going.success)} % against "
            f"{_pct(failing.success)} %: the saved episodes become loops on the refused move "
            f"(inconclusive {_pct(failing.inconclusive, 0)} → {_pct(going.inconclusive, 0)} %; "
            f"{_pct(going.refused_episodes, 0)} % of the test episodes hold at least one "
            "refused move")
    feasible = read_table(data_dir, "ch5_two_robots_move_feasibility_thesis")
    middle = _one(feasible, n_robots=2, cell_size=0.5, robot=2) if feasible is not None \
        else None
    if middle is not None:
        text += (f", and {_pct(middle.strain_cap, 0)} % of the middle robot's moves from fresh "
                 "configurations are refused: a one-cell move can double its half of the hose")
    return text + (f"). No cap at all gives {_pct(none.success)} %; a 1.5 m hose, whose "
                   f"moves from fresh configurations never reach the cap, "
                   f"{_pct(longer.success)} % ({_pct(longer.fail_robot_out, 0)} % of its "
                   "episodes end with a robot out of the workspace, and "
                   f"{_pct(longer.fail_strain_cap, 0)} % still on the cap later in the "
                   "episode).")


def _policy_bullet(data_dir, measured: Results, full: Results) -> str | None:
    ceiling = read_table(data_dir, "ch5_two_robots_ceiling_thesis")
    item = "fig_5_20"
    tail = ", 0.5 m, two robots (%)" + _T
    stationary = policy_row(full, item, STATIONARY + tail)
    indexed = policy_row(full, item, STEPS_TO_GO + tail)
    stationary_measured = policy_row(measured, item, STATIONARY + tail)
    indexed_measured = policy_row(measured, item, STEPS_TO_GO + tail)
    aliased = full.get(item, "aliased (state, action) pairs of X (tabular ceiling sample), "
                       "0.5 m, two robots (%)" + _T)
    table = read_table(data_dir, "ch5_two_robots_tabular_ceiling_full")
    if ceiling is None or stationary is None or indexed is None or table is None:
        return None
    planner = _one(ceiling, cell_size=0.5, hose_length=1.0)
    text = ("*What a policy over X does.* The planner, which sees the continuous hose, "
            f"solves {_ci(planner, 'ceiling', unit='%')} of the configurations in the "
            "simulator. The empirical MDP's policy (an estimate, not a bound; an empirical "
            f"MDP from {number(table.sample_episodes.iloc[0], 0)} random episodes, tested on "
            f"{number(table.n_test.iloc[0], 0)} fresh configurations) succeeds in "
            f"{indexed.text(1, unit='%')} with an action that depends on X and on the steps "
            f"to go, and **{stationary.text(1, unit='%')}** as a stationary policy over X (a "
            "Q-table's kind)")
    if aliased is not None:
        text += (f"; {number(aliased.ours, 0)} % of the (state, action) pairs sampled twice led"
                 " to different outcomes")
    reward_10 = full.get("fig_5_20", "success, TRQ, reward 10, 0.5 m, two robots, after "
                         "256,000 episodes" + _T)
    if reward_10 is not None:
        above = 100 * reward_10.ours > stationary.ours
        text += (f". #10's TRQ at 256,000 episodes ({number(reward_10.ours, 1, 100)} %) "
                 f"{'beats' if above else 'stays under'} that stationary policy")
    if stationary_measured is not None and indexed_measured is not None:
        text += (f", and the estimate moved from {number(indexed_measured.ours, 1)} / "
                 f"{number(stationary_measured.ours, 1)} % ({measured.profile} sample) to "
                 f"{number(indexed.ours, 1)} / {number(stationary.ours, 1)} % with the larger "
                 "sample")
    return text + "."


def _where_paragraph(data_dir, measured: Results, full: Results) -> str | None:
    long_runs = read_table(data_dir, "ch5_two_robots_long")
    indexed = policy_row(full, "fig_5_20", STEPS_TO_GO + ", 0.5 m, two robots (%)" + _T)
    planner = _ceiling(data_dir, "thesis")
    if long_runs is None or indexed is None or planner is None:
        return None
    best = long_runs.groupby(["reward_code", "distance_reading", "collision_sign"]) \
        .success.mean()
    code = best.idxmax()[0]
    rising = _rising(data_dir, code)
    measured_rate = _fig(measured, _LONG)
    printed = _long(full, "d in centimetres, o(V) added as printed")
    aliased = full.get("fig_5_20", "aliased (state, action) pairs of X (tabular ceiling "
                       "sample), 0.5 m, two robots (%)" + _T)
    text = ("**Where that leaves the 90 %.** No rule, reading, hose length or training length "
            f"we ran gives more than {_pct(best.max(), 0)} % with a Q-table (#{code}, "
            f"{number(long_runs.episodes.max(), 0)} episodes"
            f"{', still rising' if rising else ''}) or {number(indexed.ours, 0)} % with the "
            "steps-to-go policy of the empirical MDP")
    if measured_rate is not None and printed is not None and printed.ours < measured_rate.ours:
        text += "; #210 as printed gives less the longer it trains"
    shared = (f"{number(aliased.ours, 0)} % of its (state, action) pairs have" if aliased
              is not None else "many of its (state, action) pairs have")
    return text + (
            ". The task's geometry does not forbid 90 % "
            "under the thesis reading in the simulator (the planner, which sees the hose, "
            f"solves {_pct(planner, 1)} %). Whether the tabular state does is not settled: "
            f"{shared} more than one outcome, but the empirical MDP's policy is an estimate, "
            "not a bound" + (f", and #{code}'s curve has not levelled off" if rising else "")
            + ". Which of the thesis's "
            "unstated choices (its hose, its simulator's determinism in X, its training length "
            "for §5.9, its reading of #210, the test it ran) gave it 90 % the last section "
            "weighs harness by harness.")


def _physical_paragraph(data_dir) -> str | None:
    lengths = read_table(data_dir, "ch5_two_robots_hose_length_physical")
    ceiling = read_table(data_dir, "ch5_two_robots_ceiling_physical")
    tabular = read_table(data_dir, "ch5_two_robots_tabular_ceiling_physical")
    feasible = read_table(data_dir, "ch5_two_robots_move_feasibility_physical")
    summary = read_table(data_dir, "ch5_two_robots_physical")
    if lengths is None or ceiling is None or feasible is None:
        return None
    middle = pd.concat([_rows(lengths, robot=2, hose_length=1.0),
                        _rows(feasible, n_robots=2, robot=2, robot_max_force=10.0)])

    def share(column, cell):
        return _span(middle[middle.cell_size == cell][column], 1 if column == "executed" else 0)

    long_hose = _rows(lengths, robot=2, hose_length=1.5).set_index("cell_size").executed
    unlaid = lengths[~lengths.laid.astype(bool)].hose_length
    c = {(r.cell_size, r.hose_length): r for r in ceiling.itertuples()}
    stuck = middle.executed.max() < 0.1
    text = ("**Physical reading: geometry and the hose's stiffness.** Before any learning, "
            f"the middle robot can make {'almost none' if stuck else 'only some'} of its moves "
            "from fresh Algorithm 5.1 "
            f"configurations ({share('executed', 0.5)} % at 0.5 m, {share('executed', 0.2)} % "
            "at 0.2 m; feasibility and hose-length tables): each half of the nearly taut hose "
            "lies between two held points, so a one-cell move stretches it beyond the 20 % cap "
            f"({share('strain_cap', 0.5)} % of the middle robot's moves at 0.5 m, "
            f"{share('strain_cap', 0.2)} % at 0.2 m) or needs more than 10 N "
            f"({share('blocked', 0.5)} %, {share('blocked', 0.2)} %).")
    if len(long_hose):
        text += (f" A longer hose does not free it: with 1.5 m the middle robot makes "
                 f"{_pct(long_hose.get(0.5), 0)} % of its 0.5 m moves "
                 f"({_pct(long_hose.get(0.2), 0)} % at 0.2 m)")
        if len(unlaid):
            text += (f", and Algorithm 5.1 cannot lay a {number(unlaid.min(), 0)} m hose in the "
                     "2 × 2 m workspace at all")
        text += "."
    if (0.5, 1.0) in c and (0.5, 1.5) in c:
        text += (" The task's ceiling in the simulator for two robots at 0.5 m is "
                 f"**{_ci(c[0.5, 1.0], 'ceiling', unit='%')}** (1 m hose) and "
                 f"{_pct(c[0.5, 1.5].ceiling)} % with 1.5 m "
                 f"({_pct(c[0.5, 1.5].unknown, 0)} % of those searches unsettled)")
        if tabular is not None:
            row = tabular.iloc[0]
            text += (f", and the empirical MDP's policy (an estimate, not a bound) "
                     f"{_pct(row.success)} % ({_pct(row.stationary_success)} % stationary)")
        text += (": no policy can reach 90 % on this task in the simulator at the thesis's "
                 "0.5 m." if c[0.5, 1.0].ceiling_at_most < 0.9 else ".")
    if (0.2, 1.0) in c:
        small = c[0.2, 1.0]
        text += (f" At 0.2 m the ceiling is {_ci(small, 'ceiling', 0, unit='%')} with 1 m "
                 f"({_pct(small.unknown, 0)} % unsettled, so between {_pct(small.ceiling, 0)} "
                 f"and {_pct(small.ceiling_at_most, 0)} %)")
        if (0.2, 1.5) in c:
            text += f" and {_pct(c[0.2, 1.5].ceiling, 0)} % with 1.5 m"
        text += ": small moves leave the team room"
        if summary is not None:
            part = summary[summary.cell_size == 0.2].success
            runs = read_table(data_dir, "ch5_two_robots_runs_physical")
            episodes = "our" if runs is None else \
                f"our {number(runs[runs.cell_size == 0.2].n_episodes.max(), 0)}"
            text += (f", which {episodes} training episodes do not find ({_span(part)} % "
                     "success)")
        text += "."
    return text


def _qualitative_paragraph(measured: Results) -> str | None:
    rows = {(name, reading): measured.get(item, f"{quantity} [{reading} reading]")
            for name, item, quantity in (
                ("blocked", "fig_5_21", "blocked (infeasible move) rate, TRQ, 0.2 m"),
                ("blocked_diff", "fig_5_21", "blocked rate, TRQ minus Q-learning, 0.2 m"),
                ("inconclusive", "fig_5_22", "inconclusive rate, TRQ minus Q-learning, all "
                                             "cells and rewards"))
            for reading in ("thesis", "physical")}
    if any(r is None for r in rows.values()):
        return None
    blocked = rows["blocked", "physical"]
    diff = rows["blocked_diff", "physical"]
    loops = rows["inconclusive", "thesis"], rows["inconclusive", "physical"]
    thesis_blocked = rows["blocked", "thesis"]
    frequent = blocked.low > 0.1 if not math.isnan(blocked.low) else blocked.ours > 0.1
    return ("**What does match, qualitatively.** Under the physical reading "
            f"{'many' if frequent else 'few'} test episodes end in a **blocking failure** (a "
            f"move needing more than the force limit): {blocked.text(1, 100, '%')} for "
            "TRQ-learning at 0.2 m, "
            + ("as the thesis says" if frequent else "where the thesis says") +
            " (\"quite frequently a blocking state\"); TRQ minus Q-learning is "
            f"{diff.text(1, 100, signed=True)} points ({diff.verdict(side=1)} as TRQ above), "
            "where the thesis finds it \"less pronounced\". Under the thesis reading "
            + ("nothing blocks" if thesis_blocked.ours == 0 else
               "episodes block at " + thesis_blocked.text(1, 100, "%")) +
            ": the thesis's own blocking states must come from something its text does not "
            "state, such as a force limit of its robots. The thesis finds TRQ less often "
            "inconclusive than Q-learning; TRQ minus Q-learning is "
            f"{loops[0].text(1, 100, signed=True)} points under the thesis reading "
            f"({loops[0].verdict(side=-1)}) and "
            f"{loops[1].text(1, 100, signed=True)} under the physical one "
            f"({loops[1].verdict(side=-1)}).")


def _team_paragraph(data_dir) -> str | None:
    tables = {r: read_table(data_dir, f"ch5_team_size_{r}") for r in ("thesis", "physical")}
    if any(t is None for t in tables.values()):
        return None
    thesis = tables["thesis"].sort_values("n_robots")
    sizes = ", ".join(str(n) for n in thesis.n_robots)
    success = {r: ", ".join(_pct(v) for v in t.sort_values("n_robots").success)
               for r, t in tables.items()}
    visited = {r: ", ".join(number(v, 0) for v in
                            t.sort_values("n_robots").states_visited.round(-1))
               for r, t in tables.items()}
    spaces = ", ".join(scientific(v) for v in thesis.product_states)
    grows = any((t.sort_values("n_robots").states_visited.diff() > 0.05 * t.states_visited.min())
                .any() for t in tables.values())
    return (f"**Beyond the thesis: {sizes} robots** (0.2 m, TRQ, #210). Success is "
            f"{success['thesis']} % (thesis reading) and {success['physical']} % (physical) for "
            f"{sizes} robots. The states visited "
            f"{'grow with the team in places' if grows else 'stay flat or fall as the team grows'}"
            " (thesis "
            f"reading {visited['thesis']}; physical {visited['physical']}), while the dense "
            f"state space grows as {spaces}: episodes end early, so the team explores little. "
            "Observations are stable codes of the state (the same in every environment "
            "instance and process); the Q-table rows are numbered from them on first visit "
            "(`TabularIndex`), which is what makes these runs possible at all.")


NOT_MEASURED = (
    "**Not measured here:** the `full` sweep (every reward system at both cell sizes, at the "
    "thesis's length), longer runs of the readings of #210 than the long runs above, #210 at "
    "0.2 m at length, and the combinations of the changes above (each was measured alone).")


def two_robots_commentary(data_dir=DATA, profile: str = "quick"):
    """The two-robot notebook's commentary as Markdown, from its tables in ``data/`` and
    ``replication.csv``: the headline, each measured cause, the physical reading, the
    qualitative claims and the larger teams."""
    measured, full = Results(data_dir, profile), Results(data_dir, "full")
    headline = _headline_paragraph(data_dir, measured)
    if headline is None:
        return commentary("_The commentary appears once both readings have run._")
    causes = _long_bullets(data_dir, measured, full) + [_strain_bullet(data_dir),
                                              _policy_bullet(data_dir, measured, full)]
    return commentary(
        _team_intro(data_dir, profile), headline,
        "**What each measured cause explains (thesis reading, TRQ, #210, 0.5 m).**",
        [c for c in causes if c], _where_paragraph(data_dir, measured, full),
        _physical_paragraph(data_dir), _qualitative_paragraph(measured),
        _team_paragraph(data_dir), NOT_MEASURED)


__all__ = ["POLICY_PREFIXES", "ROWS", "policy_row", "single_robot_commentary",
           "single_robot_headline", "single_robot_intro", "two_robots_commentary",
           "two_robots_headline"]
