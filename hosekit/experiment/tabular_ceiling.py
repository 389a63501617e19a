"""An estimate of the best success a *tabular* policy can have on the hose-deployment task.

The agents of chapter 5 see a tabular state X: the cells of the robots and the goal and a few
binary flags (the state models X0, X1, X2 of §5.3–5.6 and Table 5.3, the team's X of §5.8).
X does not determine the hose's shape, so two configurations with the same X can answer the same
action differently: the process over X is not Markov (it is aliased). The planner of
:mod:`hosekit.experiment.planner` searches the continuous hose itself and so answers what *some*
action sequence can do from each configuration, which no policy of X alone need reach.

This module builds an empirical Markov decision process over X instead and solves it:

- :class:`TransitionCounts`: for each observed (state, action), the counts of the next states
  reached inconclusively (the episode goes on, or the step limit truncates it) and of the
  episodes that reached the goal (S_G) or failed (S_F) (§5.3);
- :func:`sample_transitions`: counts from episodes of uniformly random actions on fresh
  Algorithm 5.1 configurations;
- :func:`solve`: finite-horizon dynamic programming on the counts (reward 1 on reaching S_G);
  :class:`TabularSolution` its values and greedy, time-indexed policy;
- :func:`test_policy`: that greedy policy on the task itself, on fresh configurations;
- :func:`aliasing_share`: how often a repeated (state, action) led to different outcomes;
- :func:`estimate_tabular_ceiling`: all of the above for one task's settings, in plain numbers.

**This is an estimate, not a bound.** Because aliasing makes the process over X non-Markov,
the empirical probabilities p(s' | s, a) average over the hose shapes the *random* sampling
policy happened to meet in s; the greedy policy meets other shapes in the same s, so the model
the dynamic programme trusts is not the one it acts in, and its value V_H can overstate or
understate what the policy achieves. Finite samples add the usual optimism of a maximum over
noisy estimates, and an action never sampled in a state is not a candidate there (which can only
understate). What a tabular policy did achieve is the *tested* success of the greedy policy
(:func:`test_policy`); note that this policy is indexed by the steps to go as well as by X, a
somewhat larger class than the stationary Q-table policies of the thesis.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from gymnasium import spaces
from scipy import sparse

from hosekit import validate
from hosekit.deploy.env import HoseDeployEnv
from hosekit.deploy.rewards import OUTCOMES
from hosekit.deploy.settings import ComposedRun, TaskConfig, TeamConfig
from hosekit.deploy.team import HoseTeamEnv
from hosekit.geds import HoseParams
from hosekit.sweeps import job_streams

DEFAULT_ACTION = 0
"""Action :class:`TabularSolution` takes in a state the samples never acted in (our choice:
action 0, North, in both tasks)."""

TIE_TOLERANCE = 1e-12
"""Action values within this of a state's best count as tied (our choice: values lie in
[0, 1], so this is rounding, not a real difference); see :data:`TIE_DISCOUNT`."""

TIE_DISCOUNT = 0.9
"""Discount of the value that breaks ties between equally good actions (our choice): among
them the greedy action is the one whose discounted value, the goal reached sooner, is highest,
then the lowest action. Without it a policy with steps to spare dithers (every detour that
still arrives in time ties), and on the aliased task every extra step is another chance that
the hidden hose differs from the sampled one."""

_SEED_BOUND = 2**63 - 1
"""Reset seeds are drawn from [0, _SEED_BOUND), as :func:`hosekit.experiment.validation_seeds`
does."""


class TransitionCounts:
    """Counts of what each sampled (state, action) of a tabular task led to.

    States are Python ints of any size (the team task's codes reach 2**62, §5.8), kept in
    dicts: only the pairs met take memory.

    Parameters
    ----------
    n_actions : int
        Actions of the task (4 for one robot, §5.3; 5 for the team, §5.8).

    Attributes
    ----------
    n_actions : int
        As given.
    episodes : int
        Episodes recorded (incremented by :func:`sample_transitions`).
    steps : int
        Transitions recorded.
    """

    def __init__(self, n_actions: int):
        self.n_actions = validate.integer("n_actions", n_actions, 1)
        self.episodes = 0
        self.steps = 0
        # both keyed by (state, action) and filled in the same order: [goal, failure, total]
        # and next state -> count of inconclusive transitions
        self._tally: dict[tuple[int, int], list[int]] = {}
        self._next: dict[tuple[int, int], dict[int, int]] = {}

    def __len__(self) -> int:
        """Distinct (state, action) pairs recorded."""
        return len(self._tally)

    def record(self, state: int, action: int, outcome: str, next_state: int | None = None):
        """Count one transition of ``action`` from ``state``.

        Parameters
        ----------
        state : int
            Observed state the action was taken in.
        action : int
            The action, in ``[0, n_actions)``.
        outcome : str
            One of :data:`OUTCOMES`: ``"goal"`` (S_G reached), ``"failure"`` (S_F) or
            ``"inconclusive"`` (the episode goes on, or the step limit truncates it).
        next_state : int, optional
            The state reached; required when ``outcome`` is ``"inconclusive"``, ignored
            otherwise (S_G and S_F are absorbing, §5.3).
        """
        action = validate.integer("action", action, 0, self.n_actions - 1)
        validate.choice("outcome", outcome, OUTCOMES)
        key = (int(state), action)
        if outcome == "inconclusive" and next_state is None:
            raise ValueError("next_state must be given for an inconclusive transition")
        tally = self._tally.get(key)
        if tally is None:
            tally = self._tally[key] = [0, 0, 0]
            self._next[key] = {}
        if outcome == "inconclusive":
            following = self._next[key]
            next_state = int(next_state)
            following[next_state] = following.get(next_state, 0) + 1
        else:
            tally[OUTCOMES.index(outcome)] += 1
        tally[2] += 1
        self.steps += 1

    def pair(self, state: int, action: int) -> tuple[dict[int, int], int, int]:
        """What ``(state, action)`` led to: (next state -> count of inconclusive transitions,
        goal count, failure count); empty and zero for a pair never recorded."""
        key = (int(state), int(action))
        goal, failure, _ = self._tally.get(key, (0, 0, 0))
        return dict(self._next.get(key, {})), goal, failure

    def pairs(self):
        """Iterate ``(state, action, next_counts, goal, failure)`` over the recorded pairs
        (``next_counts`` is the live dict: do not modify it)."""
        for ((state, action), (goal, failure, _)), following in zip(
                self._tally.items(), self._next.values(), strict=True):
            yield state, action, following, goal, failure

    def states(self) -> set[int]:
        """The states some action was recorded in."""
        return {state for state, _ in self._tally}


def _check_env(env) -> int:
    space = getattr(env, "action_space", None)
    if not isinstance(space, spaces.Discrete) or not hasattr(env, "reset") or \
            not hasattr(env, "step"):
        raise ValueError(f"env must be a Gymnasium environment with a Discrete action space, "
                         f"got {type(env).__name__}")
    return int(space.n)


def _step_limit(env, horizon) -> int:
    if horizon is not None:
        return validate.integer("horizon", horizon, 1)
    config = getattr(env.unwrapped, "config", None)
    if config is None or not hasattr(config, "step_limit"):
        raise ValueError("horizon must be given for an env without unwrapped.config.step_limit")
    return validate.integer("horizon", config.step_limit, 1)


def _outcome(info) -> str:
    outcome = info.get("outcome") if isinstance(info, dict) else None
    if outcome not in OUTCOMES:
        raise ValueError(f"env must report info['outcome'] in {OUTCOMES}, got {outcome!r}")
    return outcome


def sample_transitions(env, n_episodes: int, rng: np.random.Generator, *,
                       counts: TransitionCounts | None = None, horizon: int | None = None,
                       progress: bool = False) -> TransitionCounts:
    """Count the transitions of ``n_episodes`` episodes of uniformly random actions.

    Parameters
    ----------
    env : gymnasium.Env
        A tabular task with a ``Discrete`` action space whose observations are integer states
        and whose ``info["outcome"]`` is one of :data:`OUTCOMES`:
        :class:`~hosekit.deploy.HoseDeployEnv` (§5.3–5.6) or
        :class:`~hosekit.deploy.HoseTeamEnv` (§5.8, raw state codes: not a ``TabularIndex``).
    n_episodes : int
        Episodes to run, >= 1. Each starts from ``env.reset(seed=...)`` with a seed drawn from
        ``rng`` (a fresh Algorithm 5.1 configuration, §5.2, for the hose tasks).
    rng : numpy.random.Generator
        Source of the reset seeds and the actions.
    counts : TransitionCounts, optional
        Counts to add to (same ``n_actions`` as the env); a new one by default.
    horizon : int, optional
        Largest number of steps per episode; default ``env.unwrapped.config.step_limit``
        (10 for one robot at 0.5 m, §5.6; 30 for two robots, §5.8).
    progress : bool
        Show a ``tqdm`` progress bar over the episodes.

    Returns
    -------
    TransitionCounts
        ``counts`` (or the new counts) with the episodes added. A step that ends the episode in
        S_G or S_F is counted as that outcome; any other step, including one the step limit
        truncates, as a transition to the state it reached.
    """
    n_actions = _check_env(env)
    n_episodes = validate.integer("n_episodes", n_episodes, 1)
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    limit = _step_limit(env, horizon)
    if counts is None:
        counts = TransitionCounts(n_actions)
    elif not isinstance(counts, TransitionCounts) or counts.n_actions != n_actions:
        raise ValueError(f"counts must be None or TransitionCounts of {n_actions} actions, got "
                         f"{counts!r}")
    from tqdm.auto import tqdm

    for _ in tqdm(range(n_episodes), desc="sample", disable=not progress, leave=False):
        state, _ = env.reset(seed=int(rng.integers(0, _SEED_BOUND)))
        state = int(state)
        for _ in range(limit):
            action = int(rng.integers(n_actions))
            next_state, _, terminated, truncated, info = env.step(action)
            outcome = _outcome(info)
            counts.record(state, action, outcome, int(next_state))
            if terminated or truncated or outcome != "inconclusive":
                break
            state = int(next_state)
        counts.episodes += 1
    return counts


class TabularSolution:
    """Values and greedy actions of the empirical MDP solved by :func:`solve`.

    The policy is time-indexed: its action depends on the state and the steps to go ``t``
    (``horizon`` at an episode's first step, 1 at its last).

    Attributes
    ----------
    horizon : int
        Steps of the finite horizon, H.
    default_action : int
        :data:`DEFAULT_ACTION`, taken in a state no sampled action was recorded in.
    unknown_decisions : int
        Calls of :meth:`action` for such a state so far (test episodes count their own share
        through it).
    """

    def __init__(self, index: dict[int, int], values: np.ndarray, policy: np.ndarray,
                 horizon: int):
        self._index = index
        self._values = values
        self._policy = policy
        self.horizon = horizon
        self.default_action = DEFAULT_ACTION
        self.unknown_decisions = 0

    def __contains__(self, state) -> bool:
        """Whether some action was sampled in ``state``."""
        return int(state) in self._index

    @property
    def n_states(self) -> int:
        """States some action was sampled in."""
        return len(self._index)

    def _steps_to_go(self, steps_to_go, low: int) -> int:
        if steps_to_go is None:
            return self.horizon
        return validate.integer("steps_to_go", steps_to_go, low, self.horizon)

    def value(self, state: int, steps_to_go: int | None = None) -> float:
        """V_t(state): the empirical MDP's probability of reaching S_G within ``steps_to_go``
        steps (default the horizon) acting greedily; 0 for a state no action was sampled in."""
        t = self._steps_to_go(steps_to_go, 0)
        row = self._index.get(int(state))
        return 0.0 if row is None else float(self._values[t, row])

    def action(self, state: int, steps_to_go: int | None = None) -> int:
        """The greedy action in ``state`` with ``steps_to_go`` steps left (default the
        horizon); :attr:`default_action` for a state no action was sampled in, counted in
        :attr:`unknown_decisions`."""
        t = self._steps_to_go(steps_to_go, 1)
        row = self._index.get(int(state))
        if row is None:
            self.unknown_decisions += 1
            return self.default_action
        return int(self._policy[t - 1, row])


def solve(counts: TransitionCounts, horizon: int) -> TabularSolution:
    """Finite-horizon dynamic programming on the empirical MDP of ``counts``.

    With n(s, a) the transitions recorded from (s, a), p_goal(s, a) the share of them that
    reached S_G and p(s' | s, a) the share that went inconclusively to s', V_0 = 0 and, for
    t = 1, ..., H,

        V_t(s) = max over sampled a of [ p_goal(s, a) + sum_s' p(s' | s, a) V_{t-1}(s') ],

    the Bellman recursion of a reward of 1 on reaching S_G (§5.3) and 0 otherwise, undiscounted.
    An action never sampled in s is not a candidate; a state with no sampled action (one only
    ever reached) has value 0; failures and truncations contribute 0.

    Parameters
    ----------
    counts : TransitionCounts
        The samples (:func:`sample_transitions`).
    horizon : int
        H, >= 1: the task's step limit for a whole episode.

    Returns
    -------
    TabularSolution
        V_t for t = 0..H and the greedy action for t = 1..H (ties within
        :data:`TIE_TOLERANCE` go to the action reaching S_G sooner, :data:`TIE_DISCOUNT`,
        then to the lowest action).

    Notes
    -----
    The states are numbered once, the pairs sorted by state, and their next-state shares form
    one sparse matrix (pairs x states), so each step of the recursion is two sparse products
    (the value and the tie-breaking discounted value) and a few segment reductions: about 20x
    faster than the same recursion as a loop over the counts' dicts.
    """
    if not isinstance(counts, TransitionCounts):
        raise ValueError(f"counts must be a TransitionCounts, got {type(counts).__name__}")
    horizon = validate.integer("horizon", horizon, 1)
    tallies = counts._tally
    n_pairs = len(tallies)
    index: dict[int, int] = {}
    pair_state = np.fromiter((index.setdefault(state, len(index)) for state, _ in tallies),
                             np.int64, n_pairs)
    pair_action = np.fromiter((action for _, action in tallies), np.int64, n_pairs)
    n_states = len(index)
    tally = np.array(list(tallies.values()), dtype=float).reshape(n_pairs, 3)
    rows: list[int] = []
    cols: list[int] = []
    data: list[int] = []
    column_of = index.get
    for p, following in enumerate(counts._next.values()):
        for next_state, n in following.items():
            column = column_of(next_state)
            if column is not None:  # a state never acted in has value 0 at every t
                rows.append(p)
                cols.append(column)
                data.append(n)
    rows_ = np.asarray(rows, dtype=np.int64)
    transition = sparse.csr_matrix(
        (np.asarray(data, dtype=float) / tally[rows_, 2], (rows_, np.asarray(cols, np.int64))),
        shape=(n_pairs, n_states))
    order = np.lexsort((pair_action, pair_state))  # by state, then action
    transition, pair_state, pair_action = transition[order], pair_state[order], pair_action[order]
    goal_share = tally[order, 0] / tally[order, 2]

    values = np.zeros((horizon + 1, n_states))
    policy = np.full((horizon, n_states), DEFAULT_ACTION,
                     dtype=np.min_scalar_type(counts.n_actions - 1))
    if n_pairs:
        starts = np.flatnonzero(np.r_[True, pair_state[1:] != pair_state[:-1]])
        sizes = np.diff(np.r_[starts, n_pairs])
        positions = np.arange(n_pairs)
        sooner = np.zeros(n_states)  # the discounted value of the greedy policy, t - 1 to go
        for t in range(1, horizon + 1):
            q = goal_share + transition @ values[t - 1]
            best = np.maximum.reduceat(q, starts)
            values[t] = best
            tied = q >= np.repeat(best, sizes) - TIE_TOLERANCE
            q_sooner = np.where(tied, TIE_DISCOUNT * (goal_share + transition @ sooner), -1.0)
            best_sooner = np.maximum.reduceat(q_sooner, starts)
            chosen = q_sooner >= np.repeat(best_sooner, sizes) - TIE_TOLERANCE
            first = np.minimum.reduceat(np.where(chosen, positions, n_pairs), starts)
            policy[t - 1] = pair_action[first]
            sooner = q_sooner[first]
    return TabularSolution(index, values, policy, horizon)


def test_policy(env, solution: TabularSolution, n_episodes: int, seed, *,
                stationary: bool = False) -> dict:
    """Run greedy test episodes of ``solution``'s time-indexed policy (with ``stationary``,
    its first-step action at every step: a policy of X alone, as a Q-table is); count their
    outcomes.

    Parameters
    ----------
    env : gymnasium.Env
        The task (as for :func:`sample_transitions`).
    solution : TabularSolution
        The policy (:func:`solve`); its ``horizon`` is the most steps an episode takes.
    n_episodes : int
        Test episodes, >= 1, each from ``env.reset(seed=...)`` with the seeds
        ``np.random.default_rng(seed).integers(0, 2**63 - 1, size=n_episodes)``, those of
        :func:`hosekit.experiment.validation_seeds` (fresh configurations, §5.2).
    seed : int or numpy.random.SeedSequence
        Seed of the reset seeds.

    Returns
    -------
    dict
        ``goal``, ``failure``, ``inconclusive`` (episodes of each outcome; an episode still in
        S_I after ``horizon`` steps, or truncated by the env, is inconclusive), ``steps``
        (total), ``unknown_decisions`` (steps taken in a state no sampled action was recorded
        in) and ``initial_states`` (the state of each reset).
    """
    _check_env(env)
    if not isinstance(solution, TabularSolution):
        raise ValueError(f"solution must be a TabularSolution, got {type(solution).__name__}")
    n_episodes = validate.integer("n_episodes", n_episodes, 1)
    result = dict.fromkeys(OUTCOMES, 0)
    steps = 0
    unknown_before = solution.unknown_decisions
    initial_states = []
    for episode_seed in np.random.default_rng(seed).integers(0, _SEED_BOUND, size=n_episodes):
        state, info = env.reset(seed=int(episode_seed))
        initial_states.append(int(state))
        outcome = "inconclusive"
        for k in range(solution.horizon):
            steps_to_go = solution.horizon if stationary else solution.horizon - k
            state, _, terminated, truncated, info = env.step(
                solution.action(state, steps_to_go))
            steps += 1
            outcome = _outcome(info)
            if terminated or truncated or outcome != "inconclusive":
                break
        result[outcome] += 1
    result.update(steps=steps, unknown_decisions=solution.unknown_decisions - unknown_before,
                  initial_states=initial_states)
    return result


test_policy.__test__ = False  # its name is the task's word, not a pytest test


def aliasing_share(counts: TransitionCounts) -> dict:
    """How often one (state, action) led to more than one outcome: the aliasing of X.

    Among the pairs recorded at least twice, the share whose outcome (the next state of an
    inconclusive transition, or the class S_G / S_F of a terminal one, §5.3) was not always
    the same. On a Markov, deterministic task it is 0; the hose's shape, hidden from X, makes it
    positive. Pairs sampled more often have more chances to show a second outcome, so the share
    grows with the sample.

    Returns
    -------
    dict
        ``share`` (NaN if no pair was recorded twice), ``aliased`` (pairs with more than one
        outcome) and ``compared`` (pairs recorded at least twice).
    """
    if not isinstance(counts, TransitionCounts):
        raise ValueError(f"counts must be a TransitionCounts, got {type(counts).__name__}")
    compared = aliased = 0
    for _, _, following, goal, failure in counts.pairs():
        outcomes = len(following) + (goal > 0) + (failure > 0)
        if sum(following.values()) + goal + failure >= 2:
            compared += 1
            aliased += outcomes > 1
    return {"share": aliased / compared if compared else float("nan"), "aliased": aliased,
            "compared": compared}


def estimate_tabular_ceiling(task: TaskConfig | TeamConfig, hose_params: HoseParams | None,
                             n_sample_episodes: int, n_test: int, rng: np.random.Generator, *,
                             progress: bool = False) -> dict:
    """Estimate the best success rate of a tabular policy on one task (see the module's notes:
    an estimate, not a bound).

    Samples ``n_sample_episodes`` random episodes (:func:`sample_transitions`), solves the
    empirical MDP over the task's horizon H = ``task.step_limit`` (:func:`solve`) and tests the
    greedy policy on ``n_test`` fresh configurations (:func:`test_policy`). The sampling and the
    test seeds are two independent streams spawned from one seed drawn from ``rng``.

    Parameters
    ----------
    task : TaskConfig or TeamConfig
        The single-robot task (§5.3–5.6, :class:`~hosekit.deploy.HoseDeployEnv`) or the team
        task (§5.8, :class:`~hosekit.deploy.HoseTeamEnv`).
    hose_params : HoseParams or None
        The hose (None: the default :class:`~hosekit.geds.HoseParams`).
    n_sample_episodes : int
        Random episodes sampled, >= 1.
    n_test : int
        Greedy test episodes, >= 1.
    rng : numpy.random.Generator
        Source of the root seed.
    progress : bool
        Show ``tqdm`` progress bars.

    Returns
    -------
    dict
        Plain numbers: ``estimate``, the mean of V_H over the test episodes' initial states, a
        state no sampled action was recorded in counting as 0; the test's ``success``,
        ``failure`` and ``inconclusive`` rates and ``n_test``; the same rates of the
        stationary policy on the same configurations (``stationary_success``, ...: the first
        step's action in every step, a policy a Q-table over X can hold); ``pairs``
        (distinct sampled (state, action)), ``states`` (states some action was sampled in),
        ``aliased_share`` and ``aliased_pairs_compared`` (:func:`aliasing_share`),
        ``sample_episodes``, ``sample_steps``, ``horizon``, ``unknown_decisions`` (test
        steps in such states), ``sample_time_s`` and ``solve_time_s`` (wall-clock seconds).
    """
    if not isinstance(task, (TaskConfig, TeamConfig)):
        raise ValueError(f"task must be a TaskConfig or a TeamConfig, got {type(task).__name__}")
    n_sample_episodes = validate.integer("n_sample_episodes", n_sample_episodes, 1)
    n_test = validate.integer("n_test", n_test, 1)
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    env_class = HoseTeamEnv if isinstance(task, TeamConfig) else HoseDeployEnv
    env = env_class(task, hose_params=hose_params)
    sample_seed, test_seed = job_streams(int(rng.integers(0, _SEED_BOUND)), 2)
    horizon = task.step_limit

    start = time.perf_counter()
    counts = sample_transitions(env, n_sample_episodes, np.random.default_rng(sample_seed),
                                horizon=horizon, progress=progress)
    sample_time = time.perf_counter() - start
    start = time.perf_counter()
    solution = solve(counts, horizon)
    solve_time = time.perf_counter() - start

    tested = test_policy(env, solution, n_test, test_seed)
    fixed = test_policy(env, solution, n_test, test_seed, stationary=True)
    aliasing = aliasing_share(counts)
    estimate = float(np.mean([solution.value(s) for s in tested["initial_states"]]))
    return {"estimate": estimate, "success": tested["goal"] / n_test,
            "failure": tested["failure"] / n_test,
            "inconclusive": tested["inconclusive"] / n_test, "n_test": n_test,
            "stationary_success": fixed["goal"] / n_test,
            "stationary_failure": fixed["failure"] / n_test,
            "stationary_inconclusive": fixed["inconclusive"] / n_test,
            "pairs": len(counts), "states": solution.n_states,
            "aliased_share": aliasing["share"], "aliased_pairs_compared": aliasing["compared"],
            "sample_episodes": counts.episodes, "sample_steps": counts.steps,
            "horizon": horizon, "unknown_decisions": tested["unknown_decisions"],
            "sample_time_s": sample_time, "solve_time_s": solve_time}


@dataclass(frozen=True)
class TabularCeilingRun(ComposedRun):
    """:func:`estimate_tabular_ceiling` of one task as a sweep job: the task's settings, the
    hose, and the sample and test sizes (our choices; the thesis estimates no ceiling)."""

    task: TaskConfig | TeamConfig = None
    """The task (:class:`TaskConfig` for one robot, :class:`TeamConfig` for a team); None =
    ``TaskConfig()``."""
    hose: HoseParams = field(default_factory=HoseParams)
    """The hose (:class:`hosekit.geds.HoseParams`; its defaults are our choices)."""
    n_sample_episodes: int = 10_000
    """Random-action episodes the empirical MDP is counted from, episodes (our choice)."""
    n_test: int = 1000
    """Greedy test episodes on fresh configurations, episodes (our choice)."""

    def __post_init__(self):
        self._check_task_and_hose()
        validate.integer("n_sample_episodes", self.n_sample_episodes, 1)
        validate.integer("n_test", self.n_test, 1)


def tabular_ceiling_job(config: TabularCeilingRun, rng: np.random.Generator) -> dict:
    """The sweep job of a :class:`TabularCeilingRun`: :func:`estimate_tabular_ceiling`."""
    if not isinstance(config, TabularCeilingRun):
        raise ValueError(f"config must be a TabularCeilingRun, got {type(config).__name__}")
    return estimate_tabular_ceiling(config.task, config.hose, config.n_sample_episodes,
                                    config.n_test, rng)
