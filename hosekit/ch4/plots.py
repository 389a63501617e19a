"""Figures of thesis chapter 4: the block diagrams of Figs. 4.1-4.3, drawn by code, and the
plots of the measured comparison of §4.7 (:mod:`hosekit.ch4.comparison`).

Every function returns ``(fig, ax)`` or ``(fig, axes)``; saving is left to
:func:`hosekit.report.savefig`.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

from hosekit.ch4.comparison import LABELS, ComparisonResult
from hosekit.stats import mean_ci

COLORS = {"q_learning": "tab:blue", "dyna_q": "tab:orange", "trq": "tab:green"}
STYLES = {"q_learning": "-", "dyna_q": "-", "trq": "--"}
"""TRQ is dashed: on a deterministic task its learning curves lie exactly on Q-learning's."""
_FILL = {"learn": "#dbe9f6", "world": "#f2f2f2", "model": "#e3f1df", "switch": "#fdf0d5",
         "plan": "#fbe0d8"}


# ---- block diagrams (Figs. 4.1-4.3) ------------------------------------------------------
def _box(ax, center, text, kind, width=1.9, height=1.0):
    x, y = center
    ax.add_patch(FancyBboxPatch((x - width / 2, y - height / 2), width, height,
                                boxstyle="round,pad=0.05,rounding_size=0.12",
                                facecolor=_FILL[kind], edgecolor="0.2", linewidth=1.2))
    ax.text(x, y, text, ha="center", va="center", fontsize=8.5, wrap=True)
    return {"l": (x - width / 2, y), "r": (x + width / 2, y), "t": (x, y + height / 2),
            "b": (x, y - height / 2)}


def _arrow(ax, start, end, label="", rad=0.0, label_at=None, dashed=False):
    """An arrow from ``start`` to ``end``; ``label`` at ``label_at`` (default: the midpoint)."""
    ax.add_patch(FancyArrowPatch(start, end, arrowstyle="-|>", mutation_scale=12,
                                 connectionstyle=f"arc3,rad={rad}", color="0.15",
                                 linewidth=1.1, linestyle="--" if dashed else "-"))
    if label:
        if label_at is None:
            label_at = ((start[0] + end[0]) / 2, (start[1] + end[1]) / 2 + 0.2)
        ax.text(*label_at, label, ha="center", va="center", fontsize=8, style="italic",
                bbox={"facecolor": "white", "edgecolor": "none", "pad": 0.5})


def _canvas(title, height=4.6):
    fig, ax = plt.subplots(figsize=(11, height))
    ax.set_xlim(0, 13)
    ax.set_ylim(0, 6)
    ax.set_axis_off()
    ax.set_title(title, fontsize=11)
    return fig, ax


def _real_branch(ax, y):
    """Actuators -> real system / simulator -> sensors, left to right at height ``y``."""
    act = _box(ax, (4.6, y), "actuators\n(robot command)", "world")
    sim = _box(ax, (7.2, y), "real system or\nsimulation (GEDS)", "world", width=2.1)
    sen = _box(ax, (9.8, y), "sensors and\nstate encoding", "world")
    _arrow(ax, act["r"], sim["l"])
    _arrow(ax, sim["r"], sen["l"])
    return act, sen


