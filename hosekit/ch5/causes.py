"""What turns the thesis's failures into our inconclusive episodes: one-change counterfactuals of
Table 5.3 (thesis §5.6).

Table 5.3 splits the 1,000 greedy validation episodes of each run into success / failure /
inconclusive: X(0) with Q-learning 73 / 26.3 / 0.7 %, X(1) and X(2) with TRQ-learning 79 / 19 / 2 %
and 92 / 8 / 0 %. Our runs end far more episodes at the 10-step limit (§5.6) with a greedy policy
that never reaches S_G nor S_F. This module reruns each of the three rows with *one* thing
changed at a time and measures how many points of inconclusive episodes each change removes:

- at test time, from the very agent the committed Table 5.3 trains (same configuration, same
  job seed, :func:`hosekit.sweeps.job_rng`, so ``unchanged`` reproduces it to the episode):
  ties between equal Q values broken at random instead of by the first maximum
  (``random_ties``); a random action in states training never observed instead of the argmax
  of their untouched row (``unseen_random``); a longer step limit (``step_limit``);
- in training, again from the unchanged run's job seed (the same reset seeds, initial
  configurations and exploration draws until the change makes the runs diverge): the Q-table
  initialised pessimistically or optimistically (Algorithm 4.1 says "arbitrarily"); the other
  algorithm on the same number of episodes (``no_cache``: Q-learning, every transition simulated,
  for the TRQ rows, whose cached T(s, a) ignores the hose's shape, §4.6; TRQ for the X(0)
  row, the cache added); α = 0.1 instead of the thesis's α = 1 (§5.3), which makes Q(s, a) the
  latest sample; four times the training episodes.

Besides the rates, every test records where its greedy steps were taken: in states whose
maximal Q value several actions share (the first-maximum rule then picks North before South,
East, West), in states training never observed, and whether an inconclusive episode revisits a
state (a loop of the deterministic greedy policy) or the robot's cell.

Run from a shell (``--workers 1`` on a shared machine)::

    python -m hosekit.ch5.causes --seeds 5 --workers 1

which writes ``data/ch5_inconclusive_causes.csv`` (:func:`causes_table` reads it back).
Every (row, seed, training) is one cached job of :func:`hosekit.sweeps.run_sweep`: an
interrupted run loses only the jobs that were running.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from hosekit import REPO_ROOT, sweeps, validate
from hosekit.agents import make_agent
from hosekit.ch5 import single
from hosekit.deploy.env import HoseDeployEnv
from hosekit.experiment.protocol import OUTCOMES, RATES, notebook_base, summarise, validation_seeds
from hosekit.stats import mean_ci
from hosekit.sweeps import jobs, run_sweep

TABLE_NAME = "ch5_inconclusive_causes"
"""Stem of the table :func:`run_causes` writes into the data folder."""

STEP_LIMIT_FACTOR = 2
"""The ``step_limit`` counterfactual tests with this many times the task's step limit (our
choice: 20 steps instead of the thesis's 10 at 0.5 m, §5.6)."""

PESSIMISTIC_Q = -1.0
"""Pessimistic initial Q value (our choice): reward system 10's failure reward, the lowest return
of the task (Table 5.1: +1 on S_G, -1 on S_F, 0 on S_I), so an untried action is worth a known
failure and less than any known safe move."""

OPTIMISTIC_Q = 1.0
"""Optimistic initial Q value (our choice): reward system 10's goal reward, the highest return
of the task, so every untried action looks at least as good as the best path."""

TRAINING_FACTOR = 4
"""The ``more_training`` counterfactual trains this many times the profile's episodes (our
choice)."""

TEST_RULES = ("first_max", "random_ties", "unseen_random")
"""Greedy action rules of :class:`GreedyPolicy`."""

DIAGNOSTICS = ("tied_step_share", "unseen_step_share", "revisit_share", "cell_revisit_share",
               "tied_inconclusive_share", "positive_inconclusive_share")
"""Per-test diagnostics (means over seeds in the table): the share of greedy test steps taken
in states whose maximal Q value several actions share, and in states training never observed;
the shares of inconclusive episodes that revisit a state, that revisit the robot's cell, that
took at least one step in a tied state, and that took every step from a state of positive
value max_a Q(s, a) > 0 (the agent believes the goal is a few steps away: under reward system
10 only a backed-up goal reward makes a value positive)."""


