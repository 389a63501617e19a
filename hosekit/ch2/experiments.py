"""The proof-of-concept experiments of thesis §2.2, reproduced in simulation on the GEDS hose.

Three holonomic robots (:mod:`hosekit.ch2.robots`) hold a cable at its two ends and its middle:

- §2.2.1 *following a line* (Figs. 2.2–2.3): a stiff electrical cable; the leader drives along a
  straight line, each trailing robot takes the leader's heading and sets its speed from the state
  of the cable segment ahead of it (:mod:`hosekit.ch2.heuristics`); :func:`run_line_following`;
- §2.2.2 *following a path* (Figs. 2.4–2.7): an almost weightless, almost inextensible cable;
  each robot runs a PID controller unaware of the cable, quantised to three speeds; the team runs
  unlinked, linked, with the rear robot slowed, and with the rear robot switched off
  (:func:`run_path_following`) along :func:`s_curve`, our choice of the thesis's path.

Then the tables over seeds and the thesis's claims as measured quantities (:func:`claim_measures`,
:data:`THESIS_CLAIMS`, :func:`link_effect`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from hosekit import bspline, validate
from hosekit.ch2.heuristics import (
    LineFollowingParams,
    PathController,
    PathFollowingParams,
    follower_speed,
    segment_box,
    segment_state,
)
from hosekit.ch2.robots import (
    ELECTRICAL_CABLE,
    LIGHT_CABLE,
    LIGHT_SOLVER,
    WEAK_ROBOT,
    RobotParams,
    Team,
    bulged_centerline,
)
from hosekit.control.path import Path
from hosekit.geds import HoseParams, SolverParams
from hosekit.stats import mean_ci
from hosekit.sweeps import job_streams

CASES = ("unlinked", "linked", "slowed", "switched_off")
"""The four path-following experiments of §2.2.2.3 (Figs. 2.4, 2.5, 2.6, 2.7)."""

ROBOT_NAMES = ("leader", "middle", "rear")
"""Robots 0, 1, 2 of a run (R1, R2, R3 in the figures)."""


def s_curve(start_straight: float = 1.0, radius: float = 0.6, middle: float = 0.4,
            end_straight: float = 0.6) -> Path:
    """The 'predefined path' of §2.2.2, which the thesis does not give (our choice; fits a
    3 x 2 m field): straight along +x, a left quarter turn, a straight, a right quarter turn, a
    straight, lengths and radius in m, as exact arcs and straights (``s`` is the arc length).
    """
    for name, value in (("start_straight", start_straight), ("radius", radius),
                        ("middle", middle), ("end_straight", end_straight)):
        validate.positive(name, value, "m")
    quarter = radius * math.pi / 2
    return Path([(start_straight, 0.0), (quarter, 1.0 / radius), (middle, 0.0),
                 (quarter, -1.0 / radius), (end_straight, 0.0)])


@dataclass
class LineFollowingRun:
    """A recorded line-following run (§2.2.1.3, Fig. 2.3). Robot 0 is the leader."""

    times: np.ndarray
    """Control instants, s, ``(k,)``."""
    positions: np.ndarray
    """Robot positions, m, ``(k, 3, 2)``; robot 0 leads, 1 is the middle, 2 the rear."""
    ratios: np.ndarray
    """Box ratio of the segment ahead of robots 1 and 2, ``(k, 2)``."""
    states: np.ndarray
    """States of robots 1 and 2 (strings of :data:`hosekit.ch2.heuristics.STATES`), ``(k, 2)``."""
    control_points: np.ndarray
    """Hose control points, m, ``(k, n, 2)``."""
    knots: np.ndarray
    """The hose's knot vector (to evaluate the snapshots)."""
    robot_knots: np.ndarray
    """Rest arc lengths of robots 0, 1, 2 on the hose, m."""
    heading: float
    """The line's (leader's) direction, rad."""
    params: LineFollowingParams
    """The heuristic's parameters."""

    def segment(self, k: int, follower: int, n_points: int = 60) -> np.ndarray:
        """Polyline of the segment ahead of ``follower`` (1 or 2) at snapshot ``k``."""
        u = np.linspace(self.robot_knots[follower], self.robot_knots[follower - 1], n_points)
        return bspline.evaluate(self.knots, self.control_points[k], np.sort(u))

    def state_sequence(self, follower: int) -> list[str]:
        """The successive distinct states of ``follower`` (1 or 2)."""
        seq = []
        for state in self.states[:, follower - 1]:
            if not seq or seq[-1] != state:
                seq.append(str(state))
        return seq


