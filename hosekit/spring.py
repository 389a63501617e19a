"""The clamped spring chain: the simplified hose of thesis §3.2.2 (eq. 3.2, 3.3) and the force
bound of §3.4.

``n`` robots at positions ``P_i`` (``(n, 2)`` float64, metres) are linked in a chain; the hose
segment between robots ``i`` and ``i + 1`` has nominal length ``L``. A segment pulls its two robots
towards each other with the traction of eq. 3.2,

    T_i = Ks * max(0, |P_i - P_{i+1}| - L) * (cos beta_i, sin beta_i),

where ``beta_i`` is the angle of the line from ``P_i`` to ``P_{i+1}``; a segment shorter than ``L``
(slack, compressed or folded) exerts no force. Robot ``i`` moves by eq. 3.3,

    m dV_i/dt = F'_i - T_{i-1} + T_i   (- b V_i, see below),

with ``T_{-1} = T_{n-1} = 0`` and ``F'_i`` the commanded force clamped to ``Fmax_i`` (§3.4):
``F'_i = F_i / max(1, |F_i| / Fmax_i)``.

The viscous drag ``-b V_i`` is **our addition**: eq. 3.3 has no dissipation, and a PI force law
(the reference tracker of Fig. 3.4) on an undamped mass ``m s^2`` is unstable whatever its gains
(characteristic polynomial ``m s^3 + Kp s + Ki`` lacks its ``s^2`` term). With drag the closed
loop ``m s^3 + b s^2 + Kp s + Ki`` is stable when ``b Kp > m Ki`` (Routh). ``b = 0`` recovers
eq. 3.3 exactly.

Under eq. 3.3 as printed a segment's forces on its two robots are equal and opposite, so a hose
that holds a healthy robot back tows the robot behind it forward by the same force. Two declared
options leave the printed model: :data:`HOSE_MODELS` (a hose that never tows, or that can load a
drive but never help it) and :data:`FORCE_BOUNDS` (what ``Fmax_i`` bounds).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hosekit import validate

# kernel codes of HOSE_MODELS (below)
_TWO_SIDED, _ONE_SIDED, _LOAD_ONLY = range(3)


@njit(cache=True)
def _tractions(positions, spacing, stiffness, out):
    """Eq. 3.2: write ``T_i`` (pointing from robot ``i`` to ``i + 1``) into ``out[i]``."""
    for i in range(positions.shape[0] - 1):
        dx = positions[i + 1, 0] - positions[i, 0]
        dy = positions[i + 1, 1] - positions[i, 1]
        distance = math.sqrt(dx * dx + dy * dy)
        stretch = distance - spacing
        if stretch > 0.0 and distance > 0.0:
            scale = stiffness * stretch / distance
            out[i, 0] = scale * dx
            out[i, 1] = scale * dy
        else:
            # slack or compressed: the clamped spring exerts nothing (§3.2.2)
            out[i, 0] = 0.0
            out[i, 1] = 0.0


@njit(cache=True)
def _clamp_forces(forces, fmax):
    """§3.4: ``F'_i = F_i / max(1, |F_i| / Fmax_i)``, in place."""
    for i in range(forces.shape[0]):
        norm = math.sqrt(forces[i, 0] ** 2 + forces[i, 1] ** 2)
        if norm > fmax[i]:
            scale = fmax[i] / norm
            forces[i, 0] *= scale
            forces[i, 1] *= scale


@njit(cache=True)
def _hose_forces(positions, drive, spacing, stiffness, model, tractions, out):
    """The hose's force on every robot under ``model`` (a code of :data:`HOSE_MODELS`), in place.

    ``tractions`` receives eq. 3.2's ``T_i``; ``drive`` is each robot's commanded force, whose
    direction ``load_only`` needs.
    """
    _tractions(positions, spacing, stiffness, tractions)
    n = positions.shape[0]
    for i in range(n):
        hx = 0.0
        hy = 0.0
        if i > 0:
            # -T_{i-1}: the segment behind holds robot i back (eq. 3.3)
            hx -= tractions[i - 1, 0]
            hy -= tractions[i - 1, 1]
        if i < n - 1 and model != _ONE_SIDED:
            # +T_i: the segment ahead tows robot i forward (eq. 3.3); one_sided drops it
            hx += tractions[i, 0]
            hy += tractions[i, 1]
        if model == _LOAD_ONLY:
            # only the part opposing the robot's own drive acts: the wheels neither slip
            # sideways nor can be back-driven, so the hose can load the drive, never help it
            norm = math.sqrt(drive[i, 0] ** 2 + drive[i, 1] ** 2)
            along = 0.0
            if norm > 0.0:
                along = min(0.0, (hx * drive[i, 0] + hy * drive[i, 1]) / norm)
                hx = along * drive[i, 0] / norm
                hy = along * drive[i, 1] / norm
            else:
                hx = 0.0
                hy = 0.0
        out[i, 0] = hx
        out[i, 1] = hy


