"""The hose playground of the chapter 2 notebook: move the GEDS hose's tip robot by hand.

Each change of the target or of the move's duration runs one GEDS move (eq. 2.20 with the
robot's constraint, eq. 2.26) from the hose's current state and redraws the hose, the force the
robot exerts on it (eq. 2.23, 2.27), the axial strain along it (eq. 2.6) and the verdict of the
chapter 5 task on that move under each reading (:data:`hosekit.deploy.settings.READINGS`): the
task's own :meth:`~hosekit.deploy.base.HoseTaskEnv.try_move` decides, from the same hose state,
with the move's duration and the hose's parameters. Changing the hose's stiffness or friction
runs the last move again from where it started; changing its length or control points lays a
new straight hose.
"""

from __future__ import annotations

import dataclasses
import textwrap

import numpy as np

from hosekit import validate
from hosekit.deploy.base import REFUSED
from hosekit.deploy.env import HoseDeployEnv
from hosekit.deploy.settings import (
    ACTION_STEPS,
    ACTIONS,
    READINGS,
    THESIS_STRAIN_CAP,
    TaskConfig,
)
from hosekit.geds import Hose, HoseParams, SimulationError, SolverParams
from hosekit.interactive._display import FONT, Widget, figure, nice_ceiling

STRAIN_POINTS = 101
"""Points along the hose at which the strain is drawn."""
STRAIN_TOP = 25.0
"""The strain axis reaches at least this far up, % (the physical reading's cap, 20 %, in
sight); beyond, the next of 1, 2, 2.5, 5 times a power of ten above the largest strain."""
STRAIN_BOTTOM = 5.0
"""The strain axis reaches at least this far down, % (likewise beyond)."""
ARROW_LENGTH = 0.35
"""Drawn length of the force arrow, m (its direction is the force's; its value is in the
title)."""


@dataclasses.dataclass(frozen=True)
class Verdict:
    """What the task makes of one move under one reading (§5.3, §5.8)."""

    reading: str
    """The reading (a key of :data:`hosekit.deploy.settings.READINGS`)."""
    outcome: str
    """The step's outcome: "inconclusive" (the episode goes on), "goal" or "failure"."""
    reason: str
    """The step's reason ("" for a plain executed move)."""
    refused: bool
    """Whether the task refuses the move (the robot is left where it was)."""
    action: str | None = None
    """The task's action when the move is one cell (judged as that action's step), else
    None."""

    @property
    def text(self) -> str:
        """The verdict in words."""
        if self.refused:
            kind = "refused, the episode goes on" if self.reason in REFUSED else \
                "refused, the episode fails"
        else:
            kind = "executed" if self.outcome != "failure" else "executed, the episode fails"
        text = f"{kind} ({self.reason})" if self.reason and self.outcome != "goal" else kind
        return text + (f" [action {self.action}]" if self.action else " [not a cell move]")