def line_following_team(params: LineFollowingParams, robot: RobotParams | None = None,
                        cable: HoseParams | None = None, solver: SolverParams | None = None):
    """The initial team of Fig. 2.3a: the robots on the line, both cable segments folded."""
    cable = ELECTRICAL_CABLE if cable is None else cable
    half = cable.length / 2
    x = np.array([2 * params.initial_chord, params.initial_chord, 0.0])
    anchors = np.column_stack([x[::-1], np.zeros(3)])  # from the rear robot (u = 0) forward
    centerline = bulged_centerline(anchors, half, sides=[1, -1])
    return Team.linked(centerline, cable, [2 * half, half, 0.0], robot, solver)


def run_line_following(params: LineFollowingParams | None = None,
                       robot: RobotParams | None = None, cable: HoseParams | None = None,
                       solver: SolverParams | None = None,
                       progress: bool = False) -> LineFollowingRun:
    """The line-following experiment of §2.2.1 (Fig. 2.3) on the electrical cable.

    The leader (robot 0) drives along +x at ``leader_speed``; each trailing robot drives along
    the leader's heading at the speed its segment's state gives (:func:`segment_state`).
    """
    params = LineFollowingParams() if params is None else params
    robot = RobotParams() if robot is None else robot
    if robot.max_speed < max(params.fast_speed, params.leader_speed):
        raise ValueError(f"robot.max_speed {robot.max_speed} m/s is below the heuristic's "
                         "fastest speed")
    team = line_following_team(params, robot, cable, solver)
    heading = 0.0
    along = np.array([math.cos(heading), math.sin(heading)])
    n_periods = int(round(params.duration / params.control_period))
    knots, robot_knots = team.hose.knots, team.robot_knots
    times, positions, ratios, states, snapshots = [], [], [], [], []
    for k in tqdm(range(n_periods + 1), desc="line following", disable=not progress):
        run_states, run_ratios = [], []
        for follower in (1, 2):
            u = np.sort(np.linspace(robot_knots[follower], robot_knots[follower - 1], 60))
            box = segment_box(bspline.evaluate(knots, team.hose.control_points, u), heading)
            run_ratios.append(box.ratio)
            run_states.append(segment_state(box.ratio, params))
        times.append(team.time)
        positions.append(team.positions)
        ratios.append(run_ratios)
        states.append(run_states)
        snapshots.append(team.hose.control_points.copy())
        if k == n_periods:
            break
        speeds = [params.leader_speed] + [follower_speed(s, params) for s in run_states]
        team.advance(np.outer(speeds, along), params.control_period)
    return LineFollowingRun(np.array(times), np.array(positions), np.array(ratios),
                            np.array(states), np.array(snapshots), knots, robot_knots, heading,
                            params)


@dataclass
class PathRun:
    """A recorded path-following run (§2.2.2.3, Figs. 2.4–2.7). Robot 0 leads."""

    case: str
    """One of :data:`CASES`."""
    times: np.ndarray
    """Control instants, s, ``(k,)``."""
    positions: np.ndarray
    """Robot positions, m, ``(k, 3, 2)``."""
    velocities: np.ndarray
    """Robot velocities, m/s, ``(k, 3, 2)``."""
    references: np.ndarray
    """Reference positions, m, ``(k, 3, 2)``."""
    reference_headings: np.ndarray
    """Path direction at the references, rad, ``(k, 3)``."""
    levels: np.ndarray
    """Commanded speed levels (0, 0.5, 1; NaN for a switched-off robot), ``(k, 3)``."""
    path: Path
    """The path followed."""
    control_points: np.ndarray | None = None
    """Hose control points, m, ``(k, n, 2)`` (linked cases)."""
    knots: np.ndarray | None = None
    """The hose's knot vector (linked cases)."""
    extra: dict = field(default_factory=dict)
    """Case details (e.g. which robot is slowed or switched off)."""

    @property
    def errors(self) -> np.ndarray:
        """Distance from each robot to its reference, m, ``(k, 3)``."""
        return np.linalg.norm(self.positions - self.references, axis=2)

    def travelled(self) -> np.ndarray:
        """Distance each robot travelled, m, ``(3,)``."""
        return np.linalg.norm(np.diff(self.positions, axis=0), axis=2).sum(axis=0)

    def path_deviation(self) -> np.ndarray:
        """Largest distance of each robot from the path, m, ``(3,)``."""
        return np.array([self.path.distance(self.positions[:, r]).max()
                         for r in range(self.positions.shape[1])])


