"""Figures of thesis chapter 5, §5.1–5.7 (single robot): the experimental design, a hose
configuration, greedy test episodes, learning curves, the reward systems and the success,
failure and step-limit rates of the sweeps.

Every function returns ``(fig, ax)`` or ``(fig, axes)``; saving is
:func:`hosekit.report.savefig`. Rates are drawn in percent, with the confidence intervals of
:func:`hosekit.stats.summarise` as error bars.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from hosekit.ch5.single import ALGORITHM_LABELS
from hosekit.deploy.rewards import TERMINAL_REWARDS, inconclusive_reward
from hosekit.deploy.settings import STATE_MODEL_LABELS, TaskConfig
from hosekit.plotting import HOSE_COLOR, ROBOT_COLOR

OUTCOME_COLORS = {"success": "#2b8a3e", "failure": "#c92a2a", "inconclusive": "#1971c2"}
"""Green, red, blue as in the thesis's Figs. 5.4 and 5.10."""
def _top(summary, rate) -> float:
    """Upper y limit (percent): the largest upper bound plus a margin, at most 100."""
    values = summary[[rate, f"{rate}_high"]].to_numpy(dtype=float)
    largest = np.nanmax(values) if np.isfinite(values).any() else 1.0
    return float(min(100.0, 10 * np.ceil((100 * largest + 5) / 10)))


RATE_LABELS = {"success": "success (goal reached)", "failure": "failure",
               "inconclusive": "inconclusive (step limit)"}


# --- Figs. 5.5-5.6: the experimental design ---------------------------------------------------

def design_hierarchy_figure(tree: dict):
    """Fig. 5.5: the order in which the parameters are chosen (state definition, then
    discretisation step, then reward system), listing the values present in ``tree``
    (:func:`~hosekit.ch5.single.design_tree`)."""
    models = list(dict.fromkeys(STATE_MODEL_LABELS.get(name.split(" ")[0], name)
                                for name in tree))
    algorithms = list(dict.fromkeys(name.split("(")[-1].rstrip(")") for name in tree
                                    if "(" in name))
    cells = sorted({cell for branch in tree.values() for cell in branch})
    rewards = sorted({r for branch in tree.values() for rs in branch.values() for r in rs})
    models = [",  ".join(models[:3]) + (",\n" + ",  ".join(models[3:]) if models[3:] else "")
              + (f"\nlearnt with {';  '.join(algorithms)}" if algorithms else "")]
    levels = [("state definition", models), ("discretisation step Δs", cells),
              ("reward system (Table 5.1)", [str(r) for r in rewards])]
    fig, ax = plt.subplots(figsize=(7.0, 4.4))
    for k, (title, values) in enumerate(levels):
        y = 2 - k
        ax.add_patch(plt.Rectangle((0.05, y - 0.32), 0.9, 0.64, facecolor="#e7f0fa",
                                   edgecolor="0.2"))
        ax.text(0.5, y + 0.18, title, ha="center", va="center", fontsize=11,
                fontweight="bold")
        ax.text(0.5, y - 0.10, ",  ".join(values), ha="center", va="center", fontsize=8.5,
                wrap=True)
        if k < 2:
            ax.annotate("", xy=(0.5, y - 0.66), xytext=(0.5, y - 0.33),
                        arrowprops={"arrowstyle": "-|>", "color": "0.2"})
    ax.set_xlim(0, 1)
    ax.set_ylim(-0.45, 2.45)
    ax.axis("off")
    ax.set_title("Hierarchy of the experimental design (from the sweep's configurations)")
    return fig, ax


