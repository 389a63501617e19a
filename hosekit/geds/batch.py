"""Many GEDS hoses moved in one compiled call (thesis §2.3.5–2.3.6, eq. 2.20–2.27).

A vector environment steps many hose-deployment tasks at once; each holds its own
:class:`~hosekit.geds.Hose`, with its own robots, constraints and state. :class:`HoseBatch`
moves a chosen set of them in one call of :func:`_move_parallel`, a loop over the hoses (spread
over numba's threads) that runs, for each, the very kernel :meth:`Hose.drive` runs
(:func:`hosekit.geds.dynamics.move`) on that hose's own arrays: every hose's floating-point
operations are those of its own drive, so a batched move gives the same bits as one
:meth:`Hose.drive` per hose.

The kernel moves each hose's own control points and velocities in place (numba typed lists
of the hoses' arrays); the constraint rows and the targets of a move are stacked in arrays
whose leading axis is the hose (slot ``i`` is hose ``i``). A drive keeps
:meth:`Hose.drive`'s bookkeeping: the undo point, the targets, the clock, a failed move
leaving the hose as it was. One hose, or one thread, runs the same loop without waking
numba's thread team (:func:`_move_serial`).
"""

from __future__ import annotations

import os

import numpy as np
from numba import config, get_num_threads, njit, prange, set_num_threads, typed

from hosekit.geds import dynamics
from hosekit.geds.dynamics import move
from hosekit.geds.hose import Hose, SimulationError

# After a parallel region, OpenMP's threads spin by default; on a host whose cores are busy
# (or shared by one job per core) a spinning thread takes the core from the Python thread that
# prepares the next round, and a batch of a few hoses on 2 threads ran an order of magnitude
# slower than on one. Waiting passively costs a wake-up per round instead. A value the user
# set wins; it must be set before numba starts its threads (its first parallel call).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


@njit(cache=True)
def _move_hose(i, points, velocities, start_points, start_velocities, cons, b_start, b_end,
               f_ext, duration, n_steps, forces, strains, snapshots, physics, numerics, works,
               results):
    """:meth:`Hose.drive`'s kernel part for hose ``i``: keep its undo point
    (``start_points[i]``, ``start_velocities[i]``), :func:`~hosekit.geds.dynamics.move` its
    own control points ``points[i]`` (m) and velocities ``velocities[i]`` (m/s) under the
    constraint rows ``cons[i]`` from the targets ``b_start[i]`` to ``b_end[i]`` (m), smoothstep
    profile, ``duration[i]`` seconds in ``n_steps[i]`` steps, into ``forces[i]`` (N) and
    ``strains[i]``, with its ``physics[i]`` and ``works[i]`` tuples; a failed move puts the
    hose back at its undo point. ``results[i]``: (status, Newton iterations, failed step)."""
    p = points[i]
    v = velocities[i]
    start_points[i][:, :] = p
    start_velocities[i][:, :] = v
    status, iterations, failed = move(p, v, cons[i], b_start[i], b_end[i], f_ext, duration[i],
                                      n_steps[i], True, forces[i], strains[i], snapshots,
                                      physics[i], numerics, works[i])
    if status != dynamics.OK:
        p[:, :] = start_points[i]
        v[:, :] = start_velocities[i]
    results[i, 0] = status
    results[i, 1] = iterations
    results[i, 2] = failed


@njit(cache=True, parallel=True)
def _move_parallel(slots, points, velocities, start_points, start_velocities, cons, b_start,
                   b_end, f_ext, duration, n_steps, forces, strains, snapshots, physics,
                   numerics, works, results):
    """:func:`_move_hose` for each hose of ``slots``, spread over numba's threads (the hoses
    are independent)."""
    for j in prange(slots.shape[0]):
        _move_hose(slots[j], points, velocities, start_points, start_velocities, cons, b_start,
                   b_end, f_ext, duration, n_steps, forces, strains, snapshots, physics,
                   numerics, works, results)


@njit(cache=True)
def _move_serial(slots, points, velocities, start_points, start_velocities, cons, b_start,
                 b_end, f_ext, duration, n_steps, forces, strains, snapshots, physics,
                 numerics, works, results):
    """:func:`_move_parallel` on the calling thread alone (one thread, or one hose: no
    thread team to wake)."""
    for j in range(slots.shape[0]):
        _move_hose(slots[j], points, velocities, start_points, start_velocities, cons, b_start,
                   b_end, f_ext, duration, n_steps, forces, strains, snapshots, physics,
                   numerics, works, results)


