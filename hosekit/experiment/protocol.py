"""What every learning experiment of chapters 5 and 6 shares: the run settings composed of the
task settings and the hose parameters, greedy testing, the recorded episode and the tables over
seeds.

:class:`LearningRun` holds a task's settings (``task``), the hose (``hose``) and the learning
fields; the task's and the hose's fields are read through it (``run.cell_size``) and changed with
:meth:`LearningRun.replace` (``run.replace(cell_size=0.2, youngs_modulus=1e6)``), so every
default lives once, in :mod:`hosekit.deploy.settings` or :class:`hosekit.geds.HoseParams`.
Sweep seeds hash each class's qualified name (see :func:`hosekit.sweeps.canonical`), never its
module path, so moving code never changes a result.
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pandas as pd

from hosekit import validate
from hosekit.agents import AgentSettings
from hosekit.deploy import TaskSettings
from hosekit.deploy.base import REFUSED
from hosekit.deploy.rewards import OUTCOMES
from hosekit.deploy.settings import ComposedRun
from hosekit.experiment import harness as harnesses
from hosekit.geds import HoseParams
from hosekit.stats import OUTCOME_RATES as RATES  # noqa: F401 (the outcome rates' columns)
from hosekit.stats import summarise  # noqa: F401 (the experiments' summary over seeds)

ALGORITHM_LABELS = {"q_learning": "Q-learning", "trq": "TRQ-learning"}
"""Display names of the algorithms used in chapter 5."""

THESIS_AGENT = AgentSettings(alpha=1.0, gamma=0.9, policy="epsilon_greedy", epsilon=0.2)
"""The agents' settings of thesis §5.3 and §5.6: α = 1 (a deterministic environment assumed),
γ = 0.9, ε-greedy with ε = 0.2; the other fields keep :class:`AgentSettings`' defaults."""

AGENT_FIELDS = frozenset(f.name for f in dataclasses.fields(AgentSettings)) - {"max_steps"}
"""The agents' settings a run reads through (``run.alpha``) and changes with
:meth:`LearningRun.replace`; the step limit is the task's."""


