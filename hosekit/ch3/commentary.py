"""The commentary of ``notebooks/ch3_consensus_control.ipynb``, rendered from its tables in
``data/`` (``ch3_summary``, ``ch3_pattern``, ``table_3_1``/``table_3_2``, the sensitivity
sweeps, ``ch3_closest_to_thesis``, ``ch3_sweep_ks_fmax``, ``ch3_thesis_consistency``), so a run
at another seed or profile states its own numbers; the consensus runs of Figs. 3.2–3.3, which
the notebook shows without writing a table, are passed in. The thesis's numbers come from the
tables' ``thesis`` columns (Tables 3.1–3.2); :func:`headline` is README's sentence.

Models: ``literal`` (eq. 3.3 as printed), ``net`` (Fmax bounding drive + hose), and the two
declared variants ``one_sided`` and ``load_only`` (:mod:`hosekit.spring`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from hosekit.report import (
    REPO_ROOT,
    Results,
    commentary,
    interval,
    number,
    read_table,
    scientific,
)

DATA = REPO_ROOT / "data"
TABLES = ("ch3_summary", "ch3_pattern", "table_3_1", "table_3_2", "ch3_sensitivity_speed",
          "ch3_sensitivity_gain", "ch3_sensitivity_start", "ch3_sensitivity_speed_gain",
          "ch3_closest_to_thesis", "ch3_sweep_ks_fmax", "ch3_thesis_consistency")
"""The notebook's tables the commentary reads."""
VARIANTS = ("one_sided", "load_only")


def _pct(value, signed: bool = True, digits: int = 1) -> str:
    return f"{number(value, digits, signed=signed)} %"


class _Tables:
    """The notebook's tables, read once, with the lookups the paragraphs share."""

    def __init__(self, data_dir):
        self.frames = {name: read_table(data_dir, name) for name in TABLES}
        self.summary = self.frames["ch3_summary"]

    def ready(self) -> bool:
        return all(frame is not None for frame in self.frames.values())

    def row(self, experiment: str, model: str):
        s = self.summary
        return s[(s.experiment == experiment) & (s.model == model)].iloc[0]

    def growth(self, experiment: str, model: str, digits: int = 1) -> str:
        r = self.row(experiment, model)
        return interval(r.growth_percent, r.growth_percent_low, r.growth_percent_high, digits,
                        unit="%", signed=True)

    def weak(self, experiment: str, model: str) -> str:
        return _pct(self.row(experiment, model).weak_change_percent)

    def healthy(self, experiment: str, model: str) -> str:
        r = self.row(experiment, model)
        return interval(r.healthy_increase, r.healthy_increase_low, r.healthy_increase_high, 2,
                        signed=True)

    def measure(self, experiment: str, model: str, ks: float, measure: str, i=None) -> float:
        t = self.frames["table_3_1" if experiment == "A" else "table_3_2"]
        rows = t[(t.model == model) & (t.Ks == ks) & t.measure.str.startswith(measure)]
        if i is not None:
            rows = rows[rows.i.astype(str) == str(i)]
        return float(rows.ours.iloc[0])

    def thesis_measure(self, experiment: str, ks: float, measure: str, i=None) -> float:
        t = self.frames["table_3_1" if experiment == "A" else "table_3_2"]
        rows = t[(t.model == "literal") & (t.Ks == ks) & t.measure.str.startswith(measure)]
        if i is not None:
            rows = rows[rows.i.astype(str) == str(i)]
        return float(rows.thesis.iloc[0])

    def pattern(self, experiment: str, model: str) -> pd.DataFrame:
        p = self.frames["ch3_pattern"]
        return p[(p.experiment == experiment) & (p.model == model)].sort_values("robot")

    def gaps(self) -> pd.Series:
        """Mean |growth − thesis| over A and B per model (percentage points)."""
        s = self.summary
        gap = (s.growth_percent - s["growth_percent (thesis)"]).abs()
        return gap.groupby(s.model, sort=False).mean()