@dataclass(frozen=True)
class Counterfactual:
    """One change to the protocol of Table 5.3 (thesis §5.6); every field not set keeps the
    committed run's value."""

    name: str
    """Short name, the ``counterfactual`` column of the table."""
    change: str
    """What changed, in words (the ``change`` column)."""
    rule: str = "first_max"
    """Greedy action rule of the validation (:data:`TEST_RULES`); thesis §5.6: the greedy
    action, our library's first maximum of Q."""
    step_factor: int = 1
    """Validation step limit as a multiple of the task's (thesis §5.6: 10 steps at 0.5 m)."""
    q_init: float = 0.0
    """Initial Q value, reward units (Algorithm 4.1: arbitrary; committed runs: 0)."""
    alpha: float = 0.0
    """Step size α of the training (0: the run's, thesis §5.3: 1)."""
    swap_algorithm: bool = False
    """Train with the other algorithm of Table 5.3 (Q-learning for TRQ and TRQ for
    Q-learning) on the same number of episodes."""
    episode_factor: int = 1
    """Training episodes as a multiple of the run's."""

    @property
    def at_test_only(self) -> bool:
        """Whether the change leaves training as it is (it then reuses the unchanged agent)."""
        return (self.q_init == 0.0 and self.alpha == 0.0 and not self.swap_algorithm
                and self.episode_factor == 1)


COUNTERFACTUALS = {item.name: item for item in (
    Counterfactual("unchanged", "nothing: the committed quick Table 5.3 run (first maximum of "
                   "Q, Q initialised to 0, 10 steps)"),
    Counterfactual("random_ties", "greedy test breaks ties between equal Q values uniformly at "
                   "random instead of taking the first maximum", rule="random_ties"),
    Counterfactual("unseen_random", "greedy test takes a uniformly random action in states "
                   "training never observed instead of the argmax of their all-zero row "
                   "(North)", rule="unseen_random"),
    Counterfactual("step_limit", f"greedy test runs up to {STEP_LIMIT_FACTOR}x the step limit "
                   "(20 steps instead of 10), training unchanged",
                   step_factor=STEP_LIMIT_FACTOR),
    Counterfactual("q_init_pessimistic", f"Q-table initialised to {PESSIMISTIC_Q:g} (the "
                   "failure reward) instead of 0", q_init=PESSIMISTIC_Q),
    Counterfactual("q_init_optimistic", f"Q-table initialised to {OPTIMISTIC_Q:+g} (the goal "
                   "reward) instead of 0", q_init=OPTIMISTIC_Q),
    Counterfactual("no_cache", "the other algorithm on the same episodes: Q-learning (every "
                   "transition simulated) for a TRQ row, TRQ (transitions cached) for the "
                   "Q-learning row", swap_algorithm=True),
    Counterfactual("alpha", f"step size α = {single.DIAGNOSTIC_ALPHA:g} instead of 1 (Q "
                   "averages its samples instead of keeping the latest)",
                   alpha=single.DIAGNOSTIC_ALPHA),
    Counterfactual("more_training", f"{TRAINING_FACTOR}x the training episodes",
                   episode_factor=TRAINING_FACTOR),
)}
"""Every counterfactual, in the table's order."""

OTHER_ALGORITHM = {"q_learning": "trq", "trq": "q_learning"}
"""The algorithm ``no_cache`` trains instead of the row's."""


# --- test-time policies -----------------------------------------------------------------------