def design_tree_figure(tree: dict):
    """Fig. 5.6: the tree of parameter combinations run, root → state model (algorithm) →
    cell size → reward systems; every root-to-leaf path is one experiment."""
    leaves = [(model, cell, rewards) for model, branch in tree.items()
              for cell, rewards in branch.items()]
    n = max(len(leaves), 1)
    fig, ax = plt.subplots(figsize=(9, 0.55 * n + 1.5))
    y_leaf = {k: n - 1 - k for k in range(len(leaves))}
    root = (0.0, (n - 1) / 2)
    ax.text(*root, "experiment", ha="center", va="center",
            bbox={"boxstyle": "round", "facecolor": "#fff3bf"})
    k = 0
    for model, branch in tree.items():
        ys = [y_leaf[k + j] for j in range(len(branch))]
        model_xy = (1.3, float(np.mean(ys)))
        ax.plot([root[0] + 0.35, model_xy[0] - 0.5], [root[1], model_xy[1]], color="0.5",
                lw=0.8)
        ax.text(*model_xy, model, ha="center", va="center", fontsize=8.5,
                bbox={"boxstyle": "round", "facecolor": "#e7f0fa"})
        for cell, rewards in branch.items():
            cell_xy = (2.7, y_leaf[k])
            ax.plot([model_xy[0] + 0.55, cell_xy[0] - 0.3], [model_xy[1], cell_xy[1]],
                    color="0.5", lw=0.8)
            ax.text(*cell_xy, f"Δs = {cell}", ha="center", va="center", fontsize=8.5,
                    bbox={"boxstyle": "round", "facecolor": "#ebfbee"})
            ax.plot([cell_xy[0] + 0.35, 3.3], [cell_xy[1], cell_xy[1]], color="0.5", lw=0.8)
            ax.text(3.35, cell_xy[1], "rewards " + ", ".join(str(r) for r in rewards),
                    ha="left", va="center", fontsize=8.5)
            k += 1
    ax.set_xlim(-0.6, 6.2)
    ax.set_ylim(-0.8, n - 0.2)
    ax.axis("off")
    ax.set_title(f"Tree of the parameter combinations run ({sum(len(r) for *_, r in leaves)} "
                 "leaves)")
    return fig, ax


# --- Fig. 5.1 and Figs. 5.2-5.3: configurations and episodes ----------------------------------

def initial_configuration_figure(env):
    """Fig. 5.1: the environment's current configuration with Pri (the robot's initial
    position) and Pd (the goal) labelled."""
    fig, ax = plt.subplots(figsize=(5, 5))
    env.draw(ax, trajectory=False)
    ax.annotate("Pri", env.robot, xytext=(10, 10), textcoords="offset points", fontsize=12,
                color=ROBOT_COLOR, fontweight="bold")
    ax.annotate("Pd", env.goal, xytext=(10, -14), textcoords="offset points", fontsize=12,
                color="#2b8a3e", fontweight="bold")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"An initial configuration (Algorithm 5.1), {env.config.state_model}, "
                 f"Δs = {env.config.cell_size:g} m")
    return fig, ax


def _workspace(ax, config: TaskConfig, goal):
    half = 0.5 * config.workspace
    for t in np.linspace(-half, half, config.cells_per_side + 1):
        ax.axhline(t, color="0.85", lw=0.6)
        ax.axvline(t, color="0.85", lw=0.6)
    size = config.cell_size
    corner = (np.floor((np.asarray(goal) + half) / size) * size) - half
    ax.add_patch(plt.Rectangle(tuple(corner), size, size, color="#b2f2bb", alpha=0.8,
                               zorder=0, label="goal cell"))
    ax.plot(0, 0, "ks", ms=6, label="source")
    ax.plot(*goal, "*", color="#2b8a3e", ms=13, label="goal Pd")
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def episode_figure(episode: dict, config: TaskConfig, description: str = ""):
    """Fig. 5.2: a greedy test episode (:func:`~hosekit.ch5.single.greedy_episode`):
    the initial hose (solid), the final hose (dashed) and the robot's successive positions.
    ``description`` (state model, algorithm, the training run's seed and replicate) heads the
    title."""
    fig, ax = plt.subplots(figsize=(5, 5))
    _workspace(ax, config, episode["goal"])
    hoses, robots = episode["hoses"], episode["robots"]
    ax.plot(*hoses[0].T, color=HOSE_COLOR, lw=2.5, label="initial hose")
    ax.plot(*hoses[-1].T, "--", color=HOSE_COLOR, lw=1.5, label="final hose")
    ax.plot(*robots.T, "-o", color=ROBOT_COLOR, ms=5, lw=1.2, label="robot Pr")
    for k, xy in enumerate(robots):
        ax.annotate(str(k), xy, xytext=(4, 4), textcoords="offset points", fontsize=8)
    ax.legend(loc="lower left", fontsize=8)
    head = f"{description}\n" if description else ""
    ax.set_title(f"{head}Greedy test episode: {' → '.join(episode['actions'])} "
                 f"({episode['outcome']})", fontsize=9)
    return fig, ax