@njit(cache=True)
def _integrate(positions, velocities, drive, hose, mass, drag, dt):
    """Eq. 3.3 plus drag, ``m dV/dt = drive + hose - b V``: one semi-implicit Euler step in place
    (velocity first, then position)."""
    for i in range(positions.shape[0]):
        for axis in range(2):
            total = drive[i, axis] + hose[i, axis] - drag * velocities[i, axis]
            velocities[i, axis] += dt * total / mass
            positions[i, axis] += dt * velocities[i, axis]


@njit(cache=True)
def chain_step(positions, velocities, forces, fmax, spacing, stiffness, mass, drag, dt,
               tractions, hose, bound_net, model):
    """Advance the chain by ``dt`` under commanded ``forces``, overwritten with the robots' own
    (drive) forces actually applied; ``hose`` receives the hose's forces.

    ``bound_net`` False: ``F'_i`` = the commanded force clamped to ``Fmax_i``, the hose adds to
    it (the literal §3.4 with eq. 3.3). True: the sum ``F_i + hose_i`` is clamped, and the drive
    is whatever remains once the hose is subtracted (see :data:`FORCE_BOUNDS`).
    """
    _hose_forces(positions, forces, spacing, stiffness, model, tractions, hose)
    if bound_net:
        forces += hose
        _clamp_forces(forces, fmax)
        forces -= hose
    else:
        _clamp_forces(forces, fmax)
    _integrate(positions, velocities, forces, hose, mass, drag, dt)


HOSE_MODELS = ("two_sided", "one_sided", "load_only")
"""How a stretched segment acts on its two robots.

- ``"two_sided"``: eq. 3.3 as printed, ``m dV_i/dt = F'_i - T_{i-1} + T_i``. A segment pulls its
  two robots towards each other with equal and opposite forces: whatever holds the robot ahead
  back tows the robot behind forward by the same amount (action and reaction).
- ``"one_sided"``: **not the printed model.** Eq. 3.3 without the towing term ``+T_i``: a
  segment holds back the robot ahead of it and never tows the one behind. Momentum is not
  conserved: the hose behaves as if anchored to the ground at the robot behind.
- ``"load_only"``: **not the printed model.** Both terms of eq. 3.3, but the part of a robot's
  hose force along its own commanded force that would *help* the drive is dropped (a
  non-backdrivable drive that the hose can load but never push along); the part that opposes the
  drive and the part across it act in full. A robot with no commanded force feels the whole hose.
"""
def hose_model_code(hose_model: str) -> int:
    """The kernel code of ``hose_model`` (one of :data:`HOSE_MODELS`); ``ValueError`` otherwise."""
    return HOSE_MODELS.index(validate.choice("hose_model", hose_model, HOSE_MODELS))


FORCE_BOUNDS = ("commanded", "net")
"""Two readings of the bound ``F'_i = F_i / max(1, |F_i| / Fmax_i)`` of §3.4.

- ``"commanded"`` (the literal reading): ``F_i`` is the robot's own (tracker) force; it is
  bounded, and the hose force of eq. 3.3 adds to it unbounded, so a healthy robot can tow a weak
  one and a stretched hose can hold a healthy robot back below what its drive would do alone.
- ``"net"``: the bound applies to the whole of eq. 3.3's numerator ``F_i - T_{i-1} + T_i`` (the
  thesis says ``F_i`` 'is derived from equation (3.3)'). The sum of drive and hose never exceeds
  ``Fmax_i``, whatever the hose does, so the robot's own drive is *unbounded*: a robot held back
  by a hose force ``T`` drives with up to ``Fmax_i + T`` and the hose costs it nothing once the
  robot is saturated, while a hose pulling a saturated robot forward is cancelled by its drive.
  It is a bound on each robot's acceleration force, not a model of any drive.
"""