def _increases(pattern: pd.DataFrame, robots=None, column: str = "increase") -> str:
    rows = pattern if robots is None else pattern[pattern.robot.isin(robots)]
    return ", ".join(number(v, 2 if column == "increase" else 1) for v in rows[column])


def _in_short(t: _Tables) -> str:
    literal_a, one_a, one_b = (t.row("A", "literal"), t.row("A", "one_sided"),
                               t.row("B", "one_sided"))
    load = np.mean([t.row(e, "load_only").growth_percent for e in "AB"])
    one = np.mean([one_a.growth_percent, one_b.growth_percent])
    behind = max(t.pattern("B", m).query("robot < 2").increase.max() for m in t.summary.model)
    thesis_behind = t.pattern("B", "literal").query("robot < 2").thesis
    direction = "lowers" if literal_a.growth_percent < 0 else "raises"
    return (
        f"**In short.** The printed model (`literal`) keeps the spacing, as the thesis says, but "
        f"{direction} e_pos ({t.growth('A', 'literal', 0)} in A) instead of doubling it "
        f"(thesis {_pct(literal_a['growth_percent (thesis)'], digits=0)}); it changes the weak "
        f"robot's own e_pos by {t.weak('A', 'literal')} instead of leaving it unchanged. A "
        f"hose that never tows (`one_sided`, not the printed model) changes the weak rear "
        f"robot's e_pos by {t.weak('A', 'one_sided')} and drags its neighbours, the pattern of "
        "Table 3.1, and in B drags the robots ahead of the weak one, the pattern of Table 3.2, "
        f"but it raises e_pos by {_pct(one_a.growth_percent, digits=0)} (A) and "
        f"{_pct(one_b.growth_percent, digits=0)} (B), not "
        f"{_pct(one_a['growth_percent (thesis)'], digits=0)}. `load_only` does the same at "
        f"{number(load / one, 2)} of the size. No model moves the robots *behind* the weak one "
        f"in B by more than {number(behind, 2, signed=True)} (thesis "
        f"{', '.join(number(v, 1, signed=True) for v in thesis_behind)}), and Table 3.1's hose "
        "rows contradict themselves (last section).")


def _literal(t: _Tables) -> str:
    a, b = t.row("A", "literal"), t.row("B", "literal")
    verdict = "contradicts" if a.growth_percent_high < 0 and b.growth_percent_high < 0 else \
        "does not contradict"
    thesis_weak = (t.thesis_measure("A", 0, "e_pos_i", 0), t.thesis_measure("A", 40, "e_pos_i", 0))
    thesis_next = (t.thesis_measure("A", 0, "e_pos_i", 1), t.thesis_measure("A", 40, "e_pos_i", 1))
    pattern_a = t.pattern("A", "literal")
    dis = {e: (t.measure(e, "literal", 0, "e_dis total"), t.measure(e, "literal", 40,
                                                                       "e_dis total"))
           for e in "AB"}
    thesis_dis = {e: (t.thesis_measure(e, 0, "e_dis total"), t.thesis_measure(e, 40,
                                                                              "e_dis total"))
                  for e in "AB"}
    return (
        f"**Not replicated: the printed model {verdict} the thesis's sign.** With eq. 3.3 as "
        "printed and Fmax bounding the robot's own force (`literal`), the hose changes e_pos by "
        f"{t.growth('A', 'literal')} in A and {t.growth('B', 'literal')} in B, against the "
        f"thesis's {_pct(a['growth_percent (thesis)'])} and "
        f"{_pct(b['growth_percent (thesis)'])}. Eq. 3.3 puts +T_i on robot i and −T_i on robot "
        "i + 1: a stretched segment's forces on its two robots sum to zero (test "
        "`test_two_sided_hose_is_action_and_reaction`). So a hose that holds a healthy robot "
        "back by a force T tows the weak robot forward by the same T. \"The weak robot "
        "unchanged while its neighbours are dragged\" (Table 3.1: e_pos_0 "
        f"{thesis_weak[0]:g} → {thesis_weak[1]:g}, e_pos_1 {thesis_next[0]:g} → "
        f"{thesis_next[1]:g}) would need the second without the first. In our runs the weak "
        f"robot's e_pos changes by {t.weak('A', 'literal')} in A and {t.weak('B', 'literal')} "
        f"in B ({number(pattern_a.without.iloc[0], 2)} → "
        f"{number(pattern_a.with_hose.iloc[0], 2)} in A), and the healthy robots' summed "
        f"increase is {t.healthy('A', 'literal')} in A (thesis "
        f"{number(a['healthy_increase (thesis)'], 1, signed=True)}). The thesis's own text "
        "says the rear robot \"is pulled by the other robots by the effect of the hose "
        "elasticity, then e_dis_0 drops to zero\" (§3.4.1): towing, as in eq. 3.3, yet its "
        "table keeps the towed robot's e_pos. What the literal model does reproduce is the "
        f"spacing: total e_dis goes from {number(dis['A'][0], 2)} to {number(dis['A'][1], 2)} "
        f"in A (thesis {thesis_dis['A'][0]:g} → {thesis_dis['A'][1]:g}) and from "
        f"{number(dis['B'][0], 2)} to {number(dis['B'][1], 2)} in B (thesis "
        f"{thesis_dis['B'][0]:g} → {thesis_dis['B'][1]:g}).")


