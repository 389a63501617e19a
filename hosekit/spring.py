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
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hosekit import validate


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
def _integrate(positions, velocities, forces, tractions, mass, drag, dt, include_tractions):
    """Eq. 3.3 plus drag, one semi-implicit Euler step in place (velocity first, then position).

    With ``include_tractions`` False, ``forces`` already hold the hose forces.
    """
    n = positions.shape[0]
    for i in range(n):
        for axis in range(2):
            total = forces[i, axis] - drag * velocities[i, axis]
            if include_tractions:
                if i > 0:
                    total -= tractions[i - 1, axis]
                if i < n - 1:
                    total += tractions[i, axis]
            velocities[i, axis] += dt * total / mass
            positions[i, axis] += dt * velocities[i, axis]


@njit(cache=True)
def _chain_step(positions, velocities, forces, fmax, spacing, stiffness, mass, drag, dt,
                tractions, bound_net):
    """Advance the chain by ``dt`` under commanded ``forces`` (overwritten with applied ones).

    ``bound_net`` False: clamp the commanded force ``F_i`` to ``Fmax_i`` and add the hose
    (the literal reading of eq. 3.3 and §3.4). True: clamp the sum ``F_i - T_{i-1} + T_i``, so
    the hose cannot drive a robot beyond its own bound (see :data:`FORCE_BOUNDS`).
    """
    _tractions(positions, spacing, stiffness, tractions)
    if bound_net:
        n = positions.shape[0]
        for i in range(n):
            for axis in range(2):
                if i > 0:
                    forces[i, axis] -= tractions[i - 1, axis]
                if i < n - 1:
                    forces[i, axis] += tractions[i, axis]
    _clamp_forces(forces, fmax)
    _integrate(positions, velocities, forces, tractions, mass, drag, dt, not bound_net)


FORCE_BOUNDS = ("commanded", "net")
"""Two readings of the bound of §3.4. ``"commanded"``: ``F'_i`` of §3.4 is the robot's own
(tracker) force, and the hose force of eq. 3.3 adds to it unbounded, so a healthy robot can tow a
weak one. ``"net"``: the bound applies to the whole of eq. 3.3's numerator
``F_i - T_{i-1} + T_i`` (the thesis says ``F_i`` 'is derived from equation (3.3)'): a robot's drive
cannot be pushed past its own limit by the hose, as with non-backdrivable wheels."""


def check_force_bound(force_bound):
    """Return ``force_bound`` if it is one of :data:`FORCE_BOUNDS`, else raise ``ValueError``."""
    if force_bound not in FORCE_BOUNDS:
        raise ValueError(f"force_bound must be one of {FORCE_BOUNDS}, got {force_bound!r}")
    return force_bound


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


def hose_forces(positions, spacing: float, stiffness: float) -> np.ndarray:
    """Net hose force on each robot, ``-T_{i-1} + T_i`` (eq. 3.3), as an ``(n, 2)`` array in N."""
    tractions = spring_tractions(positions, spacing, stiffness)
    net = np.zeros((tractions.shape[0] + 1, 2))
    net[:-1] += tractions
    net[1:] -= tractions
    return net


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
    """

    def __init__(self, positions, spacing, stiffness, mass, fmax, drag=0.0, velocities=None,
                 force_bound="commanded"):
        self.force_bound = check_force_bound(force_bound)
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

    @classmethod
    def straight(cls, n_robots, spacing, stiffness, mass, fmax, drag=0.0, heading=0.0,
                 force_bound="commanded"):
        """``n_robots`` at rest on a straight line from the origin, exactly ``spacing`` apart."""
        if int(n_robots) != n_robots or n_robots < 2:
            raise ValueError(f"n_robots must be an integer >= 2, got {n_robots!r}")
        offsets = np.arange(int(n_robots))[:, None] * float(spacing)
        positions = offsets * np.array([math.cos(heading), math.sin(heading)])
        return cls(positions, spacing, stiffness, mass, fmax, drag, force_bound=force_bound)

    @property
    def tractions(self) -> np.ndarray:
        """Tractions ``T_i`` (eq. 3.2) at the current positions, ``(n - 1, 2)`` in N."""
        _tractions(self.positions, self.spacing, self.stiffness, self._tractions)
        return self._tractions.copy()

    def step(self, forces, dt: float) -> np.ndarray:
        """Advance by ``dt`` seconds under the commanded ``forces`` (N, ``(n, 2)``); return the
        bounded forces applied (own force, or own plus hose for ``force_bound="net"``)."""
        forces = np.asarray(forces, dtype=np.float64)
        if forces.shape != self.positions.shape:
            raise ValueError(f"forces must have shape {self.positions.shape}, got {forces.shape}")
        dt = validate.positive("dt", dt, "s")
        self._forces[:] = forces
        _chain_step(self.positions, self.velocities, self._forces, self.fmax, self.spacing,
                    self.stiffness, self.mass, self.drag, dt, self._tractions,
                    self.force_bound == "net")
        return self._forces.copy()
