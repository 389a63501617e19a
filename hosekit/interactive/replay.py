"""Policy replay for the chapter 5 notebooks: one learned agent's greedy episode, step by step.

Choose a run (the task: one robot, §5.3–5.7, or two, §5.8–5.9; the state model, the algorithm,
the reward system, the reading, the root seed and the replicate) and a test configuration
seed; the agent of that run is trained at the notebook's size exactly as the notebook's sweep
job trains it (the same seeds, the same training environment), or read back from the file a
previous replay saved under ``build/agents/``. Then step through, play or pause its greedy
episode from that configuration (Algorithm 5.1): the hose, the robots, the goal cell, the
tabular state the agent sees, its Q values per action and the outcome.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from hosekit import check_profile, code_digest, validate
from hosekit.agents import TabularAgent, make_agent
from hosekit.ch5 import single, team
from hosekit.ch5.single import STUDY_SIZES, DeployRun, table_5_3_configs
from hosekit.ch5.team import TEAM_SIZES, TeamRun, sized_base
from hosekit.deploy.env import HoseDeployEnv
from hosekit.deploy.settings import (
    READINGS,
    REWARD_CODES,
    STATE_MODELS,
    TEAM_REWARD_CODES_ALL,
)
from hosekit.deploy.team import HoseTeamEnv, StateIndex, TabularIndex
from hosekit.interactive._display import FONT, Widget, figure
from hosekit.report import show_widgets
from hosekit.sweeps import canonical, default_cache_dir, job_rng

TASKS = ("single", "team")
"""The tasks a replay shows: one robot at the hose tip (§5.3–5.7) or two robots (§5.8–5.9)."""
BATCH_PROFILE = "smoke"
"""The size a batch run's static frame trains its agent at (seconds, never cached)."""
CELL_SIZES = (0.5, 0.2)
"""Cell sizes of chapter 5, m (§5.3–5.4, §5.8)."""


def replay_run(task: str = "single", profile: str = "quick", reading: str = "thesis",
               state_model: str = "X1", algorithm: str = "trq", reward_code: int | None = None,
               cell_size: float = 0.5):
    """The training run a replay shows, at the notebook's ``profile`` size: for one robot a
    Table 5.3 run (:func:`hosekit.ch5.single.table_5_3_configs`, its training length per
    algorithm) with the chosen state model, reward and cell; for two robots the two-robot
    sweep's run (:data:`hosekit.ch5.team.TEAM_SIZES`). The notebooks' own runs come out
    equal (same seeds) when their settings are chosen."""
    validate.choice("task", task, TASKS)
    check_profile(profile)
    validate.choice("reading", reading, tuple(READINGS))
    validate.choice("algorithm", algorithm, ("q_learning", "trq"))
    validate.choice("cell_size", cell_size, CELL_SIZES)
    if task == "single":
        validate.choice("state_model", state_model, tuple(STATE_MODELS))
        reward_code = validate.choice("reward_code", 10 if reward_code is None else reward_code,
                                      REWARD_CODES)
        size = STUDY_SIZES[profile]
        table = next(c for c in table_5_3_configs(size, DeployRun.for_reading(reading))
                     if c.algorithm == algorithm)
        return table.replace(state_model=state_model, reward_code=reward_code,
                             cell_size=cell_size)
    reward_code = validate.choice("reward_code", 210 if reward_code is None else reward_code,
                                  TEAM_REWARD_CODES_ALL)
    sizes = TEAM_SIZES[profile]
    base = sized_base(TeamRun.for_reading(reading), sizes)
    episodes = sizes["episodes_05"] if cell_size == 0.5 else sizes["episodes_02"]
    return base.replace(cell_size=cell_size, reward_code=reward_code, algorithm=algorithm,
                        n_episodes=episodes)


def agent_file(config, seed: int, replicate: int, folder=None) -> Path:
    """Where the agent of ``(config, seed, replicate)`` is saved: ``build/agents/<key>.npz``
    (beside the sweep cache, :func:`hosekit.sweeps.default_cache_dir`), the key naming the
    run, its seeds and the library's code (:func:`hosekit.code_digest`)."""
    folder = Path(folder) if folder is not None else default_cache_dir().parent / "agents"
    text = f"{canonical(config)}|{seed}|{replicate}|{code_digest()}"
    return folder / f"{hashlib.sha256(text.encode()).hexdigest()[:20]}.npz"


