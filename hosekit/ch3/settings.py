"""Chapter 3's settings: the thesis's Tables 3.1 and 3.2 (reference values), the values the
chapter leaves unstated (:class:`ControlParams`, each field with its unit and origin), one
simulation's configuration (:class:`ExperimentConfig`, :func:`weak_robot_config`), the hose laws
compared (:data:`MODELS`) and the notebook's run sizes per profile (:data:`PROFILE_SIZES`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from hosekit import validate
from hosekit.control.consensus import check_consensus_gain, check_loss_probability
from hosekit.control.path import Path
from hosekit.spring import check_force_bound, hose_model_code

# Tables 3.1 and 3.2 of the thesis, in units of 1e-3 m^2 (reference values, never outputs). The
# thesis prints four e_dis values per row, for the pairs i = 0..3; totals are in m^2.
THESIS_TABLE_3_1 = {
    "e_dis": {0: [10.2, 0.0, 0.0, 0.0], 40: [0.0, 0.0, 0.0, 0.0]},
    "e_pos": {0: [10.3, 0.2, 0.2, 0.1, 0.2], 40: [10.0, 6.9, 2.5, 1.5, 0.7]},
    "e_dis_total": {0: 0.0104, 40: 0.0000},
    "e_pos_total": {0: 0.0111, 40: 0.0216},
}


THESIS_TABLE_3_2 = {
    "e_dis": {0: [0.0, 17.4, 9.5, 0.0], 40: [0.0, 16.1, 0.0, 0.0]},
    "e_pos": {0: [0.2, 0.2, 8.0, 0.2, 0.3], 40: [1.0, 1.1, 8.4, 5.4, 1.8]},
    "e_dis_total": {0: 0.0270, 40: 0.0161},
    "e_pos_total": {0: 0.0090, 40: 0.0177},
}


THESIS_GROWTH_PERCENT = {"A": 95.0, "B": 96.7}
"""e_pos growth with the hose quoted in §3.4.1 (0.0111 -> 0.0216) and §3.4.2 (0.0090 -> 0.0177)."""


THESIS_TABLES = {"A": THESIS_TABLE_3_1, "B": THESIS_TABLE_3_2}
"""The thesis's table of each experiment (reference values only)."""


REPLICATION_ITEMS = {"A": "Table 3.1 (Exp. A, rear robot weak)",
                     "B": "Table 3.2 (Exp. B, third robot weak)"}
"""Item names of the chapter's rows in data/replication.csv."""


STARTS = ("rest", "cruise")
"""Initial motions of :attr:`ControlParams.start`."""


@dataclass(frozen=True)
class ControlParams:
    """Everything chapter 3 leaves unstated, plus the values it does state (SI units)."""

    n_robots: int = 5
    """Number of robots; thesis §3.4."""
    spacing: float = 0.2
    """Nominal hose segment length L between consecutive robots, m; thesis §3.4."""
    mass: float = 10.0
    """Robot mass m, kg; our choice (the thesis gives none): heavy enough that a 2.5 N robot is
    force-limited while it accelerates (start-up, curves, consensus transients)."""
    drag: float = 10.0
    """Viscous drag b on each robot, N s/m; our choice: eq. 3.3 is undamped, and a PI force law
    on an undamped mass is unstable (hosekit.spring). Cruising at v needs b v = 2 N, below every
    Fmax, so each robot can keep pace on its own once up to speed (§3.4.1: the error decays)."""
    speed: float = 0.2
    """Desired formation speed v along the path (d xi / dt), m/s; our choice."""
    dt: float = 0.01
    """Time step of the discrete-time simulation, s; our choice."""
    consensus_gain: float = 10.0
    """Weight a_ij of a delivered message in eq. 3.5, 1/s; our choice (equal for all sources,
    §3.3.4)."""
    loss_probability: float = 0.95
    """Probability that a consensus message is lost; our choice: the 95 % of §3.3.4 (the thesis
    states no rate for Experiments A and B)."""
    delay_steps: int = 0
    """Communication delay in time steps; our choice (the thesis names delay, gives no value)."""
    initial_spread: float = 0.05
    """Std. dev. of the robots' initial estimates xi_i(0) around 0, m; our choice (the 'lack of
    initial knowledge' of §3.3.4, and the only randomness besides message loss)."""
    cooperation_kp: float = 2.0
    """Proportional gain Kp of the cooperation law eq. 3.6, 1/s; our choice."""
    cooperation_ki: float = 1.0
    """Integral gain Ki of eq. 3.6, 1/s^2; our choice."""
    tracker_kp: float = 40.0
    """Proportional gain of the reference tracker (Fig. 3.4), N/m; our choice: with m, b it
    puts the closed loop m s^3 + b s^2 + Kp s + Ki at poles -0.37 +- 1.92j and -0.26 1/s."""
    tracker_ki: float = 10.0
    """Integral gain of the reference tracker, N/(m s); our choice (Routh margin
    b Kp / (m Ki) = 4; the integral removes the lag at constant speed)."""
    force_bound: str = "commanded"
    """What Fmax_i bounds: "commanded" (the tracker's own force, the hose adds to it: the
    literal §3.4) or "net" (own force plus hose, own drive unbounded); see
    hosekit.spring.FORCE_BOUNDS."""
    hose_model: str = "two_sided"
    """How the hose acts: "two_sided" (eq. 3.3 as printed), or our variants "one_sided" (never
    tows the robot behind) and "load_only" (loads a drive, never helps it); hosekit.spring."""
    start: str = "rest"
    """Initial motion; our choice (the thesis states none): "rest" (robots at rest on the ideal
    formation while their references already move at v) or "cruise" (robots moving at v along
    the path, trackers' integrals holding the cruise force b v)."""

    def __post_init__(self):
        if int(self.n_robots) != self.n_robots or self.n_robots < 2:
            raise ValueError(f"n_robots must be an integer >= 2, got {self.n_robots!r}")
        positive = {"spacing": "m", "mass": "kg", "speed": "m/s", "dt": "s"}
        for name, unit in positive.items():
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a finite number > 0 {unit}, got {value!r}")
        nonnegative = {"drag": "N s/m", "initial_spread": "m", "cooperation_kp": "1/s",
                       "cooperation_ki": "1/s^2", "tracker_kp": "N/m", "tracker_ki": "N/(m s)"}
        for name, unit in nonnegative.items():
            value = getattr(self, name)
            if not math.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be a finite number >= 0 {unit}, got {value!r}")
        if int(self.delay_steps) != self.delay_steps or self.delay_steps < 0:
            raise ValueError(f"delay_steps must be an integer >= 0, got {self.delay_steps!r}")
        check_loss_probability(self.loss_probability)
        check_force_bound(self.force_bound)
        hose_model_code(self.hose_model)
        validate.choice("start", self.start, STARTS)
        check_consensus_gain(self.consensus_gain, self.dt, self.n_robots)