def _heading_noise(params: PathFollowingParams, n_periods, n_robots, rng):
    """AR(1) heading errors, rad, ``(n_periods, n_robots)``, stationary std ``heading_noise``."""
    a = math.exp(-params.control_period / params.noise_time)
    noise = np.zeros((n_periods, n_robots))
    theta = params.heading_noise * rng.standard_normal(n_robots)
    for k in range(n_periods):
        noise[k] = theta
        theta = a * theta + params.heading_noise * math.sqrt(1 - a * a) * \
            rng.standard_normal(n_robots)
    noise[:, 0] *= params.leader_noise_scale
    return noise


def path_periods(params: PathFollowingParams | None = None, path: Path | None = None) -> int:
    """Control periods of one path-following run (:func:`run_path_following`): its
    ``duration``, else the time the leader's reference takes to reach the end of ``path``
    (default :func:`s_curve`) from its start ``2 spacing`` along it."""
    params = PathFollowingParams() if params is None else params
    path = s_curve() if path is None else path
    lead = 2 * params.spacing  # the leader's offset of three robots, leader first
    duration = params.duration or (path.length - lead) / params.reference_speed
    return int(round(duration / params.control_period))


def run_path_following(case: str, params: PathFollowingParams | None = None,
                       robot: RobotParams | None = None, cable: HoseParams | None = None,
                       solver: SolverParams | None = None, path: Path | None = None,
                       linked: bool | None = None, seed: int = 0,
                       progress: bool = False) -> PathRun:
    """One path-following experiment of §2.2.2.3.

    ``case`` is 'unlinked' (Fig. 2.4), 'linked' (Fig. 2.5), 'slowed' (Fig. 2.6: the rear
    robot's full speed is ``slow_factor`` of the others') or 'switched_off' (Fig. 2.7: the rear
    robot's commands are cut from the start). ``linked`` overrides whether the cable is there
    (default: all cases but 'unlinked'), e.g. to run the switched-off robot without cable.
    The heading noise comes from ``seed``; every case with the same seed sees the same noise.
    The cable's length is replaced by ``(1 + slack) * spacing`` per segment between robots.
    """
    validate.choice("case", case, CASES)
    validate.integer("seed", seed, minimum=0)
    params = PathFollowingParams() if params is None else params
    robot = RobotParams() if robot is None else robot
    cable = LIGHT_CABLE if cable is None else cable
    path = s_curve() if path is None else path
    if not isinstance(path, Path):
        raise ValueError(f"path must be a hosekit.control.path.Path, got {type(path).__name__}")
    linked = case != "unlinked" if linked is None else bool(linked)
    n_robots = 3
    offsets = params.spacing * np.arange(n_robots - 1, -1, -1.0)  # leader first
    start = path.point(offsets)
    if linked:
        cable = cable.replace(length=params.spacing * (1 + params.slack) * (n_robots - 1))
        centerline = bulged_centerline(start[::-1], cable.length / (n_robots - 1),
                                       sides=[1, -1])
        team = Team.linked(centerline, cable, np.linspace(cable.length, 0.0, n_robots), robot,
                           LIGHT_SOLVER if solver is None else solver)
    else:
        team = Team.unlinked(start, robot, (LIGHT_SOLVER if solver is None else solver).dt)
    if case == "slowed":
        team.max_speeds[-1] = params.slow_factor * robot.max_speed
    if case == "switched_off":
        team.switch_off(n_robots - 1)
    n_periods = path_periods(params, path)
    noise = _heading_noise(params, n_periods, n_robots, np.random.default_rng(seed))
    controller = PathController(params, n_robots)
    record = {k: [] for k in ("times", "positions", "velocities", "references", "headings",
                              "levels", "control_points")}
    for k in tqdm(range(n_periods + 1), desc=case, disable=not progress):
        # the references stop at the path's end (H itself would go on along the end tangent)
        s_ref = np.clip(offsets + params.reference_speed * team.time, 0.0, path.length)
        references = path.point(s_ref)
        moving = (s_ref < path.length) * params.reference_speed
        headings = path.heading(s_ref)
        feedforward = moving[:, None] * np.column_stack([np.cos(headings), np.sin(headings)])
        commands, levels = controller.command(team.positions, references, team.max_speeds,
                                              params.control_period, feedforward)
        levels = np.where(team.switched_on, levels, np.nan)
        record["times"].append(team.time)
        record["positions"].append(team.positions)
        record["velocities"].append(team.velocities)
        record["references"].append(references)
        record["headings"].append(headings)
        record["levels"].append(levels)
        if linked:
            record["control_points"].append(team.hose.control_points.copy())
        if k == n_periods:
            break
        cos, sin = np.cos(noise[k]), np.sin(noise[k])
        turned = np.column_stack([cos * commands[:, 0] - sin * commands[:, 1],
                                  sin * commands[:, 0] + cos * commands[:, 1]])
        team.advance(turned, params.control_period)
    return PathRun(case, np.array(record["times"]), np.array(record["positions"]),
                   np.array(record["velocities"]), np.array(record["references"]),
                   np.array(record["headings"]), np.array(record["levels"]), path,
                   np.array(record["control_points"]) if linked else None,
                   team.hose.knots if linked else None,
                   {"linked": linked, "slowed_robot": 2 if case == "slowed" else None,
                    "switched_off_robot": 2 if case == "switched_off" else None})


