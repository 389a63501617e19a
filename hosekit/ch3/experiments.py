"""Chapter 3's experiments: the distributed consensus-based controller driving five robots along a
path, with and without the spring-chain hose (thesis §3.4, Tables 3.1 and 3.2).

One closed-loop step (Fig. 3.4), for every robot ``i``:

1. Consensus module (eq. 3.5): update the local estimate ``xi_i`` of the coordination variable
   from whatever messages arrived (:func:`hosekit.control.consensus.consensus_step`).
2. Cooperation module (eq. 3.6): move the virtual robot ``s_i`` at
   ``u_i = v + Kp e_i + Ki int e_i``, ``e_i = psi_H(xi_i, L, i) - s_i``.
3. Reference tracker: PI force towards ``H(s_i)``, clamped to ``Fmax_i`` (§3.4).
4. Spring chain (eq. 3.2) and dynamics (eq. 3.3, plus our viscous drag) advance ``P_i``.

The measures of §3.2.3 are accumulated on the way: ``e_dis_i`` is the time mean of
``(|P_i - P_{i+1}| - L)^2`` and ``e_pos_i`` the time mean of ``|P_i - H(s_i)|^2`` (m^2).

Every value the thesis leaves unstated sits in :class:`ControlParams` with its unit and origin.

Four models of the hose are compared (:data:`MODELS`): eq. 3.3 as printed (``literal``, the
primary one), the other reading of the force bound (``net``), and two variants that are not the
printed model (``one_sided``: the hose never tows; ``load_only``: it only loads drives).
:func:`run_models` runs Experiments A and B for each on common seeds, :func:`effect_summary` and
:func:`replication_rows` turn them into the chapter's tables and rows, and :func:`growth_job`
(with :func:`growth_configs`, :func:`run_growth_sweep`, :func:`summarise`) is the sweep job of
the sensitivity studies and heat maps. :func:`thesis_consistency` checks the thesis's tables
against themselves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
import pandas as pd
from numba import njit

from hosekit import validate
from hosekit.control.consensus import (
    check_consensus_gain,
    check_loss_probability,
    consensus_step,
    delivery_mask,
)
from hosekit.control.controllers import cooperation_velocity_kernel, tracker_force_kernel
from hosekit.control.path import Path, formation_position, path_point
from hosekit.spring import chain_step, check_force_bound, hose_model_code
from hosekit.stats import mean_ci
from hosekit.stats import summarise as stats_summarise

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
class Trace:
    """Time series recorded by :func:`run_experiment` (every ``record_every`` steps)."""

    times: np.ndarray
    """s, shape (k,)."""
    positions: np.ndarray
    """Physical robots P_i, m, shape (k, n, 2)."""
    references: np.ndarray
    """Virtual robots H(s_i), m, shape (k, n, 2)."""
    estimates: np.ndarray
    """Local estimates xi_i, m, shape (k, n)."""
    forces: np.ndarray
    """Norms of the robots' own (drive) forces applied, N, shape (k, n); under the "net" bound
    they may exceed Fmax_i (hosekit.spring.FORCE_BOUNDS)."""
    delivered: np.ndarray
    """Consensus messages delivered per step, shape (steps,)."""

    @property
    def reference_error(self) -> np.ndarray:
        """|P_i - H(s_i)| in m, shape (k, n) (Figs. 3.6, 3.8)."""
        return np.linalg.norm(self.positions - self.references, axis=2)

    @property
    def distances(self) -> np.ndarray:
        """|P_i - P_{i+1}| in m, shape (k, n - 1) (Figs. 3.7, 3.9)."""
        return np.linalg.norm(np.diff(self.positions, axis=1), axis=2)


@dataclass(frozen=True)
class ExperimentResult:
    """The measures of §3.2.3 for one simulation, plus an optional :class:`Trace`."""

    e_dis: np.ndarray
    """Per pair i = 0 .. n-2, mean (|P_i - P_{i+1}| - L)^2, m^2."""
    e_pos: np.ndarray
    """Per robot i = 0 .. n-1, mean |P_i - H(s_i)|^2, m^2."""
    trace: Trace | None = None
    """Recorded time series, or None."""

    @property
    def e_dis_total(self) -> float:
        """Sum of e_dis_i, m^2."""
        return float(self.e_dis.sum())

    @property
    def e_pos_total(self) -> float:
        """Sum of e_pos_i, m^2."""
        return float(self.e_pos.sum())


class LoopParams(NamedTuple):
    """The scalars of :func:`_closed_loop`, from :class:`ControlParams` and the
    :class:`ExperimentConfig` (SI units as there)."""

    spacing: float
    """Segment length L, m (§3.4)."""
    stiffness: float
    """Hose spring constant Ks, N/m (eq. 3.2)."""
    mass: float
    """Robot mass m, kg (eq. 3.3)."""
    drag: float
    """Viscous drag b, N s/m."""
    speed: float
    """Formation speed v, m/s (eq. 3.5, 3.6)."""
    dt: float
    """Time step, s."""
    gain: float
    """Consensus weight a_ij of a delivered message, 1/s (eq. 3.5)."""
    delay: int
    """Communication delay, steps."""
    coop_kp: float
    """Kp of the cooperation law, 1/s (eq. 3.6)."""
    coop_ki: float
    """Ki of the cooperation law, 1/s^2 (eq. 3.6)."""
    track_kp: float
    """Proportional gain of the reference tracker, N/m (Fig. 3.4)."""
    track_ki: float
    """Integral gain of the reference tracker, N/(m s) (Fig. 3.4)."""
    bound_net: bool
    """Fmax bounds drive plus hose (``force_bound="net"``), else the drive alone."""
    hose_model: int
    """Code of the hose model (:func:`hosekit.spring.hose_model_code`)."""
    cruise: bool
    """Start moving at ``speed`` (``start="cruise"``), else at rest."""


class LoopRecord(NamedTuple):
    """The arrays :func:`_closed_loop` records into (those of :class:`Trace`; zero rows when
    nothing is recorded)."""

    positions: np.ndarray
    """P_i, m, (k, n, 2)."""
    references: np.ndarray
    """H(s_i), m, (k, n, 2)."""
    estimates: np.ndarray
    """xi_i, m, (k, n)."""
    forces: np.ndarray
    """Norms of the drive forces applied, N, (k, n)."""
    delivered: np.ndarray
    """Messages delivered per step, (steps,)."""


@njit(cache=True)
def _closed_loop(pieces, fmax, params, estimates0, delivered, record_every, e_pos, e_dis,
                 record):
    """Fig. 3.4 for all robots over ``delivered.shape[0]`` steps; accumulates §3.2.3 in place.

    ``params`` is a :class:`LoopParams`, ``record`` a :class:`LoopRecord`. Virtual robots start
    on the ideal formation ``psi_H(0, L, i)``, physical robots on them, at rest or
    (``params.cruise``) moving at ``params.speed`` along the path with the tracker integral
    holding the drag force ``b v``. Recording happens when ``record_every > 0``.
    """
    spacing = params.spacing
    speed = params.speed
    dt = params.dt
    delay = params.delay
    n = estimates0.shape[0]
    steps = delivered.shape[0]
    history = np.empty((delay + 1, n))
    for row in range(delay + 1):
        history[row] = estimates0
    estimates = estimates0.copy()
    updated = np.empty(n)
    virtual = np.empty(n)
    coop_integral = np.zeros((n, 1))
    track_integral = np.zeros((n, 2))
    positions = np.empty((n, 2))
    velocities = np.zeros((n, 2))
    references = np.empty((n, 2))
    forces = np.empty((n, 2))
    tractions = np.zeros((n - 1, 2))
    hose = np.zeros((n, 2))
    for i in range(n):
        virtual[i] = formation_position(pieces, 0.0, spacing, i)
        x, y, tx, ty = path_point(pieces, virtual[i])
        positions[i, 0] = x
        positions[i, 1] = y
        if params.cruise:
            velocities[i, 0] = speed * tx
            velocities[i, 1] = speed * ty
            if params.track_ki > 0.0:
                track_integral[i, 0] = params.drag * speed * tx / params.track_ki
                track_integral[i, 1] = params.drag * speed * ty / params.track_ki
    e_pos[:] = 0.0
    e_dis[:] = 0.0
    row = 0
    for step in range(steps):
        # the measures of §3.2.3 and the trace sample the state at time step * dt
        for i in range(n):
            x, y, _, _ = path_point(pieces, virtual[i])
            references[i, 0] = x
            references[i, 1] = y
            dx = positions[i, 0] - x
            dy = positions[i, 1] - y
            e_pos[i] += dx * dx + dy * dy
            if i < n - 1:
                gx = positions[i + 1, 0] - positions[i, 0]
                gy = positions[i + 1, 1] - positions[i, 1]
                gap = math.sqrt(gx * gx + gy * gy) - spacing
                e_dis[i] += gap * gap
        if record_every > 0 and step % record_every == 0:
            record.positions[row] = positions
            record.references[row] = references
            record.estimates[row] = estimates
        # reference tracker (PI in x and y) on the current reference H(s_i)
        for i in range(n):
            tracker_force_kernel(references[i], positions[i], track_integral[i],
                                 params.track_kp, params.track_ki, dt, forces[i])
        # consensus module, eq. 3.5
        history[step % (delay + 1)] = estimates
        record.delivered[step] = consensus_step(estimates, history, delivered[step], step,
                                                delay, params.gain, speed, dt, updated)
        estimates[:] = updated
        # cooperation module, eq. 3.6; the path tracking module integrates s_i
        for i in range(n):
            error = formation_position(pieces, estimates[i], spacing, i) - virtual[i]
            virtual[i] += dt * cooperation_velocity_kernel(error, coop_integral[i], speed,
                                                           params.coop_kp, params.coop_ki, dt)
        # clamp (§3.4), spring chain (eq. 3.2) and dynamics (eq. 3.3) advance P_i
        chain_step(positions, velocities, forces, fmax, spacing, params.stiffness,
                   params.mass, params.drag, dt, tractions, hose, params.bound_net,
                   params.hose_model)
        if record_every > 0 and step % record_every == 0:
            for i in range(n):
                record.forces[row, i] = math.sqrt(forces[i, 0] ** 2 + forces[i, 1] ** 2)
            row += 1
    for i in range(n):
        e_pos[i] /= steps
        if i < n - 1:
            e_dis[i] /= steps


def run_experiment(config: ExperimentConfig, rng, record_every: int = 0) -> ExperimentResult:
    """Simulate one configuration; the network and initial estimates are drawn from ``rng``.

    Parameters
    ----------
    config : ExperimentConfig
    rng : numpy.random.Generator
        The only source of randomness (initial estimates, then message losses).
    record_every : int
        Keep a :class:`Trace` sampled every this many steps (0: no trace).

    Notes
    -----
    The closed loop is one numba kernel (:func:`_closed_loop`). Measured on the shared 2-core
    machine (load about 2), a default run (2 421 steps, 5 robots, random draws included) takes
    13 ms; the same loop interpreted (``_closed_loop.py_func``, its helpers still compiled)
    takes 186 ms. The notebook's quick profile runs about 1 800 simulations.
    """
    if not isinstance(config, ExperimentConfig):
        raise ValueError(f"config must be an ExperimentConfig, got {type(config).__name__}")
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if int(record_every) != record_every or record_every < 0:
        raise ValueError(f"record_every must be an integer >= 0, got {record_every!r}")
    p = config.params
    n, steps = p.n_robots, config.steps
    estimates0 = p.initial_spread * rng.standard_normal(n)
    delivered = delivery_mask(steps, n, p.loss_probability, rng)
    k = (steps + record_every - 1) // record_every if record_every else 0
    rec_positions = np.zeros((k, n, 2))
    rec_references = np.zeros((k, n, 2))
    rec_estimates = np.zeros((k, n))
    rec_forces = np.zeros((k, n))
    rec_delivered = np.zeros(steps, dtype=np.int64)
    e_pos = np.empty(n)
    e_dis = np.empty(n - 1)
    params = LoopParams(p.spacing, float(config.stiffness), p.mass, p.drag, p.speed, p.dt,
                        p.consensus_gain, int(p.delay_steps), p.cooperation_kp,
                        p.cooperation_ki, p.tracker_kp, p.tracker_ki, p.force_bound == "net",
                        hose_model_code(p.hose_model), p.start == "cruise")
    record = LoopRecord(rec_positions, rec_references, rec_estimates, rec_forces, rec_delivered)
    _closed_loop(config.path.pieces, np.array(config.fmax), params, estimates0, delivered,
                 int(record_every), e_pos, e_dis, record)
    trace = None
    if record_every:
        times = np.arange(k) * record_every * p.dt
        trace = Trace(times, rec_positions, rec_references, rec_estimates, rec_forces,
                      rec_delivered)
    return ExperimentResult(e_dis, e_pos, trace)


def seed_streams(root_seed: int, n: int) -> list[np.random.Generator]:
    """``n`` independent generators from ``SeedSequence(root_seed).spawn(n)``."""
    if int(n) != n or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    return [np.random.default_rng(s) for s in np.random.SeedSequence(root_seed).spawn(int(n))]


@dataclass(frozen=True)
class HoseEffect:
    """Paired runs without (``Ks = 0``) and with the hose, one pair per seed; the two runs of a
    pair share their random draws (initial estimates and lost messages)."""

    without: list
    """ExperimentResult per seed at Ks = 0."""
    with_hose: list
    """ExperimentResult per seed at the configured Ks."""

    @property
    def growth_percent(self) -> np.ndarray:
        """Per seed, 100 (e_pos(Ks) - e_pos(0)) / e_pos(0)."""
        base = np.array([r.e_pos_total for r in self.without])
        hose = np.array([r.e_pos_total for r in self.with_hose])
        return 100.0 * (hose - base) / base

    def e_pos(self, hose: bool) -> np.ndarray:
        """Per-robot e_pos, shape (seeds, n), m^2."""
        return np.array([r.e_pos for r in (self.with_hose if hose else self.without)])

    def e_dis(self, hose: bool) -> np.ndarray:
        """Per-pair e_dis, shape (seeds, n - 1), m^2."""
        return np.array([r.e_dis for r in (self.with_hose if hose else self.without)])


def hose_effect(config: ExperimentConfig, rngs, record_every: int = 0) -> HoseEffect:
    """Run ``config`` and its ``Ks = 0`` twin once per generator in ``rngs`` (traces sampled
    every ``record_every`` steps, 0 for none)."""
    rngs = list(rngs)
    if not rngs:
        raise ValueError("rngs must hold at least one numpy.random.Generator")
    without, with_hose = [], []
    for rng in rngs:
        state = rng.bit_generator.state
        without.append(run_experiment(replace(config, stiffness=0.0), rng, record_every))
        rng.bit_generator.state = state
        with_hose.append(run_experiment(config, rng, record_every))
    return HoseEffect(without, with_hose)


def parameter_table(params: ControlParams | None = None) -> pd.DataFrame:
    """The fields of :class:`ControlParams` with their values and one-line docstrings (unit and
    origin), for a notebook to show which values are the thesis's and which are ours."""
    import ast
    import inspect

    params = params or ControlParams()
    tree = ast.parse(inspect.getsource(ControlParams))
    body = tree.body[0].body
    docs = {}
    for node, after in zip(body, body[1:], strict=False):
        if isinstance(node, ast.AnnAssign) and isinstance(after, ast.Expr) and isinstance(
                getattr(after, "value", None), ast.Constant):
            docs[node.target.id] = " ".join(str(after.value.value).split())
    return pd.DataFrame([{"parameter": name, "value": getattr(params, name),
                          "meaning (unit; origin)": docs.get(name, "")}
                         for name in params.__dataclass_fields__])