class GreedyPolicy:
    """A greedy test-time policy of a Q-table (thesis §5.6: "the optimal action selection policy
    derived from the learned Q") under one action rule.

    Parameters
    ----------
    q
        The Q-table, shape ``(n_states, n_actions)``, finite.
    rule
        ``"first_max"``: the first maximising action (:meth:`TabularAgent.greedy_policy`, the
        committed runs' rule); ``"random_ties"``: an action drawn uniformly among the maximising
        ones where several share the maximum, else the same; ``"unseen_random"``: a uniformly
        random action in states where ``known`` is False, else the first maximum.
    known
        Boolean array over states, True where training observed the state (needed by
        ``"unseen_random"``; for the others it only feeds :meth:`unseen`).
    rng
        ``numpy.random.Generator`` of the random draws (needed by the two random rules; drawn
        only where the rule departs from the first maximum).
    """

    def __init__(self, q, rule: str = "first_max", known=None, rng=None):
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[0] < 1 or q.shape[1] < 1 or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be a finite 2-D Q-table, got shape {q.shape}")
        validate.choice("rule", rule, TEST_RULES)
        if known is not None:
            known = np.asarray(known)
            if known.dtype != bool or known.shape != (q.shape[0],):
                raise ValueError(f"known must be a boolean array of shape ({q.shape[0]},), got "
                                 f"{known.dtype} {known.shape}")
        if rule == "unseen_random" and known is None:
            raise ValueError("known must be given for rule 'unseen_random'")
        if rule != "first_max" and not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy Generator for rule {rule!r}, got {rng!r}")
        self.q = q
        self.rule = rule
        self.known = known
        self.rng = rng
        self.first_max = np.argmax(q, axis=1)
        self.values = q.max(axis=1)
        self.maximal = q == self.values[:, None]
        self.tied = self.maximal.sum(axis=1) > 1

    def unseen(self, state: int) -> bool:
        """Whether training never observed ``state`` (False without ``known``)."""
        return self.known is not None and not self.known[state]

    def __call__(self, state: int) -> int:
        """The action in ``state``."""
        if self.rule == "random_ties" and self.tied[state]:
            return int(self.rng.choice(np.flatnonzero(self.maximal[state])))
        if self.rule == "unseen_random" and not self.known[state]:
            return int(self.rng.integers(self.q.shape[1]))
        return int(self.first_max[state])


def greedy_test(env: HoseDeployEnv, policy: GreedyPolicy, n_episodes: int, seed) -> dict:
    """``n_episodes`` greedy test episodes of ``policy`` from the reset seeds of
    :func:`~hosekit.experiment.validation_seeds` (those of
    :func:`~hosekit.experiment.greedy_outcomes`, so the first-maximum rule reproduces it), each
    until S_G, S_F or the environment's step limit (§5.3, §5.6).

    Returns the counts ``goal``, ``failure``, ``inconclusive``, ``steps``; ``tied_steps`` and
    ``unseen_steps`` (steps taken in a tied state, in an unseen state); among the inconclusive
    episodes, ``revisits`` (a state met twice), ``cell_revisits`` (the robot's cell Pr met twice),
    ``tied_inconclusive`` (one tied step or more) and ``positive_inconclusive`` (every step from
    a state whose maximal Q value is positive); and ``outcomes``, the outcome of each
    episode as an index into :data:`~hosekit.experiment.protocol.OUTCOMES` (int8).
    """
    validate.integer("n_episodes", n_episodes, 1)
    if not isinstance(policy, GreedyPolicy):
        raise ValueError(f"policy must be a GreedyPolicy, got {type(policy).__name__}")
    if policy.q.shape[0] != env.observation_space.n:
        raise ValueError(f"policy has {policy.q.shape[0]} states, env "
                         f"{env.observation_space.n}")
    counts = dict.fromkeys(("steps", "tied_steps", "unseen_steps", "revisits", "cell_revisits",
                            "tied_inconclusive", "positive_inconclusive"), 0)
    outcomes = np.zeros(n_episodes, dtype=np.int8)
    limit = env.config.step_limit
    for index, episode_seed in enumerate(validation_seeds(seed, n_episodes)):
        state, info = env.reset(seed=int(episode_seed))
        states, tied, positive = [state], 0, True
        for _ in range(limit):
            tied += bool(policy.tied[state])
            positive = positive and policy.values[state] > 0
            counts["unseen_steps"] += policy.unseen(state)
            state, _, terminated, truncated, info = env.step(policy(state))
            counts["steps"] += 1
            states.append(state)
            if terminated or truncated:
                break
        counts["tied_steps"] += tied
        outcome = OUTCOMES.index(info["outcome"])
        outcomes[index] = outcome
        if info["outcome"] == "inconclusive":
            cells = [env.decode(s)["Pr"] for s in states]
            counts["revisits"] += len(set(states)) < len(states)
            counts["cell_revisits"] += len(set(cells)) < len(cells)
            counts["tied_inconclusive"] += tied > 0
            counts["positive_inconclusive"] += bool(positive)
    counts.update({name: int(np.sum(outcomes == k)) for k, name in enumerate(OUTCOMES)})
    counts["outcomes"] = outcomes
    return counts


