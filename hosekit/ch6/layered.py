"""The thesis's future work (ch. 6), measured: learn on a simple hose model, refine on GEDS.

Four transfer protocols on the single-robot task of chapter 5 (X1, reward system 10, the
thesis's TRQ row of Table 5.3), each a :class:`TransferRun` run by the sweep job
:func:`transfer_job`:

- ``"geds"`` (a): TRQ-learning on GEDS from scratch, the chapter 5 baseline;
- ``"simple_only"`` (b): TRQ-learning on the simple chain model only
  (:mod:`hosekit.chain`), tested on GEDS;
- ``"simple_then_trq"`` (c): (b), then TRQ-learning on GEDS for ``n_episodes``, starting from
  the simple model's Q-values with an empty transition cache (its cached transitions are the
  simple model's, not GEDS's);
- ``"simple_then_q"`` (d): the same refinement with Q-learning.

Every test is on GEDS: learning-curve points of ``n_curve_tests`` greedy episodes against the
GEDS simulator steps and the wall time spent training (the simple model's included), and a
final validation of ``n_validation`` fresh greedy episodes. :func:`agreement_job` measures how
far apart the two models are (same configuration, same action: same next tabular state? same
outcome class?); the ceilings come from :func:`hosekit.experiment.planner.ceiling_job` on each
model (``TaskConfig.hose_model``).
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pandas as pd

from hosekit import validate
from hosekit.agents import make_agent
from hosekit.deploy import HoseDeployEnv, TaskConfig
from hosekit.deploy.base import REFUSED
from hosekit.deploy.settings import ComposedRun, TeamConfig
from hosekit.deploy.team import HoseTeamEnv, StateIndex, TabularIndex, restore_row
from hosekit.experiment.protocol import OUTCOMES, RATES, LearningRun, greedy_outcomes, summarise
from hosekit.geds import HoseParams
from hosekit.report import replication_row
from hosekit.stats import mean_ci, wilson_interval
from hosekit.sweeps import job_streams

PROTOCOLS = ("geds", "simple_only", "simple_then_trq", "simple_then_q")
"""The transfer protocols (a)–(d) (see the module docstring)."""

PROTOCOL_LABELS = {"geds": "(a) GEDS only, TRQ", "simple_only": "(b) simple only, TRQ",
                   "simple_then_trq": "(c) simple, then GEDS with TRQ",
                   "simple_then_q": "(d) simple, then GEDS with Q-learning"}
"""Display names of the protocols."""

GEDS_ALGORITHM = {"geds": "trq", "simple_only": "trq", "simple_then_trq": "trq",
                  "simple_then_q": "q_learning"}
"""The algorithm of each protocol's GEDS phase (``simple_only`` has none: 0 episodes)."""

INFEASIBLE = "infeasible move"
"""Outcome class of every refused move: force limit, strain cap, out of reach, solver error."""


def outcome_class(outcome: str, reason: str) -> str:
    """The class of a step's outcome compared between models: ``"goal"``, ``"inconclusive"``,
    each failure reason of §5.3 as the task names it, and every refused move (force limit,
    strain cap, out of reach, simulator error) as :data:`INFEASIBLE`, whether it fails the
    episode or, under the thesis reading, the episode goes on after it."""
    if reason in REFUSED:
        return INFEASIBLE
    if outcome != "failure":
        return outcome
    if reason.startswith("infeasible") or reason.startswith("simulator error"):
        return INFEASIBLE
    return reason