def train_agent(config, seed: int, replicate: int = 0):
    """Train the agent of the sweep job ``(config, replicate)`` under root seed ``seed`` as
    the job does (:func:`hosekit.ch5.single.train_and_test`,
    :func:`hosekit.ch5.team.train_and_test`: the job's generator split the same way, the
    training environment with its pool of initial states); ``(agent, index)``, ``index`` the
    team task's :class:`~hosekit.deploy.team.StateIndex` (None for one robot)."""
    rng = job_rng(seed, config, replicate)
    if isinstance(config, DeployRun):
        env = HoseDeployEnv(config.task, hose_params=config.hose, state_pool=True)
        agent = make_agent(config.algorithm, env, config.settings(),
                           rng=np.random.default_rng(single.job_streams(rng)[0]))
        single.train_blocks(config, agent, env)
        return agent, None
    if not isinstance(config, TeamRun):
        raise ValueError(f"config must be a DeployRun or a TeamRun, got {type(config).__name__}")
    env, _ = team.learning_envs(config)
    return team.trained_agent(config, env, team.job_streams(rng)[0]), env.index


def load_or_train(config, seed: int, replicate: int = 0, folder=None, save: bool = True):
    """:func:`train_agent`, read back from :func:`agent_file` when a replay saved it before
    (and saved there after training when ``save``); ``(agent, index, loaded)``."""
    path = agent_file(config, seed, replicate, folder)
    codes = path.with_suffix(".codes.npy")
    if path.exists() and (isinstance(config, DeployRun) or codes.exists()):
        agent = TabularAgent.load(path)
        index = None
        if isinstance(config, TeamRun):
            index = StateIndex(config.state_capacity)
            for code in np.load(codes):
                index.index(int(code))
        return agent, index, True
    agent, index = train_agent(config, seed, replicate)
    if save:
        agent.save(path)
        if index is not None:
            np.save(codes, np.array([index.code(r) for r in range(len(index))], dtype=np.int64))
    return agent, index, False


