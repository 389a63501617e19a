"""Beyond the tabular state: deep-RL baselines on the hose-deployment task (Stable-Baselines3).

The thesis's agents see a tabular state X (cells and two or three flags, §5.3–5.8) and never
the hose. Here DQN and PPO (Stable-Baselines3, CPU-only PyTorch: the optional extra
``hosekit[deep]``, ``make deep``) learn the same task, with the same dynamics, rewards,
readings and seeds, from either

- ``"hose"``: the observation that shows the hose (:mod:`hosekit.deploy.observations`), or
- ``"onehot"``: the thesis's state X with each variable one-hot encoded (:class:`OneHotState`),
  so that what the network adds is told apart from what the observation adds.

A run is a :class:`DeepRun`; :func:`deep_job` trains it for ``total_steps`` environment steps
in one schedule (exploration and learning rate over the whole budget), tests the greedy policy
every ``test_every`` steps on fresh configurations (a learning
curve against environment steps, which are simulator calls: every step of these agents runs
the simulator, as Q-learning's do) and validates it on ``n_validation`` fresh configurations
from the same reset seeds as every chapter 5 validation (:func:`hosekit.experiment.
validation_seeds`). The hyperparameters are our choices (:data:`HYPERPARAMETERS`), declared
once; γ is the thesis's 0.9.
"""

from __future__ import annotations

import importlib.util
import math
import time
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
import pandas as pd
from gymnasium import spaces

from hosekit import validate
from hosekit.deploy import HoseDeployEnv, HoseTeamEnv, TaskConfig
from hosekit.deploy.settings import TeamConfig
from hosekit.deploy.states import decode
from hosekit.experiment import OUTCOMES, greedy_outcomes
from hosekit.geds import HoseParams
from hosekit.report import replication_row
from hosekit.stats import summarise
from hosekit.sweeps import job_streams

EXTRA = ("torch", "stable_baselines3")
"""The modules of the optional extra ``hosekit[deep]``."""

INSTALL = ("the deep-RL baselines need the optional extra hosekit[deep] (Stable-Baselines3 on "
           "CPU-only PyTorch): run `make deep`, or `pip install -r environment-deep.txt`")
"""How to install what :func:`deep_job` needs (said when it is missing)."""

ALGORITHMS = ("dqn", "ppo")
"""The Stable-Baselines3 algorithms of the comparison."""

OBSERVATIONS = ("hose", "onehot")
"""What the networks see: the hose observation, or the tabular state X one-hot encoded."""

HYPERPARAMETERS = {
    "dqn": {"learning_rate": 1e-3, "buffer_size": 50_000, "learning_starts": 500,
            "batch_size": 64, "train_freq": 4, "target_update_interval": 500,
            "exploration_fraction": 0.3, "exploration_final_eps": 0.05, "gamma": 0.9},
    "ppo": {"learning_rate": 3e-4, "n_steps": 512, "batch_size": 64, "n_epochs": 10,
            "ent_coef": 0.01, "gamma": 0.9},
}
"""Stable-Baselines3's settings of each algorithm (our choice: its defaults, with γ = 0.9 as in
thesis §5.3, a replay buffer, warm-up and target period scaled to runs of 10^4–10^5 steps, and
a longer exploration for DQN); the networks are Stable-Baselines3's default MLPs (two hidden
layers of 64)."""


def deep_available() -> bool:
    """Whether the optional extra (:data:`EXTRA`) is installed."""
    return all(importlib.util.find_spec(name) is not None for name in EXTRA)