# --- the job ----------------------------------------------------------------------------------

def counterfactual_job(config: single.DeployRun, rng: np.random.Generator,
                       training: str = "unchanged") -> dict:
    """Train one Table 5.3 run with the training of counterfactual ``training`` and test it; with
    ``"unchanged"``, test it under every test-time counterfactual too.

    Parameters
    ----------
    config
        The committed run (:func:`causes_configs`); its job seed is the stream of every
        counterfactual, so ``"unchanged"`` repeats :func:`hosekit.ch5.single.train_and_test`'s
        training and validation to the episode (its learning curve, which reads nothing training
        uses, and its determinism measurement are left out).
    rng
        The job's generator (:func:`hosekit.sweeps.job_rng` of ``config``); split as
        :func:`~hosekit.ch5.single.train_and_test` splits it, plus one child for the random
        test rules.
    training
        A key of :data:`COUNTERFACTUALS` whose change is to training, or ``"unchanged"``.

    Returns
    -------
    dict
        ``tests``: counterfactual name → the counts of :func:`greedy_test` plus
        ``n_validation``; ``training``: ``algorithm``, ``episodes``, ``env_steps``,
        ``cache_fraction``, ``states_visited``, ``train_time_s``.
    """
    if not isinstance(config, single.DeployRun):
        raise ValueError(f"config must be a DeployRun, got {type(config).__name__}")
    validate.choice("training", training,
                    [name for name, item in COUNTERFACTUALS.items()
                     if name == "unchanged" or not item.at_test_only])
    change = COUNTERFACTUALS[training]
    # streams 0-3 are train_and_test's (training, curve, validation, mismatch); 4 is ours
    train_seed, _, validation_seed, _, policy_seed = sweeps.job_streams(rng, 5)
    run = config
    if change.swap_algorithm:
        run = run.replace(algorithm=OTHER_ALGORITHM[run.algorithm])
    if change.alpha:
        run = run.replace(alpha=change.alpha)
    run = run.replace(n_episodes=run.n_episodes * change.episode_factor)
    settings = dataclasses.replace(run.settings(), q_init=change.q_init)
    task = run.task
    train_env = HoseDeployEnv(task, hose_params=run.hose, state_pool=True)
    agent = make_agent(run.algorithm, train_env, settings, rng=np.random.default_rng(train_seed))
    done = 0
    while done < run.n_episodes:  # the blocks of train_and_test, between its curve points
        block = min(run.test_every, run.n_episodes - done)
        agent.train(train_env, block, deterministic=True, progress=False, keep_history=False)
        done += block
    known = np.zeros(task.n_states, dtype=bool)
    known[list(train_env.representatives)] = True

    variants = [change] if training != "unchanged" else [
        item for item in COUNTERFACTUALS.values() if item.at_test_only]
    tie_seed, unseen_seed = policy_seed.spawn(2)
    streams = {"first_max": None, "random_ties": np.random.default_rng(tie_seed),
               "unseen_random": np.random.default_rng(unseen_seed)}
    tests = {}
    for item in variants:
        test_task = task if item.step_factor == 1 else task.replace(
            max_steps=task.step_limit * item.step_factor)
        test_env = HoseDeployEnv(test_task, hose_params=run.hose)
        policy = GreedyPolicy(agent.q, item.rule, known, streams[item.rule])
        counts = greedy_test(test_env, policy, run.n_validation, validation_seed)
        tests[item.name] = {**counts, "n_validation": run.n_validation}
    counters = agent.counters
    return {"tests": tests,
            "training": {"algorithm": run.algorithm, "episodes": counters.episodes,
                         "env_steps": counters.env_steps,
                         "cache_fraction": counters.cache_fraction,
                         "states_visited": int(known.sum()),
                         "train_time_s": counters.wall_time_s}}


def train_unchanged(config, rng):
    """:func:`counterfactual_job` with the committed training (and every test-time change)."""
    return counterfactual_job(config, rng, "unchanged")