def check_force_bound(force_bound):
    """Return ``force_bound`` if it is one of :data:`FORCE_BOUNDS`, else raise ``ValueError``."""
    return validate.choice("force_bound", force_bound, FORCE_BOUNDS)


def _check_positions(positions):
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    if positions.ndim != 2 or positions.shape[1] != 2 or positions.shape[0] < 2:
        raise ValueError(f"positions must have shape (n, 2) with n >= 2, got {positions.shape}")
    if not np.all(np.isfinite(positions)):
        raise ValueError("positions must be finite")
    return positions




def spring_tractions(positions, spacing: float, stiffness: float) -> np.ndarray:
    """Tractions of the clamped spring chain, eq. 3.2.

    Parameters
    ----------
    positions : (n, 2) array
        Robot positions ``P_i`` in metres, rear robot first.
    spacing : float
        Nominal segment length ``L`` in metres (> 0).
    stiffness : float
        Spring constant ``Ks`` in N/m (>= 0; 0 means no hose).

    Returns
    -------
    (n - 1, 2) array
        ``T_i`` in newtons, pointing from robot ``i`` to robot ``i + 1``; zero for segments not
        longer than ``spacing``.
    """
    positions = _check_positions(positions)
    spacing = validate.positive("spacing", spacing, "m")
    stiffness = validate.non_negative("stiffness", stiffness, "N/m")
    out = np.empty((positions.shape[0] - 1, 2))
    _tractions(positions, spacing, stiffness, out)
    return out


def hose_forces(positions, spacing: float, stiffness: float, hose_model: str = "two_sided",
                drive=None) -> np.ndarray:
    """The hose's force on each robot, an ``(n, 2)`` array in N.

    Parameters
    ----------
    positions : (n, 2) array
        Robot positions in m, rear robot first.
    spacing, stiffness : float
        ``L`` in m and ``Ks`` in N/m, as in :func:`spring_tractions`.
    hose_model : str
        One of :data:`HOSE_MODELS`; ``"two_sided"`` is eq. 3.3's ``-T_{i-1} + T_i``.
    drive : (n, 2) array, optional
        Each robot's commanded force in N (needed by ``"load_only"``; default zero).
    """
    positions = _check_positions(positions)
    spacing = validate.positive("spacing", spacing, "m")
    stiffness = validate.non_negative("stiffness", stiffness, "N/m")
    model = hose_model_code(hose_model)
    drive = np.zeros_like(positions) if drive is None else np.array(drive, dtype=np.float64)
    if drive.shape != positions.shape or not np.all(np.isfinite(drive)):
        raise ValueError(f"drive must be a finite array of shape {positions.shape}, "
                         f"got shape {drive.shape}")
    tractions = np.empty((positions.shape[0] - 1, 2))
    out = np.empty_like(positions)
    _hose_forces(positions, drive, spacing, stiffness, model, tractions, out)
    return out


def clamp_forces(forces, fmax) -> np.ndarray:
    """Each robot's force bounded in norm by ``Fmax_i`` (§3.4); returns a new ``(n, 2)`` array.

    ``fmax`` is a scalar or one value per robot, in newtons (> 0).
    """
    forces = np.array(forces, dtype=np.float64)
    if forces.ndim != 2 or forces.shape[1] != 2:
        raise ValueError(f"forces must have shape (n, 2), got {forces.shape}")
    fmax = _check_fmax(fmax, forces.shape[0])
    _clamp_forces(forces, fmax)
    return forces


def _check_fmax(fmax, n):
    fmax = np.broadcast_to(np.asarray(fmax, dtype=np.float64), (n,)).copy()
    if not np.all(np.isfinite(fmax)) or np.any(fmax <= 0):
        raise ValueError(f"fmax must be finite and > 0 N for every robot, got {fmax}")
    return fmax