def run_path_cases(params: PathFollowingParams | None = None, robot: RobotParams | None = None,
                   cable: HoseParams | None = None, solver: SolverParams | None = None,
                   seed: int = 0, progress: bool = False) -> dict[str, PathRun]:
    """The four experiments of §2.2.2.3 with the same noise, plus their unlinked
    counterfactuals 'slowed_unlinked' and 'switched_off_unlinked' (the thesis's "in an unlinked
    system the last robot would have remained stuck")."""
    runs = {case: run_path_following(case, params, robot, cable, solver, seed=seed,
                                     progress=progress) for case in CASES}
    for case in ("slowed", "switched_off"):
        run = run_path_following(case, params, robot, cable, solver, linked=False, seed=seed)
        run.case = f"{case}_unlinked"
        runs[run.case] = run
    return runs


def tracking_table(runs: dict[str, PathRun]) -> pd.DataFrame:
    """Tracking errors per case and robot: mean, RMS, largest and final distance to the
    reference (m), largest distance from the path (m), distance travelled (m)."""
    rows = []
    for name, run in runs.items():
        errors, travelled, deviation = run.errors, run.travelled(), run.path_deviation()
        for r, robot_name in enumerate(ROBOT_NAMES):
            rows.append({"case": name, "robot": robot_name,
                         "mean_error_m": errors[:, r].mean(),
                         "rms_error_m": math.sqrt(np.mean(errors[:, r] ** 2)),
                         "max_error_m": errors[:, r].max(), "final_error_m": errors[-1, r],
                         "max_path_deviation_m": deviation[r], "travelled_m": travelled[r],
                         "duration_s": run.times[-1]})
    return pd.DataFrame(rows)


def run_seeds(params: PathFollowingParams | None = None, robot: RobotParams | None = None,
              cable: HoseParams | None = None, solver: SolverParams | None = None,
              seeds=(0,), progress: bool = False) -> list[dict[str, PathRun]]:
    """:func:`run_path_cases` for each seed in ``seeds`` (independent heading noises)."""
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    return [run_path_cases(params, robot, cable, solver, seed=int(s))
            for s in tqdm(seeds, desc="seeds", disable=not progress)]


def seed_table(runs_by_seed: list[dict[str, PathRun]]) -> pd.DataFrame:
    """:func:`tracking_table` of every seed averaged over the seeds, with the standard
    deviation across seeds of the mean error and the number of seeds."""
    tables = [tracking_table(runs).assign(seed=k) for k, runs in enumerate(runs_by_seed)]
    frame = pd.concat(tables, ignore_index=True)
    grouped = frame.groupby(["case", "robot"], sort=False)
    table = grouped.mean(numeric_only=True).drop(columns="seed")
    table["mean_error_sd_m"] = grouped["mean_error_m"].std(ddof=1).fillna(0.0)
    table["n_seeds"] = grouped.size()
    return table.reset_index()


