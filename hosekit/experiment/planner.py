"""The task's ceiling: which configurations *some* action sequence solves (thesis §5.3, §5.6).

A learnt policy can succeed at most where some sequence of actions within the step limit brings
the tip to the goal's cell (S_G, §5.3) without first entering the failure set S_F. The planner
answers that question for one configuration by searching the action sequences through the
simulator itself, saving and restoring the hose's state between branches; over many fresh
Algorithm 5.1 configurations the fraction it solves is the best success rate any policy can have
on the task as simulated (the same hose, the same force limit, the same failure tests as the
learning runs).

- :func:`plan`: a depth-limited search from an environment's current configuration;
  :class:`PlanResult` its answer (reachable, unreachable or unknown), one winning sequence and
  its cost;
- :func:`ceiling`: :func:`plan` over fresh configurations, counted;
- :class:`CeilingRun` and :func:`ceiling_job`: the same as a cached sweep job
  (``run_sweep(jobs(ceiling_job, [CeilingRun(...)]), root_seed=seed)``), with a Wilson interval;
- :func:`run_ceilings`: the same sweep with each run's configurations split over several jobs
  (:meth:`CeilingRun.split`, :func:`merge_ceiling`), so that the cores share one long search
  list; the split changes no configuration and no answer.

Run the planner on an environment of its own, not on a training one: it leaves the environment
as it found it (configuration, step count, trajectory, TRQ bookkeeping, pool, generator), but it
needs the simulator for thousands of steps, and a shared instance would interleave them with
training.
"""

from __future__ import annotations

import dataclasses
import math
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from hosekit import linalg, validate
from hosekit.deploy.base import HoseTaskEnv
from hosekit.deploy.env import HoseDeployEnv
from hosekit.deploy.settings import ComposedRun, TaskConfig, TeamConfig
from hosekit.deploy.team import HoseTeamEnv
from hosekit.geds import HoseParams
from hosekit.stats import wilson_interval
from hosekit.sweeps import Job, SweepResult, jobs, run_sweep

ANSWERS = ("reachable", "unreachable", "unknown")
"""What :func:`plan` can say about a configuration: some sequence reaches S_G; none does (every
sequence examined); the node budget ran out first."""

DEFAULT_MAX_NODES = 20_000
"""Default node budget of :func:`plan` and :func:`ceiling`, simulated steps (our choice: about
5 s at 0.25 ms a step; every solution found in 400 configurations at 0.5 and 0.2 m took at most
54 nodes, every exhaustive search at 0.5 m at most 1,516)."""

DEFAULT_DEDUPE_RESOLUTION = 0.01
"""Default grid on which configurations are compared for dedupe, m (our choice: 1 cm)."""

_BOOKKEEPING = ("representatives", "sources", "latest", "pool")
"""What ``step`` records besides the configuration; the planner hides them during a search."""


@dataclass(frozen=True)
class PlanResult:
    """What :func:`plan` found for one configuration."""

    answer: str
    """One of :data:`ANSWERS`."""
    actions: tuple[int, ...]
    """A winning action sequence (empty unless reachable); replayed with ``env.step`` from the
    planned configuration it ends in S_G."""
    nodes: int
    """Simulated steps (calls of ``env.step``): the search's cost and what ``max_nodes``
    bounds."""
    merged: int
    """Configurations reached but not searched again: one with the same dedupe key had already
    been searched with at least as many steps left."""
    bounded: int
    """Configurations not searched because the tip could not reach the goal's cell in the steps
    left, even moving straight towards it."""
    max_steps: int
    """Depth of the search, steps."""
    seconds: float
    """Wall time of the search, s."""

    @property
    def reachable(self) -> bool:
        """Whether a sequence reaching the goal was found."""
        return self.answer == "reachable"

    @property
    def complete(self) -> bool:
        """Whether the answer is final: a sequence was found, or every sequence up to the depth
        was examined (False when the search stopped at ``max_nodes``: unknown, not
        unreachable)."""
        return self.answer != "unknown"


class _OutOfNodes(Exception):
    """The node budget is spent."""