class SpringChain:
    """Robots linked by a clamped spring chain (thesis §3.2.2), stepped under commanded forces.

    The object owns ``positions`` and ``velocities`` (``(n, 2)`` float64, SI units); ``step``
    hands them to the private kernels.

    Parameters
    ----------
    positions : (n, 2) array
        Initial robot positions in m, rear robot first.
    spacing : float
        Nominal segment length ``L`` in m (thesis §3.4: 0.2 m).
    stiffness : float
        ``Ks`` in N/m (thesis §3.4: 0 without hose, 40 with).
    mass : float
        Robot mass ``m`` in kg (> 0).
    fmax : float or (n,) array
        Force bound per robot in N (§3.4).
    drag : float
        Viscous drag ``b`` in N s/m (>= 0); our addition, see the module docstring.
    velocities : (n, 2) array, optional
        Initial velocities in m/s (default zero).
    force_bound : {"commanded", "net"}
        What ``fmax`` bounds, see :data:`FORCE_BOUNDS`.
    hose_model : {"two_sided", "one_sided", "load_only"}
        How a segment acts on its robots, see :data:`HOSE_MODELS` (eq. 3.3: ``"two_sided"``).
    """

    def __init__(self, positions, spacing, stiffness, mass, fmax, drag=0.0, velocities=None,
                 force_bound="commanded", hose_model="two_sided"):
        self.force_bound = check_force_bound(force_bound)
        self.hose_model = hose_model
        self._model = hose_model_code(hose_model)
        self.positions = _check_positions(positions).copy()
        n = self.positions.shape[0]
        self.spacing = validate.positive("spacing", spacing, "m")
        self.stiffness = validate.non_negative("stiffness", stiffness, "N/m")
        self.mass = validate.positive("mass", mass, "kg")
        self.drag = validate.non_negative("drag", drag, "N s/m")
        self.fmax = _check_fmax(fmax, n)
        if velocities is None:
            self.velocities = np.zeros_like(self.positions)
        else:
            self.velocities = np.array(velocities, dtype=np.float64)
            if self.velocities.shape != self.positions.shape:
                raise ValueError(f"velocities must have shape {self.positions.shape}, "
                                 f"got {self.velocities.shape}")
        self._tractions = np.zeros((n - 1, 2))
        self._forces = np.zeros((n, 2))
        self._hose = np.zeros((n, 2))

    @classmethod
    def straight(cls, n_robots, spacing, stiffness, mass, fmax, drag=0.0, heading=0.0,
                 force_bound="commanded", hose_model="two_sided"):
        """``n_robots`` at rest on a straight line from the origin, exactly ``spacing`` apart."""
        n_robots = validate.integer("n_robots", n_robots, minimum=2)
        offsets = np.arange(n_robots)[:, None] * float(spacing)
        positions = offsets * np.array([math.cos(heading), math.sin(heading)])
        return cls(positions, spacing, stiffness, mass, fmax, drag, force_bound=force_bound,
                   hose_model=hose_model)

    @property
    def tractions(self) -> np.ndarray:
        """Tractions ``T_i`` (eq. 3.2) at the current positions, ``(n - 1, 2)`` in N."""
        _tractions(self.positions, self.spacing, self.stiffness, self._tractions)
        return self._tractions.copy()

    @property
    def hose(self) -> np.ndarray:
        """The hose's force on each robot at the last :meth:`step`, ``(n, 2)`` in N."""
        return self._hose.copy()

    def step(self, forces, dt: float) -> np.ndarray:
        """Advance by ``dt`` seconds under the commanded ``forces`` (N, ``(n, 2)``); return the
        robots' own (drive) forces applied, ``(n, 2)`` in N. Under ``force_bound="commanded"``
        they are the commanded forces clamped to ``fmax``; under ``"net"`` drive plus hose is
        clamped, so the drive itself may exceed ``fmax`` (:data:`FORCE_BOUNDS`)."""
        forces = np.asarray(forces, dtype=np.float64)
        if forces.shape != self.positions.shape:
            raise ValueError(f"forces must have shape {self.positions.shape}, got {forces.shape}")
        dt = validate.positive("dt", dt, "s")
        self._forces[:] = forces
        chain_step(self.positions, self.velocities, self._forces, self.fmax, self.spacing,
                   self.stiffness, self.mass, self.drag, dt, self._tractions, self._hose,
                   self.force_bound == "net", self._model)
        return self._forces.copy()