def hose_evolution_figure(episode: dict, config: TaskConfig, description: str = ""):
    """Fig. 5.3: the hose's evolution during an episode: the initial hose solid, every later
    hose dotted, arrows for the tip's motion; ``description`` as in :func:`episode_figure`."""
    fig, ax = plt.subplots(figsize=(5, 5))
    _workspace(ax, config, episode["goal"])
    hoses, robots = episode["hoses"], episode["robots"]
    shades = plt.cm.Blues(np.linspace(0.45, 0.95, len(hoses)))
    ax.plot(*hoses[0].T, color=HOSE_COLOR, lw=2.5, label="initial hose")
    for k in range(1, len(hoses)):
        ax.plot(*hoses[k].T, ":", color=shades[k], lw=1.8,
                label="later hoses" if k == 1 else None)
    for a, b in zip(robots[:-1], robots[1:], strict=True):
        ax.annotate("", xy=b, xytext=a, arrowprops={"arrowstyle": "-|>", "color": ROBOT_COLOR,
                                                    "lw": 1.5})
    ax.plot(*robots[0], "o", color=ROBOT_COLOR, ms=8, label="robot, start")
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title((f"{description}\n" if description else "")
                 + "Evolution of the hose during the episode", fontsize=10)
    return fig, ax


def episode_gif(episode: dict, config: TaskConfig, path, fps: float = 2.0):
    """Write the episode as an animated GIF (one frame per step) with imageio; return path."""
    import imageio.v2 as imageio
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    frames = []
    for k in range(len(episode["hoses"])):
        fig = Figure(figsize=(4, 4), dpi=80)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        _workspace(ax, config, episode["goal"])
        ax.plot(*episode["hoses"][0].T, color="0.7", lw=1.2)
        ax.plot(*episode["hoses"][k].T, color=HOSE_COLOR, lw=2.5)
        ax.plot(*episode["robots"][: k + 1].T, ":", color=ROBOT_COLOR, lw=1)
        ax.plot(*episode["robots"][k], "o", color=ROBOT_COLOR, ms=9)
        ax.set_title(f"step {k}" + (f": {episode['actions'][k - 1]}" if k else ""), fontsize=9)
        canvas.draw()
        frames.append(np.asarray(canvas.buffer_rgba())[:, :, :3].copy())
    frames += [frames[-1]] * 2  # linger on the last frame
    imageio.mimsave(path, frames, duration=1000.0 / fps, loop=0)
    return path


# --- Figs. 5.4, 5.10: learning curves ---------------------------------------------------------

def learning_curve_figure(curves, title: str):
    """Figs. 5.4 and 5.10: greedy test rates (success green, failure red, inconclusive blue)
    against training episodes, mean over seeds with the range of seeds shaded."""
    fig, ax = plt.subplots(figsize=(7, 3.8))
    for rate, color in OUTCOME_COLORS.items():
        table = curves.groupby("episodes")[rate].agg(["mean", "min", "max"])
        ax.plot(table.index, 100 * table["mean"], color=color, lw=1.8, label=RATE_LABELS[rate])
        ax.fill_between(table.index, 100 * table["min"], 100 * table["max"], color=color,
                        alpha=0.15, lw=0)
    n_seeds = curves["replicate"].nunique()
    ax.set_xlabel("training episodes")
    ax.set_ylabel("greedy test episodes (%)")
    ax.set_ylim(0, 100)
    ax.set_title(f"{title} (mean of {n_seeds} seeds, band: range)", fontsize=10)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=3)
    return fig, ax


# --- Fig. 5.7: the reward systems -------------------------------------------------------------

def reward_distance_figure(codes=(30, 40, 60, 70, 80, 90), max_distance_cm: float = 200.0):
    """Fig. 5.7: the reward of an inconclusive state against the distance d(pr, pg) (cm) for
    the reward systems whose inconclusive reward depends on it, for each value of (i, c); the
    terminal rewards of Table 5.1 as dotted lines."""
    d = np.linspace(0.0, max_distance_cm, 201)
    fig, axes = plt.subplots(2, 3, figsize=(11, 6), sharex=True)
    for ax, code in zip(axes.flat, codes, strict=True):
        for (i, c), style in {(0, 0): "-", (1, 0): "--", (0, 1): "-.", (1, 1): ":"}.items():
            ax.plot(d, [inconclusive_reward(code, x, i, c) for x in d], style, color="0.15",
                    lw=1.5, label=f"i={i}, c={c}")
        goal, fail = TERMINAL_REWARDS[code]
        ax.set_title(f"reward system {code}\n(goal {goal:g}, failure {fail:g})", fontsize=9)
        ax.set_xlabel("distance d(pr, pg) (cm)")
        ax.set_ylabel("reward, inconclusive state")
    axes.flat[0].legend(fontsize=8)
    fig.tight_layout()
    return fig, axes