@dataclass(frozen=True)
class TransferRun(LearningRun):
    """One transfer run: the task (learnt and tested on GEDS), the hose, the protocol, the
    simple-model pre-training and the GEDS training; ``algorithm`` and ``n_episodes`` are the
    GEDS phase's."""

    task_class: ClassVar[type] = TaskConfig

    task: TaskConfig = None
    """The task on GEDS (:class:`~hosekit.deploy.settings.TaskConfig`; its ``hose_model`` must
    be "geds"); None = its defaults."""
    algorithm: str = "trq"
    """Algorithm of the GEDS phase: :data:`GEDS_ALGORITHM` of the protocol."""
    protocol: str = "geds"
    """One of :data:`PROTOCOLS`."""
    pretrain_episodes: int = 0
    """Training episodes on the simple model (protocols b–d; 0 for a), episodes (our choice)."""
    pretrain_algorithm: str = "trq"
    """Algorithm on the simple model (our choice: TRQ-learning, as Table 5.3's X1 row)."""
    test_every: int = 1000
    """GEDS training episodes between two learning-curve points (thesis §5.3: 1000)."""
    pretrain_test_every: int = 1000
    """Simple-model training episodes between two learning-curve points (our choice)."""
    n_curve_tests: int = 100
    """Greedy GEDS test episodes per learning-curve point (thesis §5.3: 100)."""

    def __post_init__(self):
        super().__post_init__()
        validate.choice("protocol", self.protocol, PROTOCOLS)
        if self.task.hose_model != "geds":
            raise ValueError(f"task.hose_model must be 'geds' (runs are tested on GEDS; the "
                             f"simple model is for pre-training), got {self.task.hose_model!r}")
        if self.algorithm != GEDS_ALGORITHM[self.protocol]:
            raise ValueError(f"algorithm must be {GEDS_ALGORITHM[self.protocol]!r} for protocol "
                             f"{self.protocol!r}, got {self.algorithm!r}")
        validate.integer("pretrain_episodes", self.pretrain_episodes, 0)
        validate.choice("pretrain_algorithm", self.pretrain_algorithm, ("q_learning", "trq"))
        if (self.protocol == "geds") != (self.pretrain_episodes == 0):
            raise ValueError(f"pretrain_episodes must be 0 for protocol 'geds' and positive "
                             f"for the others, got {self.pretrain_episodes} for "
                             f"{self.protocol!r}")
        if self.protocol == "simple_only" and self.n_episodes:
            raise ValueError(f"n_episodes must be 0 for protocol 'simple_only' (no GEDS "
                             f"training), got {self.n_episodes}")
        validate.integer("test_every", self.test_every, 1)
        validate.integer("pretrain_test_every", self.pretrain_test_every, 1)
        validate.integer("n_curve_tests", self.n_curve_tests, 1)

    @property
    def simple_task(self) -> TaskConfig:
        """The same task on the simple model."""
        return self.task.replace(hose_model="simple")


@dataclass(frozen=True)
class TeamTransferRun(TransferRun):
    """One transfer run on the two-robot team task of §5.8–5.9 (:class:`TeamConfig`): the
    protocols of :class:`TransferRun`, the team's agents trained as
    :func:`hosekit.ch5.team.train_and_test` trains them (states numbered on first visit in a
    Q-table of ``state_capacity`` rows, TRQ restoring a state from its row). The simple model,
    the GEDS training and the GEDS tests share one state numbering, so a row of the
    pre-trained Q-table is the same state on GEDS."""

    task_class: ClassVar[type] = TeamConfig

    task: TeamConfig = None
    """The team task on GEDS (:class:`~hosekit.deploy.settings.TeamConfig`; its
    ``hose_model`` must be "geds"); None = its defaults."""
    state_capacity: int = 200_000
    """Rows of the Q-table (distinct states numbered on first visit, both models and the
    tests together); our choice, as :class:`hosekit.ch5.team.TeamRun`."""

    def __post_init__(self):
        super().__post_init__()
        validate.integer("state_capacity", self.state_capacity, 1)


def _train_in_blocks(agent, env, n_episodes: int, block: int, point,
                     restore_state=None) -> None:
    done = 0
    while done < n_episodes:
        step = min(block, n_episodes - done)
        agent.train(env, step, deterministic=True, progress=False, keep_history=False,
                    restore_state=restore_state)
        done += step
        point()