class OneHotState(gym.ObservationWrapper):
    """The tabular state X of a hose task as the concatenated one-hot codes of its variables
    (each variable of the state model, or of the team's state tuple, in its own radix), a
    float32 ``Box`` in [0, 1]; the wrapped environment must observe ``"tabular"``."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        task = env.unwrapped
        if task.observation_kind != "tabular":
            raise ValueError("OneHotState encodes tabular states: its environment needs "
                             f"observation='tabular', got {task.observation_kind!r}")
        self.radices = tuple(int(r) for r in task.config.radices)
        self.offsets = np.concatenate(([0], np.cumsum(self.radices)[:-1])).astype(int)
        self.observation_space = spaces.Box(0.0, 1.0, shape=(int(sum(self.radices)),),
                                            dtype=np.float32)

    def observation(self, observation) -> np.ndarray:
        out = np.zeros(self.observation_space.shape, dtype=np.float32)
        out[self.offsets + np.array(decode(int(observation), self.radices))] = 1.0
        return out


@dataclass(frozen=True)
class DeepRun:
    """One deep-RL training run: the task, the hose, the algorithm, what it sees, its budget
    of environment steps and its tests."""

    task: TaskConfig | TeamConfig = field(default_factory=TaskConfig)
    """The single-robot or team task (:mod:`hosekit.deploy.settings`)."""
    hose: HoseParams = field(default_factory=HoseParams)
    """The hose (:class:`hosekit.geds.HoseParams`; its defaults are our choices)."""
    algorithm: str = "dqn"
    """"dqn" or "ppo" (:data:`ALGORITHMS`)."""
    observation: str = "hose"
    """"hose" or "onehot" (:data:`OBSERVATIONS`)."""
    total_steps: int = 20_000
    """Training budget, environment steps (= simulator calls); our choice per profile."""
    test_every: int = 2_000
    """Environment steps between two learning-curve points."""
    n_curve_tests: int = 100
    """Greedy test episodes per learning-curve point (0: no curve)."""
    n_validation: int = 1000
    """Fresh greedy validation episodes after training (thesis §5.3, §5.6: 1000)."""
    n_envs: int = 1
    """Tasks trained on side by side (our option, off by default): 1 steps one environment
    (SB3 wraps it), more step a native vector environment of that many tasks
    (:mod:`hosekit.deploy.vector`, through :class:`hosekit.deploy.sb3.HoseSB3VecEnv`). Each
    step then collects ``n_envs`` transitions; PPO's rollout keeps its 512 transitions
    (``n_steps = 512 / n_envs``, so ``n_envs`` must divide 512) and DQN takes ``n_envs``
    gradient steps per update, one per 4 transitions as with one task. Another stream than
    one task's: runs with ``n_envs`` > 1 are runs of their own."""

    def __post_init__(self):
        if not isinstance(self.task, TaskConfig | TeamConfig):
            raise ValueError(f"task must be a TaskConfig or a TeamConfig, got "
                             f"{type(self.task).__name__}")
        if not isinstance(self.hose, HoseParams):
            raise ValueError(f"hose must be a HoseParams, got {type(self.hose).__name__}")
        validate.choice("algorithm", self.algorithm, ALGORITHMS)
        validate.choice("observation", self.observation, OBSERVATIONS)
        validate.integer("total_steps", self.total_steps, 1)
        validate.integer("test_every", self.test_every, 1)
        validate.integer("n_curve_tests", self.n_curve_tests, 0)
        validate.integer("n_validation", self.n_validation, 1)
        validate.integer("n_envs", self.n_envs, 1, 512)
        if self.algorithm == "ppo" and 512 % self.n_envs:
            raise ValueError(f"n_envs must divide PPO's rollout of 512 transitions, got "
                             f"n_envs={self.n_envs}")

    def make_env(self) -> gym.Env:
        """A fresh environment of the run's task, as the network sees it."""
        cls = HoseTeamEnv if isinstance(self.task, TeamConfig) else HoseDeployEnv
        if self.observation == "hose":
            return cls(self.task, hose_params=self.hose, observation="hose")
        return OneHotState(cls(self.task, hose_params=self.hose))

    def make_vec_env(self):
        """``n_envs`` tasks of the run in one native vector environment, as Stable-Baselines3's
        ``VecEnv`` (SAME_STEP autoreset, episode statistics by ``VecMonitor``); what the
        network sees is :meth:`make_env`'s, task by task. One numba thread (the vector
        environment's default), as PyTorch's: a sweep runs one job per core."""
        from gymnasium.vector import AutoresetMode
        from stable_baselines3.common.vec_env import VecMonitor

        from hosekit.deploy.sb3 import HoseSB3VecEnv
        from hosekit.deploy.vector import HoseDeployVectorEnv, HoseTeamVectorEnv

        cls = HoseTeamVectorEnv if isinstance(self.task, TeamConfig) else HoseDeployVectorEnv
        tasks = cls(self.n_envs, autoreset_mode=AutoresetMode.SAME_STEP, config=self.task,
                    hose_params=self.hose,
                    observation="hose" if self.observation == "hose" else "tabular")
        if self.observation == "hose":
            return VecMonitor(HoseSB3VecEnv(tasks))
        one_hot = OneHotState(tasks.envs[0])
        return VecMonitor(HoseSB3VecEnv(tasks, one_hot.observation, one_hot.observation_space))

    def make_train_env(self):
        """What the network trains on: :meth:`make_env` (one task) or, with ``n_envs`` > 1,
        :meth:`make_vec_env`."""
        return self.make_env() if self.n_envs == 1 else self.make_vec_env()


