"""What the chapter 2 notebooks cost, for ``python -m hosekit.run --estimate``.

:func:`hose_model_plan` and :func:`proof_of_concept_plan` list the work of
``notebooks/ch2_hose_model`` and ``notebooks/ch2_proof_of_concept`` as
:class:`hosekit.costs.Work` items, from the same sizes the notebooks use
(:data:`~hosekit.ch2.validation.CONVERGENCE_N_CONTROL`,
:data:`~hosekit.ch2.validation.PRESTRAIN_HOSES`,
:func:`~hosekit.ch2.experiments.proof_of_concept_setup`,
:func:`~hosekit.ch2.experiments.path_periods`).
Everything runs in the notebook's own process (no sweep). What is timed:

- the hose model: the five validation checks at 10 control points, one convergence point
  (elastica and cantilever) per control-point count, laying one random hose by both
  selections, and the tip-drag scenario;
- the proof of concept: one control period of a path-following run, linked (the GEDS cable
  between the robots) and unlinked, and one of the line-following run. A "simulator step" of
  this notebook is one control period of the team (0.1 s).

What is modeled: every linked path-following run is charged at the default robots' and
cable's price per period (the weak robots, the other slacks and resistances may make the
cable's Newton solves cheaper or dearer). The first call of every numba kernel compiles it
(tens of seconds on a fresh clone, once per machine thanks to numba's cache): not counted.
"""

from __future__ import annotations

import numpy as np

from hosekit import check_profile
from hosekit.ch2 import experiments, scenarios, validation
from hosekit.ch2.heuristics import LineFollowingParams, PathFollowingParams
from hosekit.costs import Probe, Sample, Work, timed_on_free_core
from hosekit.geds import HoseParams, SolverParams

SAMPLE_DURATION = 2.0
"""Simulated seconds of the sampled path- and line-following runs; our choice (a fraction of a
second of compute)."""


# --- probes: the hose model -------------------------------------------------------------------

def validation_checks_sample(budget: float) -> Sample:
    """Seconds of the five validation checks at 10 control points."""
    params = HoseParams()
    seconds, _, calls = timed_on_free_core(
        lambda: validation.validation_table(params, n_values=()) is None, budget)
    return Sample(seconds, 0.0, f"validation checks: {calls} timed, {seconds:.3f} s each")


def convergence_sample(n_control: int, budget: float) -> Sample:
    """Seconds of one convergence point (elastica and cantilever) at ``n_control``."""
    params = HoseParams()

    def point():
        validation.elastica_case(params, 2.0, n_control)
        validation.cantilever_tip(params, 1e-3, n_control)
        return 0.0

    seconds, _, calls = timed_on_free_core(point, budget)
    return Sample(seconds, 0.0, f"convergence point at {n_control} control points: {calls} "
                  f"timed, {1e3 * seconds:.1f} ms each")


def prestrain_sample(n_control: int, budget: float) -> Sample:
    """Seconds to lay one random hose by both selections (the prestrain table's unit)."""
    from hosekit.deploy.initial import random_polyline, rounded_centerline

    params = HoseParams()
    rng = np.random.default_rng(0)

    def lay():
        centerline = rounded_centerline(random_polyline(rng, params.length, 3, 60.0), 0.25)
        validation.prestrain_by_selection([centerline], params, n_control)
        return 0.0

    seconds, _, calls = timed_on_free_core(lay, budget, minimum=3)
    return Sample(seconds, 0.0, f"prestrain: {calls} random hoses laid both ways, "
                  f"{1e3 * seconds:.1f} ms each")


def drag_sample(n_control: int, budget: float) -> Sample:
    """Seconds and integrator steps of the tip-drag scenario."""
    params, solver = HoseParams(), SolverParams(n_control=n_control)
    seconds, steps, calls = timed_on_free_core(
        lambda: float(len(scenarios.drag_tip(params, solver).times)), budget)
    return Sample(seconds, steps, f"tip drag: {calls} timed, {seconds:.3f} s and "
                  f"{steps:.0f} recorded steps each")


# --- probes: the proof of concept -------------------------------------------------------------