def block_diagram(algorithm: str):
    """The block diagram of one state transition of ``algorithm`` (Figs. 4.1, 4.2, 4.3).

    ``algorithm`` is "trq" (Fig. 4.1), "q_learning" (Fig. 4.2) or "dyna_q" (Fig. 4.3).
    Read from left to right, as in thesis §4.7.
    """
    if algorithm == "q_learning":
        fig, ax = _canvas("Fig. 4.2 - Q-learning: every transition calls the system", 3.6)
        learn = _box(ax, (1.6, 3.6), "action-value\nlearning Q(s,a)\neq. (4.3)", "learn",
                     height=1.3)
        act, sen = _real_branch(ax, 3.6)
        _arrow(ax, learn["r"], act["l"], "a")
        _arrow(ax, sen["b"], learn["b"], "s', r", rad=-0.3, label_at=(5.7, 1.75))
        ax.set_ylim(1.2, 5.0)
    elif algorithm == "trq":
        fig, ax = _canvas("Fig. 4.1 - TRQ-learning: the switch reads T(s,a), R(s,a) when known")
        learn = _box(ax, (1.3, 3.0), "action-value\nlearning Q(s,a)\neq. (4.4)", "learn",
                     width=1.8, height=1.3)
        switch = _box(ax, (3.6, 3.0), "switch:\nT(s,a) known?", "switch", width=1.5)
        model = _box(ax, (7.2, 5.0), "model (look-up):\ns' = T(s,a), r = R(s,a)", "model",
                     width=3.0)
        act, sen = _real_branch(ax, 1.2)
        build = _box(ax, (11.9, 3.1), "model building:\nT(s,a) <- s'\nR(s,a) <- r", "model",
                     width=1.8, height=1.3)
        _arrow(ax, learn["r"], switch["l"], "s, a", label_at=(2.42, 3.35))
        _arrow(ax, switch["t"], (5.7, 4.8), "yes", rad=-0.2, label_at=(4.3, 4.35))
        _arrow(ax, (5.7, 5.25), learn["t"], "s', r from the tables\n(no system call)", rad=0.25,
               label_at=(2.6, 5.2))
        _arrow(ax, switch["b"], act["l"], "no", rad=0.2, label_at=(3.3, 1.8))
        _arrow(ax, sen["r"], build["b"], "s', r", rad=0.25, label_at=(11.6, 1.6))
        _arrow(ax, build["t"], model["r"], "store", rad=0.25, label_at=(10.6, 4.95))
        _arrow(ax, sen["b"], learn["b"], "s', r", rad=-0.25, label_at=(5.6, 0.25))
        ax.set_ylim(-0.2, 6)
    elif algorithm == "dyna_q":
        fig, ax = _canvas("Fig. 4.3 - Dyna-Q: every transition calls the system, "
                          "then N planning updates")
        learn = _box(ax, (1.6, 3.0), "action-value\nlearning Q(s,a)\neq. (4.3)", "learn",
                     height=1.3)
        act, sen = _real_branch(ax, 3.0)
        build = _box(ax, (9.8, 5.0), "model building:\nModel(s,a) <- s', r", "model",
                     width=2.3)
        model = _box(ax, (12.1, 3.0), "model\nModel(s,a)", "model", width=1.5)
        plan = _box(ax, (9.8, 0.9), "planner: N updates on\nrandom seen (s,a)", "plan",
                    width=2.6)
        _arrow(ax, learn["r"], act["l"], "a")
        _arrow(ax, sen["t"], build["b"], "s', r", label_at=(10.15, 4.0))
        _arrow(ax, build["r"], model["t"], "store", rad=-0.3, label_at=(11.95, 4.75))
        _arrow(ax, (plan["r"][0], plan["r"][1] + 0.25), model["b"], "query (s, a)", rad=0.3,
               label_at=(12.35, 1.35), dashed=True)
        _arrow(ax, (model["b"][0] - 0.4, model["b"][1]), (plan["r"][0], plan["r"][1] - 0.25),
               "s', r", rad=0.3, label_at=(11.35, 1.95))
        _arrow(ax, plan["l"], learn["b"], "N simulated updates", rad=-0.2, label_at=(4.6, 0.6))
        _arrow(ax, sen["b"], (learn["r"][0], learn["r"][1] - 0.4), "s', r", rad=-0.25,
               label_at=(6.0, 2.1))
    else:
        raise ValueError(f"algorithm must be 'q_learning', 'dyna_q' or 'trq', got {algorithm!r}")
    return fig, ax


# ---- measured comparison ---------------------------------------------------------------
def _band(ax, x, frame, color, label, linestyle="-"):
    """Mean line and 95 % Student-t band (:func:`hosekit.stats.mean_ci`) over the columns
    (seeds) of ``frame`` (rows: x)."""
    values = frame.to_numpy(dtype=float)
    mean, low, high = np.array([mean_ci(row) for row in values]).reshape(-1, 3).T
    ax.plot(x, mean, color=color, label=label, linewidth=1.6, linestyle=linestyle)
    if np.sum(~np.isnan(values), axis=1).max() > 1:
        ax.fill_between(x, low, high, color=color, alpha=0.2, linewidth=0)


def plot_test_curves(result: ComparisonResult, x: str = "episode", ax=None, ylim=None,
                     legend: bool = True):
    """Greedy test return (mean over test states) against training episodes, cumulative
    training wall time (``x="cum_wall_time_s"``) or simulator steps (``"cum_env_steps"``);
    mean and 95 % CI over seeds; logarithmic x axis (the evaluation before training is off
    the axis). ``legend=False`` leaves the legend to the caller (one for a grid of panels,
    outside the data: see :func:`figure_legend`)."""
    labels = {"episode": "training episodes", "cum_wall_time_s": "training wall time [s]",
              "cum_env_steps": "simulator steps (cumulative)"}
    if x not in labels:
        raise ValueError(f"x must be one of {sorted(labels)}, got {x!r}")
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(6, 4))
    curves = result.curves
    for algorithm in result.config.algorithms:
        part = curves[curves["algorithm"] == algorithm]
        y = part.pivot(index="episode", columns="seed", values="test_return")
        xs = part.pivot(index="episode", columns="seed", values=x).mean(axis=1).to_numpy()
        _band(ax, xs, y, COLORS[algorithm], LABELS[algorithm], STYLES[algorithm])
    optimal = curves.groupby("seed")["optimal_test_return"].first().mean()
    ax.axhline(optimal, color="0.3", linestyle=":", label="optimal policy (value iteration)")
    ax.set_xlabel(labels[x])
    ax.set_ylabel("greedy test return per episode")
    ax.set_xscale("log")
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(fontsize=8)
    return fig, ax


def figure_legend(fig, ax) -> None:
    """One legend for the whole figure, from ``ax``'s curves, centred below the panels."""
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=9,
               frameon=False)
    fig.tight_layout(rect=(0, 0.08, 1, 1))


