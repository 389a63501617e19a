"""Compile the numba kernels of the learning notebooks once, before a batch of notebook runs.

Numba compiles a kernel in the first process that calls it and caches it on disk (one cache
folder per version of the library's sources, see :mod:`hosekit`). After a fresh clone or any
edit that cache is empty, and every process that starts at once compiles the same kernels
again: the two workers of a sweep, and with ``python -m hosekit.run --jobs 2`` the workers of
two notebook runs, so that up to four processes spend their first minute compiling the GEDS
step, the task's perception and the agents' kernels side by side. :func:`warm` runs one
tiny job of each kind in one process; the runner starts it first when the cache is empty,
beside the first notebook run. Nothing it computes is kept.

Which jobs: each notebook that wants its kernels compiled ahead names a function in its
metadata, ``"hosekit": {"warmup": "package.module:function"}``, returning ``[(name,
function, config)]`` (chapter 5's single-robot runs and ceiling planner, its team task,
chapter 6's simple chain and transfer run); this module reads those names and imports no
chapter.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

WARMUP_ENV = "HOSEKIT_WARMUP"
"""``0`` keeps the runner from starting :func:`warm` (default: on when the cache is empty)."""


def cache_is_cold() -> bool:
    """Whether this version's numba cache folder (``$NUMBA_CACHE_DIR``, set on importing
    :mod:`hosekit`) holds no compiled kernel yet."""
    import hosekit  # noqa: F401  (sets NUMBA_CACHE_DIR)

    folder = Path(os.environ.get("NUMBA_CACHE_DIR", ""))
    return not folder.is_dir() or not any(folder.rglob("*.nbi"))


def declared(notebook_dir) -> list[str]:
    """The warm-up functions the notebooks of ``notebook_dir`` name in their metadata
    (``hosekit.warmup``), in the notebooks' order, each once."""
    from hosekit.run import notebook_metadata

    references = []
    for path in sorted(Path(notebook_dir).glob("*.ipynb")):
        reference = notebook_metadata(path).get("warmup")
        if reference and reference not in references:
            references.append(reference)
    return references


def workloads(notebook_dir=None):
    """``[(name, function, config)]``: the tiny jobs :func:`warm` runs, in order (each
    reuses what the ones before it compiled), from the functions the notebooks of
    ``notebook_dir`` (default: the checkout's ``notebooks/``) declare."""
    from hosekit.costs import plan_function
    from hosekit.run import notebook_folder

    jobs = []
    for reference in declared(notebook_folder(notebook_dir)):
        jobs += plan_function(reference, key="warmup")()
    return jobs


def warm(notebook_dir=None) -> list[tuple[str, float]]:
    """Run :func:`workloads` in this process; return ``[(name, seconds)]``. A workload that
    fails is skipped (its kernels are then compiled by the notebook that needs them)."""
    import numpy as np

    done = []
    for name, function, config in workloads(notebook_dir):
        start = time.perf_counter()
        try:
            function(config, np.random.default_rng(0))
        except Exception:  # a warm-up must never stop a run
            continue
        done.append((name, time.perf_counter() - start))
    return done
