"""What a notebook run costs before it runs: counts from the profile, seconds from a timed sample.

A chapter package describes a notebook run as a list of :class:`Work` items, built from the
same size dataclasses and configuration functions the notebook calls (so the estimate cannot
drift from what runs): each item is one kind of job (a training run, a ceiling search, a
closed-loop simulation), how many independent copies of it run (``jobs``: seeds, replicates),
the sweep they run in (jobs of one sweep share the workers; ``sweep=None`` runs in the
notebook's own process), and what one job costs as a sum of ``units`` × :class:`Probe` — a
short timed sample of one kind of unit on this machine (one training episode of Q-learning on a
task, one simulator step, one closed-loop run). The counts it reports (training episodes, test
episodes, simulator steps) are exact where the profile fixes them and *modeled* where they
depend on learning (TRQ-learning's simulator calls); every model says so in its note.

A notebook names its plan function in its metadata, ``"hosekit": {"plan":
"hosekit.ch5.costs:single_robot_plan"}``, called with the notebook's parameters (those the
runner would pass; a plan takes ``**params`` and uses those it needs). A notebook without one
gets a "no estimate" line from :func:`hosekit.run.main`.

Wall time on ``w`` workers: the jobs of each sweep are scheduled longest first on ``w``
identical workers (the longest job bounds a sweep however many workers there are), the
sweeps and the serial work run one after another. A worker is assumed to be a free core as
fast as the one the sample ran on.
"""

from __future__ import annotations

import heapq
import importlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from hosekit import validate


@dataclass(frozen=True)
class Sample:
    """The measured cost of one unit of some kind of work."""

    seconds: float
    """Time per unit on a free core of this machine, s (measured: wall time scaled by the
    share of a core the sample had)."""
    sim_steps: float = 0.0
    """Simulator steps per unit (measured, or 1 for a probe of one simulator step)."""
    note: str = ""
    """What was timed: the unit, how many of them, in how long."""


@dataclass(frozen=True)
class Probe:
    """A short timed sample: ``function(*arguments, budget=seconds)`` returns a
    :class:`Sample`.

    ``function`` is a module-level function and ``arguments`` are hashable, so equal probes of
    different work items are timed once."""

    function: Callable
    arguments: tuple = ()

    def run(self, budget: float) -> Sample:
        """Time the sample for about ``budget`` seconds."""
        sample = self.function(*self.arguments, budget=budget)
        if not isinstance(sample, Sample):
            raise TypeError(f"probe {self.function.__qualname__} returned "
                            f"{type(sample).__name__}, not a Sample")
        return sample


@dataclass(frozen=True)
class Work:
    """``jobs`` independent jobs of one kind; one job costs ``Σ units × probe``."""

    label: str
    """What the jobs are, e.g. ``"Table 5.3: X1 TRQ-learning"``."""
    parts: tuple[tuple[Probe, float], ...]
    """``(probe, units)`` pairs making up one job."""
    jobs: int = 1
    """Independent copies (seeds, replicates) run in parallel where ``sweep`` is set."""
    sweep: str | None = None
    """The sweep the jobs run in (its jobs share the workers); None: serial, in the notebook."""
    episodes: int = 0
    """Training episodes per job."""
    tests: int = 0
    """Greedy test episodes per job (learning-curve points and validation)."""
    sim_steps: float | None = None
    """Simulator steps per job when known or modeled; None: ``Σ units × sample.sim_steps``."""
    model: str = ""
    """What in this item is modeled rather than counted or measured (empty: nothing)."""

    def __post_init__(self):
        validate.integer("jobs", self.jobs, 0)
        for probe, units in self.parts:
            if not isinstance(probe, Probe):
                raise ValueError(f"parts must hold (Probe, units) pairs, got {probe!r}")
            validate.number("units", units, 0.0)


@dataclass
class Estimate:
    """The estimate of one notebook run: counts and wall times."""

    items: list[Work]
    samples: dict[Probe, Sample]
    episodes: int = 0
    tests: int = 0
    sim_steps: float = 0.0
    seconds_serial: float = 0.0
    """Sum of every job's time: the run on one core."""
    job_seconds: dict = field(default_factory=dict)
    """Sweep name (None: serial work) -> list of job times, s."""

    def wall_time(self, workers: int) -> float:
        """Expected wall time on ``workers`` workers, s (see the module docstring)."""
        validate.integer("workers", workers, 1)
        total = 0.0
        for sweep, times in self.job_seconds.items():
            total += sum(times) if sweep is None else makespan(times, workers)
        return total

    @property
    def jobs(self) -> int:
        return sum(len(times) for sweep, times in self.job_seconds.items() if sweep is not None)

    @property
    def models(self) -> list[str]:
        return list(dict.fromkeys(item.model for item in self.items if item.model))


def makespan(times, workers: int) -> float:
    """Finishing time of ``times`` (job durations) scheduled longest first on ``workers``
    identical workers, each job on the first worker free."""
    validate.integer("workers", workers, 1)
    free = [0.0] * min(workers, max(len(times), 1))
    for duration in sorted(times, reverse=True):
        heapq.heappush(free, heapq.heappop(free) + duration)
    return max(free)