@dataclass(frozen=True)
class LearningRun(ComposedRun):
    """One training run: the task, the hose, the algorithm and its training length."""

    task_class: ClassVar[type[TaskSettings]] = TaskSettings

    task: TaskSettings = None
    """The task's settings (:mod:`hosekit.deploy.settings`); None = the task's defaults."""
    hose: HoseParams = field(default_factory=HoseParams)
    """The hose (:class:`hosekit.geds.HoseParams`; its defaults are our choices)."""
    algorithm: str = "q_learning"
    """"q_learning" (thesis §5.3–5.5) or "trq" (TRQ-learning, thesis §5.6)."""
    n_episodes: int = 10_000
    """Training episodes; thesis Tables 5.2–5.3 use millions (our profiles: fewer)."""
    n_validation: int = 1000
    """Fresh greedy validation episodes after training; thesis §5.3, §5.6 (1000)."""
    agent: AgentSettings = THESIS_AGENT
    """The agents' settings (:class:`hosekit.agents.AgentSettings`; default
    :data:`THESIS_AGENT`); their fields read through the run (``run.alpha``) and change with
    :meth:`replace` (``run.replace(alpha=0.1)``); the step limit is the task's
    (:meth:`settings`)."""
    call_budget: int = 0
    """Simulator calls after which training stops before ``n_episodes`` (0: none; our option
    for comparisons at equal simulator budgets, not the thesis's protocol); see
    :func:`train_within`."""

    def __getattr__(self, name):
        # only called for names the run itself does not have: the agents' settings first
        if name in AGENT_FIELDS and "agent" in self.__dict__:
            return getattr(self.agent, name)
        return super().__getattr__(name)

    def replace(self, **changes):
        """A copy with some fields changed: the run's own, the agents' settings' (``alpha``,
        ``gamma``, ``epsilon``, ...), the task's and the hose's (validated again)."""
        agent = {k: changes.pop(k) for k in list(changes) if k in AGENT_FIELDS}
        if agent:
            changes["agent"] = dataclasses.replace(changes.get("agent", self.agent), **agent)
        return super().replace(**changes)

    def __post_init__(self):
        if self.task is None:
            object.__setattr__(self, "task", self.task_class())
        if not isinstance(self.task, self.task_class):
            raise ValueError(f"task must be a {self.task_class.__name__}, got "
                             f"{type(self.task).__name__}")
        if not isinstance(self.hose, HoseParams):
            raise ValueError(f"hose must be a HoseParams, got {type(self.hose).__name__}")
        validate.choice("algorithm", self.algorithm, sorted(ALGORITHM_LABELS))
        validate.integer("n_episodes", self.n_episodes, 0)
        validate.integer("n_validation", self.n_validation, 1)
        validate.integer("call_budget", self.call_budget, 0)
        if not isinstance(self.agent, AgentSettings):
            raise ValueError(f"agent must be an AgentSettings, got {type(self.agent).__name__}")
        self.settings()

    @classmethod
    def for_reading(cls, reading: str, *, robot_max_force: float = 0.0,
                    youngs_modulus: float = 0.0, hose_length: float = 0.0,
                    max_strain: float = 0.0, max_turn_deg: float = 0.0, **fields):
        """A run under ``reading`` (``"thesis"`` or ``"physical"``, see
        :data:`hosekit.deploy.settings.READINGS`) with the physical values a researcher varies;
        0 keeps the reading's (or the library's) value. These are the ch5 notebooks'
        parameters: ``robot_max_force`` (N), ``youngs_modulus`` (Pa), ``hose_length`` (m),
        ``max_strain`` (the solver's strain cap) and ``max_turn_deg`` (SmoothAngle, degrees).
        """
        task = {name: value for name, value in (("robot_max_force", robot_max_force),
                                                ("max_strain", max_strain),
                                                ("max_turn_deg", max_turn_deg)) if value}
        hose = {name: value for name, value in (("youngs_modulus", youngs_modulus),
                                                ("length", hose_length)) if value}
        run = cls(task=cls.task_class.for_reading(reading, **task), hose=HoseParams(**hose))
        return run.replace(**fields)

    @classmethod
    def of(cls, **fields):
        """A run from flat fields: the run's own, the task's and the hose's (by name)."""
        return cls().replace(**fields)

    def settings(self) -> AgentSettings:
        """The agents' settings the run trains with: :attr:`agent`, its step limit the
        task's."""
        return dataclasses.replace(self.agent, max_steps=self.task.step_limit)