def train_q_init_pessimistic(config, rng):
    """:func:`counterfactual_job` with Q initialised to :data:`PESSIMISTIC_Q`."""
    return counterfactual_job(config, rng, "q_init_pessimistic")


def train_q_init_optimistic(config, rng):
    """:func:`counterfactual_job` with Q initialised to :data:`OPTIMISTIC_Q`."""
    return counterfactual_job(config, rng, "q_init_optimistic")


def train_no_cache(config, rng):
    """:func:`counterfactual_job` with the other algorithm of Table 5.3."""
    return counterfactual_job(config, rng, "no_cache")


def train_alpha(config, rng):
    """:func:`counterfactual_job` with α = ``single.DIAGNOSTIC_ALPHA``."""
    return counterfactual_job(config, rng, "alpha")


def train_more(config, rng):
    """:func:`counterfactual_job` with :data:`TRAINING_FACTOR` times the episodes."""
    return counterfactual_job(config, rng, "more_training")


TRAINING_JOBS = {"unchanged": train_unchanged, "q_init_pessimistic": train_q_init_pessimistic,
                 "q_init_optimistic": train_q_init_optimistic, "no_cache": train_no_cache,
                 "alpha": train_alpha, "more_training": train_more}
"""One module-level job function per training: the sweep seeds a job by its configuration and
replicate only, never by its function, so every training of a (row, seed) starts from the
committed run's stream while each has its own cache entry."""


# --- sweeps and tables ------------------------------------------------------------------------

def causes_configs(size: single.StudySize, base: single.DeployRun | None = None
                   ) -> list[single.DeployRun]:
    """The three runs of Table 5.3 (X(0) Q-learning, X(1) and X(2) TRQ-learning), exactly as
    :func:`hosekit.ch5.single.table_5_3_configs` builds them for the notebook (so their job
    seeds are the committed ones); ``base`` carries the reading."""
    return [config for config in single.table_5_3_configs(size, base)
            if single.THESIS_TABLE_5_3[config.state_model]["algorithm"] == config.algorithm]


def causes_jobs(configs, n_seeds: int, trainings=tuple(TRAINING_JOBS)) -> list:
    """Sweep jobs: every training of ``trainings`` for every configuration and replicate
    ``0 .. n_seeds - 1``."""
    validate.integer("n_seeds", n_seeds, 1)
    for name in trainings:
        validate.choice("trainings", name, tuple(TRAINING_JOBS))
    return [job for name in trainings for job in jobs(TRAINING_JOBS[name], configs, n_seeds)]


def _share(count: int, total: int) -> float:
    return count / total if total else math.nan


def causes_frame(sweep) -> pd.DataFrame:
    """One row per finished job and counterfactual: the Table 5.3 row (``state_model``,
    ``algorithm``), ``counterfactual``, ``replicate``, the trained algorithm and episodes, the
    rates and the :data:`DIAGNOSTICS`."""
    rows = []
    for job, result in sweep.done():
        for name, counts in result["tests"].items():
            n = counts["n_validation"]
            inconclusive = counts["inconclusive"]
            rows.append({
                "state_model": job.config.state_model, "algorithm": job.config.algorithm,
                "counterfactual": name, "replicate": job.replicate,
                "trained_algorithm": result["training"]["algorithm"],
                "n_episodes": result["training"]["episodes"], "n_validation": n,
                "test_step_limit": job.config.task.step_limit
                * COUNTERFACTUALS[name].step_factor,
                "success": counts["goal"] / n, "failure": counts["failure"] / n,
                "inconclusive": inconclusive / n,
                "tied_step_share": _share(counts["tied_steps"], counts["steps"]),
                "unseen_step_share": _share(counts["unseen_steps"], counts["steps"]),
                "revisit_share": _share(counts["revisits"], inconclusive),
                "cell_revisit_share": _share(counts["cell_revisits"], inconclusive),
                "tied_inconclusive_share": _share(counts["tied_inconclusive"], inconclusive),
                "positive_inconclusive_share": _share(counts["positive_inconclusive"],
                                                      inconclusive)})
    return pd.DataFrame(rows)