# --- Figs. 5.8-5.9, 5.11-5.13: rates by reward system ----------------------------------------

def _series_label(row) -> str:
    return f"{STATE_MODEL_LABELS[row['state_model']]}, Δs = {row['cell_size']:g} m"


def rates_by_reward_figure(summary, rate: str, series=("state_model", "cell_size"),
                           title: str = "", algorithm: str | None = None):
    """Grouped bars: ``rate`` (percent) of each reward system, one bar per ``series`` value
    (a combination of state model and cell size), with CI error bars over seeds; a bar a series
    did not run is marked "not run" (never drawn as a zero)."""
    groups = list(summary.groupby(list(series), sort=False))
    rewards = sorted(summary["reward_code"].unique())
    width = 0.8 / max(len(groups), 1)
    fig, ax = plt.subplots(figsize=(9, 3.8))
    x = np.arange(len(rewards))
    for k, (_, group) in enumerate(groups):
        first = group.iloc[0]
        group = group.set_index("reward_code").reindex(rewards)
        mean = 100 * group[rate].to_numpy(dtype=float)
        low = 100 * group[f"{rate}_low"].to_numpy(dtype=float)
        high = 100 * group[f"{rate}_high"].to_numpy(dtype=float)
        errors = np.vstack([np.nan_to_num(mean - low), np.nan_to_num(high - mean)])
        positions = x + (k - (len(groups) - 1) / 2) * width
        ax.bar(positions, mean, width, yerr=errors, capsize=2, label=_series_label(first),
               error_kw={"lw": 0.8})
        mark_not_run(ax, positions[~np.isfinite(mean)])
    ax.set_xticks(x, [str(r) for r in rewards])
    ax.set_xlabel("reward system (Table 5.1)")
    ax.set_ylabel(f"{RATE_LABELS[rate]} (%)")
    ax.set_ylim(0, _top(summary, rate))
    what = _what(summary, algorithm)
    ax.set_title((title + " " if title else "") + f"({what}; 95 % CI)" if what else
                 (title + " " if title else "") + "(95 % CI over seeds)", fontsize=10)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return fig, ax


# --- Figs. 5.14-5.19: summaries ---------------------------------------------------------------

def _what(summary, algorithm: str | None) -> str:
    """``"Q-learning, 5 seeds"``: the algorithm (the ``algorithm`` column, else the argument)
    and the number of seeds per configuration of ``summary``."""
    names = sorted(summary["algorithm"].unique()) if "algorithm" in summary else \
        ([algorithm] if algorithm else [])
    parts = [", ".join(ALGORITHM_LABELS.get(a, a) for a in names)] if names else []
    seeds = summary["n_seeds"].dropna().astype(int) if "n_seeds" in summary else []
    if len(seeds):
        low, high = int(min(seeds)), int(max(seeds))
        parts.append(f"{low} seeds" if low == high else f"{low}-{high} seeds")
    return ", ".join(parts)


def mark_not_run(ax, positions, label: str = "not run") -> None:
    """Write ``label`` upright at the foot of each x position that has no value, so that a
    missing bar never reads as a zero."""
    for x in positions:
        ax.text(x, 0.01, label, rotation=90, ha="center", va="bottom", fontsize=6.5,
                color="0.4", transform=ax.get_xaxis_transform())


def _dodged_points(ax, categories, groups, rate: str, labels, colours=None, markers="osD^v<>p"):
    """One marker with its CI per category and group, groups side by side (a categorical axis:
    no line joins two categories). ``groups`` is a list of frames indexed by category; a
    category a group did not run is left empty."""
    x = np.arange(len(categories))
    spread = 0.6 / max(len(groups), 1)
    for k, (group, label) in enumerate(zip(groups, labels, strict=True)):
        group = group.reindex(categories)
        mean = 100 * group[rate].to_numpy(dtype=float)
        low = 100 * group[f"{rate}_low"].to_numpy(dtype=float)
        high = 100 * group[f"{rate}_high"].to_numpy(dtype=float)
        ran = np.isfinite(mean)
        offset = (k - (len(groups) - 1) / 2) * spread
        ax.errorbar(x[ran] + offset, mean[ran],
                    yerr=[np.nan_to_num(mean - low)[ran], np.nan_to_num(high - mean)[ran]],
                    fmt=markers[k % len(markers)], ls="none", capsize=2, ms=5, lw=1,
                    color=None if colours is None else colours[k], label=label)
    return x


