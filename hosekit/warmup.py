"""Compile the numba kernels of chapters 5 and 6 once, before a batch of notebook runs.

Numba compiles a kernel in the first process that calls it and caches it on disk (one cache
folder per version of the library's sources, see :mod:`hosekit`). After a fresh clone or any
edit that cache is empty, and every process that starts at once compiles the same kernels
again: the two workers of a sweep, and with ``python -m hosekit.run --jobs 2`` the workers of
two notebook runs, so that up to four processes spend their first minute compiling the GEDS
step, the task's perception and the agents' kernels side by side. :func:`warm` runs one
tiny job of each kind in one process (Q-learning and TRQ-learning on the single-robot task, the
ceiling planner, the team task, the simple chain and a transfer run); the runner starts it
first when the cache is empty, beside the first notebook run. Nothing it computes is kept.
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


def workloads():
    """``[(name, function, config)]``: the tiny jobs :func:`warm` runs, in order (each
    reuses what the ones before it compiled)."""
    from hosekit.ch5 import single, team
    from hosekit.ch6 import layered
    from hosekit.deploy.planner import CeilingRun, ceiling_job

    base = single.DeployRun.for_reading("thesis")
    runs = [(f"{run.state_model} {run.algorithm}", single.train_and_test,
             run.replace(n_episodes=3, test_every=3, n_curve_tests=1, n_validation=2))
            for run in single.table_5_3_configs(single.STUDY_SIZES["smoke"], base)[:3]]
    runs.append(("ceiling", ceiling_job,
                 CeilingRun(task=base.task, hose=base.hose, n_configurations=1, max_nodes=30)))
    runs.append(("team", team.train_and_test,
                 team.TeamRun.for_reading("thesis").replace(n_episodes=3, n_validation=2)))
    transfer = [c for c in layered.transfer_configs(layered.LAYERED_SIZES["smoke"])
                if c.protocol == "simple_then_trq"][0]
    runs.append(("simple chain, transfer", layered.transfer_job,
                 transfer.replace(pretrain_episodes=3, n_episodes=3, n_curve_tests=1,
                                  n_validation=2)))
    return runs


def warm() -> list[tuple[str, float]]:
    """Run :func:`workloads` in this process; return ``[(name, seconds)]``. A workload that
    fails is skipped (its kernels are then compiled by the notebook that needs them)."""
    import numpy as np

    done = []
    for name, function, config in workloads():
        start = time.perf_counter()
        try:
            function(config, np.random.default_rng(0))
        except Exception:  # a warm-up must never stop a run
            continue
        done.append((name, time.perf_counter() - start))
    return done