def summarise_causes(frame: pd.DataFrame, confidence: float = 0.95) -> pd.DataFrame:
    """The table of :func:`run_causes` from :func:`causes_frame`: one row per Table 5.3 row and
    counterfactual, the rates as means over seeds with intervals
    (:func:`~hosekit.stats.summarise`), the paired change against ``unchanged`` (mean over
    seeds of the per-seed differences, Student-t interval for the inconclusive rate), the
    unchanged run's and the thesis's rates, and the diagnostics' means."""
    keys = ["state_model", "algorithm", "counterfactual"]
    table = summarise(frame, keys, confidence=confidence)
    extra = frame.groupby(keys).agg(
        trained_algorithm=("trained_algorithm", "first"), n_episodes=("n_episodes", "first"),
        n_validation=("n_validation", "first"), test_step_limit=("test_step_limit", "first"),
        **{name: (name, "mean") for name in DIAGNOSTICS}).reset_index()
    table = table.merge(extra, on=keys)
    base = frame[frame.counterfactual == "unchanged"].set_index(
        ["state_model", "algorithm", "replicate"])[list(RATES)]
    changes = []
    for (model, algorithm, name), group in frame.groupby(keys):
        paired = group.set_index(["state_model", "algorithm", "replicate"])[list(RATES)]
        difference = (paired - base.reindex(paired.index)).dropna()
        row = {"state_model": model, "algorithm": algorithm, "counterfactual": name}
        for rate in RATES:
            row[f"{rate}_change"] = float(difference[rate].mean()) if len(difference) \
                else math.nan
        _, row["inconclusive_change_low"], row["inconclusive_change_high"] = mean_ci(
            difference["inconclusive"], confidence)
        changes.append(row)
    table = table.merge(pd.DataFrame(changes), on=keys)
    unchanged = table[table.counterfactual == "unchanged"].set_index(
        ["state_model", "algorithm"])[list(RATES)].add_prefix("unchanged_")
    table = table.join(unchanged, on=["state_model", "algorithm"])
    for rate in RATES:
        table[f"thesis_{rate}"] = [single.THESIS_TABLE_5_3[model][rate]
                                   for model in table.state_model]
    table["change"] = [COUNTERFACTUALS[name].change for name in table.counterfactual]
    table["order"] = table.counterfactual.map({name: k for k, name in
                                               enumerate(COUNTERFACTUALS)})
    table = table.sort_values(["state_model", "algorithm", "order"]).reset_index(drop=True)
    rates = [f"{rate}{suffix}" for rate in RATES for suffix in ("", "_low", "_high")]
    columns = (keys + ["change", "trained_algorithm", "n_episodes", "test_step_limit",
                       "n_seeds", "n_validation"] + rates
               + [f"{rate}_change" for rate in RATES]
               + ["inconclusive_change_low", "inconclusive_change_high"]
               + [f"unchanged_{rate}" for rate in RATES] + [f"thesis_{rate}" for rate in RATES]
               + list(DIAGNOSTICS))
    return table[columns]


def run_causes(profile: str = "quick", n_seeds: int = 5, *, reading: str = "thesis",
               root_seed: int = 0, workers: int | None = None, cache_dir=None,
               data_dir=REPO_ROOT / "data", trainings=tuple(TRAINING_JOBS),
               executor=None, progress: bool = True) -> pd.DataFrame:
    """Run every counterfactual of the three Table 5.3 rows at ``profile``'s Table 5.3 size
    (:data:`hosekit.ch5.single.STUDY_SIZES`) with ``n_seeds`` seeds under ``reading``, root seed
    ``root_seed`` (the notebook's ``seed``); write the table to
    ``<data_dir>/ch5_inconclusive_causes.csv`` (``..._<reading>.csv`` for a reading other than
    the thesis's) and return it. Jobs are cached in ``cache_dir``
    (:func:`hosekit.sweeps.cache_folder`); ``workers`` local processes (default: one per core)
    or ``executor`` (as :func:`hosekit.sweeps.run_sweep` takes it, e.g. ``"serial"``);
    ``trainings`` picks keys of :data:`TRAINING_JOBS` (default: all).
    """
    from hosekit.report import write_table

    validate.choice("profile", profile, tuple(single.STUDY_SIZES))
    validate.integer("n_seeds", n_seeds, 1)
    validate.integer("root_seed", root_seed, 0)
    if workers is not None:
        validate.integer("workers", workers, 1)
    base, label = notebook_base(single.DeployRun, reading, robot_max_force=0.0,
                                youngs_modulus=0.0, hose_length=0.0, max_strain=0.0,
                                max_turn_deg=0.0)
    size = single.STUDY_SIZES[profile].with_seeds(n_seeds)
    configs = causes_configs(size, base)
    sweep = run_sweep(causes_jobs(configs, n_seeds, trainings), root_seed=root_seed,
                      executor=executor, workers=workers, cache_dir=cache_dir,
                      progress=progress,
                      description="Table 5.3 counterfactuals")
    sweep.raise_if_failed()
    table = summarise_causes(causes_frame(sweep))
    name = TABLE_NAME if label == "thesis" else f"{TABLE_NAME}_{label}"
    write_table(table, name, data_dir)
    return table