def _lead_moves_left(turn: int, n_robots: int, steps_left: int) -> int:
    """How many of the next ``steps_left`` steps are the lead robot's (round robin, §5.8)."""
    first = (-turn) % n_robots
    return 0 if first >= steps_left else 1 + (steps_left - 1 - first) // n_robots


def _moves_to_goal(env: HoseTaskEnv) -> int:
    """A lower bound on the lead robot's one-cell moves into the goal's cell: along each axis,
    the distance to the cell's closed interval in whole cells (each move changes one coordinate
    by one cell)."""
    size = env.config.cell_size
    centre = env.cell_center(env.cell(env.goal))
    gaps = np.abs(env.robots[0] - centre) - 0.5 * size
    return sum(math.ceil(gap / size - 1e-9) for gap in gaps if gap > 0)


def _dedupe_key(env: HoseTaskEnv, resolution: float) -> bytes:
    """The configuration on a grid of ``resolution`` metres: turn, robots, control points."""
    grid = np.rint(np.concatenate([env.robots.ravel(), env.hose.control_points.ravel()])
                   / resolution).astype(np.int64)
    return bytes([env.turn]) + grid.tobytes()


def _action_order(env: HoseTaskEnv) -> list[int]:
    """The actions, those bringing the acting robot closest to the goal first."""
    distances = []
    for action in range(len(env.actions)):
        robot, targets = env._targets(action)
        distances.append(linalg.norm(targets[robot] - env.goal))
    return sorted(range(len(env.actions)), key=distances.__getitem__)


def _task_env(env) -> HoseTaskEnv:
    task = getattr(env, "unwrapped", env)
    if not isinstance(task, HoseTaskEnv):
        raise ValueError(f"env must be a hose task environment (HoseDeployEnv, HoseTeamEnv or a "
                         f"wrapper of one), got {type(env).__name__}")
    return task


