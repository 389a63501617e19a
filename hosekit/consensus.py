"""The path, the formation along it and the consensus estimator (thesis §3.2.1, §3.3).

- :class:`Path` is ``H(s)``, parameterised by the distance ``s`` travelled along it (§3.2.1),
  built from straight pieces and circular arcs so that ``s`` is the exact arc length. The thesis
  does not give the equation of its path (Fig. 3.5); :meth:`Path.s_curve` is **our choice**.
  Beyond its ends the path is continued along its end tangents, so ``H`` is defined for every
  ``s``.
- :meth:`Path.lookahead` is ``phi_H(s, L)``, the closest ``s' > s`` with ``|H(s) - H(s')| = L``;
  :meth:`Path.formation` gives ``psi_H(s, L, i)`` (eq. 3.1) for ``i = 0 .. n-1``.
- :func:`simulate_consensus` runs the consensus estimator of eq. 3.5 over a lossy, optionally
  delayed, all-to-all network (Figs. 3.2, 3.3). The same kernel, :func:`_consensus_step`, runs
  inside the closed-loop simulation of :mod:`hosekit.consensus_experiments`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

# Columns of the piece table: start arc length, start point, start heading, curvature, length.
_S0, _X0, _Y0, _HEADING, _CURVATURE, _LENGTH = range(6)


@njit(cache=True)
def _piece_index(pieces, s):
    """Index of the last piece whose start is <= s (0 for s before the start)."""
    k = 0
    for j in range(1, pieces.shape[0]):
        if pieces[j, _S0] <= s:
            k = j
        else:
            break
    return k


@njit(cache=True)
def _path_point(pieces, s):
    """``H(s)`` and the unit tangent ``H'(s)`` as a 4-tuple ``(x, y, tx, ty)``."""
    k = _piece_index(pieces, s)
    ds = s - pieces[k, _S0]
    heading = pieces[k, _HEADING]
    curvature = pieces[k, _CURVATURE]
    if k == pieces.shape[0] - 1 or (k == 0 and ds < 0.0):
        # tangent continuation after the end (the sentinel last piece) and before the start
        curvature = 0.0
    if curvature == 0.0:
        c, sn = math.cos(heading), math.sin(heading)
        return pieces[k, _X0] + ds * c, pieces[k, _Y0] + ds * sn, c, sn
    angle = heading + curvature * ds
    x = pieces[k, _X0] + (math.sin(angle) - math.sin(heading)) / curvature
    y = pieces[k, _Y0] - (math.cos(angle) - math.cos(heading)) / curvature
    return x, y, math.cos(angle), math.sin(angle)


@njit(cache=True)
def _chord_residual(pieces, x0, y0, s_ahead, spacing):
    """``|H(s_ahead) - (x0, y0)| - L`` and its derivative in ``s_ahead``."""
    x, y, tx, ty = _path_point(pieces, s_ahead)
    dx, dy = x - x0, y - y0
    chord = math.sqrt(dx * dx + dy * dy)
    if chord > 0.0:
        return chord - spacing, (dx * tx + dy * ty) / chord
    return -spacing, 1.0


@njit(cache=True)
def _lookahead(pieces, s, spacing):
    """``phi_H(s, L)``: the first ``s' > s`` with ``|H(s) - H(s')| = L``.

    Since a chord is never longer than its arc, the root lies at or beyond ``s + L``; we march
    from there in steps of ``L / 4`` to bracket the first sign change, then refine with Newton
    steps safeguarded by bisection (tolerance 1e-13 m).
    """
    x0, y0, _, _ = _path_point(pieces, s)
    low = s + spacing
    f_low, _ = _chord_residual(pieces, x0, y0, low, spacing)
    if f_low >= -1e-13:
        return low
    step = 0.25 * spacing
    high = low + step
    f_high, _ = _chord_residual(pieces, x0, y0, high, spacing)
    for _ in range(100000):
        if f_high >= 0.0:
            break
        low, f_low = high, f_high
        high = low + step
        f_high, _ = _chord_residual(pieces, x0, y0, high, spacing)
    guess = low - f_low * (high - low) / (f_high - f_low)
    for _ in range(100):
        f, slope = _chord_residual(pieces, x0, y0, guess, spacing)
        if abs(f) < 1e-13:
            return guess
        if f < 0.0:
            low = guess
        else:
            high = guess
        nxt = guess - f / slope if slope > 0.0 else 0.5 * (low + high)
        if not (low < nxt < high):
            nxt = 0.5 * (low + high)
        if high - low < 1e-14:
            return nxt
        guess = nxt
    return guess


