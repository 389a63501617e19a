"""Sweeps as lists of independent jobs, run on an executor, with every result cached on disk.

A *job* is an importable function, a configuration (a dataclass or a dict of plain values) and a
replicate number. :func:`run_sweep` submits the jobs that are not yet in the cache to a
``concurrent.futures`` executor and stores each result as soon as it arrives, so a sweep that is
interrupted (Ctrl-C, a killed job, a lost machine) loses only the jobs that were running, and a
re-run of a finished sweep only reads the cache.

Executors
---------
- local processes (the default): ``ProcessPoolExecutor`` with one worker per available core
  (``workers=`` or the environment variable ``HOSEKIT_WORKERS`` to change it);
- ``executor="serial"``: in this process, one job after another (debugging, tiny sweeps);
- a Dask distributed cluster when a scheduler address is given, ``scheduler="tcp://host:8786"``
  or the environment variable ``HOSEKIT_SCHEDULER``; the jobs go through Dask's own
  ``distributed.Client(address).get_executor()``;
- any ``concurrent.futures.Executor`` you pass as ``executor=`` (left open for you to shut down).

Seeds
-----
A job never sees a global seed. It is called as ``fn(config, rng)`` with a
``numpy.random.Generator`` built from the ``SeedSequence`` returned by :func:`job_seed`::

    SeedSequence(entropy=root_seed, spawn_key=(*config_words, replicate))

where ``config_words`` are the first four 32-bit words of the SHA-256 of the configuration's
canonical text (:func:`canonical`). This is the ``SeedSequence.spawn`` mechanism keyed by *what*
the job is rather than by *where* it sits in a list: ``SeedSequence(root).spawn(n)`` gives the
i-th child ``spawn_key=(i,)``, which would change a job's numbers whenever the grid is reordered,
grown or run piecewise. A content key does not, so one configuration gives identical numbers run
alone (``fn(config, job_rng(root, config, r))``), in any sweep, locally or on Dask; and child keys
of length five never coincide with the length-one keys of an index-spawned child. The seed depends
on the root seed, the configuration and the replicate only: not on the function (two algorithms
given the same configuration see the same stream) and not on the library version.

Cache
-----
A result is stored as ``<cache_dir>/<key>.pkl``, ``key`` being a SHA-256 of the function's
qualified name, the canonical configuration, the replicate, the root seed,
``hosekit.__version__`` and a digest of the library's sources (:func:`hosekit.code_digest`), so
a change to any ``hosekit`` module invalidates the cache (seeds do not change). The folder is,
in order, the ``cache_dir`` argument, ``HOSEKIT_CACHE``, or ``build/cache/`` of the checkout
(:func:`checkout_root`); an installed package without a checkout uses the user cache directory
(``$XDG_CACHE_HOME`` or ``~/.cache``) ``/hosekit/cache``, never its own site-packages.
Files are written by the submitting process (workers on other machines need no shared disk),
atomically (temporary file, then rename). Failed jobs are not cached, so the next run retries them.
The files are pickles, and reading a pickle runs whatever code its writer put in it: point the
cache (``cache_dir``, ``HOSEKIT_CACHE``) only at a folder that nobody else can write.

A long job can also resume *within* itself: a job function with a ``checkpoint`` parameter,
``fn(config, rng, checkpoint=None)``, is handed a :class:`hosekit.checkpoint.Checkpoint` kept at
``<cache_dir>/checkpoints/<key>.npz`` (see ``checkpoint_every`` of :func:`run_sweep`); it loads
it first (arrays and generator state) and saves every N episodes, so a killed sweep loses at
most N episodes of each running job.

Example
-------
In a notebook, with ``seed`` and ``n_seeds`` parameters and ``train_and_test(config, rng)`` a
module-level function of :mod:`hosekit.ch5.single`::

    configs = grid(DeployRun(), reward_code=[10, 20, 30], cell_size=[0.5, 0.2])
    sweep = run_sweep(jobs(train_and_test, configs, n_seeds), root_seed=seed)
    sweep.raise_if_failed()          # or inspect sweep.failures and go on
    rows = [dict(replicate=j.replicate, label=j.config.label, **r) for j, r in sweep.done()]
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import itertools
import math
import multiprocessing
import os
import pickle
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Mapping
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

import numpy as np

import hosekit
from hosekit import REPO_ROOT


def checkout_root() -> Path | None:
    """The hosekit checkout in use, or ``None``: the folder holding the imported package if it
    is a checkout (an editable install), else the current directory if it is one (a checkout
    beside a regular install). A checkout has ``pyproject.toml`` and ``notebooks/``."""
    for folder in (REPO_ROOT, Path.cwd()):
        if (folder / "pyproject.toml").is_file() and (folder / "notebooks").is_dir() \
                and (folder / "hosekit").is_dir():
            return folder
    return None


def default_cache_dir() -> Path:
    """``build/cache/`` of the checkout, else ``<user cache dir>/hosekit/cache``."""
    root = checkout_root()
    if root is not None:
        return root / "build" / "cache"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "hosekit" / "cache"


SCHEDULER_ENV = "HOSEKIT_SCHEDULER"
WORKERS_ENV = "HOSEKIT_WORKERS"
CACHE_ENV = "HOSEKIT_CACHE"


# --- configurations, keys and seeds ---------------------------------------------------------

def canonical(value, *, seed: bool = False) -> str:
    """Stable text of a configuration: the same value gives the same text in every process.

    Accepts dataclass instances (tagged with their class's qualified name without the module,
    so that moving a class never changes a seed), mappings with string keys (sorted), lists and
    tuples, ``str``, ``int``, ``float`` (by ``repr``, exact), ``bool``, ``None``, enums, paths,
    NumPy scalars and arrays (dtype, shape and a hash of the bytes).
    Raises ``ValueError`` for anything else (a generator, an open file, a lambda...).

    With ``seed=True`` (the text :func:`job_seed` hashes), dataclass fields whose metadata
    says ``{"seed": False}`` are left out: the fields that split one job into parts
    (:class:`hosekit.experiment.planner.CeilingRun`'s ``part`` and ``parts``), so that every
    part draws the streams of the whole. The cache key always uses the full text.
    """
    return _canonical(value, "config", seed)


def _canonical(value, where: str, seed: bool = False) -> str:
    if value is None or isinstance(value, bool):
        return repr(value)
    if isinstance(value, enum.Enum):
        return f"{type(value).__qualname__}.{value.name}"
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, int):
        return repr(int(value))
    if isinstance(value, float):
        return "float('nan')" if math.isnan(value) else repr(float(value))
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, Path):
        return f"Path({str(value)!r})"
    if isinstance(value, np.ndarray):
        data = np.ascontiguousarray(value)
        digest = hashlib.sha256(data.tobytes()).hexdigest()
        return f"ndarray({data.dtype.str},{data.shape},{digest})"
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        parts = [f"{f.name}=" + _canonical(getattr(value, f.name), f"{where}.{f.name}", seed)
                 for f in dataclasses.fields(value)
                 if not (seed and f.metadata.get("seed") is False)]
        return f"{type(value).__qualname__}({','.join(parts)})"
    if isinstance(value, Mapping):
        if not all(isinstance(k, str) for k in value):
            raise ValueError(f"{where}: mapping keys must be strings, got {list(value)!r}")
        items = ",".join(f"{k!r}:{_canonical(value[k], f'{where}[{k!r}]', seed)}"
                         for k in sorted(value))
        return "{" + items + "}"
    if isinstance(value, list | tuple):
        return "[" + ",".join(_canonical(v, f"{where}[{i}]", seed)
                              for i, v in enumerate(value)) + "]"
    raise ValueError(f"{where}: cannot build a stable key from {type(value).__name__} "
                     f"value {value!r}; use plain values, dataclasses, dicts, lists or arrays")


def _progress_bar():
    """``tqdm.auto.tqdm``, quietly falling back to the text bar where ipywidgets is missing."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="IProgress not found")
        from tqdm.auto import tqdm
    return tqdm


def _check_root_seed(root_seed) -> int:
    if isinstance(root_seed, bool) or not isinstance(root_seed, int | np.integer) or root_seed < 0:
        raise ValueError(f"root_seed must be a non-negative integer, got {root_seed!r}")
    return int(root_seed)


def _check_replicate(replicate) -> int:
    if isinstance(replicate, bool) or not isinstance(replicate, int | np.integer) or replicate < 0:
        raise ValueError(f"replicate must be a non-negative integer, got {replicate!r}")
    return int(replicate)


def job_seed(root_seed: int, config, replicate: int = 0) -> np.random.SeedSequence:
    """The ``SeedSequence`` of the job ``(config, replicate)`` under ``root_seed``.

    ``SeedSequence(entropy=root_seed, spawn_key=(*first four 32-bit words of
    sha256(canonical(config, seed=True)), replicate))``; see the module's *Seeds* section.
    """
    digest = hashlib.sha256(canonical(config, seed=True).encode()).digest()
    words = tuple(int.from_bytes(digest[i:i + 4], "little") for i in range(0, 16, 4))
    return np.random.SeedSequence(_check_root_seed(root_seed),
                                  spawn_key=(*words, _check_replicate(replicate)))


def job_rng(root_seed: int, config, replicate: int = 0) -> np.random.Generator:
    """The generator a job ``(config, replicate)`` receives in a sweep under ``root_seed``."""
    return np.random.default_rng(job_seed(root_seed, config, replicate))


def job_streams(source, n: int) -> list[np.random.SeedSequence]:
    """``n`` independent seed streams, the children of one ``SeedSequence``: the one home of a
    job's (or a notebook's) split of its randomness into named parts (training, tests, ...).

    ``source`` is a root seed (an integer >= 0: ``SeedSequence(source).spawn(n)``) or the
    ``numpy.random.Generator`` a sweep hands a job (:func:`job_rng`): four 63-bit words drawn
    from it seed the parent, ``SeedSequence(source.integers(0, 2**63 - 1, size=4)).spawn(n)``,
    which advances the generator by those four draws. The streams depend on ``source`` and on
    their index only, so the first ``k`` of ``n`` streams are the same for every ``n >= k``.
    """
    n = _check_stream_count(n)
    if isinstance(source, np.random.Generator):
        return np.random.SeedSequence(source.integers(0, 2**63 - 1, size=4)).spawn(n)
    if isinstance(source, bool) or not isinstance(source, int | np.integer) or source < 0:
        raise ValueError(f"source must be a root seed (an integer >= 0) or a "
                         f"numpy.random.Generator, got {source!r}")
    return np.random.SeedSequence(int(source)).spawn(n)


def _check_stream_count(n) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    return int(n)


def function_name(fn: Callable) -> str:
    """``module.qualname`` of a job function; ``ValueError`` if it cannot be imported by name.

    Lambdas and functions defined inside other functions cannot be sent to worker processes by
    reference, and their names would not identify them in the cache.
    """
    if not callable(fn):
        raise ValueError(f"fn must be a function, got {fn!r}")
    module = getattr(fn, "__module__", None)
    qualname = getattr(fn, "__qualname__", None)
    if not module or not qualname or "<" in qualname:
        raise ValueError(f"fn must be a module-level function (importable by name), got "
                         f"{qualname or fn!r}; define it in a module such as hosekit.ch5.single")
    return f"{module}.{qualname}"


# --- jobs ------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Job:
    """One independent unit of a sweep: ``fn(config, rng)`` for one replicate."""

    fn: Callable
    """A module-level function ``fn(config, rng) -> result``; the result must be picklable."""
    config: Any
    """A dataclass instance or a dict of plain values (see :func:`canonical`)."""
    replicate: int = 0
    """Which independent repetition of ``config`` this is (0, 1, ...); enters seed and key."""

    def key(self, root_seed: int) -> str:
        """Cache key: SHA-256 of function, configuration, replicate, root seed, version and the
        digest of the library's sources (:func:`hosekit.code_digest`): any code change makes
        new keys, so a stale result is never served. The seed does not depend on the code."""
        text = "\n".join([function_name(self.fn), canonical(self.config),
                          str(_check_replicate(self.replicate)),
                          str(_check_root_seed(root_seed)), hosekit.__version__,
                          hosekit.code_digest()])
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    def seed(self, root_seed: int) -> np.random.SeedSequence:
        """This job's ``SeedSequence`` (:func:`job_seed`)."""
        return job_seed(root_seed, self.config, self.replicate)

    def run(self, root_seed: int):
        """Compute this job here and now, exactly as a sweep would."""
        return self.fn(self.config, np.random.default_rng(self.seed(root_seed)))


def jobs(fn: Callable, configs: Iterable, n_replicates: int = 1) -> list[Job]:
    """Every configuration times replicates ``0 .. n_replicates - 1``, in that order."""
    if isinstance(n_replicates, bool) or not isinstance(n_replicates, int) or n_replicates < 1:
        raise ValueError(f"n_replicates must be a positive integer, got {n_replicates!r}")
    function_name(fn)
    return [Job(fn, config, r) for config in configs for r in range(n_replicates)]


def grid(base, **axes) -> list:
    """Configurations varying ``base`` over the cartesian product of ``axes``.

    ``grid(Config(), ks=[1, 2], fmax=[10.0, 20.0])`` gives four configurations, the last axis
    varying fastest. ``base`` is a dataclass (varied with its own ``replace`` method if it has
    one, which may route names to nested settings, else ``dataclasses.replace``) or a dict.
    """
    for name, values in axes.items():
        if isinstance(values, str) or not isinstance(values, Iterable):
            raise ValueError(f"grid axis {name!r} must be a list of values, got {values!r}")
    is_dataclass = dataclasses.is_dataclass(base) and not isinstance(base, type)
    own_replace = is_dataclass and callable(getattr(base, "replace", None))
    if not is_dataclass and not isinstance(base, Mapping):
        raise ValueError(f"base must be a dataclass instance or a dict, got {base!r}")
    if is_dataclass and not own_replace:
        unknown = sorted(set(axes) - {f.name for f in dataclasses.fields(base)})
        if unknown:
            raise ValueError(f"{type(base).__name__} has no field(s) {unknown}")
    configs = []
    for values in itertools.product(*(list(v) for v in axes.values())):
        changes = dict(zip(axes, values, strict=True))
        if own_replace:
            configs.append(base.replace(**changes))
        elif is_dataclass:
            configs.append(dataclasses.replace(base, **changes))
        else:
            configs.append({**base, **changes})
    return configs


# --- results ---------------------------------------------------------------------------------

@dataclasses.dataclass
class JobFailure:
    """A job that raised (or whose worker died), with what is needed to reproduce it."""

    job: Job
    key: str
    error: str
    """``ExceptionType: message``."""
    traceback: str

    def __str__(self) -> str:
        return (f"{function_name(self.job.fn)}(config={self.job.config!r}, "
                f"replicate={self.job.replicate}) failed: {self.error}")


class SweepError(RuntimeError):
    """Raised by :meth:`SweepResult.raise_if_failed`; ``.result`` holds everything computed."""

    def __init__(self, result: SweepResult):
        self.result = result
        lines = [f"{len(result.failures)} of {len(result.jobs)} job(s) failed:"]
        lines += [f"  - {failure}" for failure in result.failures]
        super().__init__("\n".join(lines))


@dataclasses.dataclass
class SweepResult:
    """What :func:`run_sweep` returns: one entry per job, in the order the jobs were given."""

    jobs: list[Job]
    results: list
    """The job's return value, or ``None`` where it failed (see :attr:`failures`)."""
    failures: list[JobFailure]
    root_seed: int
    computed: int
    """Jobs computed by this call (the others came from the cache)."""
    cached: int
    """Jobs read from the cache."""
    backend: str
    """``"cache"``, ``"serial"``, ``"processes(n)"``, ``"dask(<address>)"`` or the executor."""
    seconds: float

    @property
    def ok(self) -> bool:
        """True when no job failed."""
        return not self.failures

    def done(self) -> Iterator[tuple[Job, Any]]:
        """``(job, result)`` for every job that succeeded, in order."""
        failed = {f.key for f in self.failures}
        return ((job, result) for job, result in zip(self.jobs, self.results, strict=True)
                if job.key(self.root_seed) not in failed)

    def raise_if_failed(self) -> SweepResult:
        """Raise :class:`SweepError` listing every failed job; else return ``self``."""
        if self.failures:
            raise SweepError(self)
        return self

    def __repr__(self) -> str:
        return (f"SweepResult({len(self.jobs)} jobs: {self.cached} cached, {self.computed} "
                f"computed, {len(self.failures)} failed; {self.backend}, {self.seconds:.1f} s)")


# --- the cache -------------------------------------------------------------------------------

def cache_folder(cache_dir=None) -> Path:
    """The cache folder: ``cache_dir``, else ``$HOSEKIT_CACHE``, else
    :func:`default_cache_dir`."""
    folder = cache_dir or os.environ.get(CACHE_ENV) or default_cache_dir()
    return Path(folder)


def _load(path: Path, key: str):
    """``(True, result)`` if ``path`` holds the result for ``key``, else ``(False, None)``."""
    try:
        with open(path, "rb") as file:
            record = pickle.load(file)
    except FileNotFoundError:
        return False, None
    except Exception:  # an unreadable entry (other environment, damaged disk) is recomputed
        return False, None
    if not isinstance(record, dict) or record.get("key") != key:
        return False, None
    return True, record["result"]


def _store(folder: Path, key: str, job: Job, root_seed: int, result, seconds: float) -> bool:
    """Write the cache entry; ``False`` if the result cannot be pickled (nothing is written)."""
    record = {"key": key, "function": function_name(job.fn), "config": canonical(job.config),
              "replicate": job.replicate, "root_seed": root_seed,
              "version": hosekit.__version__, "seconds": seconds, "result": result}
    try:
        data = pickle.dumps(record, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError):
        return False
    folder.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=folder, prefix=f".{key}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as file:
            file.write(data)
        os.replace(temporary, folder / f"{key}.pkl")
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return True


# --- running ---------------------------------------------------------------------------------

@dataclasses.dataclass
class _Raised:
    error: str
    traceback: str


def _run_job(fn, config, root_seed: int, replicate: int, checkpoint: tuple | None):
    """Worker side: build the job's generator (and checkpoint), run it, time it; exceptions come
    back as data. ``checkpoint`` is ``(path, every, key)`` for functions that take one."""
    start = time.perf_counter()
    try:
        rng = np.random.default_rng(job_seed(root_seed, config, replicate))
        if checkpoint is None:
            result = fn(config, rng)
        else:
            from hosekit.checkpoint import Checkpoint

            saved = Checkpoint(*checkpoint)
            result = fn(config, rng, checkpoint=saved)
            saved.clear()  # the result is on its way to the cache
    except Exception as error:
        return _Raised(f"{type(error).__name__}: {error}", traceback.format_exc()), 0.0
    return result, time.perf_counter() - start


def _takes_checkpoint(fn) -> bool:
    import inspect

    try:
        return "checkpoint" in inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False


def _available_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def worker_count(workers) -> int:
    """The local worker processes of a sweep: ``workers`` if given, else ``$HOSEKIT_WORKERS``,
    else the cores this process may run on; ``ValueError`` unless a positive integer."""
    workers = workers if workers is not None else os.environ.get(WORKERS_ENV) or None
    if workers is None:
        return _available_cores()
    try:
        count = int(workers)
    except (TypeError, ValueError):
        count = 0
    if count < 1:
        raise ValueError(f"workers (or ${WORKERS_ENV}) must be a positive integer, got {workers!r}")
    return count


def _outcomes(executor: Executor, calls: list[tuple[str, tuple]]):
    """Yield ``(key, outcome, seconds)`` as the executor finishes each ``_run_job`` call."""
    futures = {executor.submit(_run_job, *arguments): key for key, arguments in calls}
    functions = {key: arguments[0] for key, arguments in calls}
    try:
        for future in as_completed(futures):
            key = futures[future]
            try:
                outcome, seconds = future.result()
            except BrokenProcessPool as error:
                outcome, seconds = _Raised(f"worker process died: {error}", ""), 0.0
            except Exception as error:  # lost by the executor, not raised by the job
                outcome = _Raised(f"{type(error).__name__} from the executor, not from the job "
                                  f"(can the workers import {function_name(functions[key])} "
                                  f"and pickle its result? on a cluster, do they share this "
                                  f"environment?): {error}",
                                  "".join(traceback.format_exception(error)))
                seconds = 0.0
            yield key, outcome, seconds
    finally:
        for future in futures:
            future.cancel()


def _serial_outcomes(calls: list[tuple[str, tuple]]):
    for key, arguments in calls:
        outcome, seconds = _run_job(*arguments)
        yield key, outcome, seconds


def run_sweep(jobs: Iterable[Job], root_seed: int, *, executor: Executor | str | None = None,
              scheduler: str | None = None, workers: int | None = None, cache_dir=None,
              use_cache: bool = True, progress: bool = True, raise_on_error: bool = False,
              checkpoint_every: int = 100, description: str = "sweep") -> SweepResult:
    """Run ``jobs``, computing only those not in the cache; return a :class:`SweepResult`.

    Parameters
    ----------
    jobs
        :class:`Job` instances (see :func:`jobs` and :func:`grid`). Jobs with the same key are
        computed once.
    root_seed
        The notebook's ``seed`` parameter; every job's stream derives from it (:func:`job_seed`).
    executor
        ``None`` (Dask if a scheduler is given, else local processes), ``"processes"``,
        ``"serial"``, ``"dask"`` (needs a scheduler), or a ``concurrent.futures.Executor``
        instance, which is used as is and left open.
    scheduler
        Address of a Dask scheduler (``"tcp://host:8786"``); default ``$HOSEKIT_SCHEDULER``.
        Ignored when ``executor`` is ``"processes"``, ``"serial"`` or an instance.
    workers
        Local processes (default ``$HOSEKIT_WORKERS``, else one per available core).
    cache_dir, use_cache
        Where results are cached (see :func:`cache_folder`); ``use_cache=False`` neither reads
        nor writes it.
    progress
        Show a ``tqdm.auto`` bar.
    raise_on_error
        After every job has run, raise :class:`SweepError` if any failed (results already
        computed stay cached).
    checkpoint_every
        For job functions with a ``checkpoint`` parameter (``fn(config, rng, checkpoint=None)``):
        they receive a :class:`hosekit.checkpoint.Checkpoint` at
        ``<cache_dir>/checkpoints/<key>.npz`` saving every this many steps, keyed by the job's
        key, deleted once the job returns; ``None`` is passed with ``use_cache=False`` and by
        :meth:`Job.run`. On a cluster the file is on the worker's disk, so a job resumes from it
        when it runs again on that machine.

    Notes
    -----
    Results are cached as they arrive, so interrupting a sweep loses only the running jobs.
    """
    start = time.perf_counter()
    jobs, root_seed, keys = _checked_jobs(jobs, root_seed, checkpoint_every)
    mode = _choose_executor(executor, scheduler)
    if mode[0] == "processes":
        mode = ("processes", worker_count(workers))
    folder = cache_folder(cache_dir)
    results = _cached_results(keys, folder) if use_cache else {}
    first_job = dict(zip(keys, jobs, strict=True))
    missing = [(key, first_job[key]) for key in dict.fromkeys(keys) if key not in results]
    cached = sum(key in results for key in keys)
    failed: dict[str, JobFailure] = {}
    backend = "cache"
    bar = _progress_bar()(total=len(jobs), initial=cached, desc=description, unit="job",
                          disable=not progress, file=sys.stderr)
    try:
        if missing:
            backend = _compute(missing, root_seed, mode, folder if use_cache else None,
                               checkpoint_every, Counter(keys), bar, results, failed)
    finally:
        bar.close()
    failures = [failed[key] if job is first_job[key] else
                dataclasses.replace(failed[key], job=job)
                for key, job in zip(keys, jobs, strict=True) if key in failed]
    result = SweepResult(jobs=jobs, results=[results.get(key) for key in keys],
                         failures=failures, root_seed=root_seed,
                         computed=sum(key in results for key, _ in missing),
                         cached=cached, backend=backend, seconds=time.perf_counter() - start)
    if failures:
        print(f"[hosekit.sweeps] {len(failures)} of {len(jobs)} job(s) failed; the others are "
              f"done (SweepResult.failures lists them)", file=sys.stderr)
    if raise_on_error:
        result.raise_if_failed()
    return result


def _checked_jobs(jobs, root_seed, checkpoint_every) -> tuple[list[Job], int, list[str]]:
    """:func:`run_sweep`'s arguments checked: the jobs as a list, the root seed and every job's
    key (which validates every function and configuration)."""
    jobs = list(jobs)
    root_seed = _check_root_seed(root_seed)
    for index, job in enumerate(jobs):
        if not isinstance(job, Job):
            raise ValueError(f"jobs[{index}] must be a hosekit.sweeps.Job, got {job!r}")
    keys = [job.key(root_seed) for job in jobs]
    if isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, int) \
            or checkpoint_every < 1:
        raise ValueError(f"checkpoint_every must be a positive integer, got {checkpoint_every!r}")
    return jobs, root_seed, keys


