"""The commentaries of the chapter 2 notebooks, rendered from their tables in ``data/``.

:func:`hose_model_commentary` reads ``ch2_validation.csv`` and ``ch2_interpolation_prestrain.csv``
(notebook ``ch2_hose_model``); :func:`proof_of_concept_commentary` reads
``ch2_path_following.csv`` and the §2.2 rows of ``replication.csv`` (notebook
``ch2_proof_of_concept``), and the sensitivity tables the notebook shows without writing them.
What the thesis says (§2.2, §2.3) and our declared choices stay in the notebooks' markdown.
"""

from __future__ import annotations

import pandas as pd

from hosekit.report import REPO_ROOT, Results, commentary, count, number, read_table, scientific

DATA = REPO_ROOT / "data"


def _sci(value: float) -> str:
    """A small relative error as prose shows it, one digit: ``7e-14``."""
    return scientific(value)


def _case(table: pd.DataFrame, case: str, n_control: int | None = None) -> pd.DataFrame:
    rows = table[table["case"].str.startswith(case)]
    if n_control is not None:
        rows = rows[rows["n_control"] == n_control]
    return rows


THESIS_N_CONTROL = 10
"""The thesis's number of control points (§2.3.6), at which the analytic checks run."""


def hose_model_commentary(data_dir=DATA):
    """The ``ch2_hose_model`` commentary: the analytic checks at the thesis's
    :data:`THESIS_N_CONTROL` control points, the elastica's convergence in the number of
    control points, the energy checks and the prestrain of the two ways to build a hose from
    sampled points."""
    n_control = THESIS_N_CONTROL
    table = read_table(data_dir, "ch2_validation")
    prestrain = read_table(data_dir, "ch2_interpolation_prestrain")
    if table is None or prestrain is None:
        return commentary("_The commentary appears once the notebook has written its tables._")
    checks = table.dropna(subset=["tolerance"])
    passed = int(checks["passed"].astype(str).eq("True").sum())
    stretch = _case(table, "axial stretch", n_control)["rel_error"].iloc[0]
    cantilever = _case(table, "cantilever", n_control)["rel_error"].iloc[0]
    drag = _case(table, "drag force", n_control)["rel_error"].iloc[0]
    elastica = _case(table, "elastica").sort_values("n_control")
    coarse, finest = elastica.iloc[0], elastica.iloc[-1]
    at_thesis = elastica[elastica["n_control"] == n_control]["rel_error"]
    at_thesis = f", {_sci(at_thesis.iloc[0])} at the thesis's {n_control}" if len(at_thesis) \
        else ""
    drift = _case(table, "energy drift")["rel_error"].iloc[0]
    work = _case(table, "robot work")["rel_error"].iloc[0]
    median = prestrain.set_index("selection")["50%"]
    largest = prestrain.set_index("selection")["max"]
    return commentary([
        f"**The analytic checks: {passed} of {len(checks)} within their tolerance.** The "
        "thesis gives the GEDS equations (2.1–2.27) but no numerical results for the hose "
        "model, so what can be compared is the physics: at the thesis's "
        f"{n_control} control points the simulator reproduces Hooke's axial stretch of eq. 2.6 "
        f"to a relative error of {_sci(stretch)} (the strain is uniform, which a cubic spline "
        f"represents exactly), the cantilever deflection `F L³ / (3 E I)` to {_sci(cantilever)} "
        "(the residue is the geometric nonlinearity of a finite load), and the steady drag "
        f"force equals the ground friction on the whole hose to {_sci(drag)}.",
        f"Convergence: the large-deflection elastica (F L²/EI = 2) has a "
        f"{number(coarse.rel_error, 1, 100)} % tip error at {coarse.n_control:.0f} control "
        f"points{at_thesis}, and {_sci(finest.rel_error)} "
        f"at {finest.n_control:.0f}, where it levels off near the hose's own axial stretch "
        "(the reference elastica is inextensible).",
        f"Energy: with friction off, the implicit midpoint scheme keeps the total energy within "
        f"a relative drift of {_sci(drift)} over the run, and the robot's work equals the "
        f"energy the hose gains to {_sci(work)}; backward Euler, the default for the learning "
        "task, is dissipative by design (it damps the stiff axial waves so large steps stay "
        "stable).",
        "Building a hose from sampled points: the thesis's uniform selection, interpolated at "
        "uniform parameters, draws well (Fig. 2.12) but starts the physical hose stretched by "
        f"{number(median['uniform'], 1, 100)} % (median of the largest strain over "
        f"{prestrain['count'].iloc[0]:.0f} random chapter-5 hoses; largest "
        f"{number(largest['uniform'], 1, 100)} %), which the model turns into spurious axial "
        "force. Sampling at the Greville abscissae cuts this to "
        f"{number(median['greville'], 1, 100)} % (largest {number(largest['greville'], 1, 100)}"
        " %), and a short settling move removes the rest; our hoses are built that way.",
    ])