def summary_by_reward_figure(summary, rate: str, algorithm: str | None = None):
    """Figs. 5.14–5.16: ``rate`` (percent, 95 % CI over seeds) for each reward system, one
    marker per state model and cell size. Reward systems are categories: markers, never lines
    joining them; a series shows only the reward systems it ran, and the axis only those some
    series ran."""
    rewards = sorted(summary["reward_code"].unique())
    series = list(summary.groupby(["state_model", "cell_size"], sort=False))
    fig, ax = plt.subplots(figsize=(8.5, 4))
    x = _dodged_points(ax, rewards, [g.set_index("reward_code") for _, g in series], rate,
                       [_series_label(g.iloc[0]) for _, g in series])
    ax.set_xticks(x, [str(r) for r in rewards])
    ax.set_xlim(-0.5, len(rewards) - 0.5)
    ax.set_xlabel("reward system (Table 5.1; only the systems that ran)")
    ax.set_ylabel(f"{RATE_LABELS[rate]} (%)")
    ax.set_ylim(0, _top(summary, rate))
    what = _what(summary, algorithm)
    ax.set_title(f"{RATE_LABELS[rate].capitalize()} by reward system"
                 + (f" ({what}; 95 % CI)" if what else " (95 % CI over seeds)"), fontsize=10)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), title="state, cell",
              title_fontsize=8)
    fig.tight_layout()
    return fig, ax


def summary_by_state_figure(summary, rate: str, algorithm: str | None = None):
    """Figs. 5.17–5.19: ``rate`` (percent, mean over seeds) as a heat map, one row per reward
    system and one column per state model and cell size, each cell annotated with its mean and
    its 95 % interval over seeds; a combination that did not run is left blank ("not run")."""
    import pandas as pd
    import seaborn as sns

    combos = summary[["state_model", "cell_size"]].drop_duplicates()
    combos = combos.sort_values(["cell_size", "state_model"], ascending=[False, True])
    columns = [f"{m}, {c:g} m" for m, c in zip(combos["state_model"], combos["cell_size"],
                                                strict=True)]
    codes = sorted(summary["reward_code"].unique())
    values = pd.DataFrame(np.nan, index=codes, columns=columns)
    notes = pd.DataFrame("not run", index=codes, columns=columns)
    for _, row in summary.iterrows():
        column = f"{row.state_model}, {row.cell_size:g} m"
        mean = 100 * row[rate]
        values.loc[row.reward_code, column] = mean
        low, high = 100 * row[f"{rate}_low"], 100 * row[f"{rate}_high"]
        notes.loc[row.reward_code, column] = \
            f"{mean:.0f}\n[{max(low, 0):.0f}, {min(high, 100):.0f}]"
    fig, ax = plt.subplots(figsize=(1.3 * len(columns) + 3.0, 0.55 * len(codes) + 1.8))
    sns.heatmap(values, ax=ax, annot=notes.to_numpy(), fmt="", cmap="viridis", vmin=0,
                vmax=max(1.0, float(np.nanmax(values.to_numpy()))), linewidths=0.5,
                linecolor="white", annot_kws={"fontsize": 7.5},
                cbar_kws={"label": f"{RATE_LABELS[rate]} (%)"})
    for r, c in zip(*np.nonzero(np.isnan(values.to_numpy())), strict=True):
        ax.text(c + 0.5, r + 0.5, "not run", ha="center", va="center", fontsize=7, color="0.4")
    ax.set_facecolor("0.93")
    ax.set_xlabel("state model and discretisation step")
    ax.set_ylabel("reward system (Table 5.1)")
    ax.tick_params(axis="y", rotation=0)
    ax.grid(False)
    what = _what(summary, algorithm)
    ax.set_title(f"{RATE_LABELS[rate].capitalize()} by state definition and reward"
                 + (f" ({what}; mean [95 % CI] over seeds)" if what
                    else " (mean [95 % CI] over seeds)"), fontsize=10)
    fig.tight_layout()
    return fig, ax