@njit(cache=True)
def _formation_position(pieces, s, spacing, index):
    """Eq. 3.1: ``psi_H(s, L, i)``, ``i`` applications of ``phi_H`` to ``s``."""
    for _ in range(index):
        s = _lookahead(pieces, s, spacing)
    return s


@njit(cache=True)
def _points(pieces, arc_lengths, out):
    for k in range(arc_lengths.shape[0]):
        x, y, _, _ = _path_point(pieces, arc_lengths[k])
        out[k, 0] = x
        out[k, 1] = y


@njit(cache=True)
def _formation(pieces, s, spacing, out):
    out[0] = s
    for i in range(1, out.shape[0]):
        out[i] = _lookahead(pieces, out[i - 1], spacing)


class Path:
    """A planar path ``H(s)`` parameterised by arc length (thesis §3.2.1).

    Built from a start point and heading and a list of pieces ``(length, curvature)``: a piece
    with curvature 0 is straight, otherwise a circular arc of radius ``1/|curvature|`` (positive
    turns left). Beyond ``[0, length]`` the path continues along its end tangents.

    Parameters
    ----------
    pieces : sequence of (float, float)
        ``(length in m > 0, curvature in 1/m)`` for each piece, in order.
    start : (float, float)
        ``H(0)`` in m.
    heading : float
        Direction of ``H'(0)`` in rad from the x axis.
    """

    def __init__(self, pieces, start=(0.0, 0.0), heading=0.0):
        pieces = [tuple(map(float, p)) for p in pieces]
        if not pieces:
            raise ValueError("pieces must hold at least one (length, curvature) pair")
        for length, curvature in pieces:
            if not math.isfinite(length) or length <= 0:
                raise ValueError(f"each piece length must be a finite number > 0 m, got {length}")
            if not math.isfinite(curvature):
                raise ValueError(f"each piece curvature must be finite (1/m), got {curvature}")
        table = np.zeros((len(pieces) + 1, 6))
        s0, (x, y), angle = 0.0, map(float, start), float(heading)
        for k, (length, curvature) in enumerate(pieces):
            table[k] = (s0, x, y, angle, curvature, length)
            end = angle + curvature * length
            if curvature == 0.0:
                x, y = x + length * math.cos(angle), y + length * math.sin(angle)
            else:
                x = x + (math.sin(end) - math.sin(angle)) / curvature
                y = y - (math.cos(end) - math.cos(angle)) / curvature
            angle = end
            s0 += length
        table[-1] = (s0, x, y, angle, 0.0, math.inf)
        self._pieces = table
        self.length = s0
        """Total arc length in m (the goal is ``H(length)``)."""
        self.min_radius = min((1.0 / abs(c) for _, c in pieces if c != 0.0), default=math.inf)
        """Smallest radius of curvature in m."""

    @classmethod
    def straight(cls, length: float, heading: float = 0.0, start=(0.0, 0.0)) -> Path:
        """A straight path of ``length`` m along ``heading`` rad."""
        return cls([(length, 0.0)], start=start, heading=heading)

    @classmethod
    def s_curve(cls, straight: float = 1.0, radius: float = 1.0, middle: float = 0.5,
                turn: float = math.pi / 2) -> Path:
        """Our choice of curved path (the thesis's Fig. 3.5 gives none): straight, left arc,
        straight, right arc, straight; lengths in m, ``turn`` in rad per arc.

        The default runs ``2 straight + middle + 2 radius turn`` = 5.64 m from the origin
        heading east, ending heading east again at (4.0, 2.5) m.
        """
        for name, value in (("straight", straight), ("radius", radius), ("middle", middle),
                            ("turn", turn)):
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        return cls([(straight, 0.0), (radius * turn, 1.0 / radius), (middle, 0.0),
                    (radius * turn, -1.0 / radius), (straight, 0.0)])

    def point(self, s) -> np.ndarray:
        """``H(s)`` in m: shape ``(2,)`` for a scalar ``s``, ``(k, 2)`` for ``k`` values."""
        arc = np.asarray(s, dtype=np.float64)
        if not np.all(np.isfinite(arc)):
            raise ValueError("s must be finite")
        flat = np.ascontiguousarray(arc.reshape(-1))
        out = np.empty((flat.shape[0], 2))
        _points(self._pieces, flat, out)
        return out[0] if arc.ndim == 0 else out.reshape(arc.shape + (2,))

    def lookahead(self, s: float, spacing: float) -> float:
        """``phi_H(s, L)`` (§3.2.1): the closest ``s' > s`` with ``|H(s) - H(s')| = L``."""
        s, spacing = self._check(s, spacing)
        return float(_lookahead(self._pieces, s, spacing))

    def formation(self, s: float, spacing: float, n_robots: int) -> np.ndarray:
        """``psi_H(s, L, i)`` for ``i = 0 .. n_robots - 1`` (eq. 3.1): arc lengths, rear first."""
        s, spacing = self._check(s, spacing)
        if int(n_robots) != n_robots or n_robots < 1:
            raise ValueError(f"n_robots must be an integer >= 1, got {n_robots!r}")
        out = np.empty(int(n_robots))
        _formation(self._pieces, s, spacing, out)
        return out

    def _check(self, s, spacing):
        if not math.isfinite(s):
            raise ValueError(f"s must be a finite arc length in m, got {s!r}")
        if not math.isfinite(spacing) or spacing <= 0:
            raise ValueError(f"spacing must be a finite number > 0 m, got {spacing!r}")
        if spacing > self.min_radius:
            # §3.2.1: phi_H is continuous and increasing only without folds tighter than L
            raise ValueError(f"spacing must be <= the path's smallest radius "
                             f"{self.min_radius:.3g} m, got {spacing!r}")
        return float(s), float(spacing)

    @property
    def pieces(self) -> np.ndarray:
        """The piece table handed to the kernels (read-only view)."""
        view = self._pieces.view()
        view.flags.writeable = False
        return view