def _net(t: _Tables) -> str:
    a, b = t.row("A", "net"), t.row("B", "net")
    return (
        "**The `net` reading is not a drive model.** Bounding drive + hose by Fmax leaves the "
        "drive itself unbounded: a robot held back by a pull T drives with up to Fmax + T, so "
        f"the hose costs a saturated robot nothing. It gives {t.growth('A', 'net')} (A) and "
        f"{t.growth('B', 'net')} (B), the weak robot's own e_pos changing by "
        f"{t.weak('A', 'net')} and {t.weak('B', 'net')}, and the healthy robots' summed "
        f"increase {number(a.healthy_increase, 2, signed=True)} and "
        f"{number(b.healthy_increase, 2, signed=True)} against the thesis's "
        f"{number(a['healthy_increase (thesis)'], 1)} and "
        f"{number(b['healthy_increase (thesis)'], 1)}. We keep it as a reading of the text, "
        "not as the answer.")


def _variants(t: _Tables) -> str:
    one_a, one_b = t.row("A", "one_sided"), t.row("B", "one_sided")
    pa, pb = t.pattern("A", "one_sided"), t.pattern("B", "one_sided")
    ratio = one_a.healthy_increase / one_a["healthy_increase (thesis)"]
    gaps = t.gaps()
    ranked = ", ".join(f"{number(gaps[m], 0)} for `{m}`" for m in gaps.sort_values().index)
    dis = {m: t.measure("B", m, 40, "e_dis_i", 1) for m in ("literal", "one_sided")}
    return (
        "**The variants (not the printed model).** `one_sided` (a segment holds back the robot "
        "ahead and never tows the one behind) gives the thesis's *pattern* in A: the weak rear "
        f"robot's e_pos changes by {t.weak('A', 'one_sided')} (the hose never acts on it), the "
        f"healthy robots are dragged (summed increase {t.healthy('A', 'one_sided')}), per robot "
        f"{_increases(pa)} (thesis {_increases(pa, column='thesis')}). But its size is "
        f"{number(ratio, 2)} of the thesis's, the growth is {t.growth('A', 'one_sided')} (A) and "
        f"{t.growth('B', 'one_sided')} (B), and the increase fades away from the weak robot in "
        f"only {number(one_a.damped, 0, 100)} % of the seeds in A. In B it drags the robots "
        f"ahead of the weak one (robots 2, 3, 4: {_increases(pb, (2, 3, 4))}; "
        f"{number(one_b.damped, 0, 100)} % of seeds damped; thesis "
        f"{_increases(pb, (2, 3, 4), 'thesis')}), raises the weak robot's own e_pos by "
        f"{interval(one_b.weak_change_percent, one_b.weak_change_percent_low, one_b.weak_change_percent_high, unit='%', signed=True)} "  # noqa: E501
        f"(the robot behind it holds it back during the start-up) and barely touches the robots "
        f"behind it ({_increases(pb, (0, 1))}), which in Table 3.2 rise by "
        f"{_increases(pb, (0, 1), 'thesis')}: no hose that only pulls, and never tows, moves "
        "robots behind a slow one. A clamped spring cannot push, so the compressed pair behind "
        "the weak robot should keep its error: the thesis's e_dis_1 goes from "
        f"{t.thesis_measure('B', 0, 'e_dis_i', 1):g} to {t.thesis_measure('B', 40, 'e_dis_i', 1):g}"
        f" and `one_sided`'s from {number(t.measure('B', 'one_sided', 0, 'e_dis_i', 1), 2)} to "
        f"{number(dis['one_sided'], 2)}, while the literal model takes it to "
        f"{number(dis['literal'], 2)} by towing the weak robot. `load_only` (the hose acts only "
        "against a robot's own drive) gives the same shape: "
        f"{t.growth('A', 'load_only')} (A), {t.growth('B', 'load_only')} (B), the weak robot's "
        f"own e_pos {t.weak('A', 'load_only')} in A and {t.weak('B', 'load_only')} in B. Mean "
        f"gap to the thesis's growth (percentage points): {ranked}; the closest variant's Figs. "
        "3.6–3.13 are `ch3_fig_3_*_<model>`.")