def _environments(config: TransferRun):
    """``(make(task, state_pool), restore_state, index)``: the environment builder of a run,
    the ``restore_state=`` its agents train with and the shared :class:`StateIndex` (None
    for the single-robot task). The team's are those of :func:`hosekit.ch5.team.learning_envs`
    and :func:`hosekit.ch5.team.trained_agent`, with one index for both models."""
    if isinstance(config, TeamTransferRun):
        index = StateIndex(config.state_capacity)

        def make(task, state_pool=False):
            return TabularIndex(HoseTeamEnv(task, hose_params=config.hose,
                                            state_pool=state_pool), index)
        return make, restore_row, index

    def make(task, state_pool=False):
        return HoseDeployEnv(task, hose_params=config.hose, state_pool=state_pool)
    return make, None, None


def transfer_job(config: TransferRun, rng: np.random.Generator) -> dict:
    """The sweep job of a :class:`TransferRun` (see the module docstring).

    The job's generator is split once into four independent streams: simple-model training,
    GEDS training, learning-curve tests, validation. Returns plain values: the validation
    rates (``success``, ``failure``, ``inconclusive``, ``n_validation``), the training cost
    (``geds_steps``, ``geds_resets``, ``geds_train_time_s``, ``simple_steps``,
    ``simple_train_time_s``, ``train_time_s``: both phases), ``job_time_s``, the failure
    reasons and the learning curve (``curve``: a dict of lists, one entry per point); for a
    :class:`TeamTransferRun` also ``states_numbered`` (distinct states of the shared
    numbering at the end).
    """
    if not isinstance(config, TransferRun):
        raise ValueError(f"config must be a TransferRun, got {type(config).__name__}")
    tic = time.perf_counter()
    pretrain_seed, train_seed, curve_seed, validation_seed = job_streams(rng, 4)
    settings = config.settings()
    make_env, restore_state, index = _environments(config)
    test_env = make_env(config.task)
    curve_rng = np.random.default_rng(curve_seed)
    curve = {name: [] for name in ("phase", "simple_episodes", "geds_episodes", "geds_steps",
                                   "simple_steps", "train_time_s", *RATES)}
    phases = {"simple": None, "geds": None}

    def point(phase: str):
        agent = phases[phase]
        simple, geds = phases["simple"], phases["geds"]
        counts = greedy_outcomes(test_env, agent.greedy_policy(), config.n_curve_tests,
                                 curve_rng.integers(0, 2**63 - 1))
        curve["phase"].append(phase)
        curve["simple_episodes"].append(simple.counters.episodes if simple else 0)
        curve["geds_episodes"].append(geds.counters.episodes if geds else 0)
        curve["geds_steps"].append(geds.counters.env_steps if geds else 0)
        curve["simple_steps"].append(simple.counters.env_steps if simple else 0)
        curve["train_time_s"].append(sum(a.counters.wall_time_s for a in (simple, geds) if a))
        for rate, outcome in zip(RATES, OUTCOMES, strict=True):
            curve[rate].append(counts[outcome] / config.n_curve_tests)

    q = None
    if config.pretrain_episodes:
        simple_env = make_env(config.simple_task, state_pool=True)
        phases["simple"] = make_agent(config.pretrain_algorithm, simple_env, settings,
                                      rng=np.random.default_rng(pretrain_seed))
        point("simple")
        _train_in_blocks(phases["simple"], simple_env, config.pretrain_episodes,
                         config.pretrain_test_every, lambda: point("simple"), restore_state)
        q = phases["simple"].q
    final = phases["simple"]
    if config.protocol != "simple_only":
        train_env = make_env(config.task, state_pool=True)
        # the Q-values carry over; the simple model's cached transitions do not
        phases["geds"] = make_agent(config.algorithm, train_env, settings,
                                    rng=np.random.default_rng(train_seed), q=q)
        if q is None:
            point("geds")
        _train_in_blocks(phases["geds"], train_env, config.n_episodes, config.test_every,
                         lambda: point("geds"), restore_state)
        final = phases["geds"]
    counts = greedy_outcomes(test_env, final.greedy_policy(), config.n_validation,
                             validation_seed)
    simple, geds = phases["simple"], phases["geds"]
    zero = 0.0
    result = {rate: counts[outcome] / config.n_validation
              for rate, outcome in zip(RATES, OUTCOMES, strict=True)}
    result.update(
        n_validation=config.n_validation,
        geds_episodes=geds.counters.episodes if geds else 0,
        geds_steps=geds.counters.env_steps if geds else 0,
        geds_resets=geds.counters.env_resets if geds else 0,
        geds_train_time_s=geds.counters.wall_time_s if geds else zero,
        simple_episodes=simple.counters.episodes if simple else 0,
        simple_steps=simple.counters.env_steps if simple else 0,
        simple_train_time_s=simple.counters.wall_time_s if simple else zero,
        train_time_s=sum(a.counters.wall_time_s for a in (simple, geds) if a),
        job_time_s=time.perf_counter() - tic,
        failure_reasons={reason: k / config.n_validation
                         for reason, k in sorted(counts["reasons"].items())},
        curve=curve)
    if index is not None:
        result["states_numbered"] = len(index)
    return result