@njit(cache=True)
def _consensus_step(estimates, history, delivered, step, delay, gain, speed, dt, out):
    """Eq. 3.5 discretised by explicit Euler, for every robot ``i``:

        xi_i <- xi_i + dt * (v - gain * sum_j delivered[i, j] * (xi_i - xi_j(t - delay)))

    ``a_ij(t) = gain`` when robot ``j``'s message reached robot ``i`` at this step and 0 when it
    was lost (equal confidence in every source, §3.3.4). ``history`` is a ring buffer of
    ``delay + 1`` past estimate vectors; row ``step % (delay + 1)`` must already hold the current
    estimates. Writes the new estimates into ``out`` and returns the number of messages delivered.
    """
    n = estimates.shape[0]
    sent = history[(step - delay) % (delay + 1)] if step >= delay else history[0]
    count = 0
    for i in range(n):
        pull = 0.0
        for j in range(n):
            if j != i and delivered[i, j]:
                pull += sent[j] - estimates[i]
                count += 1
        out[i] = estimates[i] + dt * (speed + gain * pull)
    return count


@njit(cache=True)
def _run_consensus(initial, delivered, delay, gain, speed, dt, estimates_out, counts_out):
    n = initial.shape[0]
    history = np.empty((delay + 1, n))
    for row in range(delay + 1):
        history[row] = initial
    current = initial.copy()
    estimates_out[0] = current
    for step in range(delivered.shape[0]):
        history[step % (delay + 1)] = current
        counts_out[step] = _consensus_step(current, history, delivered[step], step, delay,
                                           gain, speed, dt, estimates_out[step + 1])
        current[:] = estimates_out[step + 1]


@dataclass(frozen=True)
class ConsensusTrace:
    """Result of :func:`simulate_consensus`."""

    times: np.ndarray
    """Sample times in s, shape ``(steps + 1,)``."""
    estimates: np.ndarray
    """Local estimates ``xi_i`` in m, shape ``(steps + 1, n)``."""
    delivered: np.ndarray
    """Messages delivered at each step (0 .. n (n - 1)), shape ``(steps,)``."""
    truth: np.ndarray
    """The coordination variable of eq. ``dxi/dt = v`` started at the mean initial estimate."""

    @property
    def spread(self) -> np.ndarray:
        """Max minus min of the local estimates at each sample, in m."""
        return self.estimates.max(axis=1) - self.estimates.min(axis=1)


