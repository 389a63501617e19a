"""What ``notebooks/ch3_consensus_control`` costs, for ``python -m hosekit.run --estimate``.

:func:`consensus_control_plan` lists the notebook's closed-loop simulations as
:class:`hosekit.costs.Work` items, from the notebook's own sizes and configurations
(:func:`~hosekit.ch3.experiments.profile_sizes`,
:func:`~hosekit.ch3.experiments.sensitivity_sweeps`,
:func:`~hosekit.ch3.experiments.weak_robot_config`):
Tables 3.1 and 3.2 (every hose model, both experiments, each seed with and without the hose)
in the notebook's process, then the five sensitivity sweeps, one job per configuration and
seed (:func:`~hosekit.ch3.experiments.growth_job`: the ``Ks = 0`` run and one run per model and
stiffness), on the workers (in the notebook's process at ``smoke``, as the notebook runs them).
Simulator steps are counted exactly (:attr:`ExperimentConfig.steps`); one step is priced by
timing default runs of the closed loop. The consensus figures (two short runs of the
estimator alone) are not counted.
"""

from __future__ import annotations

import numpy as np

from hosekit import check_profile
from hosekit.ch3 import experiments as ex
from hosekit.costs import Probe, Sample, Work, timed_on_free_core


def closed_loop_sample(budget: float) -> Sample:
    """Seconds per simulator step of the closed loop (Experiment A with the hose, defaults)."""
    config = ex.weak_robot_config(0, 40.0)
    rng = np.random.default_rng(0)
    seconds, steps, calls = timed_on_free_core(
        lambda: float(ex.run_experiment(config, rng).e_pos is not None and config.steps),
        budget, minimum=3)
    return Sample(seconds / steps, 1.0, f"closed loop: {calls} runs of {steps:.0f} steps "
                  f"timed, {1e6 * seconds / steps:.2f} us per step")


def _steps(weak_robot: int, params: ex.ControlParams) -> int:
    return ex.weak_robot_config(weak_robot, 0.0, params=params).steps


def consensus_control_plan(profile: str, stiffness: float = 40.0, weak_fmax: float = 2.5,
                           healthy_fmax: float = 5.0, **_) -> list[Work]:
    """The work of ``notebooks/ch3_consensus_control.ipynb`` at ``profile`` (its parameters)."""
    check_profile(profile)
    sizes = ex.profile_sizes(profile)
    params, models = ex.ControlParams(), list(ex.MODELS)
    probe = Probe(closed_loop_sample)
    items = []
    for model in models:
        for name, weak_robot in ex.EXPERIMENT_WEAK_ROBOT.items():
            steps = 2 * _steps(weak_robot, ex.model_params(model, params))
            items.append(Work(f"Table 3.{'12'[name == 'B']}: {model}, with and without hose",
                              ((probe, float(steps)),), jobs=sizes["n_seeds"],
                              sim_steps=float(steps)))
    serial = profile == "smoke"  # the notebook's executor: serial at smoke
    sweeps = ex.sensitivity_sweeps(sizes, models, stiffness, params, weak_fmax, healthy_fmax)
    for name, (configs, n_seeds) in sweeps.items():
        for config in configs:
            runs = 1 + len(config.models) * len(config.stiffnesses)
            steps = runs * _steps(config.weak_robot, config.params)
            labels = ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}"
                               for k, v in config.labels.items())
            items.append(Work(f"{name} sweep: {labels}", ((probe, float(steps)),),
                              jobs=n_seeds, sweep=None if serial else name,
                              sim_steps=float(steps)))
    return items