# --- how far apart the two models are ---------------------------------------------------------

@dataclass(frozen=True)
class AgreementRun(ComposedRun):
    """The two models compared on the same configurations and actions (our design: the thesis
    defines no equivalence between models): random walks on GEDS from fresh Algorithm 5.1
    configurations; at every step, the simple model is put into GEDS's configuration and both
    execute the same action."""

    task: TaskConfig = None
    """The task (its ``hose_model`` is ignored: both models are run); None = its defaults."""
    hose: HoseParams = field(default_factory=HoseParams)
    """The hose (:class:`hosekit.geds.HoseParams`)."""
    n_configurations: int = 200
    """Fresh configurations walked from, configurations (our choice)."""

    def __post_init__(self):
        if self.task is None:
            object.__setattr__(self, "task", TaskConfig())
        if not isinstance(self.task, TaskConfig):
            raise ValueError(f"task must be a TaskConfig, got {type(self.task).__name__}")
        if not isinstance(self.hose, HoseParams):
            raise ValueError(f"hose must be a HoseParams, got {type(self.hose).__name__}")
        validate.integer("n_configurations", self.n_configurations, 1)


def agreement_job(config: AgreementRun, rng: np.random.Generator) -> dict:
    """The sweep job of an :class:`AgreementRun`.

    From each fresh configuration GEDS walks with uniformly random actions until a terminal
    state or the step limit; before each step the simple model is loaded with GEDS's exact
    configuration (hose, robot, goal) and takes the same action. Returns ``pairs`` (steps
    compared), ``same_state`` and ``same_outcome`` (counts of equal next tabular states and of
    equal :func:`outcome_class`), ``same_reset`` (configurations whose reset from the same seed
    gives both models the same initial state, over ``n_configurations``) and ``confusion``
    (``{"geds class|simple class": count}``).
    """
    if not isinstance(config, AgreementRun):
        raise ValueError(f"config must be an AgreementRun, got {type(config).__name__}")
    geds = HoseDeployEnv(config.task.replace(hose_model="geds"), hose_params=config.hose)
    simple = HoseDeployEnv(config.task.replace(hose_model="simple"), hose_params=config.hose)
    pairs = same_state = same_outcome = same_reset = 0
    confusion: Counter = Counter()
    for seed in rng.integers(0, 2**63 - 1, size=config.n_configurations):
        state, _ = geds.reset(seed=int(seed))
        same_reset += int(simple.reset(seed=int(seed))[0] == state)
        for _ in range(config.task.step_limit):
            action = int(rng.integers(len(geds.actions)))
            simple.load_snapshot(geds.snapshot())
            simple.steps = geds.steps
            simple.observe()
            simple_state, _, _, _, simple_info = simple.step(action)
            state, _, terminated, truncated, info = geds.step(action)
            pairs += 1
            same_state += int(simple_state == state)
            classes = (outcome_class(info["outcome"], info["reason"]),
                       outcome_class(simple_info["outcome"], simple_info["reason"]))
            same_outcome += int(classes[0] == classes[1])
            confusion["|".join(classes)] += 1
            if terminated or truncated:
                break
    return {"pairs": pairs, "same_state": same_state, "same_outcome": same_outcome,
            "same_reset": same_reset, "n_configurations": config.n_configurations,
            "confusion": dict(sorted(confusion.items()))}