def _range(values) -> str:
    values = list(values)
    return f"{number(min(values), 0, signed=True)} … {number(max(values), 0, signed=True)} %"


def _first_reaching(frame: pd.DataFrame, by: str, model: str, experiment: str,
                    thesis: float) -> str:
    rows = frame[(frame.model == model) & (frame.experiment == experiment)].sort_values(by)
    above = rows[rows.growth_percent >= thesis]
    if above.empty:
        return f"never (at most {_pct(rows.growth_percent.max(), digits=0)})"
    first = above.iloc[0]
    label = {"speed": "v = {:g} m/s", "tracker_kp": "Kp = {:g} N/m"}[by].format(first[by])
    return f"from {label} ({_pct(first.growth_percent, digits=0)})"


def _speed(t: _Tables, thesis: dict) -> str:
    speed = t.frames["ch3_sensitivity_speed"]
    parts = []
    for model in t.summary.model.unique():
        reach = "; ".join(f"{e} {_first_reaching(speed, 'speed', model, e, thesis[e])}"
                          for e in "AB")
        parts.append(f"`{model}` {reach}")
    weak = speed[speed.model == "literal"].pivot_table(index="speed", columns="experiment",
                                                       values="weak_without")
    both = speed.pivot_table(index=["speed", "model"], columns="experiment",
                             values="growth_percent")
    doubles = both[(both["A"] >= thesis["A"]) & (both["B"] >= thesis["B"])]
    return (
        "*Reference speed.* Our drag needs b·v to cruise, so the speed sets how close the weak "
        "robot works to its force bound. Where each model's growth reaches the thesis's: "
        + "; ".join(parts) + ". The weak robot's own e_pos without the hose goes from "
        f"{number(1e3 * weak['A'].iloc[0], 2)} (A) and {number(1e3 * weak['B'].iloc[0], 2)} "
        f"(B) at v = {weak.index[0]:g} m/s to {number(1e3 * weak['A'].iloc[-1], 0)} and "
        f"{number(1e3 * weak['B'].iloc[-1], 0)} at {weak.index[-1]:g} m/s (thesis "
        f"{thesis['weak A']:g} and {thesis['weak B']:g}). "
        + ("No single speed gives both experiments' growth with any model." if doubles.empty
           else "Both experiments reach the thesis's growth at " + ", ".join(
               f"v = {s:g} (`{m}`)" for s, m in doubles.index) + "."))


