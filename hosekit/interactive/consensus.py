"""The chapter 3 explorer: the consensus-controlled formation of §3.3–3.4 for one seed, with and
without the hose, as the hose's stiffness, the weak robot's force limit, the hose model and the
speed change.

Each change runs the closed loop twice (:func:`hosekit.ch3.experiments.hose_effect`: the hose
at the chosen stiffness, and its Ks = 0 twin on the same random draws) and redraws the
formation and each robot's e_pos beside the thesis's Table 3.1 (Experiment A) or 3.2
(Experiment B), read from :data:`hosekit.ch3.experiments.THESIS_TABLES`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hosekit import validate
from hosekit.ch3.experiments import (
    EXPERIMENT_WEAK_ROBOT,
    MODELS,
    THESIS_GROWTH_PERCENT,
    THESIS_TABLES,
    ControlParams,
    hose_effect,
    model_params,
    seed_streams,
    weak_robot_config,
)
from hosekit.control import Path
from hosekit.interactive._display import FONT, Widget, figure, nice_ceiling

RECORD_EVERY = 5
"""Steps between two recorded samples of the formation (0.05 s at the default time step)."""

TABLE_NAMES = {"A": "Table 3.1", "B": "Table 3.2"}
"""The thesis's table of each experiment."""

VIEW_STEP = 0.5
"""The formation's view moves in steps of this much, m (its axes, drawn once per step)."""