def train_within(agent, env, n_episodes: int, call_budget: int = 0, **options) -> bool:
    """Train ``agent`` on ``env`` for ``n_episodes`` more episodes, or until its simulator
    calls (``agent.counters.env_steps``) reach ``call_budget`` (0: no budget); ``options`` go
    to ``agent.train``. Returns whether the budget is reached.

    With a budget, the episodes are trained in chunks, each at most as long as all before it
    (a fresh agent's first chunk is one episode) and at most half the episodes the calls still
    allowed buy at the calls per episode so far, so training ends within a few episodes of the
    budget (a TRQ agent whose cache serves its steps may never reach it)."""
    validate.integer("n_episodes", n_episodes, 0)
    validate.integer("call_budget", call_budget, 0)
    target = agent.counters.episodes + n_episodes
    while agent.counters.episodes < target:
        remaining = target - agent.counters.episodes
        if call_budget:
            counters = agent.counters
            if counters.env_steps >= call_budget:
                return True
            # at most as many episodes as so far (the first alone), and half of those the
            # calls per episode so far leave: an early estimate can be far off
            per_episode = max(counters.env_steps / max(counters.episodes, 1), 1.0)
            allowed = (call_budget - counters.env_steps) / per_episode
            remaining = min(remaining, max(1, counters.episodes), max(1, int(allowed // 2)))
        agent.train(env, remaining, **options)
    return bool(call_budget) and agent.counters.env_steps >= call_budget


def validation_seeds(seed, n_episodes: int) -> np.ndarray:
    """The reset seeds of ``n_episodes`` test episodes drawn from ``seed``."""
    validate.integer("n_episodes", n_episodes, 1)
    return np.random.default_rng(seed).integers(0, 2**63 - 1, size=n_episodes)


def greedy_outcomes(env, policy, n_episodes: int, seed, known=None, *,
                    harness: str = "simulator", model=None, restore=None,
                    frequent=None) -> dict:
    """Run ``n_episodes`` greedy episodes of ``policy`` (no learning); count their outcomes.

    ``env`` is a hose task environment, or a wrapper of one whose observations index
    ``policy`` (an array of actions); ``policy`` may instead be a function of the observation
    that returns the action (a network's greedy choice; ``known`` and ``initial_states`` then
    use the task's tabular state). Each episode resets ``env`` with a seed drawn from ``seed``
    and follows the policy until a terminal state (goal or failure) or the task's step limit
    (inconclusive, §5.3). Returns ``{"goal": k, "failure": k, "inconclusive": k, "steps": total
    steps, "initial_states": [state of each reset], "reasons": Counter of failure reasons}``;
    with ``known`` (a boolean array over states, True where training observed the state) also
    ``"unseen_decisions"``, the steps taken from states training never observed. ``"refused"``
    counts the steps whose move was refused at the strain cap with the episode going on
    (``strain_cap_fails=False``, the thesis reading), ``"refused_episodes"`` the episodes with
    at least one.

    ``harness`` (:data:`hosekit.experiment.harness.HARNESSES`) says through which dynamics the
    episodes run: ``"simulator"`` (the default), ``"model"`` (the agent's learned ``model``,
    a :class:`~hosekit.experiment.harness.Model`; adds the outcome ``"off_model"``) or
    ``"hybrid"`` (``model`` where known, the simulator elsewhere, ``restore(env, state)``
    putting it into a state first). In the simulator, a ``model`` given measures the Markov
    gap of the state: ``"model_steps"`` (steps whose pair the model knows),
    ``"model_mismatch"`` (those whose simulated successor differs from the model's),
    ``"left_model"`` (episodes with such a step) and ``"on_model_goal"`` (goals of the
    others); ``frequent`` (an array of each pair's most frequent training successor, -1
    unknown) adds ``"frequent_steps"`` and ``"frequent_mismatch"`` the same way.
    """
    harnesses.check_harness(harness, model, restore)
    if harness != "simulator":
        if callable(policy):
            raise ValueError(f"harness={harness!r} needs a policy array over the tabular "
                             "states, not a function")
        limit = step_limit(env)
        seeds = validation_seeds(seed, n_episodes)
        if harness == "model":
            return harnesses.model_outcomes(env, policy, seeds, model, limit)
        return harnesses.hybrid_outcomes(env, policy, seeds, model, limit, restore)
    counts = dict.fromkeys(OUTCOMES, 0)
    steps = unseen = refused = refused_episodes = 0
    gap = dict.fromkeys(("model_steps", "model_mismatch", "left_model", "on_model_goal",
                         "frequent_steps", "frequent_mismatch"), 0)
    initial_states = []
    reasons: Counter = Counter()
    limit = step_limit(env)
    acts = callable(policy)
    for episode_seed in validation_seeds(seed, n_episodes):
        state, info = env.reset(seed=int(episode_seed))
        initial_states.append(int(env.unwrapped.state if acts else state))
        episode_refused = 0
        left = False
        for _ in range(limit):
            if known is not None and not known[env.unwrapped.state if acts else state]:
                unseen += 1
            action = policy(state) if acts else policy[state]
            before = state
            state, reward, terminated, truncated, info = env.step(int(action))
            steps += 1
            episode_refused += info.get("reason") in REFUSED
            if model is not None:
                left |= _count_gap(gap, "model", model.next_state, before, action, state)
            if frequent is not None:
                _count_gap(gap, "frequent", frequent, before, action, state)
            if terminated or truncated:
                break
        outcome = info.get("outcome") or (harnesses.terminal_outcome(env, reward)
                                          if terminated else "inconclusive")
        counts[outcome] += 1
        refused += episode_refused
        refused_episodes += episode_refused > 0
        if outcome == "failure":
            reasons[info.get("reason", "failure")] += 1
        gap["left_model"] += left
        gap["on_model_goal"] += (not left) and outcome == "goal"
    counts.update(steps=steps, reasons=reasons, initial_states=initial_states, refused=refused,
                  refused_episodes=refused_episodes)
    if known is not None:
        counts["unseen_decisions"] = unseen
    if model is not None or frequent is not None:
        counts.update(gap)
    return counts


def step_limit(env) -> int:
    """The step limit of a test episode: the hose task's ``config.step_limit``, else the
    environment's registered ``max_episode_steps`` (the toy-text tasks)."""
    config = getattr(env.unwrapped, "config", None)
    if config is not None:
        return int(config.step_limit)
    if env.spec is not None and env.spec.max_episode_steps:
        return int(env.spec.max_episode_steps)
    raise ValueError("env has no step limit: a hose task's config.step_limit or a registered "
                     "max_episode_steps")


def _count_gap(gap: dict, name: str, table: np.ndarray, state, action, following) -> bool:
    """Count one simulated step against a successor table; True if the table knew the pair
    and predicted another successor."""
    predicted = int(table[int(state), int(action)])
    if predicted < 0:
        return False
    gap[f"{name}_steps"] += 1
    differs = predicted != int(following)
    gap[f"{name}_mismatch"] += differs
    return differs


def greedy_episode(env, policy: np.ndarray, seed: int) -> dict:
    """One greedy episode recorded for drawing: the hose polyline and the robots' positions
    after every step, the acting robot and action of each step, the outcome and its reason."""
    task = env.unwrapped
    state, info = env.reset(seed=int(seed))
    hoses, robots, actions = [task.polyline()], [task.robots.copy()], []
    initial = dict(info["variables"])
    for _ in range(task.config.step_limit):
        action = int(policy[state])
        state, _, terminated, truncated, info = env.step(action)
        hoses.append(task.polyline())
        robots.append(task.robots.copy())
        actions.append((info["robot"], task.actions[action]))
        if terminated or truncated:
            break
    return {"hoses": np.array(hoses), "robots": np.array(robots), "actions": actions,
            "goal": task.goal.copy(), "goal_cell": task.cell_center(task.cell(task.goal)),
            "cell_size": task.config.cell_size, "workspace": task.config.workspace,
            "outcome": info["outcome"], "reason": info["reason"],
            "initial_variables": initial, "seed": int(seed)}


def results_frame(sweep, config_columns, scalar_columns=None) -> pd.DataFrame:
    """One row per finished job of a sweep: ``config_columns`` read from the job's run (its
    own, its task's or its hose's fields), the replicate and the results (all, or
    ``scalar_columns``)."""
    rows = []
    for job, result in sweep.done():
        row = {name: getattr(job.config, name) for name in config_columns}
        row["replicate"] = job.replicate
        row.update(result if scalar_columns is None
                   else {name: result[name] for name in scalar_columns})
        rows.append(row)
    return pd.DataFrame(rows)


def check_common_parameters(profile, seed, n_seeds) -> None:
    """Check the parameters every learning notebook declares (chapters 5 and 6);
    ``ValueError`` naming the one that is wrong (papermill passes them unchecked)."""
    from hosekit import PROFILES

    validate.choice("profile", profile, PROFILES)
    validate.integer("seed", seed, 0)
    validate.integer("n_seeds", n_seeds, 0)


def notebook_base(cls, reading: str, *, robot_max_force: float, youngs_modulus: float,
                  hose_length: float, max_strain: float, max_turn_deg: float):
    """The base run of a chapter 5 notebook and the label its outputs carry.

    Checks the physical parameters (each a number >= 0; 0 keeps the reading's or the library's
    value) and returns ``(run, label)``: ``label`` is the reading's name when only the reading
    was chosen, else ``"<reading>_custom"``, so that a run with other physical values never
    overwrites the committed outputs of a reading.
    """
    validate.choice("reading", reading, ("thesis", "physical"))
    values = {"robot_max_force": robot_max_force, "youngs_modulus": youngs_modulus,
              "hose_length": hose_length, "max_strain": max_strain,
              "max_turn_deg": max_turn_deg}
    for name, value in values.items():
        if value == math.inf and name == "robot_max_force":
            continue
        validate.non_negative(name, value)
    run = cls.for_reading(reading, **values)
    plain = cls.for_reading(reading)
    label = reading if (run.task, run.hose) == (plain.task, plain.hose) else f"{reading}_custom"
    return run, label


def tag_rows(rows: list[dict], label: str) -> list[dict]:
    """Replication rows with the reading named in their quantity (``"... [thesis reading]"``)."""
    suffix = f" [{label.replace('_', ' ')} reading]"
    return [{**row, "quantity": row["quantity"] + suffix} for row in rows]