def mean_confidence_interval(values, level: float = 0.95) -> tuple[float, float, float]:
    """Mean and Student-t confidence interval ``(mean, low, high)``; NaN bounds for one value."""
    values = np.asarray(values, dtype=np.float64)
    if values.ndim != 1 or values.size < 1:
        raise ValueError("values must be a non-empty 1-d array")
    return mean_ci(values, level)


def performance_table(effect: HoseEffect, thesis: dict, stiffness: float) -> pd.DataFrame:
    """Tables 3.1/3.2 in long form: one row per (Ks, measure, robot or pair, or total), our seed
    mean and standard deviation in units of 1e-3 m^2 beside the thesis's value (column
    ``thesis``, always the thesis's Ks = 0 and Ks = 40 rows, whatever ``stiffness`` is)."""
    rows = []
    for ks, hose in ((0, False), (stiffness, True)):
        key = 0 if not hose else 40
        for measure in ("e_dis", "e_pos"):
            values = (effect.e_dis if measure == "e_dis" else effect.e_pos)(hose) * 1e3
            mean = values.mean(axis=0)
            sd = values.std(axis=0, ddof=1) if len(values) > 1 else np.full(mean.shape, math.nan)
            for i in range(values.shape[1]):
                reference = thesis[measure][key]
                rows.append({"Ks": ks, "measure": f"{measure}_i (1e-3 m^2)", "i": i,
                             "ours": mean[i], "ours_sd": sd[i],
                             "thesis": reference[i] if i < len(reference) else math.nan})
            total = values.sum(axis=1)
            rows.append({"Ks": ks, "measure": f"{measure} total (1e-3 m^2)", "i": "sum",
                         "ours": total.mean(),
                         "ours_sd": total.std(ddof=1) if len(total) > 1 else math.nan,
                         "thesis": 1e3 * thesis[f"{measure}_total"][key]})
    return pd.DataFrame(rows)