@dataclass(frozen=True)
class ExperimentConfig:
    """One simulation of §3.4: a hose stiffness, a force bound per robot, the shared parameters.

    ``duration=None`` runs until the rear reference ``xi`` has covered ``path.length - (n-1) L``,
    i.e. until the front robot's reference is (about) at the goal ``H(path.length)``.
    """

    stiffness: float
    """Hose spring constant Ks, N/m; thesis §3.4: 0 (no hose) or 40."""
    fmax: tuple
    """Force bound Fmax_i per robot, rear first, N; thesis §3.4.1, §3.4.2."""
    params: ControlParams = field(default_factory=ControlParams)
    """The unstated values."""
    path: Path = field(default_factory=Path.s_curve)
    """H(s); our choice of curve, Fig. 3.5 (see Path.s_curve)."""
    duration: float | None = None
    """Simulated time in s; None derives it from the path (see above)."""

    def __post_init__(self):
        if not math.isfinite(self.stiffness) or self.stiffness < 0:
            raise ValueError(f"stiffness must be a finite number >= 0 N/m, got {self.stiffness!r}")
        fmax = tuple(float(f) for f in self.fmax)
        if len(fmax) != self.params.n_robots:
            raise ValueError(f"fmax must hold one bound per robot ({self.params.n_robots}), "
                             f"got {len(fmax)}")
        if not all(math.isfinite(f) and f > 0 for f in fmax):
            raise ValueError(f"fmax must be finite and > 0 N for every robot, got {fmax}")
        object.__setattr__(self, "fmax", fmax)
        if not isinstance(self.path, Path):
            raise ValueError(f"path must be a hosekit.control.Path, got {type(self.path)}")
        if self.params.spacing > self.path.min_radius:
            raise ValueError(f"spacing must be <= the path's smallest radius "
                             f"{self.path.min_radius:.3g} m, got {self.params.spacing}")
        if self.duration is not None and (not math.isfinite(self.duration) or self.duration <= 0):
            raise ValueError(f"duration must be None or a finite number > 0 s, "
                             f"got {self.duration!r}")

    @property
    def steps(self) -> int:
        """Number of time steps simulated."""
        p = self.params
        duration = self.duration
        if duration is None:
            duration = max(self.path.length - (p.n_robots - 1) * p.spacing, p.spacing) / p.speed
        return max(1, int(round(duration / p.dt)))


def weak_robot_config(weak_robot: int, stiffness: float, weak_fmax: float = 2.5,
                      fmax: float = 5.0, params: ControlParams | None = None,
                      **kwargs) -> ExperimentConfig:
    """All robots bounded to ``fmax`` N except ``weak_robot`` (index from the rear), bounded to
    ``weak_fmax`` N. Experiment A is ``weak_robot=0``, Experiment B ``weak_robot=2`` (§3.4)."""
    params = params or ControlParams()
    if int(weak_robot) != weak_robot or not 0 <= weak_robot < params.n_robots:
        raise ValueError(f"weak_robot must be an integer in [0, {params.n_robots - 1}], "
                         f"got {weak_robot!r}")
    bounds = [float(fmax)] * params.n_robots
    bounds[int(weak_robot)] = float(weak_fmax)
    return ExperimentConfig(stiffness=stiffness, fmax=tuple(bounds), params=params, **kwargs)


