"""Chapter 3's sweeps: :func:`growth_job` (one seed of the hose comparison, a
:func:`hosekit.sweeps.run_sweep` job on a :class:`GrowthRun`), the configurations of the
notebook's sensitivity studies and heat maps (:func:`growth_configs`,
:func:`sensitivity_sweeps`), their runner (:func:`run_growth_sweep`), and Experiments A and B
for every model on common seeds (:func:`run_models`)."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from hosekit import validate
from hosekit.ch3.loop import hose_effect, run_experiment
from hosekit.ch3.settings import (
    EXPERIMENT_WEAK_ROBOT,
    MODELS,
    ControlParams,
    model_params,
    weak_robot_config,
)
from hosekit.sweeps import jobs, run_sweep


def growth_measures(e_pos_without, e_pos_with, weak_robot: int) -> dict:
    """The hose's effect on one run pair (per-robot e_pos in m^2, without and with the hose):
    ``growth_percent`` of the total, ``weak_change_percent`` of the weak robot's own e_pos,
    ``healthy_increase`` (summed increase of the other robots, m^2), ``damped`` (the increase
    falls strictly with distance from the weak robot on each side, 1.0 or 0.0), and without the
    hose the weak robot's e_pos ``weak_without`` and the other robots' mean ``healthy_without``
    (m^2)."""
    without = np.asarray(e_pos_without, dtype=np.float64)
    with_hose = np.asarray(e_pos_with, dtype=np.float64)
    increase = with_hose - without
    return {"growth_percent": 100.0 * (with_hose.sum() / without.sum() - 1.0),
            "weak_change_percent": 100.0 * (with_hose[weak_robot] / without[weak_robot] - 1.0),
            "healthy_increase": float(np.delete(increase, weak_robot).sum()),
            "damped": float(_damped(increase, weak_robot)),
            "weak_without": float(without[weak_robot]),
            "healthy_without": float(np.delete(without, weak_robot).mean())}


def _damped(increase, weak_robot):
    ahead = increase[weak_robot + 1:]
    behind = increase[:weak_robot][::-1]
    return bool(np.all(np.diff(ahead) < 0) and np.all(np.diff(behind) < 0))


@dataclass(frozen=True, eq=False)
class GrowthRun:
    """One :func:`growth_job` configuration: a weak robot, the force bounds, the stiffnesses and
    models compared on one seed, and the labels its rows carry."""

    weak_robot: int
    """Index of the weak robot from the rear (:data:`EXPERIMENT_WEAK_ROBOT`)."""
    weak_fmax: float
    """Force bound of the weak robot, N (thesis §3.4: 2.5)."""
    healthy_fmax: float
    """Force bound of the other robots, N (thesis §3.4: 5)."""
    stiffnesses: tuple
    """Hose spring constants Ks run with the hose, N/m."""
    models: tuple
    """Keys of :data:`MODELS`, each run at every stiffness."""
    params: ControlParams
    """The unstated values; each model replaces their hose law and bound."""
    labels: dict
    """Copied to every output row (the experiment, the bound, the swept values)."""


def growth_job(config: GrowthRun, rng: np.random.Generator) -> dict:
    """One seed of the hose comparison for several models (a :func:`hosekit.sweeps.run_sweep`
    job): the ``Ks = 0`` run once, then every model at every stiffness, all on the same random
    draws (common random numbers; at ``Ks = 0`` every model is the same).

    Returns per-robot e_pos (m^2) without the hose and per model and stiffness.
    """
    state = rng.bit_generator.state

    def run(stiffness, params):
        rng.bit_generator.state = state
        return run_experiment(weak_robot_config(config.weak_robot, stiffness,
                                                config.weak_fmax, config.healthy_fmax,
                                                params=params), rng).e_pos.tolist()

    with_hose = {}
    for model in config.models:
        params = model_params(model, config.params)
        with_hose[model] = [run(float(ks), params) for ks in config.stiffnesses]
    return {"e_pos_without": run(0.0, config.params), "e_pos_with": with_hose}


def growth_configs(models, stiffnesses, params: ControlParams | None = None,
                   experiments=("A", "B"), weak_fmax=2.5, healthy_fmax: float = 5.0,
                   **axes) -> list[GrowthRun]:
    """The :func:`growth_job` configurations of a sweep: every experiment (``"A"``, ``"B"``),
    every weak-robot bound (``weak_fmax``, N: a number or a list) and the cartesian product of
    ``axes``, each a :class:`ControlParams` field with a list of values (``speed=[0.1, 0.2]``).
    The experiment, the bound and the axis values are copied to ``labels``."""
    models = tuple(validate.choice("models", m, MODELS) for m in models)
    stiffnesses = tuple(validate.non_negative("stiffnesses", k, "N/m") for k in stiffnesses)
    if not models or not stiffnesses:
        raise ValueError("models and stiffnesses must be non-empty")
    params = ControlParams() if params is None else params
    unknown = sorted(set(axes) - set(ControlParams.__dataclass_fields__))
    if unknown:
        raise ValueError(f"axes must be ControlParams fields, got {unknown}")
    fmaxes = list(np.atleast_1d(weak_fmax))
    fmaxes = [validate.positive("weak_fmax", float(f), "N") for f in fmaxes]
    healthy_fmax = validate.positive("healthy_fmax", healthy_fmax, "N")
    configs = []
    for experiment in experiments:
        validate.choice("experiments", experiment, EXPERIMENT_WEAK_ROBOT)
        for fmax in fmaxes:
            for values in itertools.product(*(list(v) for v in axes.values())):
                changes = dict(zip(axes, values, strict=True))
                configs.append(GrowthRun(
                    weak_robot=EXPERIMENT_WEAK_ROBOT[experiment], weak_fmax=fmax,
                    healthy_fmax=healthy_fmax, stiffnesses=stiffnesses, models=models,
                    params=replace(params, **changes),
                    labels={"experiment": experiment, "weak_fmax": fmax, **changes}))
    return configs


def run_growth_sweep(configs, n_seeds: int, root_seed: int, progress: bool = True,
                     **sweep_options) -> pd.DataFrame:
    """Run :func:`growth_job` for every configuration and seed on
    :func:`hosekit.sweeps.run_sweep` (local processes by default, Dask when a scheduler is set,
    cached on disk; ``sweep_options`` go to ``run_sweep``). One row per (configuration, seed,
    model, Ks) with the labels and :func:`growth_measures`."""
    n_seeds = validate.integer("n_seeds", n_seeds, minimum=1)
    sweep = run_sweep(jobs(growth_job, list(configs), n_seeds), root_seed, progress=progress,
                      **sweep_options)
    sweep.raise_if_failed()
    rows = []
    for job, result in sweep.done():
        config = job.config
        without = np.array(result["e_pos_without"])
        for model, per_ks in result["e_pos_with"].items():
            for ks, e_pos in zip(config.stiffnesses, per_ks, strict=True):
                rows.append({**config.labels, "model": model, "Ks": ks,
                             "replicate": job.replicate,
                             **growth_measures(without, np.array(e_pos), config.weak_robot)})
    return pd.DataFrame(rows)


def run_models(models, seeds: dict, stiffness: float = 40.0, weak_fmax: float = 2.5,
               healthy_fmax: float = 5.0, params: ControlParams | None = None,
               record_every: int = 5) -> dict:
    """Experiments A and B for every model, each model on the same seeds (common random
    numbers): ``{(model, experiment): HoseEffect}``.

    ``seeds`` maps an experiment (``"A"``, ``"B"``) to its list of ``numpy.random.SeedSequence``;
    traces are kept every ``record_every`` steps (0 for none).
    """
    for model in models:
        validate.choice("models", model, MODELS)
    effects = {}
    for model in models:
        model_settings = model_params(model, params)
        for name, sequences in seeds.items():
            validate.choice("seeds", name, EXPERIMENT_WEAK_ROBOT)
            config = weak_robot_config(EXPERIMENT_WEAK_ROBOT[name], stiffness, weak_fmax,
                                       healthy_fmax, params=model_settings)
            rngs = [np.random.default_rng(sequence) for sequence in sequences]
            effects[model, name] = hose_effect(config, rngs, record_every)
    return effects


def sensitivity_sweeps(sizes: dict, models, stiffness: float, params: ControlParams,
                       weak_fmax: float, healthy_fmax: float) -> dict[str, tuple[list, int]]:
    """The notebook's sensitivity sweeps and heat map: sweep name -> ``(growth_configs,
    seeds)`` for :func:`run_growth_sweep`, from ``sizes`` (:func:`profile_sizes`)."""
    def growth(kps=None, **axes):
        if kps is None:
            return growth_configs(models, (stiffness,), params, weak_fmax=weak_fmax,
                                  healthy_fmax=healthy_fmax, **axes)
        # the notebook's axis order: the other axes first, then the gains
        return [config for kp in kps
                for config in growth_configs(models, (stiffness,), params,
                                             weak_fmax=weak_fmax, healthy_fmax=healthy_fmax,
                                             **axes, tracker_kp=[kp], tracker_ki=[kp / 4])]

    return {
        "speed": (growth(speed=sizes["speeds"]), sizes["sensitivity_seeds"]),
        "tracker gains": (growth(kps=sizes["tracker_kps"]), sizes["sensitivity_seeds"]),
        "start": (growth(start=["rest", "cruise"]), sizes["start_seeds"]),
        "speed x gain": (growth(kps=sizes["joint_kps"], speed=sizes["joint_speeds"]),
                         sizes["joint_seeds"]),
        "Ks x Fmax": (growth_configs(models, sizes["sweep_ks"], params, experiments=("A",),
                                     healthy_fmax=healthy_fmax, weak_fmax=sizes["sweep_fmax"]),
                      sizes["sweep_seeds"]),
    }


__all__ = ["GrowthRun", "growth_configs", "growth_job", "growth_measures", "run_growth_sweep",
           "run_models", "sensitivity_sweeps"]