def delivery_mask(steps: int, n_robots: int, loss_probability: float, rng) -> np.ndarray:
    """Random ``(steps, n, n)`` booleans: ``[k, i, j]`` is True when robot ``j``'s message to
    robot ``i`` at step ``k`` arrives. Each message is lost independently with probability
    ``loss_probability`` (drawn from ``rng``, a ``numpy.random.Generator``)."""
    check_loss_probability(loss_probability)
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    mask = rng.random((int(steps), int(n_robots), int(n_robots))) >= loss_probability
    idx = np.arange(int(n_robots))
    mask[:, idx, idx] = False
    return mask


def check_loss_probability(loss_probability):
    """Raise ``ValueError`` unless ``loss_probability`` is in [0, 1]."""
    if not np.isfinite(loss_probability) or not 0.0 <= loss_probability <= 1.0:
        raise ValueError(f"loss_probability must be in [0, 1], got {loss_probability!r}")
    return float(loss_probability)


def check_consensus_gain(gain, dt, n_robots):
    """Raise ``ValueError`` unless ``0 <= gain`` and the explicit Euler step of eq. 3.5 is stable
    even when every message arrives: ``gain * dt * (n - 1) <= 1``."""
    if not np.isfinite(gain) or gain < 0:
        raise ValueError(f"consensus_gain must be a finite number >= 0 (1/s), got {gain!r}")
    if gain * dt * (n_robots - 1) > 1.0:
        raise ValueError(f"consensus_gain must be <= 1 / (dt (n - 1)) = "
                         f"{1.0 / (dt * (n_robots - 1)):.4g} 1/s for a stable step, got {gain!r}")
    return float(gain)


def simulate_consensus(initial, steps: int, dt: float, gain: float, loss_probability: float,
                       rng, delay_steps: int = 0, speed: float = 0.0) -> ConsensusTrace:
    """Local estimates of the coordination variable under eq. 3.5 on a lossy network.

    Every robot broadcasts its estimate to every other robot at each step; each message is lost
    with probability ``loss_probability`` and, if delivered, carries the sender's estimate from
    ``delay_steps`` steps earlier.

    Parameters
    ----------
    initial : (n,) array
        Initial local estimates in m (n >= 2).
    steps : int
        Number of time steps (>= 1).
    dt : float
        Time step in s (> 0).
    gain : float
        Consensus weight ``a_ij`` of a delivered message, in 1/s (``gain dt (n-1) <= 1``).
    loss_probability : float
        Probability in [0, 1] that a message is lost (thesis §3.3.4: 0.95).
    rng : numpy.random.Generator
        The only source of randomness.
    delay_steps : int
        Communication delay in steps (>= 0).
    speed : float
        ``v`` in m/s, the common drift of eq. 3.5.
    """
    initial = np.ascontiguousarray(initial, dtype=np.float64)
    if initial.ndim != 1 or initial.shape[0] < 2 or not np.all(np.isfinite(initial)):
        raise ValueError(f"initial must be a finite 1-d array of >= 2 estimates, got shape "
                         f"{initial.shape}")
    if int(steps) != steps or steps < 1:
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    if not np.isfinite(dt) or dt <= 0:
        raise ValueError(f"dt must be a finite number > 0 s, got {dt!r}")
    if int(delay_steps) != delay_steps or delay_steps < 0:
        raise ValueError(f"delay_steps must be an integer >= 0, got {delay_steps!r}")
    if not np.isfinite(speed):
        raise ValueError(f"speed must be finite (m/s), got {speed!r}")
    n = initial.shape[0]
    gain = check_consensus_gain(gain, dt, n)
    delivered = delivery_mask(int(steps), n, loss_probability, rng)
    estimates = np.empty((int(steps) + 1, n))
    counts = np.empty(int(steps), dtype=np.int64)
    _run_consensus(initial, delivered, int(delay_steps), gain, float(speed), float(dt),
                   estimates, counts)
    times = np.arange(int(steps) + 1) * dt
    return ConsensusTrace(times, estimates, counts, initial.mean() + speed * times)