def table_layout(frame: pd.DataFrame) -> pd.DataFrame:
    """Tables 3.1/3.2 as printed in the thesis: rows ``(Ks, measure, source)`` with source
    ``ours`` or ``thesis``, columns robot (or pair) ``0 .. 4`` and ``total``; 1e-3 m^2.

    ``frame`` is one reading of :func:`performance_table`'s output.
    """
    rows = {}
    for record in frame.itertuples(index=False):
        measure = record.measure.split()[0].removesuffix("_i")
        column = "total" if record.i == "sum" else int(record.i)
        for source in ("ours", "thesis"):
            rows.setdefault((record.Ks, measure, source), {})[column] = getattr(record, source)
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index = pd.MultiIndex.from_tuples(table.index, names=["Ks", "measure", "source"])
    return table[sorted(c for c in table.columns if c != "total") + ["total"]]


def effect_measures(effect: HoseEffect, weak_robot: int) -> pd.DataFrame:
    """:func:`growth_measures` for every seed of ``effect``, one row per seed."""
    rows = [growth_measures(without.e_pos, with_hose.e_pos, weak_robot)
            for without, with_hose in zip(effect.without, effect.with_hose, strict=True)]
    return pd.DataFrame(rows)


def increase_table(effect: HoseEffect, thesis: dict) -> pd.DataFrame:
    """Per robot, the e_pos increase with the hose (1e-3 m^2): seed mean, 95 % interval, and the
    thesis's ``e_pos(Ks=40) - e_pos(Ks=0)`` (column ``thesis``)."""
    increase = 1e3 * (effect.e_pos(True) - effect.e_pos(False))
    rows = []
    for i in range(increase.shape[1]):
        mean, low, high = mean_ci(increase[:, i])
        rows.append({"robot": i, "increase": mean, "increase_low": low, "increase_high": high,
                     "without": 1e3 * effect.e_pos(False)[:, i].mean(),
                     "with_hose": 1e3 * effect.e_pos(True)[:, i].mean(),
                     "thesis": thesis["e_pos"][40][i] - thesis["e_pos"][0][i],
                     "n_seeds": increase.shape[0]})
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class HoseModel:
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
    "literal": HoseModel("two_sided", "commanded", "eq. 3.3 as printed", True),
    "net": HoseModel("two_sided", "net", "eq. 3.3 with Fmax bounding drive + hose", True),
    "one_sided": HoseModel("one_sided", "commanded", "variant: hose never tows (not eq. 3.3)",
                           False),
    "load_only": HoseModel("load_only", "commanded",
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


def growth_job(config: dict, rng: np.random.Generator) -> dict:
    """One seed of the hose comparison for several models (a :func:`hosekit.sweeps.run_sweep`
    job): the ``Ks = 0`` run once, then every model at every stiffness, all on the same random
    draws (common random numbers; at ``Ks = 0`` every model is the same).

    ``config`` keys: ``weak_robot``, ``weak_fmax``, ``healthy_fmax`` (N), ``stiffnesses``
    (tuple, N/m), ``models`` (tuple of :data:`MODELS` keys), ``params`` (a
    :class:`ControlParams`, whose hose law and bound are replaced per model), and optionally
    ``labels`` (a dict copied to the output rows). Returns per-robot e_pos (m^2) without the hose
    and per model and stiffness.
    """
    state = rng.bit_generator.state

    def run(stiffness, params):
        rng.bit_generator.state = state
        return run_experiment(weak_robot_config(config["weak_robot"], stiffness,
                                                config["weak_fmax"], config["healthy_fmax"],
                                                params=params), rng).e_pos.tolist()

    with_hose = {}
    for model in config["models"]:
        params = model_params(model, config["params"])
        with_hose[model] = [run(float(ks), params) for ks in config["stiffnesses"]]
    return {"e_pos_without": run(0.0, config["params"]), "e_pos_with": with_hose}


def growth_configs(models, stiffnesses, params: ControlParams | None = None,
                   experiments=("A", "B"), weak_fmax=2.5, healthy_fmax: float = 5.0,
                   **axes) -> list[dict]:
    """The :func:`growth_job` configurations of a sweep: every experiment (``"A"``, ``"B"``),
    every weak-robot bound (``weak_fmax``, N: a number or a list) and the cartesian product of
    ``axes``, each a :class:`ControlParams` field with a list of values (``speed=[0.1, 0.2]``).
    The experiment, the bound and the axis values are copied to ``labels``."""
    import itertools

    models = tuple(validate.choice("models", m, MODELS) for m in models)
    stiffnesses = tuple(validate.non_negative("stiffnesses", k, "N/m") for k in stiffnesses)
    if not models or not stiffnesses:
        raise ValueError("models and stiffnesses must be non-empty")
    params = ControlParams() if params is None else params
    unknown = sorted(set(axes) - set(ControlParams.__dataclass_fields__))
    if unknown:
        raise ValueError(f"axes must be ControlParams fields, got {unknown}")
    fmaxes = list(np.atleast_1d(weak_fmax))
    fmaxes = [validate.positive("weak_fmax", float(f), "N") for f in fmaxes]
    healthy_fmax = validate.positive("healthy_fmax", healthy_fmax, "N")
    configs = []
    for experiment in experiments:
        validate.choice("experiments", experiment, EXPERIMENT_WEAK_ROBOT)
        for fmax in fmaxes:
            for values in itertools.product(*(list(v) for v in axes.values())):
                changes = dict(zip(axes, values, strict=True))
                configs.append({"weak_robot": EXPERIMENT_WEAK_ROBOT[experiment],
                                "weak_fmax": fmax, "healthy_fmax": healthy_fmax,
                                "stiffnesses": stiffnesses, "models": models,
                                "params": replace(params, **changes),
                                "labels": {"experiment": experiment, "weak_fmax": fmax,
                                           **changes}})
    return configs


def run_growth_sweep(configs, n_seeds: int, root_seed: int, progress: bool = True,
                     **sweep_options) -> pd.DataFrame:
    """Run :func:`growth_job` for every configuration and seed on
    :func:`hosekit.sweeps.run_sweep` (local processes by default, Dask when a scheduler is set,
    cached on disk; ``sweep_options`` go to ``run_sweep``). One row per (configuration, seed,
    model, Ks) with the labels and :func:`growth_measures`."""
    from hosekit.sweeps import jobs, run_sweep

    n_seeds = validate.integer("n_seeds", n_seeds, minimum=1)
    sweep = run_sweep(jobs(growth_job, list(configs), n_seeds), root_seed, progress=progress,
                      **sweep_options)
    sweep.raise_if_failed()
    rows = []
    for job, result in sweep.done():
        config = job.config
        without = np.array(result["e_pos_without"])
        for model, per_ks in result["e_pos_with"].items():
            for ks, e_pos in zip(config["stiffnesses"], per_ks, strict=True):
                rows.append({**config["labels"], "model": model, "Ks": ks,
                             "replicate": job.replicate,
                             **growth_measures(without, np.array(e_pos), config["weak_robot"])})
    return pd.DataFrame(rows)


def growth_measures(e_pos_without, e_pos_with, weak_robot: int) -> dict:
    """The hose's effect on one run pair (per-robot e_pos in m^2, without and with the hose):
    ``growth_percent`` of the total, ``weak_change_percent`` of the weak robot's own e_pos,
    ``healthy_increase`` (summed increase of the other robots, m^2), ``damped`` (the increase
    falls strictly with distance from the weak robot on each side, 1.0 or 0.0), and without the
    hose the weak robot's e_pos ``weak_without`` and the other robots' mean ``healthy_without``
    (m^2)."""
    without = np.asarray(e_pos_without, dtype=np.float64)
    with_hose = np.asarray(e_pos_with, dtype=np.float64)
    increase = with_hose - without
    return {"growth_percent": 100.0 * (with_hose.sum() / without.sum() - 1.0),
            "weak_change_percent": 100.0 * (with_hose[weak_robot] / without[weak_robot] - 1.0),
            "healthy_increase": float(np.delete(increase, weak_robot).sum()),
            "damped": float(_damped(increase, weak_robot)),
            "weak_without": float(without[weak_robot]),
            "healthy_without": float(np.delete(without, weak_robot).mean())}


def _damped(increase, weak_robot):
    ahead = increase[weak_robot + 1:]
    behind = increase[:weak_robot][::-1]
    return bool(np.all(np.diff(ahead) < 0) and np.all(np.diff(behind) < 0))


def summarise(frame: pd.DataFrame, by, measures=("growth_percent", "weak_change_percent",
                                                  "healthy_increase", "damped", "weak_without",
                                                  "healthy_without")) -> pd.DataFrame:
    """Seed means of ``measures`` with Student-t 95 % intervals (``<measure>_low``/``_high``)
    per group of ``by`` columns (in the frame's order), and ``n_seeds``:
    :func:`hosekit.stats.summarise` with no rate columns."""
    table = stats_summarise(frame, by, measures, rates=(), sort=False)
    if table.empty:
        return table
    measure_columns = [c for m in measures for c in (m, f"{m}_low", f"{m}_high")]
    return table[[*by, *measure_columns, "n_seeds"]]


def thesis_measures(thesis: dict, weak_robot: int) -> dict:
    """:func:`growth_measures` computed from a thesis table (Ks = 0 and Ks = 40 rows; reference
    values only)."""
    return growth_measures(1e-3 * np.array(thesis["e_pos"][0]),
                           1e-3 * np.array(thesis["e_pos"][40]), weak_robot)


def thesis_consistency(thesis: dict, name: str) -> pd.DataFrame:
    """Whether a thesis table's e_dis can hold together with its e_pos.

    With the references ``L`` apart (``|H(s_i) - H(s_{i+1})| = L``) the triangle inequality gives
    ``| |P_i - P_{i+1}| - L | <= |E_i| + |E_{i+1}|`` for any errors ``E_i = P_i - H(s_i)``, and
    Minkowski's inequality turns it into ``e_dis_i <= (sqrt(e_pos_i) + sqrt(e_pos_{i+1}))^2``.
    If moreover the errors lie along the path (signed lags ``a_i``, as on a straight path), then
    ``|P_i - P_{i+1}| - L = a_i - a_{i+1}`` and ``e_dis_i >= (sqrt(e_pos_i) -
    sqrt(e_pos_{i+1}))^2``.

    Returns one row per Ks and pair with the printed e_dis, both bounds (1e-3 m^2), whether the
    printed value (one decimal, so +- 0.05) lies within them, and for Ks > 0 the largest rms hose
    force the printed e_dis allows, ``Ks sqrt(e_dis + 0.05e-3)`` (N): the spring pulls only as
    much as it is stretched.
    """
    rows = []
    for ks in (0, 40):
        e_pos = np.array(thesis["e_pos"][ks])
        for i, printed in enumerate(thesis["e_dis"][ks]):
            low = (math.sqrt(e_pos[i]) - math.sqrt(e_pos[i + 1])) ** 2
            high = (math.sqrt(e_pos[i]) + math.sqrt(e_pos[i + 1])) ** 2
            rows.append({"table": name, "Ks": ks, "pair": f"{i}-{i + 1}", "e_dis printed": printed,
                         "e_pos_i": e_pos[i], "e_pos_i+1": e_pos[i + 1],
                         "lower bound (errors along the path)": low,
                         "upper bound (any errors)": high,
                         "within lower bound": bool(printed + 0.05 >= low),
                         "within upper bound": bool(printed - 0.05 <= high),
                         "largest rms hose force (N)":
                             ks * math.sqrt(1e-3 * (printed + 0.05)) if ks else math.nan})
    return pd.DataFrame(rows)


def closest_to_thesis(summary: pd.DataFrame, by) -> pd.DataFrame:
    """Per model, the row of a :func:`summarise` table over experiments A and B and the ``by``
    columns whose growths lie closest to the thesis's (smallest ``|growth_A - 95| +
    |growth_B - 96.7|``, percentage points), with both growths, the gap and, without the hose,
    the weak and the healthy robots' e_pos (1e-3 m^2) beside the thesis's."""
    by = list(by)
    wide = summary.pivot_table(index=["model", *by], columns="experiment",
                               values=["growth_percent", "weak_without", "healthy_without"])
    if not {"A", "B"} <= set(wide.columns.get_level_values(1)):
        raise ValueError("summary must hold experiments A and B")
    gap = sum((wide["growth_percent", name] - THESIS_GROWTH_PERCENT[name]).abs()
              for name in ("A", "B"))
    rows = []
    for _, model_gap in gap.groupby(level="model", sort=False):
        key = model_gap.idxmin()
        row = dict(zip(["model", *by], key, strict=True))
        for name, thesis in (("A", THESIS_TABLE_3_1), ("B", THESIS_TABLE_3_2)):
            weak = EXPERIMENT_WEAK_ROBOT[name]
            row[f"growth {name} (%)"] = wide.loc[key, ("growth_percent", name)]
            row[f"growth {name} thesis (%)"] = THESIS_GROWTH_PERCENT[name]
            row[f"weak e_pos {name} without hose (1e-3 m^2)"] = 1e3 * wide.loc[
                key, ("weak_without", name)]
            row[f"weak e_pos {name} thesis"] = thesis["e_pos"][0][weak]
        row["healthy e_pos without hose (1e-3 m^2)"] = 1e3 * wide.loc[
            key, ("healthy_without", "A")]
        row["healthy e_pos thesis"] = float(np.mean(np.delete(THESIS_TABLE_3_1["e_pos"][0], 0)))
        row["gap (percentage points)"] = model_gap.loc[key]
        rows.append(row)
    return pd.DataFrame(rows)


THESIS_TABLES = {"A": THESIS_TABLE_3_1, "B": THESIS_TABLE_3_2}
"""The thesis's table of each experiment (reference values only)."""
REPLICATION_ITEMS = {"A": "Table 3.1 (Exp. A, rear robot weak)",
                     "B": "Table 3.2 (Exp. B, third robot weak)"}
"""Item names of the chapter's rows in data/replication.csv."""
_QUANTITIES = {"growth_percent": "e_pos growth with hose (%)",
               "weak_change_percent": "weak robot's own e_pos change with hose (%)",
               "healthy_increase": "healthy robots' summed e_pos increase with hose (1e-3 m^2)",
               "damped": "share of seeds with increase damped away from weak robot"}


def run_models(models, seeds: dict, stiffness: float = 40.0, weak_fmax: float = 2.5,
               healthy_fmax: float = 5.0, params: ControlParams | None = None,
               record_every: int = 5) -> dict:
    """Experiments A and B for every model, each model on the same seeds (common random
    numbers): ``{(model, experiment): HoseEffect}``.

    ``seeds`` maps an experiment (``"A"``, ``"B"``) to its list of ``numpy.random.SeedSequence``;
    traces are kept every ``record_every`` steps (0 for none).
    """
    for model in models:
        validate.choice("models", model, MODELS)
    effects = {}
    for model in models:
        model_settings = model_params(model, params)
        for name, sequences in seeds.items():
            validate.choice("seeds", name, EXPERIMENT_WEAK_ROBOT)
            config = weak_robot_config(EXPERIMENT_WEAK_ROBOT[name], stiffness, weak_fmax,
                                       healthy_fmax, params=model_settings)
            rngs = [np.random.default_rng(sequence) for sequence in sequences]
            effects[model, name] = hose_effect(config, rngs, record_every)
    return effects


def model_tables(effects: dict, stiffness: float) -> dict:
    """Tables 3.1 and 3.2 (:func:`performance_table`) of every model, one long table per
    experiment with a ``model`` column: ``{experiment: DataFrame}``."""
    tables = {}
    for (model, name), effect in effects.items():
        frame = performance_table(effect, THESIS_TABLES[name], stiffness)
        frame.insert(0, "model", model)
        frame["n_seeds"] = len(effect.without)
        tables.setdefault(name, []).append(frame)
    return {name: pd.concat(frames, ignore_index=True) for name, frames in tables.items()}


def effect_summary(effects: dict) -> pd.DataFrame:
    """Per experiment and model, the seed means and 95 % intervals of :func:`growth_measures`
    (the e_pos measures in 1e-3 m^2) beside the thesis's values (columns ``<measure> (thesis)``;
    the growth is the one §3.4.1 and §3.4.2 quote, from the printed totals, not the 96.4 % and
    98.9 % the rounded per-robot values give)."""
    frames = []
    for (model, name), effect in effects.items():
        frame = effect_measures(effect, EXPERIMENT_WEAK_ROBOT[name])
        frame.insert(0, "model", model)
        frame.insert(0, "experiment", name)
        frames.append(frame)
    summary = summarise(pd.concat(frames, ignore_index=True), ["experiment", "model"])
    for measure in ("healthy_increase", "weak_without", "healthy_without"):
        for column in (measure, f"{measure}_low", f"{measure}_high"):
            summary[column] *= 1e3
    theirs = {name: thesis_measures(THESIS_TABLES[name], weak)
              for name, weak in EXPERIMENT_WEAK_ROBOT.items()}
    for measure in ("weak_change_percent", "healthy_increase", "damped"):
        scale = 1e3 if measure == "healthy_increase" else 1.0
        summary[f"{measure} (thesis)"] = [scale * theirs[e][measure] for e in summary.experiment]
    summary["growth_percent (thesis)"] = summary.experiment.map(THESIS_GROWTH_PERCENT)
    return summary


def replication_rows(summary: pd.DataFrame, profile: str) -> list[dict]:
    """The chapter's rows of data/replication.csv from :func:`effect_summary`: per experiment and
    model the growth, the weak robot's own change, the healthy robots' increase and the damped
    share, the model named in the quantity. A literal-model growth whose whole interval has the
    sign opposite to the thesis's is marked "not replicated"."""
    from hosekit.report import replication_row

    rows = []
    for record in summary.to_dict("records"):
        label = MODELS[record["model"]].label
        for measure, quantity in _QUANTITIES.items():
            low, high = ((math.nan, math.nan) if measure == "damped" else
                         (record[f"{measure}_low"], record[f"{measure}_high"]))
            thesis = record[f"{measure} (thesis)"]
            verdict = ""
            if measure == "growth_percent" and record["model"] == "literal" and (
                    high < 0 < thesis or low > 0 > thesis):
                verdict = " (not replicated: the printed model predicts the opposite sign)"
            rows.append(replication_row(REPLICATION_ITEMS[record["experiment"]],
                                        f"{quantity}, {label}{verdict}", thesis,
                                        record[measure], low, high, record["n_seeds"], profile))
    return rows


def closest_model(summary: pd.DataFrame, exclude=("literal",)) -> tuple[str, pd.Series]:
    """The model of :func:`effect_summary` (other than ``exclude``) whose growth is closest to
    the thesis's, by the mean over experiments of ``|growth - thesis|`` (percentage points); and
    that mean for every model."""
    gap = (summary.growth_percent - summary["growth_percent (thesis)"]).abs()
    distance = gap.groupby(summary.model, sort=False).mean()
    candidates = distance.drop(list(exclude), errors="ignore")
    if candidates.empty:
        raise ValueError("exclude must leave at least one model")
    return str(candidates.idxmin()), distance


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


def sensitivity_sweeps(sizes: dict, models, stiffness: float, params: ControlParams,
                       weak_fmax: float, healthy_fmax: float) -> dict[str, tuple[list, int]]:
    """The notebook's sensitivity sweeps and heat map: sweep name -> ``(growth_configs,
    seeds)`` for :func:`run_growth_sweep`, from ``sizes`` (:func:`profile_sizes`)."""
    def growth(kps=None, **axes):
        if kps is None:
            return growth_configs(models, (stiffness,), params, weak_fmax=weak_fmax,
                                  healthy_fmax=healthy_fmax, **axes)
        # the notebook's axis order: the other axes first, then the gains
        return [config for kp in kps
                for config in growth_configs(models, (stiffness,), params,
                                             weak_fmax=weak_fmax, healthy_fmax=healthy_fmax,
                                             **axes, tracker_kp=[kp], tracker_ki=[kp / 4])]

    return {
        "speed": (growth(speed=sizes["speeds"]), sizes["sensitivity_seeds"]),
        "tracker gains": (growth(kps=sizes["tracker_kps"]), sizes["sensitivity_seeds"]),
        "start": (growth(start=["rest", "cruise"]), sizes["start_seeds"]),
        "speed x gain": (growth(kps=sizes["joint_kps"], speed=sizes["joint_speeds"]),
                         sizes["joint_seeds"]),
        "Ks x Fmax": (growth_configs(models, sizes["sweep_ks"], params, experiments=("A",),
                                     healthy_fmax=healthy_fmax, weak_fmax=sizes["sweep_fmax"]),
                      sizes["sweep_seeds"]),
    }