def causes_table(data_dir=REPO_ROOT / "data", reading: str = "thesis") -> pd.DataFrame | None:
    """The table :func:`run_causes` wrote into ``data_dir`` for ``reading``, or None if there is
    none."""
    validate.choice("reading", reading, ("thesis", "physical"))
    name = TABLE_NAME if reading == "thesis" else f"{TABLE_NAME}_{reading}"
    path = Path(data_dir) / f"{name}.csv"
    return pd.read_csv(path) if path.exists() else None


THESIS_SCALE_TABLE = "ch5_inconclusive_causes_thesis_scale"
"""Table of :func:`thesis_scale_causes` (profile ``full``)."""


def thesis_scale_causes(state_model: str = "X2", seed: int = 0, *, n_validation: int = 1000,
                        n_episodes: int = 0, checkpoint_dir=None, data_dir=REPO_ROOT / "data",
                        progress: bool = True) -> pd.DataFrame:
    """The test-time counterfactuals (:data:`TEST_RULES`) of one Table 5.3 row at the thesis's
    training length (thesis reading): train as ``python -m hosekit.ch5.thesis_scale`` does (the
    same run, seed and checkpoint, so an existing checkpoint is reused and an interrupted run
    resumes), then test the trained agent on the same ``n_validation`` fresh configurations as
    that run's validation under each rule. ``first_max`` reproduces the thesis-scale run's own
    validation. ``n_episodes`` other than 0 trains that many episodes instead. Writes
    ``<data_dir>/ch5_inconclusive_causes_thesis_scale.csv`` (rows of other models and seeds
    kept) and returns this run's rows."""
    import pickle

    from hosekit.agents import TabularAgent
    from hosekit.ch5 import thesis_scale
    from hosekit.report import write_table
    from hosekit.stats import wilson_interval

    validate.choice("state_model", state_model, sorted(single.THESIS_TABLE_5_3))
    validate.integer("seed", seed, 0)
    algorithm = single.THESIS_TABLE_5_3[state_model]["algorithm"]
    config = single.DeployRun.for_reading("thesis", state_model=state_model,
                                          algorithm=algorithm,
                                          n_episodes=n_episodes or
                                          thesis_scale.thesis_episodes(state_model),
                                          n_validation=n_validation)
    folder = Path(checkpoint_dir or thesis_scale.CHECKPOINT_DIR)
    thesis_scale.run_at_scale(config, seed, checkpoint_dir=folder, progress=progress)
    name = thesis_scale.checkpoint_name(config, seed)
    agent_path, env_path = thesis_scale._paths(folder, name)
    agent = TabularAgent.load(agent_path)
    with open(env_path, "rb") as handle:
        representatives = pickle.load(handle)["representatives"]
    known = np.zeros(config.task.n_states, dtype=bool)
    known[list(representatives)] = True
    validation_seed = sweeps.job_streams(seed, 3)[2]  # run_at_scale's validation
    draws = np.random.SeedSequence([seed, 1]).spawn(len(TEST_RULES))
    env = HoseDeployEnv(config.task, hose_params=config.hose)
    thesis = single.THESIS_TABLE_5_3[state_model]
    rows = []
    for rule, draw in zip(TEST_RULES, draws, strict=True):
        policy = GreedyPolicy(agent.q, rule, known, np.random.default_rng(draw))
        counts = greedy_test(env, policy, n_validation, validation_seed)
        row = {"state_model": state_model, "algorithm": algorithm, "seed": seed,
               "episodes": agent.counters.episodes, "rule": rule, "n_validation": n_validation}
        for rate, key in (("success", "goal"), ("failure", "failure"),
                          ("inconclusive", "inconclusive")):
            row[rate] = counts[key] / n_validation
            row[f"{rate}_low"], row[f"{rate}_high"] = wilson_interval(counts[key], n_validation)
            row[f"thesis_{rate}"] = thesis[rate]
        row["tied_step_share"] = _share(counts["tied_steps"], counts["steps"])
        row["revisit_share"] = _share(counts["revisits"], counts["inconclusive"])
        row["profile"] = "full"
        rows.append(row)
    table = pd.DataFrame(rows)
    path = Path(data_dir) / f"{THESIS_SCALE_TABLE}.csv"
    if path.exists():
        old = pd.read_csv(path)
        old = old[~((old["state_model"] == state_model) & (old["seed"] == seed))]
        table = pd.concat([old, table], ignore_index=True)
    write_table(table, THESIS_SCALE_TABLE, data_dir)
    record_thesis_scale(data_dir)
    return table[(table["state_model"] == state_model) & (table["seed"] == seed)]