def claim_measures(runs_by_seed: list[dict[str, PathRun]]) -> dict[str, tuple]:
    """The §2.2.2.3 claims as measured quantities, each ``(mean, ci_low, ci_high)`` over the
    seeds: follower (middle and rear) mean error linked / unlinked; rear error slowed / linked;
    middle robot's largest distance from the path, slowed and linked; middle error
    switched-off / linked; the switched-off robot's travelled distance linked and unlinked."""
    def per_seed(function):
        return mean_ci([function(runs) for runs in runs_by_seed])

    def mean_error(runs, case, robots):
        return float(runs[case].errors[:, robots].mean())

    return {
        "unlinked_mean_error_m": per_seed(lambda r: mean_error(r, "unlinked", [0, 1, 2])),
        "follower_error_linked_over_unlinked": per_seed(
            lambda r: mean_error(r, "linked", [1, 2]) / mean_error(r, "unlinked", [1, 2])),
        "leader_error_linked_over_unlinked": per_seed(
            lambda r: mean_error(r, "linked", [0]) / mean_error(r, "unlinked", [0])),
        "rear_error_slowed_over_linked": per_seed(
            lambda r: mean_error(r, "slowed", [2]) / mean_error(r, "linked", [2])),
        "middle_path_deviation_slowed_m": per_seed(
            lambda r: float(r["slowed"].path_deviation()[1])),
        "middle_path_deviation_linked_m": per_seed(
            lambda r: float(r["linked"].path_deviation()[1])),
        "middle_error_switched_off_over_linked": per_seed(
            lambda r: mean_error(r, "switched_off", [1]) / mean_error(r, "linked", [1])),
        "switched_off_travel_linked_m": per_seed(
            lambda r: float(r["switched_off"].travelled()[2])),
        "switched_off_travel_unlinked_m": per_seed(
            lambda r: float(r["switched_off_unlinked"].travelled()[2])),
    }


THESIS_CLAIMS = {
    "unlinked_mean_error_m": ("fig_2_4", "unlinked robots follow the desired positions easily "
                              "and accurately"),
    "follower_error_linked_over_unlinked": ("fig_2_5", "linked: the leader's wanderings are "
                                            "propagated to the other robots, mispositioned "
                                            "toward the end (ratio > 1)"),
    "leader_error_linked_over_unlinked": ("fig_2_5", "linked: the rear robots' inertia "
                                          "impedes the leader's course corrections (ratio > 1)"),
    "rear_error_slowed_over_linked": ("fig_2_6", "slowed rear robot: the robots are unable to "
                                      "follow their references (ratio > 1)"),
    "middle_path_deviation_slowed_m": ("fig_2_6", "slowed rear robot: the middle robot is "
                                       "moved out of the path, taking a shortcut"),
    "middle_path_deviation_linked_m": ("fig_2_6", "(reference for the shortcut: linked team "
                                       "with all robots healthy)"),
    "middle_error_switched_off_over_linked": ("fig_2_7", "switched-off rear robot: the robots "
                                              "lag from their references since the beginning "
                                              "and never recover (ratio > 1)"),
    "switched_off_travel_linked_m": ("fig_2_7", "the switched-off robot has been moving, "
                                     "albeit far from its reference (> 0 m)"),
    "switched_off_travel_unlinked_m": ("fig_2_7", "in an unlinked system the switched-off "
                                       "robot would have remained at its initial position "
                                       "(0 m)"),
}
"""For each measure of :func:`claim_measures`: the figure and the thesis's statement."""


def squeeze_states(sequence, longest: int = 8) -> list[str]:
    """A long state sequence cut to its first ``longest`` states and '...' (a chattering
    tail)."""
    return sequence if len(sequence) <= longest else sequence[:longest] + ["..."]