class PolicyReplay(Widget):
    """Step through one learned agent's greedy episode (§5.3–5.9).

    Parameters
    ----------
    task : str
        "single" (one robot at the tip, ch5_single_robot) or "team" (two robots,
        ch5_two_robots).
    profile : str
        The notebook's profile: the run's training length (:func:`replay_run`). A batch run
        (:func:`hosekit.report.show_widgets` False) trains at :data:`BATCH_PROFILE` instead,
        in memory only.
    reading, state_model, algorithm, reward_code, cell_size
        The run (:func:`replay_run`; ``state_model`` is the single robot's only).
    seed : int
        The notebook's root seed (its ``seed`` parameter).
    replicate : int
        Which of the run's seeds (replicates) to replay.
    configuration_seed : int
        Seed of the test episode's initial configuration (Algorithm 5.1).
    agent_dir : path
        Folder of the saved agents (default ``build/agents/``).
    """

    def __init__(self, task: str = "single", profile: str = "quick", reading: str = "thesis",
                 state_model: str = "X1", algorithm: str = "trq",
                 reward_code: int | None = None, cell_size: float = 0.5, seed: int = 0,
                 replicate: int = 0, configuration_seed: int = 0, agent_dir=None):
        self.task = validate.choice("task", task, TASKS)
        profile = check_profile(profile)
        self.live = show_widgets()
        self.profile = profile if self.live else BATCH_PROFILE
        self.agent_dir = agent_dir
        self.configuration_seed = validate.integer("configuration_seed", configuration_seed, 0)
        self.message = ""
        self.choose_run(reading=reading, state_model=state_model, algorithm=algorithm,
                        reward_code=reward_code, cell_size=cell_size, seed=seed,
                        replicate=replicate)

    # ------------------------------------------------------------------ the run and its agent
    def choose_run(self, *, reading: str, state_model: str, algorithm: str,
                   reward_code: int | None, cell_size: float, seed: int,
                   replicate: int = 0) -> None:
        """Set the run, load or train its agent (:func:`load_or_train`; a batch run trains
        in memory) and start its episode from :attr:`configuration_seed`."""
        self.seed = validate.integer("seed", seed, 0)
        self.replicate = validate.integer("replicate", replicate, 0)
        self.config = replay_run(self.task, self.profile, reading, state_model, algorithm,
                                 reward_code, cell_size)
        self.reading = reading
        self.agent, self.index, loaded = load_or_train(self.config, self.seed, self.replicate,
                                                       self.agent_dir, save=self.live)
        self.policy = self.agent.greedy_policy()
        where = "read from build/agents" if loaded else \
            ("trained and saved" if self.live else "trained (batch frame, not saved)")
        self.message = (f"{self.config.label if self.task == 'single' else self._team_label()}"
                        f", {self.reading} reading, {self.config.n_episodes:,} episodes at the "
                        f"{self.profile} size, seed {self.seed}, replicate {self.replicate}: "
                        f"{where}")
        if self.task == "single":
            self.env = HoseDeployEnv(self.config.task, hose_params=self.config.hose)
        else:
            self.env = TabularIndex(HoseTeamEnv(self.config.task, hose_params=self.config.hose),
                                    self.index)
        self.restart()

    def _team_label(self) -> str:
        c = self.config
        return (f"{c.n_robots} robots r{c.reward_code} {c.cell_size:g} m "
                f"{'TRQ' if c.algorithm == 'trq' else 'Q'}")

    # ------------------------------------------------------------------ the episode
    def restart(self, configuration_seed: int | None = None) -> None:
        """Start the greedy episode again (from ``configuration_seed`` if given), and redraw."""
        if configuration_seed is not None:
            self.configuration_seed = validate.integer("configuration_seed",
                                                       configuration_seed, 0)
        self.observation, info = self.env.reset(seed=self.configuration_seed)
        self.steps = 0
        self.outcome, self.reason = "inconclusive", ""
        self.done = False
        self.actions: list[str] = []
        self.returns = 0.0
        self.refresh()

    @property
    def task_env(self):
        """The unwrapped task (:class:`HoseDeployEnv` or :class:`HoseTeamEnv`)."""
        return self.env.unwrapped

    @property
    def q_values(self) -> np.ndarray:
        """The agent's Q values of the current state, one per action."""
        return self.agent.q[self.observation].copy()

    @property
    def greedy_action(self) -> int:
        """The action the greedy policy takes in the current state."""
        return int(self.policy[self.observation])

    def step(self, redraw: bool = True) -> bool:
        """Take the greedy action; False (and nothing done) once the episode has ended."""
        if self.done:
            return False
        action = self.greedy_action
        acting = self.task_env.turn
        self.observation, reward, terminated, truncated, info = self.env.step(action)
        self.steps += 1
        self.returns += reward
        name = self.task_env.actions[action]
        self.actions.append(name if self.task == "single" else f"r{acting + 1} {name}")
        self.outcome, self.reason = info["outcome"], info["reason"]
        self.done = terminated or truncated
        if redraw:
            self.refresh()
        return True

    def go_to(self, step: int) -> None:
        """Show the episode after ``step`` greedy steps (replayed from its start when going
        back; the task is deterministic), or after its last one."""
        step = validate.integer("step", step, 0)
        if step < self.steps:
            self.restart()
        while self.steps < step and self.step(redraw=False):
            pass
        self.refresh()

    # ------------------------------------------------------------------ drawing
    def state_text(self) -> str:
        """The tabular state the agent sees: its variables (§5.3–5.6, §5.8) and its code."""
        variables = self.task_env.variables
        if self.task == "single":
            shown = {name: variables[name] for name in self.config.task.variables}
        else:
            shown = variables
        return ", ".join(f"{k}={v}" for k, v in shown.items()) + \
            f" (state {int(self.task_env.state)})"

    def outcome_text(self) -> str:
        """The episode's outcome so far."""
        limit = self.task_env.config.step_limit
        if not self.done:
            text = f"step {self.steps} of at most {limit}"
            return text + (f" ({self.reason})" if self.reason else "")
        kind = {"goal": "goal reached", "failure": "failure",
                "inconclusive": "inconclusive (step limit)"}[self.outcome]
        return f"{kind} after {self.steps} steps" + (f": {self.reason}" if self.reason else "")

    def _build_figure(self):
        """Left: the workspace, the goal cell, the hose and the robots (the task's own
        drawing, made anew at each step); right: the Q values of the current state, the
        greedy action marked."""
        fig = figure(8.0, 4.7, left=0.09, top=0.85, bottom=0.24, wspace=0.32)
        scene, values = fig.subplots(1, 2, width_ratios=(1.25, 1))
        names = self.task_env.actions
        art = {"bars": values.bar(range(len(names)), np.zeros(len(names)), color="#adb5bd"),
               "note": values.text(0.5, 0.5, "", transform=values.transAxes, ha="center",
                                   va="center", fontsize=FONT, color="0.3", wrap=True),
               "scene title": scene.set_title("", fontsize=FONT),
               "values title": values.set_title("", fontsize=FONT)}
        values.set_xticks(range(len(names)), names, fontsize=FONT)
        values.axhline(0, color="0.4", lw=0.6)
        values.set_ylabel("Q(s, a)", fontsize=FONT)
        values.tick_params(labelsize=FONT)
        self._axes, self._artists, self._scene_artists, self._drawn = (scene, values), art, [], {}
        return fig

    def _update_figure(self) -> None:
        scene, values = self._axes
        art = self._artists
        for artist in self._scene_artists:  # the task's drawing of the step before
            artist.remove()
        before = set(scene.get_children())
        self.task_env.draw(scene)
        self._scene_artists = [a for a in scene.get_children() if a not in before
                               and a is not scene.get_legend()]
        if self._drawn.get("agent") is not self.agent:  # a new run: its scale and legend
            self._drawn["agent"] = self.agent
            finite = self.agent.q[np.isfinite(self.agent.q)]
            low, high = (float(finite.min()), float(finite.max())) if finite.size else (0, 1)
            margin = 0.08 * max(high - low, 1e-9)
            values.set_ylim(min(low, 0.0) - margin, max(high, 0.0) + margin)
            scene.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=4,
                         fontsize=FONT, frameon=False, columnspacing=1.0)
            self._background = None
        scene.tick_params(labelsize=FONT)
        art["scene title"].set_text(self.outcome_text())
        q = self.q_values
        for k, bar in enumerate(art["bars"]):
            bar.set_height(float(q[k]) if np.isfinite(q[k]) else 0.0)
            bar.set_color("#d9480f" if (k == self.greedy_action and not self.done)
                          else "#adb5bd")
        art["note"].set_text(self.q_note())
        names = self.task_env.actions
        turn = f"robot {self.task_env.turn + 1}'s turn; " if self.task == "team" else ""
        after = "next: " + names[self.greedy_action] if not self.done else "episode over"
        art["values title"].set_text(f"{turn}{after}\n{_wrap(self.state_text(), 48)}")

    def _moving(self) -> list:
        art = self._artists
        return [*self._scene_artists, *art["bars"], art["note"], art["scene title"],
                art["values title"]]

    def q_note(self) -> str:
        """What the Q chart says of the state beyond its bars: the episode's end, or a state
        whose Q values training left all equal."""
        if self.done:
            return ("the episode has ended: no action is taken\nfrom a terminal state, "
                    "and learning never\nupdates its Q values")
        q = self.q_values
        if np.all(q == q[0]):
            return ("all Q values equal: a state training never updated\n"
                    "(the greedy action is the first of the ties)")
        return ""

    def status_html(self) -> str:
        """The run, the state, the Q values and the outcome, as HTML."""
        q = ", ".join(f"{name} {value:.3g}"
                      for name, value in zip(self.task_env.actions, self.q_values, strict=True))
        return (f"<b>run</b> {self.message}<br><b>state</b> {self.state_text()}<br>"
                f"<b>Q</b> {q}<br><b>actions</b> {' '.join(self.actions) or '–'}<br>"
                f"<b>outcome</b> {self.outcome_text()}; return {self.returns:.3g}")

    # ------------------------------------------------------------------ controls
    def _build_controls(self) -> dict:
        import ipywidgets as w

        style = {"description_width": "120px"}
        wide = w.Layout(width="260px")
        config = self.config
        single = self.task == "single"
        rewards = REWARD_CODES if single else TEAM_REWARD_CODES_ALL
        controls = {
            "reading": w.Dropdown(options=list(READINGS), value=self.reading,
                                  description="reading", style=style, layout=wide),
            "algorithm": w.Dropdown(options=[("Q-learning", "q_learning"), ("TRQ-learning", "trq")],
                                    value=config.algorithm, description="algorithm",
                                    style=style, layout=wide),
            "reward_code": w.Dropdown(options=list(rewards), value=config.reward_code,
                                      description="reward system", style=style, layout=wide),
            "cell_size": w.Dropdown(options=list(CELL_SIZES), value=config.cell_size,
                                    description="cell (m)", style=style, layout=wide),
            "seed": w.BoundedIntText(value=self.seed, min=0, max=2**31 - 1,
                                     description="root seed", style=style, layout=wide),
            "replicate": w.BoundedIntText(value=self.replicate, min=0, max=99,
                                          description="replicate", style=style, layout=wide),
            "load": w.Button(description="load / train", icon="cogs",
                             button_style="primary"),
            "configuration_seed": w.BoundedIntText(value=self.configuration_seed, min=0,
                                                   max=2**31 - 1,
                                                   description="config. seed",
                                                   style=style, layout=wide),
            "step": w.Button(description="step", icon="step-forward",
                             tooltip="take the greedy action", layout=w.Layout(width="100px")),
            "outcome": w.HTML(),
            "restart": w.Button(description="restart", icon="fast-backward",
                                layout=w.Layout(width="100px")),
            "play": w.Play(value=0, min=0, max=self.task_env.config.step_limit, interval=700,
                           description="play"),
        }
        if single:
            controls["state_model"] = w.Dropdown(options=list(STATE_MODELS),
                                                 value=config.state_model,
                                                 description="state model", style=style,
                                                 layout=wide)

        def load(_):
            self.message = "training or loading the agent ..."
            self.status.value = self.status_html()
            self.choose_run(reading=controls["reading"].value,
                            state_model=(controls["state_model"].value if single else "X1"),
                            algorithm=controls["algorithm"].value,
                            reward_code=controls["reward_code"].value,
                            cell_size=controls["cell_size"].value,
                            seed=controls["seed"].value, replicate=controls["replicate"].value)
            self._sync_play()

        def step(_):
            self.step()
            self._sync_play()

        def restart(_):
            self.restart()
            self._sync_play()

        def configuration(change):
            self.restart(change["new"])
            self._sync_play()

        def play(change):
            if not self._syncing:
                self.go_to(change["new"])
                if self.done and controls["play"].playing:
                    controls["play"].playing = False

        controls["load"].on_click(load)
        controls["step"].on_click(step)
        controls["restart"].on_click(restart)
        controls["configuration_seed"].observe(configuration, names="value")
        controls["play"].observe(play, names="value")
        return controls

    _syncing = False

    def _sync_controls(self) -> None:
        """The step button off once the episode has ended, its outcome beside it."""
        step = self.controls["step"]
        step.disabled = self.done
        step.tooltip = (f"the episode has ended: {self.outcome_text()}" if self.done
                        else "take the greedy action")
        self.controls["outcome"].value = (f"<b>episode over</b>: {self.outcome_text()}"
                                          if self.done else "")

    def _sync_play(self) -> None:
        """Put the play control at the current step without stepping."""
        if "controls" not in self.__dict__:
            return
        self._syncing = True
        try:
            play = self.controls["play"]
            play.max = self.task_env.config.step_limit
            play.value = self.steps
        finally:
            self._syncing = False

    def _layout(self, controls, image, status):
        import ipywidgets as w

        run = [controls[name] for name in ("reading", "state_model", "algorithm", "reward_code",
                                           "cell_size", "seed", "replicate") if name in controls]
        episode = w.HBox([controls["configuration_seed"], controls["restart"],
                          controls["step"], controls["play"]])
        return w.VBox([w.HBox([w.VBox(run[:4]), w.VBox([*run[4:], controls["load"]])]),
                       episode, controls["outcome"], image, status])


def _wrap(text: str, width: int) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width))


__all__ = ["PolicyReplay", "agent_file", "load_or_train", "replay_run", "train_agent"]