def _cached_results(keys, folder: Path) -> dict[str, Any]:
    """The results of ``keys`` (each once) found in the cache ``folder``."""
    results: dict[str, Any] = {}
    for key in dict.fromkeys(keys):
        found, value = _load(folder / f"{key}.pkl", key)
        if found:
            results[key] = value
    return results


def _compute(missing, root_seed: int, mode, folder: Path | None, checkpoint_every: int,
             counts: Counter, bar, results: dict, failed: dict) -> str:
    """Run the ``missing`` ``(key, job)`` pairs on the executor ``mode``, storing each result in
    the cache ``folder`` (``None``: no cache) as it arrives, into ``results`` or, failed, into
    ``failed``; advance ``bar`` by each key's ``counts``. Returns the backend's name."""
    takes = {fn: _takes_checkpoint(fn) for fn in {job.fn for _, job in missing}}
    calls = [(key, (job.fn, job.config, root_seed, job.replicate,
                    (str(folder / "checkpoints" / f"{key}.npz"), checkpoint_every, key)
                    if folder is not None and takes[job.fn] else None))
             for key, job in missing]
    jobs_of = dict(missing)
    backend, outcomes, close = _start(mode, calls)
    interrupted = True
    try:
        for key, outcome, seconds in outcomes:
            if isinstance(outcome, _Raised):
                failed[key] = JobFailure(jobs_of[key], key, outcome.error, outcome.traceback)
            elif folder is not None and not _store(folder, key, jobs_of[key], root_seed,
                                                   outcome, seconds):
                failed[key] = JobFailure(jobs_of[key], key, "TypeError: the job's result "
                                         "cannot be pickled, so it cannot be cached", "")
            else:
                results[key] = outcome
            if key in failed:
                bar.write(f"[hosekit.sweeps] {failed[key]}", file=sys.stderr)
            bar.update(counts[key])
            bar.set_postfix(failed=len(failed), refresh=False)
        interrupted = False
    finally:
        close(interrupted)
    return backend