def link_effect(params: PathFollowingParams | None = None, robot: RobotParams | None = None,
                seeds=(0,), cable: HoseParams | None = None,
                solver: SolverParams | None = None) -> dict[str, tuple]:
    """How the cable changes tracking (Fig. 2.5 against Fig. 2.4): for each seed, the mean
    error of the followers (middle, rear) and of the leader, linked over unlinked, as
    ``(mean, ci_low, ci_high)`` over ``seeds``; also the plain mean errors, m."""
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    measures = {"follower_ratio": [], "leader_ratio": [], "follower_linked_m": [],
                "follower_unlinked_m": [], "leader_linked_m": [], "leader_unlinked_m": []}
    for seed in seeds:
        pair = {case: run_path_following(case, params, robot, cable, solver, seed=int(seed))
                for case in ("unlinked", "linked")}
        follower = {case: float(run.errors[:, 1:].mean()) for case, run in pair.items()}
        leader = {case: float(run.errors[:, 0].mean()) for case, run in pair.items()}
        measures["follower_ratio"].append(follower["linked"] / follower["unlinked"])
        measures["leader_ratio"].append(leader["linked"] / leader["unlinked"])
        for case in pair:
            measures[f"follower_{case}_m"].append(follower[case])
            measures[f"leader_{case}_m"].append(leader[case])
    return {name: mean_ci(values) for name, values in measures.items()}


@dataclass(frozen=True)
class ProofOfConceptSetup:
    """What ``notebooks/ch2_proof_of_concept`` runs at one profile
    (:func:`proof_of_concept_setup`)."""

    seeds: list
    """Heading-noise seeds of the path-following experiments (from ``SeedSequence(seed)``)."""
    line_params: LineFollowingParams
    path_params: PathFollowingParams
    robot: RobotParams
    noise_scales: list
    """Leader heading-noise scales of the noise-sensitivity table (first 3 seeds)."""
    slacks: list
    """Cable slacks of the noise-sensitivity table."""
    strengths: dict
    """Robot models of the robot-strength table (first 3 seeds), name -> :class:`RobotParams`."""
    resistances: list
    """Switched-off robot resistances of the off-resistance table (every seed), N."""


PROOF_OF_CONCEPT_SIZES = {
    # noise seeds, line and path durations (s; 0: the whole path), the sensitivity tables' axes
    "smoke": dict(n_seeds=1, line_duration=8.0, path_duration=6.0, noise_scales=[1.0],
                  slacks=[None], resistances=[None]),
    "quick": dict(n_seeds=5, line_duration=30.0, path_duration=0.0,
                  noise_scales=[1.0, 3.0, 5.0], slacks=[0.03, None],
                  resistances=[0.3, 1.0, 2.0, 3.5]),
    "full": dict(n_seeds=20, line_duration=30.0, path_duration=0.0,
                 noise_scales=[1.0, 2.0, 3.0, 4.0, 5.0], slacks=[0.03, None, 0.2],
                 resistances=[0.3, 0.6, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]),
}
"""Run sizes per profile; our choice. ``None`` in ``slacks`` is the notebook's ``slack``, in
``resistances`` the default robot's ``off_resistance``."""


def proof_of_concept_setup(profile: str, seed: int = 0, n_seeds: int = 0,
                           heading_noise: float = 0.2, slack: float = 0.1) -> ProofOfConceptSetup:
    """The settings ``notebooks/ch2_proof_of_concept`` runs at ``profile`` with its parameters
    (``n_seeds=0``: the profile's)."""
    from hosekit import check_profile

    size = PROOF_OF_CONCEPT_SIZES[check_profile(profile)]
    n_seeds = n_seeds or size["n_seeds"]
    seeds = [int(s.generate_state(1)[0] % 2**31) for s in job_streams(seed, n_seeds)]
    robot = RobotParams()
    return ProofOfConceptSetup(
        seeds=seeds,
        line_params=LineFollowingParams(duration=size["line_duration"]),
        path_params=PathFollowingParams(heading_noise=heading_noise, slack=slack,
                                        duration=size["path_duration"]),
        robot=robot,
        noise_scales=list(size["noise_scales"]),
        slacks=[slack if s is None else s for s in size["slacks"]],
        strengths={"default": robot,
                   "medium": robot.replace(drive_damping=5.0, traction=0.5,
                                           off_resistance=0.35),
                   "weak": WEAK_ROBOT},
        resistances=[robot.off_resistance if r is None else r for r in size["resistances"]])
