"""The consensus estimator of the formation's progress (thesis §3.3).

:func:`simulate_consensus` runs the consensus estimator of eq. 3.5 over a lossy, optionally
delayed, all-to-all network (Figs. 3.2, 3.3). The same kernel, :func:`consensus_step`, runs
inside the closed-loop simulation of :mod:`hosekit.ch3.experiments`. The path ``H(s)`` is
:class:`hosekit.control.path.Path`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@njit(cache=True)
def consensus_step(estimates, history, delivered, step, delay, gain, speed, dt, out):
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
        counts_out[step] = consensus_step(current, history, delivered[step], step, delay,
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