def record_thesis_scale(data_dir=REPO_ROOT / "data") -> list[dict]:
    """Replication rows (profile ``full``, thesis reading) of the test-time rules other than the
    first maximum in ``<data_dir>/ch5_inconclusive_causes_thesis_scale.csv``, written to
    ``<data_dir>/replication.csv``: each rate of each row under each rule."""
    from hosekit.experiment.protocol import ALGORITHM_LABELS, tag_rows
    from hosekit.report import replication_row, update_replication

    path = Path(data_dir) / f"{THESIS_SCALE_TABLE}.csv"
    if not path.exists():
        return []
    rows = []
    for _, run in pd.read_csv(path).iterrows():
        if run.rule == "first_max":
            continue
        item = f"Table 5.3 ({run.state_model}, {ALGORITHM_LABELS[run.algorithm]})"
        for rate in ("success", "failure", "inconclusive"):
            rows.append(replication_row(
                item, f"{rate} rate at the thesis's length, greedy test with {run.rule} (%)",
                100 * run[f"thesis_{rate}"], 100 * run[rate], 100 * run[f"{rate}_low"],
                100 * run[f"{rate}_high"], 1, "full"))
    rows = tag_rows(rows, "thesis")
    update_replication(rows, data_dir)
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hosekit.ch5.causes",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=5, help="seeds per row (default 5)")
    parser.add_argument("--workers", type=int, default=None,
                        help="local worker processes (default: one per core)")
    parser.add_argument("--data", type=Path, default=REPO_ROOT / "data",
                        help="where the table is written")
    parser.add_argument("--profile", default="quick", choices=sorted(single.STUDY_SIZES),
                        help="whose Table 5.3 size to run (default quick)")
    parser.add_argument("--reading", default="thesis", choices=["thesis", "physical"])
    parser.add_argument("--seed", type=int, default=0, help="root seed (the notebook's seed)")
    parser.add_argument("--cache", type=Path, default=None,
                        help="sweep cache folder (default build/cache or $HOSEKIT_CACHE)")
    parser.add_argument("--thesis-scale", default="", choices=["", "X0", "X1", "X2"],
                        help="instead: the test-time rules on this Table 5.3 row trained at the "
                             "thesis's length (resumable, thesis reading)")
    args = parser.parse_args(argv)
    tic = time.perf_counter()
    if args.thesis_scale:
        table = thesis_scale_causes(args.thesis_scale, args.seed, data_dir=args.data)
        print(table.round(4).to_string(index=False))
        print(f"written to {args.data}; {time.perf_counter() - tic:.0f} s")
        return 0
    table = run_causes(args.profile, args.seeds, reading=args.reading, root_seed=args.seed,
                       workers=args.workers, cache_dir=args.cache, data_dir=args.data)
    shown = ["state_model", "algorithm", "counterfactual", "success", "failure", "inconclusive",
             "inconclusive_change", "tied_step_share", "unseen_step_share", "revisit_share"]
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table[shown].round(4).to_string(index=False))
    print(f"{len(table)} rows written to {args.data}; {time.perf_counter() - tic:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