# --- the study plan ---------------------------------------------------------------------------

READINGS = ("thesis", "physical")
"""Both readings of the task's rules run in one notebook run (see the notebook)."""

CELL_SIZES = (0.5, 0.2)
"""Cell sizes, m (thesis §5.3–5.4)."""


@dataclass(frozen=True)
class LayeredSize:
    """How much of the chapter 6 study a profile runs (every field is our choice)."""

    pretrain_episodes: int
    """Simple-model training episodes of protocols (b)–(d)."""
    geds_episodes: int
    """GEDS training episodes of protocols (a), (c), (d)."""
    test_every: int
    """GEDS training episodes between learning-curve points."""
    pretrain_test_every: int
    """Simple-model training episodes between learning-curve points."""
    n_curve_tests: int
    """Greedy GEDS test episodes per learning-curve point."""
    n_validation: int
    """Fresh greedy GEDS validation episodes per run (thesis §5.6: 1000)."""
    n_seeds: int
    """Independent runs (seeds) of every protocol, reading and cell size."""
    n_agreement: int
    """Fresh configurations walked by each model-agreement job."""
    n_ceiling: int
    """Fresh configurations planned from by each ceiling job."""
    ceiling_nodes: int
    """Node budget of each configuration's ceiling search, simulated steps."""
    team_pretrain_episodes: int = 0
    """Simple-model training episodes of the two-robot protocols (b)–(d)."""
    team_geds_episodes: int = 0
    """GEDS training episodes of the two-robot protocols (a), (c), (d)."""
    team_test_every: int = 1
    """Two-robot GEDS training episodes between learning-curve points."""
    team_pretrain_test_every: int = 1
    """Two-robot simple-model training episodes between learning-curve points."""
    team_n_curve_tests: int = 1
    """Greedy GEDS test episodes per two-robot learning-curve point."""
    team_n_validation: int = 1
    """Fresh greedy GEDS validation episodes per two-robot run."""
    team_n_seeds: int = 1
    """Independent runs (seeds) of every two-robot protocol."""
    team_capacity: int = 1
    """Q-table rows of a two-robot run (states numbered on first visit)."""


LAYERED_SIZES = {
    "smoke": LayeredSize(pretrain_episodes=30, geds_episodes=20, test_every=10,
                         pretrain_test_every=15, n_curve_tests=3, n_validation=10, n_seeds=2,
                         n_agreement=3, n_ceiling=2, ceiling_nodes=200,
                         team_pretrain_episodes=8, team_geds_episodes=6, team_test_every=3,
                         team_pretrain_test_every=4, team_n_curve_tests=2,
                         team_n_validation=4, team_n_seeds=1, team_capacity=20_000),
    "quick": LayeredSize(pretrain_episodes=3000, geds_episodes=3000, test_every=300,
                         pretrain_test_every=1500, n_curve_tests=20, n_validation=1000,
                         n_seeds=3, n_agreement=30, n_ceiling=40, ceiling_nodes=1000,
                         team_pretrain_episodes=20_000, team_geds_episodes=3000,
                         team_test_every=1000, team_pretrain_test_every=5000,
                         team_n_curve_tests=20, team_n_validation=1000, team_n_seeds=3,
                         team_capacity=200_000),
    "full": LayeredSize(pretrain_episodes=200_000, geds_episodes=50_000, test_every=5000,
                        pretrain_test_every=20_000, n_curve_tests=100, n_validation=1000,
                        n_seeds=5, n_agreement=400, n_ceiling=400, ceiling_nodes=20_000,
                        team_pretrain_episodes=200_000, team_geds_episodes=50_000,
                        team_test_every=5000, team_pretrain_test_every=20_000,
                        team_n_curve_tests=100, team_n_validation=1000, team_n_seeds=5,
                        team_capacity=2_000_000),
}
"""Run sizes of the chapter 6 notebook per profile."""