def probes_of(items: list[Work]) -> list[Probe]:
    """The distinct probes of ``items``, in order of first use."""
    return list(dict.fromkeys(probe for item in items for probe, _ in item.parts))


SAMPLE_BUDGET = 10.0
"""Seconds of timed samples :func:`measure` shares out among its probes (our choice: the
whole estimate, imports and set-up included, stays under about 30 s)."""
PROBE_MINIMUM = 0.05
"""Seconds every probe gets however many there are."""


def measure(probes, progress: bool = False, known: dict | None = None,
            budget: float = SAMPLE_BUDGET) -> dict[Probe, Sample]:
    """Time every probe not in ``known`` (a dict of earlier samples, updated in place), each
    for ``budget`` / (number of probes) seconds (at least :data:`PROBE_MINIMUM`); return
    ``known``. A tqdm bar over the probes with ``progress``."""
    from tqdm.auto import tqdm

    validate.positive("budget", budget, "s")
    known = {} if known is None else known
    todo = [probe for probe in dict.fromkeys(probes) if probe not in known]
    each = max(budget / max(len(todo), 1), PROBE_MINIMUM)
    for probe in tqdm(todo, desc="timing samples", disable=not progress, leave=False):
        known[probe] = probe.run(each)
    return known


def estimate(items: list[Work], samples: dict[Probe, Sample]) -> Estimate:
    """Add up ``items`` with the measured ``samples`` (every probe of ``items`` must be in
    ``samples``: see :func:`measure`)."""
    result = Estimate(items=list(items), samples=samples)
    for item in items:
        seconds = sum(units * samples[probe].seconds for probe, units in item.parts)
        steps = item.sim_steps if item.sim_steps is not None else \
            sum(units * samples[probe].sim_steps for probe, units in item.parts)
        result.episodes += item.jobs * item.episodes
        result.tests += item.jobs * item.tests
        result.sim_steps += item.jobs * steps
        result.seconds_serial += item.jobs * seconds
        result.job_seconds.setdefault(item.sweep, []).extend([seconds] * item.jobs)
    return result


def plan_function(reference: str, key: str = "plan") -> Callable:
    """The function named ``"package.module:function"`` by a notebook's metadata
    ``hosekit.<key>`` (its cost plan, or with ``key="warmup"`` its warm-up jobs, see
    :mod:`hosekit.warmup`); ``ValueError`` naming the reference if it cannot be loaded."""
    module_name, sep, attribute = str(reference).partition(":")
    if not sep or not module_name or not attribute.isidentifier():
        raise ValueError(f"hosekit.{key} must look like 'package.module:function', got "
                         f"{reference!r}")
    try:
        function = getattr(importlib.import_module(module_name), attribute)
    except (ImportError, AttributeError) as error:
        raise ValueError(f"hosekit.{key} {reference!r} cannot be loaded: {error}") from None
    if not callable(function):
        raise ValueError(f"hosekit.{key} {reference!r} is not a function")
    return function


def timed(run_once: Callable[[], float], budget: float, minimum: int = 3,
          maximum: int = 1_000_000) -> tuple[float, float, int]:
    """Call ``run_once`` (which returns its simulator steps) until ``budget`` seconds have
    passed and at least ``minimum`` calls are done (at most ``maximum``); return
    ``(seconds per call, simulator steps per call, calls)``."""
    validate.positive("budget", budget, "s")
    calls, steps, started = 0, 0.0, time.perf_counter()
    while calls < maximum and (calls < minimum or time.perf_counter() - started < budget):
        steps += run_once()
        calls += 1
    elapsed = time.perf_counter() - started
    return elapsed / calls, steps / calls, calls


def timed_on_free_core(run_once: Callable[[], float], budget: float, minimum: int = 1,
                       warm_up: bool = True) -> tuple[float, float, int]:
    """:func:`timed` with the seconds scaled to a free core (by the process's CPU time over
    its wall time while the sample ran: below 1 when other work shares the cores); one call
    first, untimed, with ``warm_up`` (numba compilation, caches)."""
    if warm_up:
        run_once()
    wall, cpu = time.perf_counter(), time.process_time()
    seconds, steps, calls = timed(run_once, budget, minimum=minimum)
    share = (time.process_time() - cpu) / max(time.perf_counter() - wall, 1e-12)
    return seconds * min(share, 1.0), steps, calls


def duration(seconds: float) -> str:
    """``seconds`` as a short human duration: ``45 s``, ``12 min``, ``3.4 h``, ``5.2 d``."""
    if not math.isfinite(seconds):
        return "?"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.0f} min"
    if seconds < 48 * 3600:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} d"


def count(value: float) -> str:
    """A count in short form: ``950``, ``12.3 k``, ``4.5 M``, ``1.2 G``."""
    for limit, suffix in ((1e9, " G"), (1e6, " M"), (1e3, " k")):
        if value >= limit:
            return f"{value / limit:.1f}{suffix}"
    return f"{value:.0f}"