def _choose_executor(executor, scheduler):
    """Validate the executor choice; return ``("serial"|"processes"|"dask", address)``
    or ``("instance", executor)``."""
    if isinstance(executor, Executor):
        return "instance", executor
    if executor not in (None, "processes", "serial", "dask"):
        raise ValueError(f"executor must be None, 'processes', 'serial', 'dask' or a "
                         f"concurrent.futures.Executor, got {executor!r}")
    address = scheduler or os.environ.get(SCHEDULER_ENV) or None
    if executor == "dask" and not address:
        raise ValueError(f"executor='dask' needs scheduler='tcp://host:8786' or ${SCHEDULER_ENV}")
    if executor in ("processes", "serial"):
        return executor, None
    if address is not None:
        if not isinstance(address, str) or ":" not in address:
            raise ValueError(f"scheduler must be an address like 'tcp://host:8786', "
                             f"got {address!r}")
        return "dask", address
    return "processes", None


def _start(mode, calls):
    """Open the executor; return ``(backend, outcomes iterator, close)``."""
    kind, detail = mode
    if kind == "serial":
        return "serial", _serial_outcomes(calls), lambda interrupted: None
    if kind == "instance":
        return type(detail).__name__, _outcomes(detail, calls), lambda interrupted: None
    if kind == "dask":
        from distributed import Client

        client = Client(detail)
        pool = client.get_executor(pure=False)

        def close(interrupted):
            pool.shutdown(wait=False)
            client.close()

        return f"dask({detail})", _outcomes(pool, calls), close
    count = min(detail, len(calls))
    # spawn: the notebook kernel is multi-threaded, and forking a threaded process can deadlock
    pool = ProcessPoolExecutor(count, mp_context=multiprocessing.get_context("spawn"))

    def close(interrupted):
        # Ctrl-C in a notebook reaches the kernel only, and the workers would finish their jobs
        # first: stop them (their finished work is cached, their checkpoints stay).
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=not interrupted, cancel_futures=True)
        if interrupted:
            for process in processes:
                process.terminate()

    return f"processes({count})", _outcomes(pool, calls), close