# --- the proof of concept (§2.2) ---------------------------------------------------------------

def _error(table: pd.DataFrame, case: str, robot: str, column: str = "mean_error_m") -> float:
    return float(table[(table["case"] == case) & (table["robot"] == robot)][column].iloc[0])


def _cm(value: float) -> str:
    return f"{number(value, 1, 100)} cm"


def proof_of_concept_commentary(data_dir=DATA, profile: str = "quick", resistance=None):
    """The ``ch2_proof_of_concept`` commentary: Figs. 2.4–2.7 from ``ch2_path_following.csv``
    and the §2.2 rows of ``replication.csv`` (``profile``'s), with their intervals over seeds
    and verdicts against the thesis's claims; ``resistance``, the notebook's
    :func:`~hosekit.ch2.tables.off_resistance_sensitivity` table (shown, not written), adds the
    switched-off robot's travel at each resistance."""
    table = read_table(data_dir, "ch2_path_following")
    results = Results(data_dir, profile)
    if table is None or ("fig_2_7", "switched_off_travel_linked_m") not in results:
        return commentary("_The commentary appears once the notebook has written its tables._")
    n = results["fig_2_4", "unlinked_mean_error_m"].n_seeds
    middle = results["fig_2_3", "middle_robot_state_sequence"]
    rear = results["fig_2_3", "rear_robot_state_sequence"]
    same = {True: "the same", False: "not the same"}
    unlinked = results["fig_2_4", "unlinked_mean_error_m"]
    follower = results["fig_2_5", "follower_error_linked_over_unlinked"]
    leader = results["fig_2_5", "leader_error_linked_over_unlinked"]
    weak_follower = results["fig_2_5", "follower_error_linked_over_unlinked_weak_robots"]
    weak_leader = results["fig_2_5", "leader_error_linked_over_unlinked_weak_robots"]
    slowed = results["fig_2_6", "rear_error_slowed_over_linked"]
    shortcut = results["fig_2_6", "middle_path_deviation_slowed_m"]
    healthy = results["fig_2_6", "middle_path_deviation_linked_m"]
    dragged = results["fig_2_7", "switched_off_travel_linked_m"]
    stuck = results["fig_2_7", "switched_off_travel_unlinked_m"]
    lag = results["fig_2_7", "middle_error_switched_off_over_linked"]
    bullets = [
        f"Intervals are Student-t 95 % over the {count(n, 'seed')} of this run (profile "
        f"`{profile}`).",
        "**Figs. 2.2–2.3 (following a line).** The middle robot's sequence of segment states is "
        f"{_said(middle.ours)} against the thesis's {_said(_thesis_text(middle))} "
        f"({same[_thesis_text(middle) == middle.ours]}); the rear robot's is "
        f"{_said(rear.ours)} against {_said(_thesis_text(rear))} "
        f"({same[_thesis_text(rear) == rear.ours]}). The thesis's failed runs (the rear robot "
        "losing its orientation to the cable's rigidity, the middle robot blocked by its "
        "bending) cannot occur with our holonomic robots, which have no orientation for the "
        "cable to twist.",
        f"**Fig. 2.4 (unlinked).** The robots track their references to "
        f"{unlinked.text(1, 100, 'cm')} (mean error), \"easily and accurately\", as in the "
        "thesis.",
        f"**Fig. 2.5 (linked): {_pair_verdict(follower, leader)} with our default robots, "
        f"{_pair_verdict(weak_follower, weak_leader)} with weak ones.** The linked followers' "
        f"error over the unlinked ones' is {follower.text(2)} and the leader's "
        f"{leader.text(2)} with our default robots and the nearly weightless cable; with weak "
        f"robots (`robots.WEAK_ROBOT`) they are {weak_follower.text(2)} and "
        f"{weak_leader.text(2)}{_picture(weak_follower, weak_leader)}. The cable acts only "
        "when a segment is pulled taut, and then only as much as the robots' drives yield; the "
        "thesis's SR1 robots were small servo-driven robots, so weak drives are plausible, but "
        "we cannot tell which regime they were in.",
        f"**Fig. 2.6 (rear robot slowed): {_ratio_verdict(slowed)} for the rear robot.** The "
        f"slowed rear robot cannot follow its reference (mean error "
        f"{_cm(_error(table, 'slowed', 'rear'))}, {slowed.text(1)} times the linked case); "
        f"the middle robot, which tows it, has a mean error of "
        f"{_cm(_error(table, 'slowed', 'middle'))} against {_cm(_error(table, 'linked', 'middle'))}"
        f" linked, and its largest distance from the path (the \"shortcut\") is "
        f"{shortcut.text(1, 100, 'cm')} against {healthy.text(1, 100, 'cm')} when all are "
        f"healthy ({_apart(shortcut, healthy)}). Without the cable the slowed robot ends "
        f"{_cm(_error(table, 'slowed_unlinked', 'rear', 'final_error_m'))} behind (mean "
        f"{_cm(_error(table, 'slowed_unlinked', 'rear'))}): the cable makes the team tow its "
        "slow member.",
        f"**Fig. 2.7 (rear robot switched off): {dragged.verdict(side=1)}.** The switched-off "
        f"robot is dragged along {dragged.text(2, unit='m')}, whereas unlinked it travels "
        f"{number(stuck.ours, 2)} m, as the thesis says. The middle robot that drags it lags "
        f"its reference {lag.text(1)} times its linked error.",
    ]
    if resistance is not None and len(resistance):
        bullets.append(_resistance_text(resistance))
    return commentary(bullets)