def _gain(t: _Tables) -> str:
    gain = t.frames["ch3_sensitivity_gain"]
    one = gain[gain.model == "one_sided"].pivot_table(index="tracker_kp", columns="experiment",
                                                      values="growth_percent")
    stiff, soft = one.index.max(), one.index.min()
    others = "; ".join(f"`{m}` within {_range(gain[gain.model == m].growth_percent)}"
                       for m in ("literal", "net"))
    return (
        "*Tracker gains* (Kp with Ki = Kp/4). Softer trackers let the hose drag the healthy "
        f"robots further: `one_sided` goes from {_pct(one.loc[stiff, 'A'])} (A) and "
        f"{_pct(one.loc[stiff, 'B'])} (B) at Kp = {stiff:g} N/m to {_pct(one.loc[soft, 'A'])} "
        f"and {_pct(one.loc[soft, 'B'])} at Kp = {soft:g} N/m; {others} over the gains.")


def _joint(t: _Tables) -> str:
    closest = t.frames["ch3_closest_to_thesis"].set_index("model")
    joint = t.frames["ch3_sensitivity_speed_gain"]
    best = closest["gap (percentage points)"].idxmin()
    b = closest.loc[best]
    cells = "; ".join(
        f"`{m}` at v = {r.speed:g} m/s, Kp = {r.tracker_kp:g} N/m (A "
        f"{_pct(r['growth A (%)'], digits=0)}, B {_pct(r['growth B (%)'], digits=0)})"
        for m, r in closest.iterrows() if m != best)
    return (
        "*Speed and gain together* (heat maps `ch3_sensitivity_speed_gain`). The closest cell "
        f"to both of the thesis's growths is `{best}` at v = {b.speed:g} m/s and Kp = "
        f"{b.tracker_kp:g} N/m (A {_pct(b['growth A (%)'], digits=0)}, B "
        f"{_pct(b['growth B (%)'], digits=0)}; {number(b['gap (percentage points)'], 0)} "
        "percentage points off in all), where without the hose the weak robot carries "
        f"{number(b['weak e_pos A without hose (1e-3 m^2)'], 0)} (A) and "
        f"{number(b['weak e_pos B without hose (1e-3 m^2)'], 0)} (B) and each healthy robot "
        f"{number(b['healthy e_pos without hose (1e-3 m^2)'], 1)} (thesis "
        f"{b['weak e_pos A thesis']:g}, {b['weak e_pos B thesis']:g} and "
        f"{b['healthy e_pos thesis']:g}). The closest cell of each other model: {cells}. Over "
        "the whole grid `literal` spans "
        f"{_range(joint[joint.model == 'literal'].growth_percent)} and `net` "
        f"{_range(joint[joint.model == 'net'].growth_percent)}.")


def _start(t: _Tables) -> str:
    start = t.frames["ch3_sensitivity_start"].set_index(["experiment", "start", "model"])
    rest, cruise = start.loc[("A", "rest", "literal")], start.loc[("A", "cruise", "literal")]

    def growth(e, m):
        r = start.loc[(e, "cruise", m)]
        return interval(r.growth_percent, r.growth_percent_low, r.growth_percent_high,
                        unit="%", signed=True)

    models = "; ".join(f"`{m}` {growth('A', m)} (A) and {growth('B', m)} (B)"
                       for m in t.summary.model.unique())
    return (
        "*Start at rest or at cruise speed.* Without the hose the weak robot's e_pos is "
        f"{number(1e3 * rest.weak_without, 2)} from rest and "
        f"{number(1e3 * cruise.weak_without, 2)} at cruise (A; healthy robots "
        f"{number(1e3 * rest.healthy_without, 2)} and {number(1e3 * cruise.healthy_without, 2)})."
        f" Started at cruise speed: {models}.")


def _ks_fmax(t: _Tables, thesis_growth: float, thesis_fmax: float = 2.5) -> str:
    sweep = t.frames["ch3_sweep_ks_fmax"]
    literal = sweep[sweep.model == "literal"].growth_percent
    parts = []
    for fmax in sorted(sweep.weak_fmax.unique()):
        if fmax > thesis_fmax:
            break
        reach = []
        for model in VARIANTS:
            rows = sweep[(sweep.model == model) & (sweep.weak_fmax == fmax)
                         & (sweep.growth_percent > thesis_growth)].sort_values("Ks")
            reach.append(f"`{model}` " + (f"from Ks = {rows.Ks.iloc[0]:g} N/m" if len(rows)
                                          else "nowhere"))
        parts.append(f"at Fmax = {fmax:g} N " + " and ".join(reach))
    net = sweep[sweep.model == "net"].growth_percent
    return (
        f"*Ks × the weak robot's Fmax* (heat maps, Exp. A). The literal hose spans "
        f"{_range(literal)}. The variants exceed the thesis's "
        f"{_pct(thesis_growth, digits=0)}: " + "; ".join(parts) + f". `net` spans {_range(net)}.")