class HoseBatch:
    """GEDS hoses of one layout (control points, constraint rows and solver settings), moved
    together by :meth:`drive`.

    Parameters
    ----------
    hoses : sequence of Hose
        The hoses, slot ``i`` being ``hoses[i]``; they may differ in shape, robots' positions,
        constraints and material, not in their number of control points, of constraint rows
        or in their solver settings.
    max_steps : int
        Most time steps of one drive (the buffers' length).
    threads : int, optional
        numba threads a drive spreads the hoses over (default: numba's setting,
        ``numba.get_num_threads()``, at each drive).
    """

    def __init__(self, hoses, max_steps: int, threads: int | None = None):
        hoses = list(hoses)
        if not hoses or not all(isinstance(hose, Hose) for hose in hoses):
            raise ValueError("hoses must be a non-empty sequence of geds.Hose")
        if int(max_steps) != max_steps or max_steps < 1:
            raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")
        first = hoses[0]
        shape = (first.n_control, first.constraints.shape[0])
        for index, hose in enumerate(hoses):
            if (hose.n_control, hose.constraints.shape[0]) != shape:
                raise ValueError(f"hoses must share one layout: hose {index} has "
                                 f"{hose.n_control} control points and "
                                 f"{hose.constraints.shape[0]} constraint rows, hose 0 "
                                 f"{shape[0]} and {shape[1]}")
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                    or not 1 <= threads <= config.NUMBA_NUM_THREADS):
            raise ValueError(f"threads must be None or an integer in [1, "
                             f"{config.NUMBA_NUM_THREADS}] (numba's threads), got {threads!r}")
        self.hoses = hoses
        self.max_steps = int(max_steps)
        self.threads = threads
        count, (n, nc) = len(hoses), shape
        # the hoses' own state arrays (updated in place, never replaced by a Hose)
        self._points = typed.List([hose.control_points for hose in hoses])
        self._velocities = typed.List([hose.velocities for hose in hoses])
        self._start_points = typed.List([hose._drive_start[0] for hose in hoses])
        self._start_velocities = typed.List([hose._drive_start[1] for hose in hoses])
        self._cons = np.zeros((count, nc, 2 * n))
        self._cons_of: list = [None] * count
        """The constraint rows each slot of ``_cons`` holds (a hose replaces its rows when it
        lays a new shape)."""
        self._b_start = np.zeros((count, nc))
        self._b_end = np.zeros((count, nc))
        self._duration = np.zeros(count)
        self._n_steps = np.zeros(count, dtype=np.int64)
        self._forces = np.zeros((count, self.max_steps, nc))
        self._strains = np.zeros((count, self.max_steps))
        self._results = np.zeros((count, 3), dtype=np.int64)
        self._no_force = np.zeros(2 * n)
        self._no_snapshots = np.zeros((0, n, 2))
        self._arguments = [hose._move_arguments() for hose in hoses]
        self._numerics = self._arguments[0][1]
        self._physics = typed.List([arguments[0] for arguments in self._arguments])
        self._works = typed.List([arguments[2] for arguments in self._arguments])

    def __len__(self) -> int:
        return len(self.hoses)

    def _refresh(self, slot: int) -> None:
        """Take up hose ``slot``'s move arguments again if it has rebuilt them (new
        parameters, solver or mass matrix)."""
        arguments = self.hoses[slot]._move_arguments()
        if arguments is self._arguments[slot]:
            return
        if arguments[1] != self._numerics:
            raise ValueError(f"hoses must share one solver: hose {slot}'s numerics "
                             f"{arguments[1]} differ from the batch's {self._numerics}")
        self._arguments[slot] = arguments
        self._physics[slot] = arguments[0]
        self._works[slot] = arguments[2]

    def drive(self, requests) -> list:
        """:meth:`Hose.drive` of several hoses in one compiled call.

        ``requests`` is a sequence of ``(slot, robot_positions, duration, n_steps)``: the hose
        in ``slot`` (each at most once), its robots' targets (finite float ``(n_robots, 2)``,
        m), the move's duration (s) and its time steps (a positive int, at most
        ``max_steps``), as :meth:`Hose.drive` takes them (unchecked, as there). Returns, per
        request, the robots' forces (N, ``(n_steps, n_robots, 2)``, in a buffer the next
        drive overwrites) or the :class:`~hosekit.geds.SimulationError` that
        :meth:`Hose.drive` would raise; a hose whose move failed is left as it was, and
        :meth:`Hose.undo_drive` undoes a successful one.
        """
        slots = np.empty(len(requests), dtype=np.int64)
        for j, (slot, positions, duration, n_steps) in enumerate(requests):
            hose = self.hoses[slot]
            self._refresh(slot)
            if self._cons_of[slot] is not hose.constraints:
                np.copyto(self._cons[slot], hose.constraints)
                self._cons_of[slot] = hose.constraints
            k = hose._n_source_rows
            self._b_start[slot] = hose.targets
            end = self._b_end[slot]
            end[:k] = hose.targets[:k]
            end[k:] = positions.ravel()
            self._duration[slot] = duration
            self._n_steps[slot] = n_steps
            slots[j] = slot
        arguments = (slots, self._points, self._velocities, self._start_points,
                     self._start_velocities, self._cons, self._b_start, self._b_end,
                     self._no_force, self._duration, self._n_steps, self._forces,
                     self._strains, self._no_snapshots, self._physics, self._numerics,
                     self._works, self._results)
        threads = get_num_threads()
        wanted = min(self.threads or threads, len(requests))  # no idle thread woken
        if wanted == 1:
            _move_serial(*arguments)
        elif wanted == threads:
            _move_parallel(*arguments)
        else:
            set_num_threads(wanted)
            try:
                _move_parallel(*arguments)
            finally:
                set_num_threads(threads)
        return [self._finish(slot, duration, n_steps)
                for slot, _, duration, n_steps in requests]

    def _finish(self, slot: int, duration: float, n_steps: int):
        """What :meth:`Hose.drive` does after its kernel, for hose ``slot``: its forces, or
        the error of a failed move (the hose untouched)."""
        hose = self.hoses[slot]
        status, _, failed = self._results[slot]
        if status != dynamics.OK:
            try:
                hose._raise(status, duration, hose.time + failed * duration / n_steps)
            except SimulationError as error:
                return error
        hose._drive_undo = (hose.targets, hose.time)
        hose.targets = self._b_end[slot].copy()
        hose.time += duration
        k = hose._n_source_rows
        return self._forces[slot, :n_steps, k:].reshape(n_steps, hose.n_robots, 2)


__all__ = ["HoseBatch"]