def table_5_3_figure(table):
    """Table 5.3 drawn: success, failure and inconclusive rates of ours (with CI) beside the
    thesis's, per state model and algorithm."""
    fig, ax = plt.subplots(figsize=(7, 3.6))
    x = np.arange(len(table))
    width = 0.13
    for k, rate in enumerate(("success", "failure", "inconclusive")):
        mean = 100 * table[rate].to_numpy()
        errors = np.vstack([np.nan_to_num(mean - 100 * table[f"{rate}_low"].to_numpy()),
                            np.nan_to_num(100 * table[f"{rate}_high"].to_numpy() - mean)])
        offset = (2 * k - 2.5) * width
        ax.bar(x + offset, mean, width, yerr=errors, capsize=2, color=OUTCOME_COLORS[rate],
               label=f"{rate}, ours")
        ax.bar(x + offset + width, 100 * table[f"thesis_{rate}"].to_numpy(), width,
               color=OUTCOME_COLORS[rate], alpha=0.35, hatch="//", label=f"{rate}, thesis")
    ax.set_xticks(x, [f"{m}\n{ALGORITHM_LABELS.get(a, a)}"
                      for m, a in zip(table["state_model"], table["algorithm"], strict=True)])
    ax.set_ylabel("validation episodes (%)")
    ax.set_ylim(0, 110)
    ax.legend(fontsize=7, ncol=3)
    ax.set_title("Table 5.3: ours (solid, 95 % CI) beside the thesis (hatched)", fontsize=10)
    return fig, ax


def sensitivity_figure(summary):
    """Validation success and the share of episodes ending in an infeasible move against the
    robot's force limit, one line per Young's modulus of the hose (our study)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for modulus, rows in summary.groupby("youngs_modulus"):
        rows = rows.sort_values("robot_max_force")
        label = f"E = {modulus / 1e6:g} MPa"
        for ax, column in zip(axes, ("success", "infeasible"), strict=True):
            values = 100 * rows[column].to_numpy()
            low = 100 * rows[f"{column}_low"].to_numpy()
            high = 100 * rows[f"{column}_high"].to_numpy()
            ax.errorbar(rows["robot_max_force"], values,
                        yerr=[np.nan_to_num(values - low), np.nan_to_num(high - values)],
                        marker="o", capsize=3, label=label)
    for ax, title in zip(axes, ("success", "episodes ending in an infeasible move"),
                         strict=True):
        ax.set_xscale("log")
        ax.set_xlabel("robot force limit (N)")
        ax.set_ylabel(f"{title} (%)")
        ax.set_ylim(0, 100)
        ax.legend()
    axes[0].set_title("TRQ-learning, X(1), reward 10, 0.5 m cells")
    axes[1].set_title("why episodes fail")
    fig.tight_layout()
    return fig, axes


HARNESS_COLORS = {"success": "#2a9d8f", "failure": "#e76f51", "inconclusive": "#e9c46a",
                  "off_model": "#8d99ae"}
"""Colours of the outcome classes in :func:`harness_figure`."""


def harness_figure(table, label_of, title: str):
    """The outcome split of every run of a harness table (one group of bars per row label,
    one stacked bar per harness: success, failure, inconclusive, off_model; means over seeds,
    the success interval as an error bar). ``label_of(row)`` names a configuration."""
    from hosekit.experiment.harness import HARNESSES

    groups = list(dict.fromkeys(label_of(row) for _, row in table.iterrows()))
    width = 0.8 / len(HARNESSES)
    fig, ax = plt.subplots(figsize=(max(6.0, 1.6 * len(groups)), 4.2))
    for k, name in enumerate(HARNESSES):
        part = table[table["harness"] == name]
        x = np.array([groups.index(label_of(row)) for _, row in part.iterrows()]) \
            + (k - (len(HARNESSES) - 1) / 2) * width
        bottom = np.zeros(len(part))
        for outcome, colour in HARNESS_COLORS.items():
            values = part[outcome].to_numpy()
            ax.bar(x, values, width * 0.92, bottom=bottom, color=colour,
                   label=outcome.replace("_", " ") if k == 0 else None,
                   edgecolor="white", linewidth=0.5)
            bottom += values
        ax.errorbar(x, part["success"], yerr=[part["success"] - part["success_low"],
                                              part["success_high"] - part["success"]],
                    fmt="none", ecolor="black", elinewidth=0.8, capsize=2)
        for xi in x:
            ax.text(xi, 1.01, name[0].upper(), ha="center", va="bottom", fontsize=7)
    ax.set_xticks(range(len(groups)))
    ax.set_xticklabels(groups, rotation=30, ha="right", fontsize=8)
    ax.set_ylim(0, 1.08)
    ax.set_ylabel("share of test episodes")
    ax.set_title(f"{title}\nS = simulator, M = model, H = hybrid harness", fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    fig.tight_layout()
    return fig, ax
