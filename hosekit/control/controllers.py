"""The two PI laws of the distributed control scheme (thesis §3.3.4, §3.3.5, Fig. 3.4).

- Cooperation module, eq. 3.6: the ``i``-th virtual robot moves along the path at
  ``u_i = v + Kp e_i + Ki int e_i``, with ``e_i = psi_H(xi_i, L, i) - s_i`` the gap between where
  the robot's own estimate ``xi_i`` of the coordination variable says it should be and where its
  virtual robot is.
- Reference tracker: the physical robot ``i`` is driven by the force
  ``F_i = Kp (H(s_i) - P_i) + Ki int (H(s_i) - P_i)`` in x and y (Fig. 3.4; the thesis names it
  a PI controller and gives no gains, so the gains are ours).

Both update their integral state in place; the kernels (:func:`cooperation_velocity_kernel`,
:func:`tracker_force_kernel`) are called from the closed loop of :mod:`hosekit.ch3.experiments`,
the Python wrappers of the same names without ``_kernel`` serve tests and exploration.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def cooperation_velocity_kernel(error, integral, speed, kp, ki, dt):
    """Eq. 3.6 for one virtual robot: integrate ``error`` (m) and return ``u_i`` (m/s).

    ``integral`` is a length-1 array holding ``int e dt`` (m s), updated in place.
    """
    integral[0] += error * dt
    return speed + kp * error + ki * integral[0]


@njit(cache=True)
def tracker_force_kernel(reference, position, integral, kp, ki, dt, out):
    """The PI reference tracker for one robot: ``out = Kp e + Ki int e`` with
    ``e = reference - position`` (2-vectors, m); ``integral`` (m s) is updated in place."""
    for axis in range(2):
        error = reference[axis] - position[axis]
        integral[axis] += error * dt
        out[axis] = kp * error + ki * integral[axis]


def _check_gains(kp, ki, dt):
    for name, value in (("kp", kp), ("ki", ki)):
        if not np.isfinite(value) or value < 0:
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    if not np.isfinite(dt) or dt <= 0:
        raise ValueError(f"dt must be a finite number > 0 s, got {dt!r}")


def cooperation_velocity(error: float, integral: np.ndarray, speed: float, kp: float,
                         ki: float, dt: float) -> float:
    """Velocity ``u_i`` (m/s) of a virtual robot along the path, eq. 3.6.

    Parameters
    ----------
    error : float
        ``psi_H(xi_i, L, i) - s_i`` in m.
    integral : (1,) float64 array
        Running ``int e dt`` in m s, updated in place.
    speed : float
        ``v``, the desired speed of the formation in m/s.
    kp, ki : float
        Gains in 1/s and 1/s^2 (>= 0).
    dt : float
        Time step in s (> 0).
    """
    _check_gains(kp, ki, dt)
    if not (isinstance(integral, np.ndarray) and integral.shape == (1,)
            and integral.dtype == np.float64):
        raise ValueError("integral must be a float64 array of shape (1,)")
    return float(cooperation_velocity_kernel(float(error), integral, float(speed), kp, ki, dt))


def tracker_force(reference, position, integral: np.ndarray, kp: float, ki: float,
                  dt: float) -> np.ndarray:
    """Force (N, shape ``(2,)``) the PI reference tracker commands, before the ``Fmax`` clamp.

    ``reference`` is ``H(s_i)`` and ``position`` is ``P_i`` (m); ``integral`` is a float64
    ``(2,)`` array (m s) updated in place; ``kp`` in N/m, ``ki`` in N/(m s); ``dt`` in s.
    """
    _check_gains(kp, ki, dt)
    if not (isinstance(integral, np.ndarray) and integral.shape == (2,)
            and integral.dtype == np.float64):
        raise ValueError("integral must be a float64 array of shape (2,)")
    out = np.empty(2)
    tracker_force_kernel(np.asarray(reference, dtype=np.float64),
                         np.asarray(position, dtype=np.float64), integral, kp, ki, dt, out)
    return out
