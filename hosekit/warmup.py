"""Compile the numba kernels once, ahead of the runs that need them, and say so when a call
must compile.

Numba compiles a kernel in the first process that calls it and caches it on disk (one cache
folder per version of the library's sources, see :mod:`hosekit`). After a fresh clone or any
edit that cache is empty: the first call into the GEDS hose then spends a minute or two
compiling, and every process that starts at once compiles the same kernels again (the two
workers of a sweep, the workers of two notebook runs side by side). Two things follow.

- :func:`warm` runs one tiny job of each kind in one process, so that later processes load the
  kernels from the cache. Which jobs is not known here: each notebook that wants its kernels
  compiled ahead names a function in its metadata, ``"hosekit": {"warmup":
  "package.module:function"}``, returning ``[(name, function, config)]``, and the caller
  (:mod:`hosekit.run`: ``make env`` and the runner on an empty cache) hands those names in.
  This module reads no notebook and imports no chapter.
- :func:`announce_compilation` (installed on ``import hosekit``) logs one line, once per
  process, when a hosekit kernel is compiled rather than loaded from the cache, on the logger
  :data:`COMPILE_LOGGER`; ``logging.getLogger("hosekit.compile").setLevel(logging.ERROR)`` or
  ``HOSEKIT_COMPILE_NOTICE=0`` silences it.
"""

from __future__ import annotations

import logging
import os
import time
from pathlib import Path

WARMUP_ENV = "HOSEKIT_WARMUP"
"""``0`` keeps the runner from starting :func:`warm` (default: on when the cache is empty)."""

NOTICE_ENV = "HOSEKIT_COMPILE_NOTICE"
"""``0`` keeps :func:`announce_compilation` quiet (the runner sets it for its kernels: it
announces its own warm-up)."""

COMPILE_LOGGER = "hosekit.compile"
"""The logger of the one-line compile notice."""

COLD_TIME = "1 to 2 min"
"""What compiling costs on a 2-core machine, as the notice gives it: the README's Quickstart
54 s with an empty cache, every notebook's kernels 112 s (docs/running.md, *The first run*)."""

NOTICE = ("hosekit: compiling the GEDS and learning kernels once into {folder}, about {time} "
          "on 2 cores; later calls load them in seconds (`make env` compiles them ahead; "
          "silence this with logging.getLogger('hosekit.compile').setLevel(logging.ERROR))")


def _off(variable: str) -> bool:
    return os.environ.get(variable, "").strip().lower() in ("0", "false", "no", "off")


def cache_is_cold() -> bool:
    """Whether this version's numba cache folder (``$NUMBA_CACHE_DIR``, set on importing
    :mod:`hosekit`, which importing this module does first) holds no compiled kernel yet."""
    folder = Path(os.environ.get("NUMBA_CACHE_DIR", ""))
    return not folder.is_dir() or not any(folder.rglob("*.nbi"))


def workloads(references) -> list:
    """``[(name, function, config)]``: the tiny jobs of the warm-up functions ``references``
    (``"package.module:function"`` each), in order (each job reuses what the ones before it
    compiled)."""
    from hosekit.costs import plan_function

    jobs = []
    for reference in references:
        jobs += plan_function(reference, key="warmup")()
    return jobs


def warm(references) -> list[tuple[str, float]]:
    """Run :func:`workloads` of ``references`` in this process; return ``[(name, seconds)]``.
    A workload that fails is skipped (its kernels are then compiled by the run that needs
    them). Nothing it computes is kept."""
    import numpy as np

    done = []
    for name, function, config in workloads(references):
        start = time.perf_counter()
        try:
            function(config, np.random.default_rng(0))
        except Exception:  # a warm-up must never stop a run
            continue
        done.append((name, time.perf_counter() - start))
    return done


def _compile_notice():
    """numba's ``numba:compile`` event listener: the event fires only when a kernel is
    compiled, never when it is loaded from the cache. The first hosekit kernel logs
    :data:`NOTICE`; later ones stay quiet."""
    from numba.core import event

    class CompileNotice(event.Listener):
        said = False

        def on_start(self, started):
            if self.said or _off(NOTICE_ENV):
                return
            dispatcher = (started.data or {}).get("dispatcher")
            module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
            if not module.startswith("hosekit."):
                return
            self.said = True
            logging.getLogger(COMPILE_LOGGER).warning(NOTICE.format(
                folder=os.environ.get("NUMBA_CACHE_DIR", "numba's cache"), time=COLD_TIME))

        def on_end(self, ended):
            pass

    return CompileNotice()


_LISTENER = None


def announce_compilation() -> None:
    """Install the one-line compile notice (see the module's docstring); idempotent."""
    global _LISTENER
    if _LISTENER is not None:
        return
    from numba.core import event

    _LISTENER = _compile_notice()
    event.register("numba:compile", _LISTENER)