EXPERIMENT_WEAK_ROBOT = {"A": 0, "B": 2}
"""Index of the weak (2.5 N) robot in Experiments A (rear) and B (third), thesis §3.4."""


@dataclass(frozen=True)
class HoseLaw:
    """One model of how the hose acts on the robots: a hose law and a reading of the bound."""

    hose_model: str
    """One of hosekit.spring.HOSE_MODELS."""
    force_bound: str
    """One of hosekit.spring.FORCE_BOUNDS."""
    label: str
    """Short name used in tables, figures and replication rows."""
    printed: bool
    """True when the model is a reading of the printed eq. 3.3 and §3.4."""


MODELS = {
    "literal": HoseLaw("two_sided", "commanded", "eq. 3.3 as printed", True),
    "net": HoseLaw("two_sided", "net", "eq. 3.3 with Fmax bounding drive + hose", True),
    "one_sided": HoseLaw("one_sided", "commanded", "variant: hose never tows (not eq. 3.3)",
                           False),
    "load_only": HoseLaw("load_only", "commanded",
                           "variant: hose only loads drives (not eq. 3.3)", False),
}
"""The models compared in the notebook. ``literal`` is the primary one; ``net`` is the other
reading of the bound of §3.4 (a robot's own drive is then unbounded, hosekit.spring.FORCE_BOUNDS);
``one_sided`` and ``load_only`` are our variants (hosekit.spring.HOSE_MODELS)."""


def model_params(model: str, params: ControlParams | None = None) -> ControlParams:
    """``params`` (default :class:`ControlParams`) with the hose law and bound of ``model``."""
    validate.choice("model", model, MODELS)
    params = ControlParams() if params is None else params
    if not isinstance(params, ControlParams):
        raise ValueError(f"params must be a ControlParams, got {type(params).__name__}")
    return replace(params, hose_model=MODELS[model].hose_model,
                   force_bound=MODELS[model].force_bound)


PROFILE_SIZES = {
    # seeds per experiment; the sensitivity sweeps (values, seeds); the Ks x Fmax heat maps
    "smoke": dict(n_seeds=3, speeds=[0.2, 0.24], tracker_kps=[40.0], sensitivity_seeds=2,
                  start_seeds=2, sweep_ks=[40.0], sweep_fmax=[2.5, 5.0], sweep_seeds=1,
                  joint_speeds=[0.2, 0.22], joint_kps=[40.0], joint_seeds=1),
    "quick": dict(n_seeds=30, speeds=[0.1, 0.15, 0.2, 0.21, 0.22, 0.23, 0.24, 0.25],
                  tracker_kps=[10.0, 20.0, 40.0, 80.0, 160.0], sensitivity_seeds=10,
                  start_seeds=15, sweep_ks=[10.0, 20.0, 40.0, 80.0, 120.0, 160.0, 200.0],
                  sweep_fmax=list(np.arange(0.5, 5.01, 0.5)), sweep_seeds=4,
                  joint_speeds=[0.2, 0.21, 0.22, 0.23, 0.24], joint_kps=[10.0, 20.0, 40.0, 80.0],
                  joint_seeds=4),
    "full": dict(n_seeds=100, speeds=list(np.round(np.arange(0.05, 0.301, 0.01), 3)),
                 tracker_kps=[5.0, 10.0, 20.0, 40.0, 80.0, 160.0, 320.0], sensitivity_seeds=20,
                 start_seeds=50, sweep_ks=list(np.arange(10.0, 201.0, 10.0)),
                 sweep_fmax=list(np.arange(0.5, 5.01, 0.25)), sweep_seeds=10,
                 joint_speeds=list(np.round(np.arange(0.18, 0.261, 0.01), 3)),
                 joint_kps=[5.0, 10.0, 20.0, 40.0, 80.0, 160.0], joint_seeds=10),
}
"""Run sizes of ``notebooks/ch3_consensus_control`` per profile; our choice."""


def profile_sizes(profile: str) -> dict:
    """A copy of :data:`PROFILE_SIZES` for ``profile``."""
    import copy

    from hosekit import check_profile

    return copy.deepcopy(PROFILE_SIZES[check_profile(profile)])


__all__ = ["EXPERIMENT_WEAK_ROBOT", "MODELS", "PROFILE_SIZES", "REPLICATION_ITEMS", "STARTS",
           "THESIS_GROWTH_PERCENT", "THESIS_TABLES", "THESIS_TABLE_3_1", "THESIS_TABLE_3_2",
           "ControlParams", "ExperimentConfig", "HoseLaw", "model_params", "profile_sizes",
           "weak_robot_config"]