def transfer_configs(size: LayeredSize, readings=READINGS, cell_sizes=CELL_SIZES
                     ) -> list[TransferRun]:
    """The four protocols at every reading and cell size (X1, reward 10, Table 5.3's TRQ
    row)."""
    configs = []
    for reading in readings:
        for cell in cell_sizes:
            base = TransferRun.for_reading(reading, cell_size=cell, state_model="X1",
                                           reward_code=10, test_every=size.test_every,
                                           pretrain_test_every=size.pretrain_test_every,
                                           n_curve_tests=size.n_curve_tests,
                                           n_validation=size.n_validation)
            for protocol in PROTOCOLS:
                configs.append(base.replace(
                    protocol=protocol, algorithm=GEDS_ALGORITHM[protocol],
                    pretrain_episodes=0 if protocol == "geds" else size.pretrain_episodes,
                    n_episodes=0 if protocol == "simple_only" else size.geds_episodes))
    return configs


def team_transfer_configs(size: LayeredSize, reading: str = "thesis", cell_size: float = 0.5
                          ) -> list[TeamTransferRun]:
    """The four protocols on the two-robot team task (reward system 210, as the thesis's
    two-robot runs and :func:`hosekit.ch5.team.sweep_configs`'s TRQ runs) under ``reading``
    at ``cell_size``, sized by the ``team_*`` fields of ``size``."""
    base = TeamTransferRun.for_reading(reading, cell_size=cell_size, n_robots=2,
                                       reward_code=210, test_every=size.team_test_every,
                                       pretrain_test_every=size.team_pretrain_test_every,
                                       n_curve_tests=size.team_n_curve_tests,
                                       n_validation=size.team_n_validation,
                                       state_capacity=size.team_capacity)
    return [base.replace(protocol=protocol, algorithm=GEDS_ALGORITHM[protocol],
                         pretrain_episodes=0 if protocol == "geds"
                         else size.team_pretrain_episodes,
                         n_episodes=0 if protocol == "simple_only" else size.team_geds_episodes)
            for protocol in PROTOCOLS]


def agreement_configs(size: LayeredSize, readings=READINGS, cell_sizes=CELL_SIZES
                      ) -> list[AgreementRun]:
    """One model-agreement job per reading and cell size."""
    return [AgreementRun(task=TaskConfig.for_reading(reading, cell_size=cell, state_model="X1",
                                                     reward_code=10),
                         n_configurations=size.n_agreement)
            for reading in readings for cell in cell_sizes]


def ceiling_configs(size: LayeredSize, readings=READINGS, cell_sizes=CELL_SIZES) -> list:
    """One ceiling job per model, reading and cell size."""
    from hosekit.experiment.planner import CeilingRun

    return [CeilingRun(task=TaskConfig.for_reading(reading, cell_size=cell, state_model="X1",
                                                   reward_code=10, hose_model=model),
                       n_configurations=size.n_ceiling, max_nodes=size.ceiling_nodes)
            for reading in readings for cell in cell_sizes for model in ("geds", "simple")]


# --- tables -----------------------------------------------------------------------------------

def transfer_frame(sweep) -> pd.DataFrame:
    """One row per finished transfer job: reading, cell size, protocol, replicate, results."""
    rows = []
    for job, result in sweep.done():
        row = {"reading": job.config.task.reading, "cell_size": job.config.cell_size,
               "protocol": job.config.protocol, "replicate": job.replicate}
        row.update({k: v for k, v in result.items() if k not in ("curve", "failure_reasons")})
        rows.append(row)
    return pd.DataFrame(rows)


