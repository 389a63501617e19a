"""The tables of the ``ch2_proof_of_concept`` notebook: the settings in use, the sensitivity
studies of the §2.2.2 claims (leader noise and cable slack, the robots' strength, a
switched-off robot's resistance), and the rows of ``data/replication.csv`` for §2.2."""

from __future__ import annotations

import dataclasses

import pandas as pd

from hosekit.ch2.experiments import (
    THESIS_CLAIMS,
    LineFollowingRun,
    PathRun,
    claim_measures,
    link_effect,
    run_path_following,
    squeeze_states,
)
from hosekit.ch2.heuristics import PathFollowingParams
from hosekit.ch2.robots import CABLES, RobotParams
from hosekit.report import replication_row


def settings_table(groups: dict) -> pd.DataFrame:
    """One row per field of each settings dataclass in ``groups`` (name -> instance):
    columns group, field, value."""
    rows = []
    for name, settings in groups.items():
        if not dataclasses.is_dataclass(settings):
            raise ValueError(f"groups[{name!r}] must be a settings dataclass, got "
                             f"{type(settings).__name__}")
        rows += [{"group": name, "field": f.name, "value": getattr(settings, f.name)}
                 for f in dataclasses.fields(settings)]
    return pd.DataFrame(rows)


def cable_table(cables: dict | None = None) -> pd.DataFrame:
    """Stiffnesses and mass per length of the cable presets (default: both of §2.2)."""
    cables = CABLES if cables is None else cables
    return pd.DataFrame([{"cable": name, "E A (N)": cable.stretching_stiffness,
                          "E I (N m^2)": cable.bending_stiffness,
                          "mu (g/m)": cable.linear_density * 1e3}
                         for name, cable in cables.items()])


def _check_seeds(seeds) -> list[int]:
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    return seeds


def noise_sensitivity(params: PathFollowingParams, robot: RobotParams, seeds,
                      leader_noise_scales, slacks) -> pd.DataFrame:
    """Does the link propagate the leader's wanderings (Fig. 2.5)? The unlinked and linked runs
    with the leader's heading noise scaled by each of ``leader_noise_scales`` (the followers
    keep theirs) and each cable ``slack``: leader and follower mean and largest errors (m),
    averaged over ``seeds``, indexed by scale, slack and case."""
    rows = []
    for scale in leader_noise_scales:
        for slack in slacks:
            varied = dataclasses.replace(params, leader_noise_scale=scale, slack=slack)
            for seed in _check_seeds(seeds):
                for case in ("unlinked", "linked"):
                    run = run_path_following(case, varied, robot, seed=seed)
                    rows.append({"leader_noise_scale": scale, "slack": slack, "case": case,
                                 "leader_mean_error_m": run.errors[:, 0].mean(),
                                 "leader_max_error_m": run.errors[:, 0].max(),
                                 "follower_mean_error_m": run.errors[:, 1:].mean(),
                                 "follower_max_error_m": run.errors[:, 1:].max()})
    return pd.DataFrame(rows).groupby(["leader_noise_scale", "slack", "case"]).mean()


def robot_strength(params: PathFollowingParams, robots: dict, seeds) -> pd.DataFrame:
    """The link's effect (:func:`~hosekit.ch2.experiments.link_effect`, means over ``seeds``)
    for each robot model in ``robots`` (name -> :class:`RobotParams`)."""
    rows = []
    for name, robot in robots.items():
        effect = link_effect(params, robot, seeds=_check_seeds(seeds))
        rows.append({"robots": name, "drive_damping_N_s_per_m": robot.drive_damping,
                     "traction_N": robot.traction,
                     **{key: value[0] for key, value in effect.items()}})
    return pd.DataFrame(rows)


def off_resistance_sensitivity(params: PathFollowingParams, robot: RobotParams, resistances,
                               seeds) -> pd.DataFrame:
    """How catastrophic is a switched-off robot (Fig. 2.7)? The switched-off case with the
    rear robot resisting each of ``resistances`` (N), for each of ``seeds``: one row per run,
    its travel and the others' errors (m). Near the others' combined traction the outcome
    depends on the noise, so each seed is shown, not a mean."""
    rows = []
    for resistance in resistances:
        for seed in _check_seeds(seeds):
            run = run_path_following("switched_off", params,
                                     robot.replace(off_resistance=resistance), seed=seed)
            rows.append({"off_resistance_N": resistance, "seed": seed,
                         "switched_off_travel_m": run.travelled()[2],
                         "leader_mean_error_m": run.errors[:, 0].mean(),
                         "middle_mean_error_m": run.errors[:, 1].mean(),
                         "middle_final_error_m": run.errors[-1, 1]})
    return pd.DataFrame(rows)


def replication_rows(line_run: LineFollowingRun, runs_by_seed: list[dict[str, PathRun]],
                     weak_effect: dict[str, tuple], profile: str) -> list[dict]:
    """Rows of ``data/replication.csv`` for §2.2: the thesis's statements beside ours, from the
    line-following run, the path-following runs of every seed, and the link's effect with the
    weak robots (:func:`~hosekit.ch2.experiments.link_effect` of
    :data:`~hosekit.ch2.robots.WEAK_ROBOT` over the same seeds as ``runs_by_seed``)."""
    n_seeds = len(runs_by_seed)
    rows = [
        replication_row("fig_2_3", "middle_robot_state_sequence",
                        "stretching > advancing > shrinking > advancing (Fig. 2.3a-d)",
                        " > ".join(squeeze_states(line_run.state_sequence(1))), n_seeds=1,
                        profile=profile),
        replication_row("fig_2_3", "rear_robot_state_sequence",
                        "stretching > advancing > stretching > shrinking (Fig. 2.3a-f)",
                        " > ".join(squeeze_states(line_run.state_sequence(2))), n_seeds=1,
                        profile=profile),
    ]
    for name, (mean, low, high) in claim_measures(runs_by_seed).items():
        item, statement = THESIS_CLAIMS[name]
        rows.append(replication_row(item, name, statement, mean, low, high, n_seeds=n_seeds,
                                    profile=profile))
    weak = {"follower_ratio": ("follower_error_linked_over_unlinked_weak_robots",
                               "linked: the leader's wanderings are propagated to the other "
                               "robots (ratio > 1)"),
            "leader_ratio": ("leader_error_linked_over_unlinked_weak_robots",
                             "linked: the rear robots' inertia impedes the leader's course "
                             "corrections (ratio > 1)")}
    for key, (name, statement) in weak.items():
        rows.append(replication_row("fig_2_5", name,
                                    f"{statement}; our weak robots, ch2.robots.WEAK_ROBOT",
                                    *weak_effect[key], n_seeds=n_seeds, profile=profile))
    return rows