class HosePlayground(Widget):
    """Move the tip robot of a GEDS hose and see its force, strain and the task's verdicts.

    Parameters
    ----------
    params : HoseParams
        The hose (§2.3; default the library's); its length, Young's modulus and Coulomb
        friction are the playground's sliders.
    n_control : int
        Control points of the hose (thesis §2.3.6: 10).
    duration : float
        Duration of a move, s (the chapter 5 task's 0.5 m cell at 0.5 m/s: 1 s).
    cell_size : float
        Cell of the chapter 5 task whose verdicts are shown, m (§5.3: 0.5 or 0.2); with
        ``duration`` it sets the task's robot speed.

    Notes
    -----
    The playground's own hose uses the task's GEDS solver (:class:`TaskConfig`'s ``dt``,
    friction law, Newton settings) with the thesis reading's strain guard
    (:data:`THESIS_STRAIN_CAP`), so a move the thesis reading executes is drawn as that task
    simulates it. The hose starts straight along +x from the source, the robot at its tip.
    """

    def __init__(self, params: HoseParams | None = None, n_control: int = 10,
                 duration: float = 1.0, cell_size: float = 0.5):
        params = HoseParams() if params is None else params
        if not isinstance(params, HoseParams):
            raise ValueError(f"params must be a HoseParams, got {type(params).__name__}")
        self.params = params
        self.n_control = validate.integer("n_control", n_control, 4)
        self.duration = validate.positive("duration", duration, "s")
        TaskConfig(cell_size=cell_size)  # ValueError naming cell_size if it does not tile
        self.cell_size = float(cell_size)
        self._envs: dict = {}
        self.reset()

    # ------------------------------------------------------------------ state
    def solver(self) -> SolverParams:
        """The GEDS solver of the playground's hose (the task's, thesis strain guard)."""
        return TaskConfig(n_control=self.n_control, max_strain=THESIS_STRAIN_CAP).solver_params()

    def _new_hose(self) -> Hose:
        return Hose.straight(self.params, self.solver(), robot_knots=[self.params.length])

    def reset(self) -> None:
        """Lay a new straight hose (the robot at its tip) and forget every move."""
        self.hose = self._new_hose()
        self.history: list[dict] = []
        """Hose states before each move made, the latest last (for :meth:`undo`)."""
        self.moves: list[np.ndarray] = []
        """Targets of the moves made, m."""
        self.forces = np.zeros((0, 2))
        self.largest_force = 0.0
        self.error = ""
        self.verdicts: dict[str, Verdict] = {}
        self.refresh()

    @property
    def robot(self) -> np.ndarray:
        """Where the tip robot is, m."""
        return self.hose.robot_positions()[0].copy()

    def strain(self) -> tuple[np.ndarray, np.ndarray]:
        """``(u, eps_s)``: the axial strain |q'(u)| - 1 along the hose (eq. 2.6) at
        :data:`STRAIN_POINTS` rest arc lengths u, m."""
        u = np.linspace(0.0, self.params.length, STRAIN_POINTS)
        return u, self.hose.stretching_force_density(u) / self.params.stretching_stiffness

    def _env(self, reading: str) -> HoseDeployEnv:
        """The chapter 5 task under ``reading`` for this hose and move duration (cached)."""
        key = (reading, self.params, self.n_control, self.duration, self.cell_size)
        env = self._envs.get(key)
        if env is None:
            config = TaskConfig.for_reading(reading, cell_size=self.cell_size,
                                            robot_speed=self.cell_size / self.duration,
                                            n_control=self.n_control)
            env = HoseDeployEnv(config, hose_params=self.params)
            self._envs[key] = env
        return env

    def verdict(self, reading: str, state: dict, target) -> Verdict:
        """The task's verdict under ``reading`` on moving the robot to ``target`` from the
        hose state ``state`` (:meth:`Hose.get_state`), by the task's own rule: a one-cell
        move is the task's :meth:`~hosekit.deploy.base.HoseTaskEnv.step` of that action (its
        V-flag check included, §5.5); any other target goes through
        :meth:`~hosekit.deploy.base.HoseTaskEnv.try_move` (the same step without the V flags,
        which belong to the four actions)."""
        env = self._env(reading)
        robots = np.array(state["targets"][-2:], dtype=float).reshape(1, 2)
        env.load_snapshot({"hose": state, "robots": robots, "goal": np.zeros(2), "turn": 0})
        targets = np.asarray(target, dtype=float).reshape(1, 2)
        action = self.cell_action(robots[0], targets[0])
        if action is None:
            outcome, reason = env.try_move(targets)
        else:
            env.observe()
            _, _, _, _, info = env.step(action)
            outcome, reason = info["outcome"], info["reason"]
        return Verdict(reading, outcome, reason, np.array_equal(env.robots, robots),
                       None if action is None else ACTIONS[action])

    def cell_action(self, robot, target) -> int | None:
        """The task's action that moves the robot from ``robot`` to ``target`` (one cell of
        :attr:`cell_size` north, south, east or west, within 1 mm), else None."""
        steps = self.cell_size * np.array(ACTION_STEPS)
        misses = np.max(np.abs(np.asarray(robot) + steps - np.asarray(target)), axis=1)
        best = int(np.argmin(misses))
        return best if misses[best] < 1e-3 else None

    # ------------------------------------------------------------------ callbacks
    def move_to(self, x: float, y: float) -> None:
        """Move the robot to ``(x, y)`` (m) in one GEDS move of :attr:`duration`; record the
        robot's force and the task's verdicts, and redraw. A move the solver cannot make
        leaves the hose as it was (:attr:`error` says why)."""
        target = np.array([validate.number("x", x, unit="m"), validate.number("y", y, unit="m")])
        state = self.hose.get_state()
        self.verdicts = {reading: self.verdict(reading, state, target) for reading in READINGS}
        try:
            result = self.hose.move_robots(target[None], self.duration,
                                           n_steps=self.hose.settle_steps(self.duration))
        except SimulationError as error:
            self.error = f"the GEDS move failed ({error.kind}): the hose stays as it was"
            self.forces = np.zeros((0, 2))
            self.largest_force = 0.0
        else:
            self.error = ""
            self.history.append(state)
            self.moves.append(target)
            self.forces = result.robot_forces[:, 0]
            self.largest_force = float(np.sqrt(np.max(np.sum(self.forces**2, axis=-1))))
        self.refresh()

    def undo(self) -> None:
        """Put the hose back where it was before the last move, and redraw."""
        if self.history:
            self.hose.set_state(self.history.pop())
            self.moves.pop()
        self.forces = np.zeros((0, 2))
        self.largest_force = 0.0
        self.error = ""
        self.verdicts = {}
        self.refresh()

    def set_duration(self, duration: float) -> None:
        """Change the move's duration, s, and run the last move again with it."""
        self.duration = validate.positive("duration", duration, "s")
        self._rerun()

    def set_hose(self, **fields) -> None:
        """Change the hose's parameters (fields of :class:`HoseParams`, and ``n_control``).

        A new length or number of control points lays a new straight hose; another stiffness
        or friction keeps the hose's shape and runs the last move again."""
        n_control = fields.pop("n_control", self.n_control)
        known = {f.name for f in dataclasses.fields(HoseParams)}
        unknown = sorted(set(fields) - known)
        if unknown:
            raise ValueError(f"fields must be HoseParams fields or n_control, got {unknown}")
        params = dataclasses.replace(self.params, **fields)
        n_control = validate.integer("n_control", n_control, 4)
        relay = params.length != self.params.length or n_control != self.n_control
        self.params, self.n_control = params, n_control
        if relay:
            self.reset()
            return
        state = self.hose.get_state()
        self.hose = self._new_hose()
        self.hose.set_state(state)
        self._rerun()

    def _rerun(self) -> None:
        if not self.moves:
            self.refresh()
            return
        self.hose.set_state(self.history.pop())
        self.move_to(*self.moves.pop())

    # ------------------------------------------------------------------ drawing
    def reach(self) -> float:
        """How far from the source the target sliders go, m: the workspace's half side plus
        0.2 m, or the hose's length if longer (the robot laid at the tip stays in range)."""
        return max(0.5 * TaskConfig().workspace + 0.2, float(self.params.length))

    def _build_figure(self):
        """Left: the hose, its control points, the source, the robot and its force; right:
        the strain along the hose beside each reading's strain cap. The legends stand below
        the drawings."""
        from matplotlib.patches import FancyArrowPatch

        fig = figure(8.0, 4.9, top=0.8, left=0.08, bottom=0.25, wspace=0.35)
        ax, strain_ax = fig.subplots(1, 2, width_ratios=(1.15, 1))
        half = 0.5 * TaskConfig().workspace
        ax.add_patch(_square(half))
        artists = {
            "hose": ax.plot([], [], color="#1f3b73", lw=2.5, label="hose")[0],
            "control": ax.plot([], [], "o--", color="0.55", ms=3.5, lw=0.7,
                               label="control points")[0],
            "source": ax.plot(0, 0, "ks", ms=7, label="source")[0],
            "robot": ax.plot([], [], "o", color="#d9480f", ms=10, label="robot")[0],
            "moves": ax.plot([], [], "x", color="#d9480f", ms=5, lw=0.8,
                             label="targets so far")[0],
            "force": FancyArrowPatch((0, 0), (0, 0), arrowstyle="-|>", mutation_scale=16,
                                     shrinkA=0, shrinkB=0,
                                     color="#c92a2a", lw=1.8, label="force on the hose"),
            "strain": strain_ax.plot([], [], color="#1f3b73", lw=2, label="strain")[0],
        }
        ax.add_patch(artists["force"])
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)", fontsize=FONT)
        ax.set_ylabel("y (m)", fontsize=FONT)
        ax.tick_params(labelsize=FONT)
        fig.legend(*ax.get_legend_handles_labels(), loc="upper center",
                   bbox_to_anchor=(0.5, -0.17), bbox_transform=ax.transAxes, ncols=3,
                   fontsize=FONT, frameon=False, handlelength=1.6, columnspacing=1.0)
        for reading, rules in READINGS.items():
            cap = 100 * rules["max_strain"]
            artists[f"cap {reading}"] = strain_ax.axhline(
                cap, color="0.5", ls=":", lw=1, label=f"{reading} cap {cap:g} %")
        strain_ax.set_xlabel("rest arc length u (m)", fontsize=FONT)
        strain_ax.set_ylabel("axial strain (%)", fontsize=FONT)
        strain_ax.tick_params(labelsize=FONT)
        strain_ax.set_title("strain along the hose", fontsize=FONT)
        artists["caps legend"] = fig.legend(
            *strain_ax.get_legend_handles_labels(), loc="upper center",
            bbox_to_anchor=(0.5, -0.17), bbox_transform=strain_ax.transAxes, ncols=2,
            fontsize=FONT, frameon=False)
        artists["title"] = ax.set_title("", fontsize=FONT)
        artists["verdicts"] = fig.suptitle("", fontsize=FONT, x=0.01, ha="left")
        self._axes, self._artists, self._drawn_reach = (ax, strain_ax), artists, None
        return fig

    def _update_figure(self) -> None:
        ax, strain_ax = self._axes
        art = self._artists
        reach = self.reach()
        if reach != self._drawn_reach:  # the axes hold the sliders' range and the arrow
            limit = reach + ARROW_LENGTH + 0.05
            ax.set_xlim(-limit, limit)
            ax.set_ylim(-limit, limit)
            self._drawn_reach = reach
            self._still_changed(ax)
        art["hose"].set_data(*self.hose.points(201).T)
        art["control"].set_data(*self.hose.control_points.T)
        robot = self.robot
        art["robot"].set_data([robot[0]], [robot[1]])
        moves = np.array(self.moves).reshape(-1, 2)
        art["moves"].set_data(moves[:, 0], moves[:, 1])
        art["force"].set_visible(bool(len(self.forces)))
        if len(self.forces):
            force = self.forces[-1]
            tip = robot + ARROW_LENGTH * force / max(np.linalg.norm(force), 1e-9)
            art["force"].set_positions(tuple(robot), tuple(tip))
        art["title"].set_text(self._force_text())
        u, eps = self.strain()
        art["strain"].set_data(u, 100 * eps)
        top = max(STRAIN_TOP, nice_ceiling(110 * float(eps.max())))
        limits = (-max(STRAIN_BOTTOM, nice_ceiling(-110 * float(eps.min()))), top)
        if limits != strain_ax.get_ylim() or strain_ax.get_xlim()[1] != self.params.length:
            for reading, rules in READINGS.items():
                art[f"cap {reading}"].set_visible(100 * rules["max_strain"] <= top)
            strain_ax.set_xlim(0.0, float(self.params.length))
            strain_ax.set_ylim(*limits)
            self._still_changed(strain_ax)
        lines = [textwrap.fill(line, 85, subsequent_indent="    ")
                 for line in self._verdict_lines()] or ["the task's verdicts: no move yet"]
        art["verdicts"].set_text("\n".join(lines))

    def _moving(self) -> list:
        art = self._artists
        return [art[name] for name in ("hose", "control", "robot", "moves", "force", "strain",
                                       "title", "verdicts")]

    def _force_text(self) -> str:
        if self.error:
            return self.error
        if not len(self.forces):
            return f"robot at ({self.robot[0]:.2f}, {self.robot[1]:.2f}) m"
        return (f"force on the hose at the end {np.linalg.norm(self.forces[-1]):.2f} N, "
                f"largest {self.largest_force:.2f} N")

    def _verdict_lines(self) -> list[str]:
        return [f"{reading} reading: {verdict.text}"
                for reading, verdict in self.verdicts.items()]

    def status_html(self) -> str:
        """The robot, its force and each reading's verdict, as HTML."""
        lines = [f"<b>robot</b> ({self.robot[0]:.3f}, {self.robot[1]:.3f}) m; "
                 f"{len(self.moves)} move(s); {self._force_text()}"]
        lines += [f"<b>{reading}</b>: {verdict.text}"
                  for reading, verdict in self.verdicts.items()]
        return "<br>".join(lines)

    # ------------------------------------------------------------------ controls
    def _build_controls(self) -> dict:
        import ipywidgets as w

        reach = self.reach()
        style = {"description_width": "110px"}
        sliders = {
            "x": w.FloatSlider(value=self.robot[0], min=-reach, max=reach, step=0.05,
                               description="target x (m)", continuous_update=False,
                               style=style),
            "y": w.FloatSlider(value=self.robot[1], min=-reach, max=reach, step=0.05,
                               description="target y (m)", continuous_update=False,
                               style=style),
            "duration": w.FloatSlider(value=self.duration, min=0.1, max=5.0, step=0.1,
                                      description="duration (s)", continuous_update=False,
                                      style=style),
            "length": w.FloatSlider(value=self.params.length, min=0.5, max=1.5, step=0.05,
                                    description="length (m)", continuous_update=False,
                                    style=style),
            "youngs_modulus": w.FloatLogSlider(value=self.params.youngs_modulus, base=10,
                                               min=5, max=8, step=0.1,
                                               description="Young's E (Pa)",
                                               continuous_update=False, style=style),
            "coulomb_friction": w.FloatSlider(value=self.params.coulomb_friction, min=0.0,
                                              max=1.5, step=0.05, description="Coulomb μ",
                                              continuous_update=False, style=style),
            "n_control": w.IntSlider(value=self.n_control, min=4, max=20,
                                     description="control points", continuous_update=False,
                                     style=style),
            "undo": w.Button(description="undo", icon="undo"),
            "reset": w.Button(description="reset", icon="refresh"),
        }

        def on_target(change):
            if not self._syncing:
                self.move_to(sliders["x"].value, sliders["y"].value)

        sliders["x"].observe(on_target, names="value")
        sliders["y"].observe(on_target, names="value")
        sliders["duration"].observe(lambda c: self.set_duration(c["new"]), names="value")
        for name in ("length", "youngs_modulus", "coulomb_friction", "n_control"):
            sliders[name].observe(lambda c, name=name: self.set_hose(**{name: c["new"]}),
                                  names="value")
        sliders["undo"].on_click(lambda _: self.undo())
        sliders["reset"].on_click(lambda _: self.reset())
        return sliders

    _syncing = False

    def _sync_controls(self) -> None:
        """Put the target sliders at the robot's real position, within :meth:`reach`, without
        moving it (after every move, refused or not, an undo, a reset, a new length)."""
        self._syncing = True
        try:
            reach = self.reach()
            for axis, value in zip(("x", "y"), self.robot, strict=True):
                slider = self.controls[axis]
                slider.min, slider.max = -reach, reach
                slider.value = float(np.clip(value, -reach, reach))
        finally:
            self._syncing = False

    def _layout(self, controls, image, status):
        import ipywidgets as w

        move = w.VBox([w.HTML("<b>next move</b>"), controls["x"], controls["y"],
                       controls["duration"], w.HBox([controls["undo"], controls["reset"]])])
        hose = w.VBox([w.HTML("<b>the hose</b>"), controls["length"],
                       controls["youngs_modulus"], controls["coulomb_friction"],
                       controls["n_control"]])
        return w.VBox([w.HBox([move, hose]), image, status])


def _square(half: float):
    from matplotlib.patches import Rectangle

    return Rectangle((-half, -half), 2 * half, 2 * half, fill=False, ec="0.6", lw=1,
                     ls="--", label="workspace (§5.1)")


__all__ = ["HosePlayground", "Verdict"]