def curves_frame(sweep) -> pd.DataFrame:
    """The learning curves in long form: one row per job and curve point."""
    frames = []
    for job, result in sweep.done():
        frame = pd.DataFrame(result["curve"])
        frame["reading"] = job.config.task.reading
        frame["cell_size"] = job.config.cell_size
        frame["protocol"] = job.config.protocol
        frame["replicate"] = job.replicate
        frames.append(frame)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def agreement_table(sweep) -> pd.DataFrame:
    """Per reading and cell size: the fractions of steps with the same next state and the same
    outcome class, and of resets with the same initial state, each with a 95 % Wilson
    interval (steps of one walk are not independent: the intervals are optimistic)."""
    rows = []
    for job, result in sweep.done():
        row = {"reading": job.config.task.reading, "cell_size": job.config.cell_size,
               "pairs": result["pairs"], "n_configurations": result["n_configurations"]}
        for name, n in (("same_state", result["pairs"]), ("same_outcome", result["pairs"]),
                        ("same_reset", result["n_configurations"])):
            row[name] = result[name] / n
            row[f"{name}_low"], row[f"{name}_high"] = wilson_interval(result[name], n)
        rows.append(row)
    return pd.DataFrame(rows).sort_values(["reading", "cell_size"], ignore_index=True)


def confusion_table(sweep) -> pd.DataFrame:
    """Outcome classes of GEDS (rows) against the simple model's (columns), summed over every
    reading and cell size, per reading: long form (reading, cell_size, geds, simple, count)."""
    rows = []
    for job, result in sweep.done():
        for key, count in result["confusion"].items():
            geds, simple = key.split("|")
            rows.append({"reading": job.config.task.reading, "cell_size": job.config.cell_size,
                         "geds": geds, "simple": simple, "count": count})
    return pd.DataFrame(rows)


def ceiling_table(sweep) -> pd.DataFrame:
    """Per reading, cell size and model: the ceiling with its Wilson interval."""
    rows = []
    for job, result in sweep.done():
        task = job.config.task
        rows.append({"reading": task.reading, "cell_size": task.cell_size,
                     "hose_model": task.hose_model, "n_configurations": result["n_configurations"],
                     "ceiling": result["ceiling"], "ceiling_low": result["ceiling_low"],
                     "ceiling_high": result["ceiling_high"],
                     "ceiling_at_most": result["ceiling_at_most"],
                     "nodes_total": result["nodes_total"]})
    return pd.DataFrame(rows).sort_values(["reading", "cell_size", "hose_model"],
                                          ignore_index=True)


def summary_table(frame: pd.DataFrame) -> pd.DataFrame:
    """Per reading, cell size and protocol: the GEDS validation rates (mean over seeds, 95 %
    interval: Student t, Wilson for one seed) and the training cost (GEDS steps, simple-model
    steps, wall time; mean and Student t interval)."""
    table = summarise(frame, ["reading", "cell_size", "protocol"],
                      columns=("success", "failure", "inconclusive", "geds_steps",
                               "simple_steps", "train_time_s"))
    table["protocol_label"] = table["protocol"].map(PROTOCOL_LABELS)
    order = {p: k for k, p in enumerate(PROTOCOLS)}
    return table.sort_values(["reading", "cell_size", "protocol"],
                             key=lambda c: c.map(order) if c.name == "protocol" else c,
                             ignore_index=True)


REACH_FRACTION = 0.9
"""The success level whose cost is compared: this fraction of the baseline's (a) mean GEDS
validation success at the end of its training, per reading and cell size (our choice)."""