def _depends(t: _Tables) -> list[str]:
    s = t.summary
    thesis = {e: float(s[s.experiment == e]["growth_percent (thesis)"].iloc[0]) for e in "AB"}
    thesis["weak A"] = t.thesis_measure("A", 0, "e_pos_i", 0)
    thesis["weak B"] = t.thesis_measure("B", 0, "e_pos_i", 2)
    return [_speed(t, thesis), _gain(t), _joint(t), _start(t), _ks_fmax(t, thesis["A"])]


def _consistency(t: _Tables) -> str:
    c = t.frames["ch3_thesis_consistency"]
    hose = c[(c.table == 3.1) & (c.Ks == 40)]
    failing = hose[~hose["within lower bound"].astype(str).eq("True")]
    pairs = ", ".join(f"{p}: {number(v, 2)}" for p, v in
                      zip(failing.pair, failing["lower bound (errors along the path)"],
                          strict=True))
    force = hose["largest rms hose force (N)"].max()
    upper = c[(c.table == 3.2) & (c.pair == "1-2")]
    printed = ", ".join(f"{v:g}" for v in upper["e_dis printed"])
    bounds = ", ".join(number(v, 1) for v in upper["upper bound (any errors)"])
    return (
        "**The thesis's tables against themselves.** With the references L apart, e_dis_i can "
        "be at most (√e_pos_i + √e_pos_{i+1})² whatever the direction of the errors, and at "
        "least (√e_pos_i − √e_pos_{i+1})² if the errors lie along the path. Table 3.1's hose "
        f"rows fail the second bound in {len(failing)} of {len(hose)} pairs: e_dis is printed "
        f"0.0 where the printed e_pos require at least ({pairs}; total "
        f"{number(failing['lower bound (errors along the path)'].sum(), 2)} against the printed "
        f"0.0). The printed zeros also allow at most {number(force, 2)} N rms of hose force on "
        "any robot, a small force to drag robot 1 to the printed lag. Table 3.2's e_dis_1 "
        f"({printed} without and with the hose) exceeds even the direction-free upper bounds "
        f"({bounds}). On a straight path, our own runs meet both bounds (test "
        "`test_our_straight_path_run_respects_both_bounds`). So the e_dis and e_pos of the "
        "thesis's tables cannot come from the same trajectories under the printed formulas "
        "with the references L apart. Either the robots' errors were mostly across the path "
        "(then the lower bound does not apply, but Table 3.2's upper bound still fails), or "
        "e_dis was computed another way (another time window, the references' spacing, or "
        "another run). The text does not let us tell which.")


def _consensus(t: _Tables, consensus, delayed, dt: float) -> str:
    text = ""
    if consensus is not None:
        spread = consensus.spread
        at_5 = int(round(5.0 / dt))
        text = (
            "**Consensus (Figs. 3.2, 3.3)** works as the thesis says: under this run's message "
            f"loss the spread of the five estimates falls from {number(spread[0], 2)} m to "
            f"{scientific(spread[at_5], 1)} m within 5 s, with "
            f"{number(consensus.delivered.mean(), 2)} messages delivered per step and none in "
            f"{number(100 * np.mean(consensus.delivered == 0), 0)} % of the steps")
        if delayed is not None:
            text += (f"; with every message 0.1 s old the estimates stay "
                     f"{number(1e3 * delayed.spread[-1], 1)} mm apart (eq. 3.5 has no delay "
                     "compensation)")
        text += ". "
    a, b = t.row("A", "literal"), t.row("B", "literal")
    return text + (
        "Without the hose the weak robot carries the error alone in both experiments (A: "
        f"e_pos_0 {number(a.weak_without, 2)} against about {number(a.healthy_without, 2)} for "
        f"each healthy robot; B: e_pos_2 {number(b.weak_without, 2)}, with both pairs around it "
        f"deviating, e_dis_1 {number(t.measure('B', 'literal', 0, 'e_dis_i', 1), 2)} and "
        f"e_dis_2 {number(t.measure('B', 'literal', 0, 'e_dis_i', 2), 2)}, as §3.4.2 "
        "describes). Two slips in the text: §3.4.2 calls e_dis the values (1.0, 1.1, 5.4, 1.8) "
        "that Table 3.2 lists as e_pos, and \"Ks = 40 Nm\" should read N/m.")