class ConsensusExplorer(Widget):
    """One seed of Experiment A or B (§3.4) under the chosen hose, with and without it.

    Parameters
    ----------
    experiment : str
        "A" (rear robot weak, Table 3.1) or "B" (third robot weak, Table 3.2).
    model : str
        The hose model, a key of :data:`hosekit.ch3.experiments.MODELS` ("literal": eq. 3.3 as
        printed; "net"; the variants "one_sided" and "load_only").
    stiffness : float
        Hose spring constant Ks with the hose, N/m (thesis §3.4: 40).
    weak_fmax : float
        Force bound of the weak robot, N (thesis §3.4: 2.5).
    speed : float
        Formation speed along the path, m/s (our choice: 0.2, :class:`ControlParams`).
    seed : int
        Root seed of the run's one stream (:func:`hosekit.ch3.experiments.seed_streams`).
    healthy_fmax : float
        Force bound of the other robots, N (thesis §3.4: 5).
    params : ControlParams
        The other values of the loop (default the library's).
    """

    def __init__(self, experiment: str = "A", model: str = "literal", stiffness: float = 40.0,
                 weak_fmax: float = 2.5, speed: float | None = None, seed: int = 0,
                 healthy_fmax: float = 5.0, params: ControlParams | None = None):
        self.params = ControlParams() if params is None else params
        if not isinstance(self.params, ControlParams):
            raise ValueError(f"params must be a ControlParams, got {type(self.params).__name__}")
        self.experiment = validate.choice("experiment", experiment, tuple(EXPERIMENT_WEAK_ROBOT))
        self.model = validate.choice("model", model, tuple(MODELS))
        self.stiffness = validate.non_negative("stiffness", stiffness, "N/m")
        self.weak_fmax = validate.positive("weak_fmax", weak_fmax, "N")
        self.speed = validate.positive("speed", self.params.speed if speed is None else speed,
                                       "m/s")
        self.seed = validate.integer("seed", seed, 0)
        self.healthy_fmax = validate.positive("healthy_fmax", healthy_fmax, "N")
        self.sample_fraction = 1.0 / 3.0
        """Where in the run the formation is drawn (0 start, 1 end; the notebook's Fig. 3.1
        at a third)."""
        self.path = Path.s_curve()
        self.run()

    # ------------------------------------------------------------------ state
    def config(self):
        """The :class:`~hosekit.ch3.experiments.ExperimentConfig` of the current settings
        (with the hose)."""
        params = model_params(self.model, replace(self.params, speed=self.speed))
        return weak_robot_config(EXPERIMENT_WEAK_ROBOT[self.experiment], self.stiffness,
                                 self.weak_fmax, self.healthy_fmax, params=params)

    def run(self) -> None:
        """Run the closed loop with and without the hose for the seed, and redraw."""
        rng = seed_streams(self.seed, 1)[0]
        self.effect = hose_effect(self.config(), [rng], RECORD_EVERY)
        self.without, self.with_hose = self.effect.without[0], self.effect.with_hose[0]
        self.refresh()

    @property
    def e_pos(self) -> dict[str, np.ndarray]:
        """Each robot's e_pos without and with the hose, 1e-3 m^2 (§3.2.3)."""
        return {"without": 1e3 * self.without.e_pos, "with": 1e3 * self.with_hose.e_pos}

    @property
    def growth_percent(self) -> float:
        """100 (e_pos(Ks) - e_pos(0)) / e_pos(0) of the seed, %."""
        return float(self.effect.growth_percent[0])

    def thesis(self) -> dict:
        """The thesis's e_pos per robot (1e-3 m^2) and totals (m^2) of this experiment, Ks = 0
        and Ks = 40 (Tables 3.1–3.2), and its quoted growth (%): reference values only."""
        table = THESIS_TABLES[self.experiment]
        return {"e_pos": table["e_pos"], "e_pos_total": table["e_pos_total"],
                "growth_percent": THESIS_GROWTH_PERCENT[self.experiment]}

    # ------------------------------------------------------------------ callbacks
    def update(self, **settings) -> None:
        """Change some of ``experiment``, ``model``, ``stiffness``, ``weak_fmax``, ``speed``,
        ``seed`` (validated, named in the error) and run the loop again."""
        checks = {"experiment": lambda v: validate.choice("experiment", v,
                                                          tuple(EXPERIMENT_WEAK_ROBOT)),
                  "model": lambda v: validate.choice("model", v, tuple(MODELS)),
                  "stiffness": lambda v: validate.non_negative("stiffness", v, "N/m"),
                  "weak_fmax": lambda v: validate.positive("weak_fmax", v, "N"),
                  "speed": lambda v: validate.positive("speed", v, "m/s"),
                  "seed": lambda v: validate.integer("seed", v, 0)}
        unknown = set(settings) - set(checks)
        if unknown:
            raise ValueError(f"settings must be among {tuple(checks)}, got {sorted(unknown)}")
        checked = {name: checks[name](value) for name, value in settings.items()}
        for name, value in checked.items():
            setattr(self, name, value)
        self.run()

    def show_time(self, fraction: float) -> None:
        """Draw the formation at ``fraction`` of the run (0 start, 1 end); no new run."""
        self.sample_fraction = validate.number("fraction", fraction, 0.0, 1.0)
        self.refresh()

    # ------------------------------------------------------------------ drawing
    def _build_figure(self):
        """Left: the path and both formations at one time; right: e_pos per robot, ours
        with and without the hose beside the thesis's table. The legends stand below the
        drawings; the settings and the seed's growth are in the titles."""
        from matplotlib.ticker import MaxNLocator, MultipleLocator

        fig = figure(8.0, 4.9, left=0.08, bottom=0.3, top=0.9, wspace=0.28)
        scene, bars = fig.subplots(1, 2, width_ratios=(1.2, 1))
        s = np.linspace(-0.3, self.path.length, 400)
        scene.plot(*self.path.point(s).T, "--", color="0.6", lw=1, label="path H(s)")
        art = {
            "references": scene.plot([], [], "o", color="tab:red", ms=6, mfc="none",
                                     label="references H(s_i)")[0],
            "bare": scene.plot([], [], "o", color="0.45", ms=6,
                               label="robots, no hose (Ks = 0)")[0],
            "hose": scene.plot([], [], "-", color="k", lw=2.2, alpha=0.55)[0],
            "robots": scene.plot([], [], "o", color="tab:green", ms=7,
                                 label="robots, with the hose")[0],
            "weak": scene.plot([], [], "o", ms=13, mfc="none", mec="tab:orange", mew=2,
                               label="weak robot")[0],
        }
        scene.set_aspect("equal")
        scene.set_xlabel("x (m)", fontsize=FONT)
        scene.set_ylabel("y (m)", fontsize=FONT)
        scene.tick_params(labelsize=FONT)
        for axis in (scene.xaxis, scene.yaxis):
            axis.set_major_locator(MultipleLocator(VIEW_STEP))
        art["scene title"] = scene.set_title("", fontsize=FONT)
        n = len(self.without.e_pos)
        x = np.arange(n)
        width = 0.2
        styles = (("ours, Ks = 0", "0.55", None), ("ours, with the hose", "tab:green", None),
                  ("thesis, Ks = 0", "0.8", "//"), ("thesis, Ks = 40", "#b2f2bb", "//"))
        art["bars"] = [bars.bar(x + (k - 1.5) * width, np.zeros(n), width, color=colour,
                                hatch=hatch, edgecolor="0.3", lw=0.5, label=label)
                       for k, (label, colour, hatch) in enumerate(styles)]
        bars.set_ylabel("e_pos (1e-3 m²)", fontsize=FONT)
        bars.tick_params(labelsize=FONT)
        bars.yaxis.set_major_locator(MaxNLocator(5))
        art["bars title"] = bars.set_title("", fontsize=FONT)
        for ax in (scene, bars):  # figure legends: an axes's region is rendered without them
            fig.legend(*ax.get_legend_handles_labels(), loc="upper center",
                       bbox_to_anchor=(0.5, -0.2), bbox_transform=ax.transAxes, ncols=2,
                       fontsize=FONT - 1, frameon=False)
        self._axes, self._artists, self._drawn = (scene, bars), art, {}
        return fig

    def _still(self, ax, key: str, value) -> bool:
        """Whether the still part's ``key`` already shows ``value`` (else it is noted, and
        the still part of ``ax`` is rendered again)."""
        if self._drawn.get(key) == value:
            return True
        self._drawn[key] = value
        self._still_changed(ax)
        return False

    def _update_figure(self) -> None:
        scene, bars = self._axes
        art = self._artists
        trace, bare = self.with_hose.trace, self.without.trace
        sample = min(int(round(self.sample_fraction * (len(trace.times) - 1))),
                     len(trace.times) - 1)
        art["references"].set_data(*trace.references[sample].T)
        art["bare"].set_data(*bare.positions[sample].T)
        robots = trace.positions[sample]
        art["hose"].set_data(*robots.T)
        art["robots"].set_data(*robots.T)
        weak = EXPERIMENT_WEAK_ROBOT[self.experiment]
        art["weak"].set_data([robots[weak][0]], [robots[weak][1]])
        centre = np.round(robots.mean(axis=0) / VIEW_STEP) * VIEW_STEP
        if not self._still(scene, "centre", tuple(centre)):
            scene.set_xlim(centre[0] - 0.9, centre[0] + 0.9)
            scene.set_ylim(centre[1] - 0.65, centre[1] + 0.65)
        art["scene title"].set_text(
            f"Exp. {self.experiment}, {MODELS[self.model].label}\nKs = {self.stiffness:g} N/m, "
            f"weak Fmax = {self.weak_fmax:g} N, v = {self.speed:g} m/s, "
            f"t = {trace.times[sample]:.1f} s")
        thesis = self.thesis()["e_pos"]
        ours = self.e_pos
        series = (ours["without"], ours["with"], np.array(thesis[0], dtype=float),
                  np.array(thesis[40], dtype=float))
        top = nice_ceiling(1.25 * max(float(np.max(v)) for v in series))
        for container, values in zip(art["bars"][:2], series[:2], strict=True):
            for bar, value in zip(container, values, strict=True):
                bar.set_height(value)
        if not self._still(bars, "bars", (top, self.experiment)):
            bars.set_ylim(0.0, top)
            x = np.arange(len(ours["without"]))
            bars.set_xticks(x, [f"robot {i}" + ("\n(weak)" if i == weak else "") for i in x],
                            fontsize=FONT)
            for container, values in zip(art["bars"][2:], series[2:], strict=True):
                for bar, value in zip(container, values, strict=True):
                    bar.set_height(value)
        art["bars title"].set_text(
            f"seed {self.seed}: e_pos growth {self.growth_percent:+.0f} %\n(thesis "
            f"{TABLE_NAMES[self.experiment]}: {self.thesis()['growth_percent']:+.0f} %)")

    def _moving(self) -> list:
        """The formation, the titles and our bars; the thesis's bars (they change with the
        experiment only) belong to the still part."""
        art = self._artists
        bars = [bar for container in art["bars"][:2] for bar in container]
        return [art[name] for name in ("references", "bare", "hose", "robots", "weak",
                                       "scene title", "bars title")] + bars

    def status_html(self) -> str:
        """e_pos totals, ours and the thesis's, as an HTML table."""
        thesis = self.thesis()
        ours = self.e_pos
        return ("<table><tr><th></th><th>e_pos total, Ks = 0</th><th>with the hose</th>"
                "<th>growth</th></tr>"
                f"<tr><td>ours (seed {self.seed}, Ks = {self.stiffness:g} N/m)</td>"
                f"<td>{ours['without'].sum():.2f}e-3 m²</td>"
                f"<td>{ours['with'].sum():.2f}e-3 m²</td><td>{self.growth_percent:+.1f} %</td>"
                f"</tr><tr><td>thesis ({TABLE_NAMES[self.experiment]}, Ks = 40 N/m)</td>"
                f"<td>{1e3 * thesis['e_pos_total'][0]:.2f}e-3 m²</td>"
                f"<td>{1e3 * thesis['e_pos_total'][40]:.2f}e-3 m²</td>"
                f"<td>{thesis['growth_percent']:+.1f} %</td></tr></table>")

    # ------------------------------------------------------------------ controls
    def _build_controls(self) -> dict:
        import ipywidgets as w

        style = {"description_width": "100px"}
        controls = {
            "experiment": w.ToggleButtons(options=[(f"Exp. {k} ({TABLE_NAMES[k]})", k)
                                                   for k in EXPERIMENT_WEAK_ROBOT],
                                          value=self.experiment, style=style),
            "model": w.Dropdown(options=list(MODELS), value=self.model,
                                description="hose model", style=style,
                                tooltip="; ".join(f"{name}: {m.label}"
                                                  for name, m in MODELS.items()),
                                layout=w.Layout(width="300px")),
            "stiffness": w.FloatSlider(value=self.stiffness, min=0.0, max=200.0, step=5.0,
                                       description="Ks (N/m)", continuous_update=False,
                                       style=style),
            "weak_fmax": w.FloatSlider(value=self.weak_fmax, min=0.5, max=10.0, step=0.25,
                                       description="weak Fmax (N)", continuous_update=False,
                                       style=style),
            "speed": w.FloatSlider(value=self.speed, min=0.05, max=0.5, step=0.01,
                                   description="speed v (m/s)", continuous_update=False,
                                   style=style),
            "seed": w.BoundedIntText(value=self.seed, min=0, max=2**31 - 1,
                                     description="seed", style=style),
            "time": w.FloatSlider(value=self.sample_fraction, min=0.0, max=1.0, step=0.01,
                                  description="time (share)", continuous_update=True,
                                  style=style),
        }
        for name in ("experiment", "model", "stiffness", "weak_fmax", "speed", "seed"):
            controls[name].observe(lambda c, name=name: self.update(**{name: c["new"]}),
                                   names="value")
        controls["time"].observe(lambda c: self.show_time(c["new"]), names="value")
        return controls

    def _layout(self, controls, image, status):
        import ipywidgets as w

        left = w.VBox([controls["experiment"], controls["model"], controls["seed"]],
                      layout=w.Layout(width="400px"))
        right = w.VBox([controls["stiffness"], controls["weak_fmax"], controls["speed"],
                        controls["time"]])
        return w.VBox([w.HBox([left, right]), image, status])


__all__ = ["ConsensusExplorer"]