def plan(env, max_steps: int | None = None, max_nodes: int = DEFAULT_MAX_NODES,
         dedupe_resolution: float | None = DEFAULT_DEDUPE_RESOLUTION) -> PlanResult:
    """Whether some action sequence brings the tip from the current configuration to the goal.

    A depth-first search over action sequences of at most ``max_steps`` steps, simulated with
    the environment's own ``step`` (so S_G and S_F are exactly the task's, §5.3), the hose saved
    and restored between branches. The search stops at the first sequence reaching S_G; a
    failure (S_F) ends its branch.

    Parameters
    ----------
    env
        A :class:`~hosekit.deploy.env.HoseDeployEnv` or :class:`~hosekit.deploy.team.HoseTeamEnv`
        (or a wrapper of one: the search runs on ``env.unwrapped``), in the configuration to
        plan from. Give the planner an instance of its own (see Notes).
    max_steps
        Depth of the search, steps; default the steps left in the episode,
        ``config.step_limit - env.steps`` (§5.6: 10 at 0.5 m; §5.8: 30 for two robots).
    max_nodes
        Budget of simulated steps; when it runs out the answer is ``"unknown"``.
    dedupe_resolution
        Grid, m, on which two configurations count as the same (see Notes); ``None`` for an
        exact search that never merges configurations.

    Returns
    -------
    PlanResult
        The answer, one winning sequence, the nodes simulated, the configurations merged and
        bounded away, the depth and the wall time.

    Notes
    -----
    Speed-ups, none of which changes an exact answer:

    - actions are tried best first, those bringing the acting robot closest to the goal first,
      so a direct route is usually found within a few nodes;
    - a configuration from which the tip cannot reach the goal's cell in the lead robot's moves
      left, even moving straight towards it, is not searched (an admissible bound);
    - a terminal failure is not expanded.

    Dedupe: a configuration whose key (the turn, the robots' positions and the hose's control
    points, rounded to ``dedupe_resolution``) was already searched with at least as many steps
    left is not searched again. Two hoses within the grid's rounding of each other, or with the
    same shape but different velocities, are then taken for one, though the simulator may carry
    them to different outcomes; so with dedupe a "reachable" answer is certain (its sequence is
    a real simulation), an "unreachable" one is not proven, and the ceiling counted from
    reachable answers is a lower bound. ``dedupe_resolution=None`` searches exactly.

    The environment is left in the configuration it started in, with its step count,
    trajectory, state variables, TRQ bookkeeping (representatives, sources, latest), pool and
    generator as they were: ``step`` records into these, so the search swaps them for scratch
    containers and switches the pool off while it runs, and sets the step count before each
    branch so that the environment's own step limit counts from where the planner started.
    Still, run the planner on its own instance (say ``HoseDeployEnv(config)``, state pool off),
    not on an environment a learner is using.

    Measured (400 fresh configurations of the single-robot task, 10 N, 2 shared cores, about
    0.25 ms a node): at 0.5 m and 10 steps every search ends, in 68 nodes on average with dedupe
    (0.04 s; 4 to find a solution, 376 to exhaust) against 279 exact (0.14 s; up to 9,264), with
    the same answer for every configuration. At 0.2 m and 25 steps a solution takes 10 nodes on
    average, but exhausting a goal the tip cannot reach does not fit 5,000 nodes (5 % of the
    configurations, all with every lattice point of the goal's cell beyond the hose's length).
    """
    task = _task_env(env)
    steps_left = task.config.step_limit - task.steps
    depth = max(steps_left, 0) if max_steps is None else validate.integer("max_steps", max_steps, 1)
    budget = validate.integer("max_nodes", max_nodes, 1)
    resolution = None if dedupe_resolution is None else \
        validate.positive("dedupe_resolution", dedupe_resolution, "m")
    tic = time.perf_counter()
    search = _Search(task, depth, budget, resolution)
    with _scratch_bookkeeping(task):
        try:
            found = depth > 0 and search.worth_searching(depth) and search.branch(0)
            answer = "reachable" if found else "unreachable"
        except _OutOfNodes:
            answer = "unknown"
    return PlanResult(answer=answer, actions=tuple(search.path) if answer == "reachable" else (),
                      nodes=search.nodes, merged=search.merged, bounded=search.bounded,
                      max_steps=depth, seconds=time.perf_counter() - tic)


class _Search:
    """The depth-first search of :func:`plan` on ``task`` from its current configuration: the
    branch taken so far (``path``) and the counts of nodes simulated, configurations merged by
    dedupe and bounded away."""

    def __init__(self, task: HoseTaskEnv, depth: int, budget: int, resolution: float | None):
        self.task, self.depth, self.budget, self.resolution = task, depth, budget, resolution
        self.start_steps = task.steps
        self.visited: dict[bytes, int] = {}
        self.path: list[int] = []
        self.nodes = self.merged = self.bounded = 0

    def worth_searching(self, steps_left: int) -> bool:
        """Whether the current configuration, with ``steps_left`` steps, may still reach the
        goal (the admissible bound) and was not searched with as many steps left (dedupe)."""
        task = self.task
        if _moves_to_goal(task) > _lead_moves_left(task.turn, task.n_robots, steps_left):
            self.bounded += 1
            return False
        if self.resolution is not None:
            key = _dedupe_key(task, self.resolution)
            if self.visited.get(key, -1) >= steps_left:
                self.merged += 1
                return False
            self.visited[key] = steps_left
        return True

    def branch(self, done: int) -> bool:
        """Try every action, best first, from the configuration ``done`` steps deep; True once
        a sequence reaches the goal (then in ``path``). Raises :class:`_OutOfNodes` when the
        budget is spent."""
        task = self.task
        parent = task.snapshot()
        for k, action in enumerate(_action_order(task)):
            if self.nodes >= self.budget:
                raise _OutOfNodes
            if k:
                task.load_snapshot(parent)
                task.observe()
            for name in _BOOKKEEPING:
                getattr(task, name).clear()
            task.steps = self.start_steps + done
            task.trajectory = []
            _, _, terminated, _, info = task.step(action)
            self.nodes += 1
            self.path.append(action)
            if info["outcome"] == "goal":
                return True
            left = self.depth - done - 1
            if not terminated and left > 0 and self.worth_searching(left) \
                    and self.branch(done + 1):
                return True
            self.path.pop()
        return False