def _per_episode(result, algorithm, column, window):
    episodes = result.episodes
    part = episodes[episodes["algorithm"] == algorithm]
    table = part.pivot(index="episode", columns="seed", values=column).astype(float)
    return table.rolling(window, min_periods=1).mean()


def plot_work_per_episode(result: ComparisonResult, window: int = 20):
    """(a) simulator steps per training episode, (b) Q-table updates per episode (real,
    cached and planned); rolling mean over ``window`` episodes, 95 % CI over seeds."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for algorithm in result.config.algorithms:
        calls = _per_episode(result, algorithm, "env_steps", window)
        _band(axes[0], calls.index.to_numpy(), calls, COLORS[algorithm], LABELS[algorithm],
              STYLES[algorithm])
        episodes = result.episodes[result.episodes["algorithm"] == algorithm].copy()
        episodes["updates"] = episodes["length"] + episodes["planning_updates"]
        result_updates = episodes.pivot(index="episode", columns="seed", values="updates")
        result_updates = result_updates.astype(float).rolling(window, min_periods=1).mean()
        _band(axes[1], result_updates.index.to_numpy(), result_updates, COLORS[algorithm],
              LABELS[algorithm], STYLES[algorithm])
    axes[0].set_ylabel("simulator steps per episode")
    axes[1].set_ylabel("Q-table updates per episode")
    for ax, tag in zip(axes, "ab", strict=True):
        ax.set_xlabel("training episode")
        ax.set_yscale("symlog", linthresh=1)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"({tag}) rolling mean over {window} episodes", fontsize=9)
    return fig, axes


def plot_cache_fraction(results: dict, window: int = 20):
    """Fraction of TRQ-learning steps served by the T, R tables per training episode, for each
    task in ``results`` (task label -> :class:`ComparisonResult`); 95 % CI over seeds."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for (label, result), color in zip(results.items(), ["tab:green", "tab:purple"],
                                      strict=False):
        episodes = result.episodes[result.episodes["algorithm"] == "trq"].copy()
        episodes["fraction"] = episodes["cache_hits"] / episodes["length"].clip(lower=1)
        table = episodes.pivot(index="episode", columns="seed", values="fraction")
        table = table.astype(float).rolling(window, min_periods=1).mean()
        _band(ax, table.index.to_numpy(), table, color, label)
    ax.set_xscale("log")
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("training episode")
    ax.set_ylabel("fraction of steps served by the cache")
    ax.set_title(f"TRQ-learning (rolling mean over {window} episodes)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig, ax


def plot_value_functions(result: ComparisonResult, shape=(4, 12), hidden=(), seed: int = 0):
    """V*(s) = max_a Q*(s, a) by value iteration beside max_a Q(s, a) learned by each algorithm
    (run ``seed``) and the largest error over seeds, as grids of ``shape`` (row-major states).
    States in ``hidden`` (never acted in: cliff cells, terminal goal) are greyed out."""
    v_star = result.optimal_q.max(axis=1)
    algorithms = result.config.algorithms
    rows = len(algorithms) + 1
    fig, axes = plt.subplots(rows, 2, figsize=(12, 1.5 * rows + 0.6), squeeze=False,
                             layout="constrained")
    mask = np.zeros(v_star.size, dtype=bool)
    mask[list(hidden)] = True
    low, high = float(v_star[~mask].min()), float(v_star[~mask].max())
    worst = {algorithm: np.max([np.abs(q.max(axis=1) - v_star)
                                for (a, _), q in result.q_tables.items() if a == algorithm],
                               axis=0) for algorithm in algorithms}
    top_error = max(1e-6, max(float(e[~mask].max()) for e in worst.values()))
    panels = [("V*(s) by value iteration", v_star, None)]
    panels += [(f"{LABELS[a]}: max_a Q(s,a) learned, seed {seed}",
                result.q_tables[(a, seed)].max(axis=1), worst[a]) for a in algorithms]
    for row, (title, values, errors) in enumerate(panels):
        left = axes[row, 0].imshow(np.ma.masked_array(values, mask).reshape(shape),
                                   cmap="viridis", vmin=low, vmax=high)
        axes[row, 0].set_title(title, fontsize=9)
        if errors is None:
            axes[row, 1].set_axis_off()
            axes[row, 1].text(0.0, 0.5, f"{v_star.size} states, row-major on the grid; grey: "
                              f"never acted in\n(cliff, terminal goal); gamma = "
                              f"{result.config.settings.gamma}", fontsize=9,
                              transform=axes[row, 1].transAxes)
            continue
        right = axes[row, 1].imshow(np.ma.masked_array(errors, mask).reshape(shape),
                                    cmap="magma", vmin=0, vmax=top_error)
        axes[row, 1].set_title(f"|max_a Q - V*|, worst of {result.config.n_seeds} seeds "
                               f"(largest {float(errors[~mask].max()):.3g})", fontsize=9)
    fig.colorbar(left, ax=axes[:, 0], location="left", fraction=0.03,
                 label="value [reward units]")
    fig.colorbar(right, ax=axes[1:, 1], fraction=0.03, label="error [reward units]")
    for ax in axes.flat:
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_facecolor("0.8")
    return fig, axes