def _apart(first, second) -> str:
    """Whether two intervals over seeds overlap ("not separated") or not."""
    if first.low > second.high:
        return "above it"
    if first.high < second.low:
        return "below it"
    return "not separated"


def _said(sequence: str) -> str:
    return f"*{sequence}*"


def _thesis_text(result) -> str:
    """A qualitative thesis statement without its figure reference: "a > b (Fig. 2.3a-d)"."""
    return str(result.thesis).split(" (")[0]


def _ratio_verdict(result) -> str:
    """A linked-over-unlinked ratio against the thesis's claim that it exceeds 1."""
    return {"replicated": "reproduced", "not separated": "not separated from no effect",
            "contradicts": "contradicted"}[result.verdict(1.0, side=1)]


def _pair_verdict(follower, leader) -> str:
    """The followers' and the leader's linked-over-unlinked ratios against the thesis's claims
    that both exceed 1 (errors passed along the cable, the leader's corrections impeded)."""
    first, second = _ratio_verdict(follower), _ratio_verdict(leader)
    if first == second:
        return f"{first} for the followers and the leader"
    return f"{first} for the followers, {second} for the leader"


def _picture(follower, leader) -> str:
    """The clause naming the thesis's picture of Fig. 2.5, when both ratios replicate it."""
    if _ratio_verdict(follower) == _ratio_verdict(leader) == "reproduced":
        return (", the thesis's picture of errors passed along the cable and the leader's "
                "corrections impeded")
    return ""


def _resistance_text(resistance: pd.DataFrame) -> str:
    parts = []
    for value, runs in resistance.groupby("off_resistance_N"):
        travel = runs["switched_off_travel_m"]
        parts.append(f"at {value:g} N it travels {number(travel.min(), 2)}–"
                     f"{number(travel.max(), 2)} m over the {count(len(runs), 'run')} (the leader "
                     f"{number(runs['leader_mean_error_m'].max(), 2)} m behind at most, on "
                     "average over the run)")
    return ("**How catastrophic is a switched-off robot?** It depends on its resistance "
            "against the others' traction (table above): " + "; ".join(parts) + ".")




def headline(data_dir=DATA, profile: str = "quick") -> str | None:
    """README's chapter 2 sentence: the analytic checks passed and the switched-off robot's
    travel (Fig. 2.7) with its verdict."""
    table = read_table(data_dir, "ch2_validation")
    results = Results(data_dir, profile)
    dragged = results.get("fig_2_7", "switched_off_travel_linked_m")
    if table is None or dragged is None:
        return None
    checks = table.dropna(subset=["tolerance"])
    passed = int(checks["passed"].astype(str).eq("True").sum())
    verdict = dragged.verdict(side=1)
    return (f"**Chapter 2.** The GEDS model passes {passed} of its {len(checks)} analytic "
            "checks (axial stretch, cantilever, elastica convergence, drag force, energy "
            "conservation and the robots' work); a switched-off robot is dragged along "
            f"{dragged.text(2, unit='m')} by the cable, as §2.2 says ({verdict}).")


__all__ = ["THESIS_N_CONTROL", "headline", "hose_model_commentary", "proof_of_concept_commentary"]