def consensus_control_commentary(data_dir=DATA, profile: str = "quick", consensus=None,
                                 delayed=None, dt: float = 0.01):
    """The chapter 3 commentary from ``data_dir``'s tables: the printed model against Tables
    3.1–3.2, the ``net`` reading, the two variants, what the result depends on (speed, gains,
    both, the start, Ks × Fmax), the thesis's tables against themselves; with ``consensus``
    (and ``delayed``, the same network with delayed messages: results of
    :func:`hosekit.control.simulate_consensus` at time step ``dt``, s) the consensus runs."""
    t = _Tables(data_dir)
    if not t.ready():
        return commentary("_The commentary appears once the notebook has written its tables._")
    n = int(t.summary.n_seeds.iloc[0])
    sizes = {name: int(t.frames[name].n_seeds.iloc[0]) for name in
             ("ch3_sensitivity_speed", "ch3_sensitivity_start", "ch3_sweep_ks_fmax")}
    return commentary(
        f"Intervals are Student-t 95 % over seeds (profile `{profile}`: {n} seeds per "
        f"experiment, {sizes['ch3_sensitivity_speed']} per point of the speed and gain sweeps, "
        f"{sizes['ch3_sensitivity_start']} for the start study, "
        f"{sizes['ch3_sweep_ks_fmax']} per heat-map cell). e_pos and e_dis in 1e-3 m².",
        _in_short(t), _literal(t), _net(t), _variants(t),
        "**What it depends on that the thesis does not state.**", _depends(t),
        _consistency(t), _consensus(t, consensus, delayed, dt))


def headline(data_dir=DATA, profile: str = "quick") -> str | None:
    """README's chapter 3 sentence: the printed model's growth of e_pos in A and B against the
    thesis's, its verdict, and the never-towing variant's growth."""
    results = Results(data_dir, profile)
    items = ("Table 3.1 (Exp. A, rear robot weak)", "Table 3.2 (Exp. B, third robot weak)")
    literal = [results.get(item, "e_pos growth with hose (%), eq. 3.3 as printed (not "
                           "replicated: the printed model predicts the opposite sign)")
               for item in items]
    variant = [results.get(item, "e_pos growth with hose (%), variant: hose never tows (not "
                           "eq. 3.3)") for item in items]
    if any(r is None for r in literal + variant):
        return None
    verdicts = {r.verdict(0.0, side=1) for r in literal}
    lowers = verdicts == {"contradicts"}
    word = "*lowers*" if lowers else ("raises" if verdicts == {"replicated"} else "changes")
    sign = {r.verdict(0.0, side=1) for r in variant} == {"replicated"}
    return (
        f"**Chapter 3.** {'Not replicated' if lowers else 'Not established'}: the printed model "
        f"(eq. 3.3) {word} the position error with the hose "
        f"({' and '.join(_pct(r.ours, digits=0) for r in literal)}, thesis "
        f"{' and '.join(_pct(float(r.thesis), digits=0) for r in literal)}); a hose that never "
        f"tows, our variant, gives {'the thesis' if sign else 'not the thesis'}'s sign at "
        f"{' and '.join(_pct(r.ours, digits=0) for r in variant)}.")


__all__ = ["TABLES", "VARIANTS", "consensus_control_commentary", "headline"]