def reach_table(curves: pd.DataFrame, summary: pd.DataFrame,
                fraction: float = REACH_FRACTION) -> pd.DataFrame:
    """What each protocol spent to first reach ``fraction`` of the baseline's final success on
    a learning-curve point: per reading, cell size and protocol, the level, how many seeds got
    there, and the mean GEDS steps and wall time at that point over the seeds that did (95 %
    Student t interval; NaN where none did)."""
    rows = []
    for (reading, cell, protocol), group in curves.groupby(["reading", "cell_size", "protocol"]):
        base = summary[(summary.reading == reading) & (summary.cell_size == cell)
                       & (summary.protocol == "geds")]
        level = fraction * float(base["success"].iloc[0]) if len(base) else np.nan
        steps, seconds = [], []
        for _, run in group.groupby("replicate"):
            hit = run[run["success"] >= level]
            if len(hit) and level > 0:
                steps.append(float(hit["geds_steps"].iloc[0]))
                seconds.append(float(hit["train_time_s"].iloc[0]))
        row = {"reading": reading, "cell_size": cell, "protocol": protocol, "level": level,
               "n_seeds": group["replicate"].nunique(), "seeds_reaching": len(steps)}
        for name, values in (("geds_steps", steps), ("train_time_s", seconds)):
            mean, low, high = mean_ci(values)
            # steps and seconds are never negative: the t-interval's lower end is clipped at 0
            row[name], row[f"{name}_low"], row[f"{name}_high"] = mean, \
                (max(0.0, low) if np.isfinite(low) else low), high
        rows.append(row)
    return pd.DataFrame(rows)


ITEM = "ch6 layered learning"
"""The replication item of the chapter 6 notebook."""


def replication_rows(summary: pd.DataFrame, reach: pd.DataFrame, profile: str,
                     task: str = "") -> list[dict]:
    """Replication rows: per reading and cell size, the GEDS success of the baseline (a) and
    of the layered protocol (c) at the end of training, and the GEDS steps each took to reach
    the level of :func:`reach_table` (the thesis gives no number: "much faster than the brute
    force approach", ch. 6). ``task`` names a task other than the single robot's in every
    quantity (``"two robots"``)."""
    claim = "much faster than brute force (no number)"
    rows = []
    for (reading, cell), group in summary.groupby(["reading", "cell_size"]):
        where = f"[{reading} reading, {cell:g} m{', ' + task if task else ''}]"
        for protocol in ("geds", "simple_only", "simple_then_trq"):
            part = group[group.protocol == protocol]
            if part.empty:
                continue
            r = part.iloc[0]
            rows.append(replication_row(
                ITEM, f"GEDS validation success (%), {PROTOCOL_LABELS[protocol]} {where}", "",
                100 * r["success"], 100 * r["success_low"], 100 * r["success_high"],
                int(r["n_seeds"]), profile))
        cost = reach[(reach.reading == reading) & (reach.cell_size == cell)]
        for protocol in ("geds", "simple_then_trq"):
            part = cost[cost.protocol == protocol]
            if part.empty:
                continue
            r = part.iloc[0]
            rows.append(replication_row(
                ITEM, f"GEDS steps to {REACH_FRACTION:.0%} of (a)'s success, "
                f"{PROTOCOL_LABELS[protocol]} {where}",
                claim if protocol == "simple_then_trq" else "",
                r["geds_steps"], np.clip(r["geds_steps_low"], 0.0, None), r["geds_steps_high"],
                int(r["n_seeds"]), profile))  # a count: its t-interval is cut at 0 (NaN stays)
    return rows


def warmup_jobs() -> list:
    """The tiny job that compiles the simple chain's and the transfer's kernels ahead of a
    batch (:mod:`hosekit.warmup`; named in ``ch6_future_work``'s metadata)."""
    transfer = [c for c in transfer_configs(LAYERED_SIZES["smoke"])
                if c.protocol == "simple_then_trq"][0]
    return [("simple chain, transfer", transfer_job,
             transfer.replace(pretrain_episodes=3, n_episodes=3, n_curve_tests=1,
                              n_validation=2))]
