"""Chapter 3's closed loop (Fig. 3.4) as one numba kernel, and the runs built on it.

One closed-loop step, for every robot ``i``:

1. Consensus module (eq. 3.5): update the local estimate ``xi_i`` of the coordination variable
   from whatever messages arrived (:func:`hosekit.control.consensus.consensus_step`).
2. Cooperation module (eq. 3.6): move the virtual robot ``s_i`` at
   ``u_i = v + Kp e_i + Ki int e_i``, ``e_i = psi_H(xi_i, L, i) - s_i``.
3. Reference tracker: PI force towards ``H(s_i)``, clamped to ``Fmax_i`` (§3.4).
4. Spring chain (eq. 3.2) and dynamics (eq. 3.3, plus our viscous drag) advance ``P_i``.

The measures of §3.2.3 are accumulated on the way: ``e_dis_i`` is the time mean of
``(|P_i - P_{i+1}| - L)^2`` and ``e_pos_i`` the time mean of ``|P_i - H(s_i)|^2`` (m^2).
:func:`run_experiment` runs one :class:`~hosekit.ch3.settings.ExperimentConfig`,
:func:`hose_effect` a configuration and its ``Ks = 0`` twin on common random numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from numba import njit

from hosekit.ch3.settings import ExperimentConfig
from hosekit.control.consensus import consensus_step, delivery_mask
from hosekit.control.controllers import cooperation_velocity_kernel, tracker_force_kernel
from hosekit.control.path import formation_position, path_point
from hosekit.spring import chain_step, hose_model_code
from hosekit.sweeps import job_streams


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
    """``n`` independent generators from the streams of ``root_seed``
    (:func:`hosekit.sweeps.job_streams`)."""
    if int(n) != n or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    return [np.random.default_rng(s) for s in job_streams(root_seed, int(n))]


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


__all__ = ["ExperimentResult", "HoseEffect", "LoopParams", "LoopRecord", "Trace", "hose_effect",
           "run_experiment", "seed_streams"]