@contextmanager
def _scratch_bookkeeping(task: HoseTaskEnv):
    """Run a search on ``task`` with scratch containers for what ``step`` records (the TRQ
    bookkeeping and the pool) and the pool off; afterwards the configuration, step count,
    trajectory, containers and pool setting are those it started with."""
    start = task.snapshot()
    start_steps, start_trajectory = task.steps, task.trajectory
    saved = {name: getattr(task, name) for name in _BOOKKEEPING}
    state_pool = task.state_pool
    for name in _BOOKKEEPING:
        setattr(task, name, [] if name == "pool" else {})
    task.state_pool = False
    try:
        yield
    finally:
        task.load_snapshot(start)
        task.observe()
        for name, container in saved.items():
            setattr(task, name, container)
        task.state_pool = state_pool
        task.steps, task.trajectory = start_steps, start_trajectory


def ceiling(env, n_configurations: int, rng: np.random.Generator, *,
            max_steps: int | None = None, max_nodes: int = DEFAULT_MAX_NODES,
            dedupe_resolution: float | None = DEFAULT_DEDUPE_RESOLUTION,
            only: range | None = None) -> dict:
    """:func:`plan` from ``n_configurations`` fresh Algorithm 5.1 configurations.

    Parameters
    ----------
    env
        The task environment to plan on, without a state pool (each configuration is
        ``env.reset(seed=...)``, a fresh Algorithm 5.1 draw); an instance of its own.
    n_configurations
        Configurations to plan from.
    rng
        Draws the reset seeds.
    max_steps, max_nodes, dedupe_resolution
        As in :func:`plan`; ``max_steps`` defaults to the task's step limit.
    only
        Plan only these of the ``n_configurations`` (a ``range`` of indices): the seeds of
        all are drawn as without it, so the configurations planned are the same ones (one
        part of a split run, :meth:`CeilingRun.split`).

    Returns
    -------
    dict
        ``n_configurations``; the counts ``reachable``, ``unreachable``, ``unknown``; per
        configuration, in order, the lists ``seeds`` (its reset seed, so other controllers can
        be run on the same configurations), ``answers``, ``nodes``, ``seconds`` and
        ``plan_lengths`` (steps of the winning sequence, 0 unless reachable); the totals
        ``nodes_total`` and ``seconds_total``.
    """
    task = _task_env(env)
    n = validate.integer("n_configurations", n_configurations, 1)
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if task.state_pool:
        raise ValueError("env must not use a state pool (state_pool=False): the ceiling plans "
                         "from fresh Algorithm 5.1 configurations")
    seeds = [int(s) for s in rng.integers(0, 2**63 - 1, size=n)]
    if only is not None:
        if not isinstance(only, range) or only.step != 1 or not 0 <= only.start <= only.stop <= n:
            raise ValueError(f"only must be a range of indices within 0..{n}, got {only!r}")
        seeds = seeds[only.start:only.stop]
    result = {"n_configurations": len(seeds), **dict.fromkeys(ANSWERS, 0), "seeds": seeds,
              "answers": [], "nodes": [], "seconds": [], "plan_lengths": []}
    for seed in seeds:
        task.reset(seed=seed)
        found = plan(task, max_steps=max_steps, max_nodes=max_nodes,
                     dedupe_resolution=dedupe_resolution)
        result[found.answer] += 1
        result["answers"].append(found.answer)
        result["nodes"].append(found.nodes)
        result["seconds"].append(found.seconds)
        result["plan_lengths"].append(len(found.actions))
    result["nodes_total"] = int(sum(result["nodes"]))
    result["seconds_total"] = float(sum(result["seconds"]))
    return result


# --- the sweep job ------------------------------------------------------------------------------