def path_period_sample(linked: bool, budget: float) -> Sample:
    """Seconds per control period of a path-following run, ``linked`` by the cable or not."""
    params = PathFollowingParams(duration=SAMPLE_DURATION)
    periods = experiments.path_periods(params) + 1
    case = "linked" if linked else "unlinked"

    def run():
        experiments.run_path_following(case, params, seed=0)
        return float(periods)

    seconds, _, calls = timed_on_free_core(run, budget)
    return Sample(seconds / periods, 1.0, f"path following, {case}: {calls} runs of "
                  f"{periods} periods timed, {1e3 * seconds / periods:.2f} ms per period")


def line_period_sample(budget: float) -> Sample:
    """Seconds per control period of the line-following run (electrical cable)."""
    params = LineFollowingParams(duration=SAMPLE_DURATION)
    periods = line_periods(params)
    seconds, _, calls = timed_on_free_core(
        lambda: experiments.run_line_following(params) is None, budget)
    return Sample(seconds / periods, 1.0, f"line following: {calls} runs of {periods} periods "
                  f"timed, {1e3 * seconds / periods:.2f} ms per period")


def line_periods(params: LineFollowingParams) -> int:
    """Control periods :func:`~hosekit.ch2.experiments.run_line_following` records."""
    return int(round(params.duration / params.control_period)) + 1


# --- plans ------------------------------------------------------------------------------------

def hose_model_plan(profile: str, n_control: int = 10, **_) -> list[Work]:
    """The work of ``notebooks/ch2_hose_model.ipynb`` at ``profile`` (its parameters)."""
    check_profile(profile)
    n_hoses = validation.PRESTRAIN_HOSES[profile]
    items = [Work("validation checks (10 control points)",
                  ((Probe(validation_checks_sample), 1.0),)),
             Work(f"prestrain: {n_hoses} random hoses, two selections",
                  ((Probe(prestrain_sample, (n_control,)), float(n_hoses)),)),
             Work("tip drag", ((Probe(drag_sample, (n_control,)), 1.0),))]
    items += [Work(f"convergence: {n} control points", ((Probe(convergence_sample, (n,)), 1.0),))
              for n in validation.CONVERGENCE_N_CONTROL[profile]]
    return items


def path_runs(setup: experiments.ProofOfConceptSetup) -> dict[str, tuple[int, int]]:
    """Path-following runs of the notebook by table: name -> ``(linked runs, unlinked runs)``."""
    n_seeds, few = len(setup.seeds), len(setup.seeds[:3])
    return {
        # run_seeds: the four cases (three linked) and two unlinked counterfactuals per seed
        "path following: four cases and two counterfactuals": (3 * n_seeds, 3 * n_seeds),
        "noise sensitivity": (len(setup.noise_scales) * len(setup.slacks) * few,) * 2,
        "robot strength": (len(setup.strengths) * few,) * 2,
        "weak robots' link effect": (n_seeds, n_seeds),
        "off-resistance sensitivity": (len(setup.resistances) * n_seeds, 0),
    }


def proof_of_concept_plan(profile: str, seed: int = 0, n_seeds: int = 0,
                          heading_noise: float = 0.2, slack: float = 0.1, **_) -> list[Work]:
    """The work of ``notebooks/ch2_proof_of_concept.ipynb`` at ``profile`` (its parameters)."""
    setup = experiments.proof_of_concept_setup(profile, seed=seed, n_seeds=n_seeds,
                                               heading_noise=heading_noise, slack=slack)
    periods = experiments.path_periods(setup.path_params) + 1
    model = ("proof of concept: every linked run charged at the default robots' and cable's "
             "price per control period")
    line = line_periods(setup.line_params)
    items = [Work("line following (electrical cable)", ((Probe(line_period_sample), line),),
                  sim_steps=line)]
    for label, (linked, unlinked) in path_runs(setup).items():
        parts = ((Probe(path_period_sample, (True,)), linked * periods),
                 (Probe(path_period_sample, (False,)), unlinked * periods))
        items.append(Work(f"{label}: {linked} linked, {unlinked} unlinked runs", parts,
                          model=model if linked else ""))
    return items