def _model(config: DeepRun, env: gym.Env, seed: int):
    """``config``'s Stable-Baselines3 model on ``env`` (:data:`HYPERPARAMETERS`, on the CPU,
    one thread: a sweep runs one job per core)."""
    import torch
    from stable_baselines3 import DQN, PPO

    torch.set_num_threads(1)
    cls = {"dqn": DQN, "ppo": PPO}[config.algorithm]
    settings = dict(HYPERPARAMETERS[config.algorithm])
    if config.n_envs > 1:  # the same transitions per update (see DeepRun.n_envs)
        if config.algorithm == "ppo":
            settings["n_steps"] //= config.n_envs
        else:
            settings["gradient_steps"] = config.n_envs
    return cls("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **settings)


def deep_job(config: DeepRun, rng: np.random.Generator) -> dict:
    """Train ``config`` and test it; the job of a sweep. ``ImportError`` saying how to
    install the extra if it is missing.

    Returns ``success``, ``failure``, ``inconclusive`` (validation rates), ``n_validation``,
    ``env_steps`` (training steps, all simulator calls), ``agent_steps`` (the same count: the
    environment steps), ``episodes`` (training episodes ended), ``train_time_s``,
    ``job_time_s`` and ``curve`` (lists ``env_steps``, ``agent_steps``, ``success``,
    ``failure``, ``inconclusive`` after each block of ``test_every`` steps, starting at 0)."""
    if not deep_available():
        raise ImportError(INSTALL)
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    if not isinstance(config, DeepRun):
        raise ValueError(f"config must be a DeepRun, got {type(config).__name__}")
    tic = time.perf_counter()
    train_seed, curve_seed, validation_seed = job_streams(rng, 3)
    model_seed = int(train_seed.generate_state(1)[0] % (2**31 - 1))
    torch.manual_seed(model_seed)
    train_env, test_env = config.make_train_env(), config.make_env()
    if config.n_envs == 1:
        train_env.reset(seed=model_seed)
    model = _model(config, train_env, model_seed)
    curve_rng = np.random.default_rng(curve_seed)

    def act(observation):
        return int(model.predict(observation, deterministic=True)[0])

    curve = {name: [] for name in ("env_steps", "agent_steps", "success", "failure",
                                   "inconclusive")}

    def curve_point():
        if config.n_curve_tests == 0:
            return
        counts = greedy_outcomes(test_env, act, config.n_curve_tests,
                                 curve_rng.integers(0, 2**63 - 1))
        curve["env_steps"].append(int(model.num_timesteps))
        curve["agent_steps"].append(int(model.num_timesteps))
        for outcome, key in zip(OUTCOMES, ("success", "failure", "inconclusive"), strict=True):
            curve[key].append(counts[outcome] / config.n_curve_tests)

    class Tests(BaseCallback):
        """A learning-curve point every ``test_every`` steps, timed apart from training."""

        def __init__(self):
            super().__init__()
            self.next_point, self.test_time, self.episodes = config.test_every, 0.0, 0

        def _on_step(self) -> bool:
            self.episodes += int(np.sum(self.locals["dones"]))
            if self.num_timesteps >= self.next_point:
                start = time.perf_counter()
                curve_point()
                self.test_time += time.perf_counter() - start
                self.next_point += config.test_every
            return True

    curve_point()
    tests = Tests()
    start = time.perf_counter()
    model.learn(config.total_steps, callback=tests, progress_bar=False)
    train_time = time.perf_counter() - start - tests.test_time
    if not curve["env_steps"] or curve["env_steps"][-1] != model.num_timesteps:
        curve_point()
    counts = greedy_outcomes(test_env, act, config.n_validation, validation_seed)
    n = config.n_validation
    return {"success": counts["goal"] / n, "failure": counts["failure"] / n,
            "inconclusive": counts["inconclusive"] / n, "n_validation": n,
            "env_steps": int(model.num_timesteps), "agent_steps": int(model.num_timesteps),
            "episodes": tests.episodes, "train_time_s": train_time,
            "job_time_s": time.perf_counter() - tic, "curve": curve,
            "failure_reasons": {reason: k / n for reason, k in sorted(counts["reasons"].items())}}



# --- the comparison's runs, tables and figure ------------------------------------------------

@dataclass(frozen=True)
class DeepSize:
    """The comparison's sizes at one profile (our choices: ``quick`` runs the notebook in about
    22 minutes on two cores)."""

    total_steps: int
    """Training budget of a single-robot network, environment steps (= simulator calls); the
    tabular agents' budget of simulator calls on the same task."""
    test_every: int
    """Environment steps between a network's learning-curve points (single robot)."""
    n_curve_tests: int
    """Greedy test episodes per learning-curve point."""
    n_validation: int
    """Validation episodes per run (thesis §5.3: 1000)."""
    n_seeds: int
    """Independent runs per configuration."""
    team_total_steps: int
    """Training budget of a two-robot network, environment steps; the tabular agents' budget
    of simulator calls on the team task."""
    team_test_every: int
    """Environment steps between learning-curve points (two robots)."""
    q_episodes: int
    """Most training episodes of tabular Q-learning (single robot); it stops earlier, at the
    budget of simulator calls (about 4 per episode)."""
    q_test_every: int
    """Training episodes between Q-learning's learning-curve points (single robot)."""
    trq_episodes: int
    """Most training episodes of TRQ-learning (single robot): its cache serves most steps, so
    it stops here, far below the budget of calls."""
    trq_test_every: int
    """Training episodes between TRQ-learning's learning-curve points (single robot)."""
    team_q_episodes: int
    """Most training episodes of tabular Q-learning (two robots; stops at the budget of calls)."""
    team_trq_episodes: int
    """Most training episodes of TRQ-learning (two robots; stops at the budget of calls if it
    reaches it first)."""


DEEP_SIZES = {
    "smoke": DeepSize(600, 300, 5, 20, 1, 300, 300, 200, 50, 200, 50, 50, 50),
    "quick": DeepSize(20_000, 2_000, 100, 1000, 3, 20_000, 4_000,
                      20_000, 250, 160_000, 2_000, 10_000, 20_000),
    "full": DeepSize(200_000, 10_000, 100, 1000, 5, 200_000, 20_000,
                     200_000, 2_500, 1_600_000, 20_000, 100_000, 200_000),
}
"""Run sizes per profile."""

SINGLE_TASK = {"cell_size": 0.5, "state_model": "X1", "reward_code": 10}
"""The single-robot task of the comparison: Table 5.3's X(1) row (0.5 m cells, reward 10;
the one-hot encoding encodes X(1))."""

TEAM_TASK = {"n_robots": 2, "cell_size": 0.5, "reward_code": 210}
"""The two-robot task of the comparison: Fig. 5.20's best run (0.5 m cells, reward 210)."""


def deep_configs(size: DeepSize, readings=("thesis", "physical")) -> list[DeepRun]:
    """Every algorithm and observation on the single-robot task under each reading, and on
    the two-robot task under the thesis reading."""
    runs = []
    tasks = [(TaskConfig.for_reading(r, **SINGLE_TASK), size.total_steps, size.test_every)
             for r in readings]
    tasks.append((TeamConfig.for_reading("thesis", **TEAM_TASK), size.team_total_steps,
                  size.team_test_every))
    for task, steps, every in tasks:
        for algorithm in ALGORITHMS:
            for observation in OBSERVATIONS:
                runs.append(DeepRun(task=task, algorithm=algorithm, observation=observation,
                                    total_steps=steps, test_every=every,
                                    n_curve_tests=size.n_curve_tests,
                                    n_validation=size.n_validation))
    return runs


def tabular_runs(size: DeepSize, readings=("thesis", "physical")) -> list[tuple]:
    """The tabular agents run beside the networks, as ``(n_robots, reading, fields)``: the
    fields of chapter 5's run on :data:`SINGLE_TASK` (one robot, with a learning curve) or
    :data:`TEAM_TASK` (two robots, validation only) under that reading. Each may call the
    simulator as often as the networks step (``call_budget``), up to its most episodes."""
    runs = []
    for reading in readings:
        for algorithm, episodes, every in (("q_learning", size.q_episodes, size.q_test_every),
                                           ("trq", size.trq_episodes, size.trq_test_every)):
            runs.append((1, reading, {
                "algorithm": algorithm, "n_episodes": episodes, "test_every": every,
                "call_budget": size.total_steps, "n_curve_tests": size.n_curve_tests,
                "n_validation": size.n_validation}))
    for algorithm, episodes in (("q_learning", size.team_q_episodes),
                                ("trq", size.team_trq_episodes)):
        runs.append((2, "thesis", {"algorithm": algorithm, "n_episodes": episodes,
                                   "call_budget": size.team_total_steps,
                                   "n_validation": size.n_validation}))
    return runs


def _labels(config) -> dict:
    return {"n_robots": config.task.n_robots, "reading": config.task.reading,
            "algorithm": config.algorithm,
            "observation": getattr(config, "observation", "tabular")}


def results_frame(sweep) -> pd.DataFrame:
    """One row per finished :func:`deep_job`: task, algorithm, observation, replicate and the
    validation rates, steps and times."""
    rows = []
    for job, result in sweep.done():
        rows.append({**_labels(job.config), "replicate": job.replicate,
                     **{k: result[k] for k in ("success", "failure", "inconclusive",
                                               "n_validation", "episodes", "env_steps",
                                               "agent_steps", "train_time_s")}})
    return pd.DataFrame(rows)


def curves_frame(sweep) -> pd.DataFrame:
    """The learning curves of a sweep of :func:`deep_job` or of chapter 5's jobs (their
    ``curve`` against ``env_steps``, simulator calls, and ``agent_steps``, environment steps),
    one row per job and point."""
    frames = []
    keys = ("env_steps", "agent_steps", "success", "failure", "inconclusive")
    for job, result in sweep.done():
        # a run without a curve (chapter 5's team runs) is its final point
        points = result["curve"] if "curve" in result else {k: [result[k]] for k in keys}
        curve = pd.DataFrame({k: points[k] for k in keys})
        frames.append(curve.assign(**_labels(job.config), replicate=job.replicate))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def summary_table(frame: pd.DataFrame) -> pd.DataFrame:
    """Validation rates and training cost per task, algorithm and observation: mean and 95 %
    interval over seeds (:func:`hosekit.stats.summarise`)."""
    return summarise(frame, ["n_robots", "reading", "algorithm", "observation"],
                     columns=("success", "failure", "inconclusive", "episodes", "env_steps",
                              "agent_steps", "train_time_s"))


def references(data_dir) -> dict:
    """What the comparison is held against, from chapter 5's recorded tables in ``data_dir``:
    ``{(n_robots, reading): {label: success}}`` with the planner's ceiling (0.5 m, 1 m hose)
    and the empirical MDP's stationary policy (an estimate, not a bound) over X(1) (one
    robot) or the team's X (two robots); tasks without a record are left out."""
    from pathlib import Path

    found: dict = {}

    def read(name):
        path = Path(data_dir) / f"{name}.csv"
        return pd.read_csv(path) if path.exists() else None

    for n_robots, reading in ((1, "thesis"), (1, "physical"), (2, "thesis")):
        prefix = "ch5" if n_robots == 1 else "ch5_two_robots"
        values = {}
        ceiling = read(f"{prefix}_ceiling_{reading}")
        if ceiling is not None:
            row = ceiling[(ceiling.n_robots == n_robots) & np.isclose(ceiling.cell_size, 0.5)
                          & np.isclose(ceiling.hose_length, 1.0)]
            if len(row):
                values["planner's ceiling"] = float(row.ceiling.iloc[0])
        tabular = read(f"{prefix}_tabular_ceiling_{reading}")
        if tabular is not None:
            model = "X1" if n_robots == 1 else "team"
            row = tabular[(tabular.state_model == model) & np.isclose(tabular.cell_size, 0.5)]
            if len(row):
                values["tabular estimate (stationary)"] = float(row.stationary_success.iloc[0])
        if values:
            found[n_robots, reading] = values
    return found


LABELS = {"dqn": "DQN", "ppo": "PPO", "q_learning": "Q-learning", "trq": "TRQ-learning",
          "hose": "hose observation", "onehot": "X one-hot", "tabular": "tabular X"}
"""Display names of the algorithms and observations."""

ITEM = "deep RL baseline"
"""The item of the comparison's rows in ``data/replication.csv``."""


def replication_rows(summary: pd.DataFrame, profile: str) -> list[dict]:
    """One row per task, algorithm and observation: our validation success (%) with its
    interval; the thesis studied no such agent."""
    rows = []
    for row in summary.itertuples():
        robots = "1 robot" if row.n_robots == 1 else f"{row.n_robots} robots"
        quantity = (f"validation success (%), {LABELS[row.algorithm]}, "
                    f"{LABELS[row.observation]}, {robots}, 0.5 m "
                    f"[{row.reading} reading]")
        rows.append(replication_row(ITEM, quantity, "not studied", 100 * row.success,
                                    100 * row.success_low, 100 * row.success_high,
                                    row.n_seeds, profile))
    return rows


def _interval(row) -> str:
    return f"{100 * row.success:.1f} % [{100 * row.success_low:.1f}, {100 * row.success_high:.1f}]"


def _separation(row, other) -> int:
    """+1 if ``row``'s success interval lies above ``other``'s, -1 below, 0 if they overlap."""
    if row.success_low > other.success_high:
        return 1
    return -1 if row.success_high < other.success_low else 0


def _mean_curve(part: pd.DataFrame, x: str = "env_steps") -> pd.DataFrame:
    """One configuration's greedy test success against ``x`` averaged over seeds: each seed's
    curve interpolated linearly at every seed's points, over the range all seeds cover (a
    tabular agent's points fall at different calls in each seed)."""
    seeds = [group.sort_values(x) for _, group in part.groupby("replicate")]
    end = min(group[x].max() for group in seeds)
    grid = np.unique(np.concatenate([group[x].to_numpy(float) for group in seeds]))
    grid = grid[grid <= end]
    success = np.mean([np.interp(grid, group[x], group["success"]) for group in seeds], axis=0)
    return pd.DataFrame({x: grid, "success": success})


def _curve_at(curves: pd.DataFrame, value: float, x: str = "env_steps", **where) -> float:
    """A configuration's mean greedy test success (:func:`_mean_curve`) at ``x`` = ``value``;
    NaN without a curve of two points or more or outside the range its seeds cover."""
    part = curves
    for key, wanted in where.items():
        part = part[part[key] == wanted]
    if part.empty:
        return float("nan")
    mean = _mean_curve(part, x)
    if len(mean) < 2 or not mean[x].iloc[0] <= value <= mean[x].iloc[-1]:
        return float("nan")
    return float(np.interp(value, mean[x], mean["success"]))


def comparison_text(summary: pd.DataFrame, refs: dict | None = None,
                    curves: pd.DataFrame | None = None) -> str:
    """The commentary's comparison, as Markdown, from :func:`summary_table` (and
    :func:`references`, :func:`curves_frame`): per task, the best network on the hose
    observation and the best on X one-hot, each against the best tabular agent (with the
    simulator calls each spent), whether the intervals over seeds separate them, the
    network's learning curve at the tabular agent's own number of calls (the comparison at
    equal simulator calls) and the tabular agent's curve at the network's number of
    environment steps (the comparison at equal steps), and how far the best network that sees
    the hose is from the planner's ceiling."""
    lines = []
    refs = refs or {}
    for (n_robots, reading), part in summary.groupby(["n_robots", "reading"], sort=True):
        tabular = part[part.observation == "tabular"]
        if tabular.empty:
            continue
        rival = tabular.sort_values("success", ascending=False).iloc[0]
        task = f"{n_robots} robot{'s' if n_robots > 1 else ''}, {reading} reading"
        text = (f"- **{task}.** Best tabular agent: {LABELS[rival.algorithm]}, "
                f"{_interval(rival)} after {rival.env_steps:,.0f} simulator calls "
                f"({rival.agent_steps:,.0f} environment steps, {rival.episodes:,.0f} "
                "episodes).")
        for observation in OBSERVATIONS:
            networks = part[part.observation == observation]
            if networks.empty:
                continue
            best = networks.sort_values("success", ascending=False).iloc[0]
            verdict = {1: "above it (the intervals do not overlap)",
                       -1: "below it (the intervals do not overlap)",
                       0: "not separated from it (the intervals overlap)"}[
                           _separation(best, rival)]
            text += (f" On the {LABELS[observation]}: {LABELS[best.algorithm]}, "
                     f"{_interval(best)} after {best.env_steps:,.0f} calls, {verdict}, "
                     f"{100 * (best.success - rival.success):+.1f} points")
            if curves is not None and not curves.empty:
                equal = _curve_at(curves, rival.env_steps, n_robots=n_robots, reading=reading,
                                  algorithm=best.algorithm, observation=observation)
                if np.isfinite(equal):
                    text += (f"; at the tabular agent's {rival.env_steps:,.0f} calls its "
                             f"learning curve reads {100 * equal:.1f} %")
                steps = _curve_at(curves, best.agent_steps, "agent_steps", n_robots=n_robots,
                                  reading=reading, algorithm=rival.algorithm,
                                  observation="tabular")
                if np.isfinite(steps):
                    text += (f"; at its {best.agent_steps:,.0f} environment steps the tabular "
                             f"agent's curve reads {100 * steps:.1f} %")
            text += "."
            ceiling = refs.get((n_robots, reading), {}).get("planner's ceiling")
            if observation == "hose" and ceiling is not None:
                text += (f" The planner's ceiling is {100 * ceiling:.1f} %, "
                         f"{100 * (ceiling - best.success):.1f} points above it.")
        lines.append(text)
    return "\n".join(lines) if lines else "_No comparison: the runs are missing._"


CURVE_AXES = {"env_steps": "simulator calls", "agent_steps": "environment steps"}
"""The x axes of the learning curves: simulator calls (TRQ's cache-served steps are not
calls) or environment steps (every step an agent takes)."""


def curves_figure(curves: pd.DataFrame, references: dict | None = None,
                  x: str = "env_steps"):
    """Greedy test success against simulator calls or environment steps (``x``, a key of
    :data:`CURVE_AXES`), one panel per task: the mean over seeds of each algorithm and
    observation (:func:`_mean_curve`), the tabular agents' curves beside them, and
    ``references`` (``{(n_robots, reading): {label: success}}``, e.g. the planner's ceiling)
    as horizontal lines."""
    validate.choice("x", x, tuple(CURVE_AXES))
    import matplotlib.pyplot as plt

    tasks = list(curves.groupby(["n_robots", "reading"], sort=True).groups)
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.2 * len(tasks), 3.6), squeeze=False,
                             sharey=True)
    styles = {"hose": "-", "onehot": "--", "tabular": ":"}
    for ax, (n_robots, reading) in zip(axes[0], tasks, strict=True):
        part = curves[(curves.n_robots == n_robots) & (curves.reading == reading)]
        for (algorithm, observation), group in part.groupby(["algorithm", "observation"]):
            mean = _mean_curve(group, x)
            ax.plot(mean[x], 100 * mean["success"], styles[observation],
                    marker="o" if len(mean) == 1 else None,
                    label=f"{LABELS[algorithm]}, {LABELS[observation]}")
        for label, value in (references or {}).get((n_robots, reading), {}).items():
            ax.axhline(100 * value, color="0.5", lw=0.8, ls="-.")
            ax.annotate(label, (1.0, 100 * value), xycoords=("axes fraction", "data"),
                        ha="right", va="bottom", fontsize=7, color="0.35")
        ax.set_xscale("symlog", linthresh=100)
        ax.set_xlim(0, 1.2 * part[x].max())
        ax.set_xlabel(f"{CURVE_AXES[x]} (symlog: linear below 100)")
        ax.set_title(f"{n_robots} robot{'s' if n_robots > 1 else ''}, {reading} reading",
                     fontsize=10)
    axes[0][0].set_ylabel("greedy test success (%)")
    axes[0][0].set_ylim(0, 100)
    axes[0][-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return fig, axes


# --- what the notebook costs (python -m hosekit.run --estimate) ------------------------------

Q_CALLS_PER_EPISODE = {1: 4.0, 2: 8.0}
"""Simulator calls of a Q-learning training episode by team size, for the estimate (our model,
from quick runs: 20,168 calls in 5,000 single-robot episodes, 8,102 in 1,000 team episodes)."""

TEST_EPISODE_STEPS = {1: 5.0, 2: 20.0}
"""Steps of a greedy test episode by team size, for the estimate (our model: the single robot's
validation episodes average about 5 steps, the team's about 20)."""


def deep_step_sample(config: DeepRun, budget: float = 0.5):
    """Seconds per training step of ``config``'s algorithm on its task and observation (a
    probe of :mod:`hosekit.costs`; needs the extra)."""
    from hosekit.costs import Sample

    model = _model(config, config.make_train_env(), 0)
    model.learn(64)  # set up outside the sample
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < budget or steps < 256:
        model.learn(256, reset_num_timesteps=False)
        steps += 256
    seconds = (time.perf_counter() - start) / steps
    return Sample(seconds, 1.0, f"{LABELS[config.algorithm]}, {LABELS[config.observation]}, "
                  f"{config.task.n_robots} robot(s): {steps} training steps timed, "
                  f"{1e3 * seconds:.2f} ms each")


def deep_plan(profile: str, n_seeds: int = 0, data_dir=None, **_) -> list:
    """The jobs of ``notebooks/ch6_deep_rl.ipynb`` at ``profile`` (its parameters), as
    :class:`hosekit.costs.Work` items: each network's training steps and greedy test steps
    at its training step's price (:data:`TEST_EPISODE_STEPS` per episode, an upper bound), and
    the tabular agents priced as chapter 5's runs (:mod:`hosekit.experiment.pricing`)."""
    from hosekit import check_profile
    from hosekit.costs import Probe, Work
    from hosekit.experiment import LearningRun, pricing

    check_profile(profile)
    size = DEEP_SIZES[profile]
    seeds = n_seeds or size.n_seeds
    items = []
    for config in deep_configs(size):
        tests = (config.total_steps // config.test_every + 1) * config.n_curve_tests \
            + config.n_validation
        steps = config.total_steps + tests * TEST_EPISODE_STEPS[config.task.n_robots]
        probe = Probe(deep_step_sample, (DeepRun(task=config.task, algorithm=config.algorithm,
                                                 observation=config.observation),))
        items.append(Work(f"{LABELS[config.algorithm]}, {LABELS[config.observation]}, "
                          f"{config.task.n_robots} robot(s), {config.task.reading} reading",
                          ((probe, steps),), seeds, "deep RL", tests=tests, sim_steps=steps,
                          model="greedy test steps charged at a training step's price"))
    for n_robots, reading, fields in tabular_runs(size):
        fields = dict(fields)
        budget, every = fields.pop("call_budget"), fields.pop("test_every", 0)
        fields.pop("n_curve_tests", None)
        if n_robots == 1:
            task = TaskConfig.for_reading(reading, **SINGLE_TASK)
            points, tail, note = pricing.single_robot_trq_model(reading, data_dir)
        else:
            task = TeamConfig.for_reading(reading, **TEAM_TASK)
            points, tail, note = {}, None, "team TRQ: every step a simulator call (an upper bound)"
        if fields["algorithm"] == "q_learning":  # it stops at the budget of calls
            fields["n_episodes"] = min(fields["n_episodes"],
                                       math.ceil(budget / Q_CALLS_PER_EPISODE[n_robots]))
        run = LearningRun(task=task, **fields)
        tests = size.n_validation + (pricing.curve_tests(run.n_episodes, every,
                                                         size.n_curve_tests) if every else 0)

        def calls(config, points=points, tail=tail, note=note, budget=budget):
            found = pricing.trq_calls(config.n_episodes, points.get("X1", []),
                                      config.task.step_limit, tail)
            return min(found, budget), note
        robots = "1 robot" if n_robots == 1 else "2 robots"
        items.append(pricing.run_work(f"tabular {LABELS[run.algorithm]}, {robots}, {reading} "
                                      "reading", run, seeds, f"tabular, {robots}", calls,
                                      reading, tests=tests))
    return items

# --- the long two-robot run (python -m hosekit.ch6.deep) -------------------------------------

LONG_TEAM = DeepRun(task=TeamConfig.for_reading("thesis", **TEAM_TASK), algorithm="ppo",
                    observation="hose", total_steps=DEEP_SIZES["full"].team_total_steps,
                    test_every=DEEP_SIZES["full"].team_test_every, n_curve_tests=100,
                    n_validation=1000)
"""The long two-robot run: PPO on the hose observation (the best network on the team task at
``quick``) for the ``full`` profile's budget, ten times ``quick``'s: whether the budget is
what keeps the networks from the task."""

LONG_TABLE = "ch6_deep_rl_team_long"
"""The table of the long run in ``data/`` (its curve: ``<name>_curves``)."""


def run_long_team(data_dir, n_seeds: int = 3, root_seed: int = 0, cache_dir=None,
                  progress: bool = True) -> pd.DataFrame:
    """Run :data:`LONG_TEAM` ``n_seeds`` times (a sweep: each finished seed is cached, so an
    interrupted run resumes with the seeds it has), write its summary and curves to
    ``data_dir`` (:data:`LONG_TABLE`) and its replication row (profile ``full``); return the
    summary."""
    from hosekit.report import update_replication, write_table
    from hosekit.sweeps import jobs, run_sweep

    validate.integer("n_seeds", n_seeds, 1)
    sweep = run_sweep(jobs(deep_job, [LONG_TEAM], n_replicates=n_seeds), root_seed=root_seed,
                      cache_dir=cache_dir, progress=progress, raise_on_error=True,
                      description="long two-robot deep run")
    summary = summary_table(results_frame(sweep))
    write_table(summary, LONG_TABLE, data_dir)
    write_table(curves_frame(sweep), f"{LONG_TABLE}_curves", data_dir)
    rows = replication_rows(summary, "full")
    for row in rows:
        row["quantity"] += f", after {LONG_TEAM.total_steps:,} steps"
    update_replication(rows, data_dir)
    return summary


def long_team_text(data_dir, summary: pd.DataFrame | None = None) -> str:
    """The commentary's sentence on the long run, from ``data_dir``'s :data:`LONG_TABLE`
    (and the notebook's ``summary``, for the same network at its own budget); empty without
    the table."""
    from pathlib import Path

    path = Path(data_dir) / f"{LONG_TABLE}.csv"
    if not path.exists():
        return ""
    row = pd.read_csv(path).iloc[0]
    text = (f"- **2 robots, {LABELS[row.algorithm]} on the {LABELS[row.observation]} for "
            f"{row.env_steps:,.0f} steps** (`python -m hosekit.ch6.deep`, {row.n_seeds:.0f} "
            f"seeds): {_interval(row)}")
    if summary is not None:
        same = summary[(summary.n_robots == 2) & (summary.algorithm == row.algorithm)
                       & (summary.observation == row.observation)]
        if len(same):
            short = same.iloc[0]
            overlap = "do not overlap" if _separation(row, short) else "overlap"
            text += (f", against {_interval(short)} after {short.env_steps:,.0f} steps: "
                     f"{100 * (row.success - short.success):+.1f} points for "
                     f"{row.env_steps / short.env_steps:.0f} times the budget "
                     f"(the intervals {overlap})")
    return text + "."


def main(argv=None) -> int:
    """``python -m hosekit.ch6.deep [--seeds N] [--data DIR]``: the long two-robot run."""
    import argparse

    from hosekit.sweeps import checkout_root

    parser = argparse.ArgumentParser(prog="python -m hosekit.ch6.deep",
                                     description=main.__doc__)
    parser.add_argument("--seeds", type=int, default=3, help="independent runs (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    root = checkout_root()
    parser.add_argument("--data", default=str(root / "data") if root else "data",
                        help="folder of the tables (default: the checkout's data/)")
    parser.add_argument("--cache", default=None, help="sweep result cache (default build/cache)")
    args = parser.parse_args(argv)
    if not deep_available():
        parser.exit(2, INSTALL + "\n")
    summary = run_long_team(args.data, args.seeds, args.seed, args.cache)
    print(long_team_text(args.data) or summary.to_string())
    return 0


__all__ = ["ALGORITHMS", "CURVE_AXES", "DEEP_SIZES", "EXTRA", "HYPERPARAMETERS", "INSTALL",
           "LONG_TABLE", "LONG_TEAM", "OBSERVATIONS", "DeepRun", "DeepSize", "OneHotState",
           "comparison_text", "curves_figure", "curves_frame", "deep_available", "deep_configs",
           "deep_job", "deep_plan", "deep_step_sample", "long_team_text", "main", "references",
           "replication_rows", "results_frame", "run_long_team", "summary_table",
           "tabular_runs"]


if __name__ == "__main__":
    raise SystemExit(main())
