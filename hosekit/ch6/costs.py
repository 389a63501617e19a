"""What ``notebooks/ch6_future_work`` costs, for ``python -m hosekit.run --estimate``.

:func:`future_work_plan` lists the notebook's sweeps from the same size table and configuration
functions the notebook runs (:data:`~hosekit.ch6.layered.LAYERED_SIZES`,
:func:`~hosekit.ch6.layered.transfer_configs`, :func:`~hosekit.ch6.layered.agreement_configs`,
:func:`~hosekit.ch6.layered.ceiling_configs`) as :class:`hosekit.costs.Work` items, priced by
the experiment core's probes (:mod:`hosekit.experiment.pricing`) on the same task:

- the GEDS phase of a transfer run as a training run of its algorithm, episodes and test
  protocol (TRQ-learning's simulator calls modeled from chapter 5's recorded runs);
- the simple-model phase as TRQ-learning episodes *on GEDS*: an upper bound (the chain's action
  costs about 1/2 to 1/5 of GEDS's, ``benchmarks/bench_simple_model.py``), with its GEDS
  learning-curve tests;
- a model-agreement walk as one greedy episode per configuration on each model;
- a ceiling search at the node budget of its size (the recorded chapter 5 searches are of the
  GEDS model only): an upper bound.
"""

from __future__ import annotations

from hosekit import check_profile
from hosekit.ch6 import layered
from hosekit.costs import Probe, Work
from hosekit.deploy.settings import TaskConfig
from hosekit.experiment import pricing
from hosekit.experiment.protocol import LearningRun


def _phase_view(config: layered.TransferRun, *, algorithm: str, n_episodes: int,
                test_every: int, n_validation: int, task=None, hose=None):
    """One phase of a transfer run as a plain learning run of the same task and hose (what the
    probes price) and its greedy test episodes (learning-curve points and validation);
    ``task`` and ``hose`` stand in for the run's own (a single-robot task pricing a team's)."""
    view = LearningRun(task=config.task if task is None else task,
                       hose=config.hose if hose is None else hose, algorithm=algorithm,
                       n_episodes=n_episodes, n_validation=n_validation)
    return view, pricing.curve_tests(n_episodes, test_every, config.n_curve_tests) + n_validation


def _transfer_work(label: str, config: layered.TransferRun, seeds: int, sweep: str,
                   calls_model, reading: str, task=None, hose=None, model: str = "") -> Work:
    """One transfer protocol's jobs: its simple-model phase, then its GEDS phase, each priced
    as a chapter 5 run of its algorithm and length (:func:`_deploy_view`); the last phase
    carries the GEDS validation episodes. ``model`` replaces the notes of what is modeled."""
    phases = []
    if config.pretrain_episodes:
        last = config.n_validation if not config.n_episodes else 1
        phases.append(_phase_view(config, algorithm=config.pretrain_algorithm,
                                  n_episodes=config.pretrain_episodes,
                                  test_every=config.pretrain_test_every, n_validation=last,
                                  task=task, hose=hose))
    if config.n_episodes:
        phases.append(_phase_view(config, algorithm=config.algorithm,
                                  n_episodes=config.n_episodes, test_every=config.test_every,
                                  n_validation=config.n_validation, task=task, hose=hose))
    parts, episodes, tests, notes = [], 0, 0, []
    for phase, phase_tests in phases:
        work = pricing.run_work(label, phase, seeds, sweep, calls_model, reading,
                                tests=phase_tests)
        parts += list(work.parts)
        episodes += work.episodes
        tests += work.tests
        if work.model:
            notes.append(work.model)
    if config.pretrain_episodes:
        notes.append("simple-model episodes charged at GEDS prices (an upper bound)")
    return Work(label, tuple(parts), seeds, sweep, episodes, tests,
                model=model or "; ".join(dict.fromkeys(notes)))


def future_work_plan(profile: str, n_seeds: int = 0, data_dir=None, **_) -> list[Work]:
    """The jobs of ``notebooks/ch6_future_work.ipynb`` at ``profile`` (its parameters)."""
    check_profile(profile)
    size = layered.LAYERED_SIZES[profile]
    seeds = n_seeds if n_seeds > 0 else size.n_seeds
    items: list[Work] = []
    models = {reading: pricing.single_robot_trq_model(reading, data_dir)
              for reading in layered.READINGS}

    def calls_model_of(reading):
        points, tail, note = models[reading]

        def calls_model(run):
            return pricing.trq_calls(run.n_episodes, points.get(run.state_model, []),
                                       run.task.step_limit, tail), note
        return calls_model

    for config in layered.transfer_configs(size):
        reading = config.task.reading
        label = (f"transfer {layered.PROTOCOL_LABELS[config.protocol]}, "
                 f"{config.task.cell_size:g} m ({reading} reading)")
        items.append(_transfer_work(label, config, seeds, "transfer", calls_model_of(reading),
                                    reading))

    team_seeds = n_seeds if n_seeds > 0 else size.team_n_seeds
    for config in layered.team_transfer_configs(size):
        reading = config.task.reading
        proxy = LearningRun(task=TaskConfig.for_reading(reading, cell_size=config.task.cell_size,
                                                        state_model="X1", reward_code=10))
        label = (f"two-robot transfer {layered.PROTOCOL_LABELS[config.protocol]}, "
                 f"{config.task.cell_size:g} m ({reading} reading)")
        items.append(_transfer_work(
            label, config, team_seeds, "two-robot transfer", calls_model_of(reading), reading,
            task=proxy.task, hose=proxy.hose,
            model="two-robot transfer priced as single-robot X1 runs of the same lengths on "
                  "each model's phase (our approximation)"))

    for config in layered.agreement_configs(size):
        reading = config.task.reading
        probe_run = LearningRun(task=config.task, algorithm="q_learning")
        q_probe = Probe(pricing.q_episode_sample,
                        (pricing.probe_config(probe_run, "q_learning", reading),))
        items.append(Work(f"model agreement, {config.task.cell_size:g} m ({reading} reading)",
                          ((q_probe, 2 * config.n_configurations),), 1, "agreement",
                          tests=config.n_configurations,
                          model="a walk charged as one greedy episode on each model"))

    for config in layered.ceiling_configs(size):
        reading = config.task.reading
        probe_run = LearningRun(task=config.task.replace(hose_model="geds"), algorithm="trq")
        nodes = getattr(config, "max_nodes", size.ceiling_nodes)
        work = pricing.search_work(
            f"ceiling, {config.task.cell_size:g} m, {config.task.hose_model} model "
            f"({reading} reading)", probe_run, config.n_configurations, nodes, "ceilings",
            reading)
        items.append(Work(work.label, work.parts, work.jobs, work.sweep, work.episodes,
                          work.tests, work.sim_steps,
                          model="each search charged its whole node budget (an upper bound)"))
    return items