@dataclass(frozen=True)
class CeilingRun(ComposedRun):
    """The ceiling of one task (§5.3, §5.6, §5.8) as a sweep job: the task's settings, the hose,
    and the planner's budget. Every value here is our choice; the thesis measures no ceiling."""

    task: TaskConfig | TeamConfig = None
    """The task (:class:`~hosekit.deploy.settings.TaskConfig` for one robot,
    :class:`~hosekit.deploy.settings.TeamConfig` for a team); None = ``TaskConfig()``."""
    hose: HoseParams = field(default_factory=HoseParams)
    """The hose (:class:`hosekit.geds.HoseParams`; its defaults are our choices)."""
    n_configurations: int = 400
    """Fresh Algorithm 5.1 configurations planned from, configurations (our choice: a 95 %
    Wilson interval about ±5 points wide)."""
    max_nodes: int = DEFAULT_MAX_NODES
    """Node budget of each configuration's search, simulated steps (our choice); a search
    that spends it counts as unknown."""
    dedupe_resolution: float | None = DEFAULT_DEDUPE_RESOLUTION
    """Grid on which configurations are merged, m (our choice: 1 cm); None = exact search."""
    part: int = field(default=0, metadata={"seed": False})
    """Which part of a split run this job plans (0-based; see :meth:`split`); not in the
    seed, so every part draws the whole run's configurations."""
    parts: int = field(default=1, metadata={"seed": False})
    """Parts the run's configurations are split into (1: one job plans them all)."""

    def __post_init__(self):
        self._check_task_and_hose()
        validate.integer("n_configurations", self.n_configurations, 1)
        validate.integer("max_nodes", self.max_nodes, 1)
        if self.dedupe_resolution is not None:
            validate.positive("dedupe_resolution", self.dedupe_resolution, "m")
        validate.integer("parts", self.parts, 1)
        if self.parts > self.n_configurations:
            raise ValueError(f"parts must be at most n_configurations "
                             f"({self.n_configurations}), got {self.parts}")
        validate.integer("part", self.part, 0)
        if self.part >= self.parts:
            raise ValueError(f"part must be below parts ({self.parts}), got {self.part}")

    @property
    def indices(self) -> range:
        """The configurations this job plans: part ``part`` of ``parts`` near-equal slices."""
        n, k = self.n_configurations, self.parts
        return range(self.part * n // k, (self.part + 1) * n // k)

    def split(self, parts: int) -> list[CeilingRun]:
        """The run as ``parts`` jobs (at most one per configuration) that together plan the
        same configurations with the same answers (:func:`merge_ceiling` joins them)."""
        parts = min(validate.integer("parts", parts, 1), self.n_configurations)
        return [dataclasses.replace(self, part=k, parts=parts) for k in range(parts)]

    def whole(self) -> CeilingRun:
        """The unsplit run this part belongs to."""
        return dataclasses.replace(self, part=0, parts=1)

    def make_env(self) -> HoseTaskEnv:
        """A fresh environment of the task (no state pool)."""
        kind = HoseTeamEnv if isinstance(self.task, TeamConfig) else HoseDeployEnv
        return kind(self.task, hose_params=self.hose)


def ceiling_job(config: CeilingRun, rng: np.random.Generator) -> dict:
    """The sweep job of a :class:`CeilingRun`: :func:`ceiling` on a fresh environment (of
    its part's configurations, for a split run).

    Returns the dict of :func:`ceiling` plus ``ceiling`` (reachable / n, the best success any
    policy can have, a lower bound while some configurations are unknown or dedupe merged
    configurations), ``ceiling_low`` and ``ceiling_high`` (its 95 % Wilson interval),
    ``ceiling_at_most`` ((reachable + unknown) / n) with ``ceiling_at_most_high`` (its Wilson
    upper bound), ``step_limit``, ``max_nodes`` and ``dedupe_resolution``; plain values only.
    """
    if not isinstance(config, CeilingRun):
        raise ValueError(f"config must be a CeilingRun, got {type(config).__name__}")
    only = config.indices if config.parts > 1 else None
    result = ceiling(config.make_env(), config.n_configurations, rng,
                     max_nodes=config.max_nodes, dedupe_resolution=config.dedupe_resolution,
                     only=only)
    return _with_rates(result, config)


def _with_rates(result: dict, config: CeilingRun) -> dict:
    n = result["n_configurations"]
    low, high = wilson_interval(result["reachable"], n)
    at_most = result["reachable"] + result["unknown"]
    result.update(ceiling=result["reachable"] / n, ceiling_low=low, ceiling_high=high,
                  ceiling_at_most=at_most / n, ceiling_at_most_high=wilson_interval(at_most, n)[1],
                  step_limit=config.task.step_limit, max_nodes=config.max_nodes,
                  dedupe_resolution=config.dedupe_resolution)
    return result


def merge_ceiling(parts: list[dict], config: CeilingRun) -> dict:
    """The result of the whole run ``config`` from its parts' results, in part order: what
    one unsplit :func:`ceiling_job` returns (counts summed, per-configuration lists joined,
    rates and intervals recomputed)."""
    if not parts:
        raise ValueError("merge_ceiling needs the results of at least one part")
    merged = {"n_configurations": sum(r["n_configurations"] for r in parts),
              **{answer: sum(r[answer] for r in parts) for answer in ANSWERS}}
    for name in ("seeds", "answers", "nodes", "seconds", "plan_lengths"):
        merged[name] = [value for r in parts for value in r[name]]
    merged["nodes_total"] = int(sum(merged["nodes"]))
    merged["seconds_total"] = float(sum(merged["seconds"]))
    whole = config.whole()
    if merged["n_configurations"] != whole.n_configurations:
        raise ValueError(f"the parts plan {merged['n_configurations']} configurations, the run "
                         f"{whole.n_configurations}")
    return _with_rates(merged, whole)


CEILING_PARTS = 8
"""Jobs each ceiling run is split into by :func:`run_ceilings` (our choice: a search list of a
few hundred configurations in chunks of about 50, enough to keep two to eight cores busy)."""


def run_ceilings(configs, root_seed: int, parts: int = CEILING_PARTS, **sweep_options):
    """Run the ceiling of each of ``configs`` (:class:`CeilingRun`) as a sweep of
    ``parts`` jobs per run (:meth:`CeilingRun.split`, cached one by one); return a
    :class:`hosekit.sweeps.SweepResult` with one job per run, of :func:`ceiling_job` on the
    whole run, and its merged result (:func:`merge_ceiling`): the same configurations,
    answers and rates as an unsplit sweep, which one test checks. ``sweep_options`` go to
    :func:`hosekit.sweeps.run_sweep`; a run with a failed part is failed."""
    configs = list(configs)
    for index, config in enumerate(configs):
        if not isinstance(config, CeilingRun):
            raise ValueError(f"configs[{index}] must be a CeilingRun, got "
                             f"{type(config).__name__}")
    pieces = [config.split(parts) for config in configs]
    sweep = run_sweep(jobs(ceiling_job, [p for split in pieces for p in split]), root_seed,
                      **sweep_options)
    failed = {failure.key: failure for failure in sweep.failures}
    wholes, results, failures, at = [], [], [], 0
    for config, split in zip(configs, pieces, strict=True):
        job = Job(ceiling_job, config.whole())
        mine = sweep.jobs[at:at + len(split)]
        outcomes = sweep.results[at:at + len(split)]
        at += len(split)
        lost = [failed[j.key(root_seed)] for j in mine if j.key(root_seed) in failed]
        wholes.append(job)
        if lost:
            failures.append(dataclasses.replace(lost[0], job=job, key=job.key(root_seed)))
            results.append(None)
        else:
            results.append(merge_ceiling(outcomes, config))
    return SweepResult(jobs=wholes, results=results, failures=failures,
                       root_seed=sweep.root_seed, computed=sweep.computed, cached=sweep.cached,
                       backend=sweep.backend, seconds=sweep.seconds)


__all__ = ["ANSWERS", "CEILING_PARTS", "CeilingRun", "PlanResult", "ceiling", "ceiling_job",
           "merge_ceiling", "plan", "run_ceilings"]
