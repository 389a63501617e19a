"""Speed-up of a CPU-bound toy sweep: Dask LocalCluster with 2 workers against 1, and the local
process pool with 2 workers against 1, all in one run and printed side by side.

    .venv/bin/python benchmarks/bench_sweeps.py [--jobs 8] [--job-seconds 0.4] [--repeats 3]

Every executor gets the same jobs without the cache (``use_cache=False``), after a warm-up so
that worker start-up and first imports are not timed; the start-up costs are printed apart.
The ideal ratio is 2.0; on a machine whose cores are busy with other work it is lower, and the
last column (each job's CPU time over its wall time, averaged) shows by how much.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np

from hosekit.sweeps import jobs, run_sweep


def spin(config, rng):
    """A CPU-bound job: ``config["rounds"]`` passes of elementwise maths over 200 000 numbers.

    Returns the sum and the job's share of a core (CPU time over wall time): below 1 when other
    processes on the machine compete for the cores.

    In place on preallocated arrays: Dask's workers set ``MALLOC_TRIM_THRESHOLD_``, which makes
    every fresh 1.6 MB temporary an ``mmap`` with its page faults, so an allocating loop runs
    about twice as slowly there and the benchmark would measure the allocator, not the executor.
    """
    wall, cpu = time.perf_counter(), time.process_time()
    values = rng.random(200_000)
    sines, cosines = np.empty_like(values), np.empty_like(values)
    for _ in range(config["rounds"]):
        np.sin(values, out=sines)
        np.cos(values, out=cosines)
        np.multiply(sines, cosines, out=values)
        values += 0.5
    return {"value": float(values.sum()), "cpu_share":
            (time.process_time() - cpu) / (time.perf_counter() - wall)}


def _rounds_for(seconds: float) -> int:
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    spin({"rounds": 20}, rng)
    per_round = (time.perf_counter() - start) / 20
    return max(1, round(seconds / per_round))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=8, help="jobs in the sweep")
    parser.add_argument("--job-seconds", type=float, default=0.4, help="target time per job")
    parser.add_argument("--repeats", type=int, default=3,
                        help="rounds over all executors, interleaved; the best time counts")
    args = parser.parse_args(argv)

    from distributed import LocalCluster

    rounds = _rounds_for(args.job_seconds)
    todo = jobs(spin, [{"rounds": rounds, "index": i} for i in range(args.jobs)])
    warm_up = jobs(spin, [{"rounds": 1, "index": i} for i in range(4)])
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(f"{args.jobs} jobs of {rounds} rounds (~{args.job_seconds} s each alone); {cores} "
          f"cores, load average {os.getloadavg()[0]:.2f} before the run")

    with contextlib.ExitStack() as stack:
        executors, started = {"serial, in process": {"executor": "serial"}}, {}
        for workers in (1, 2):
            start = time.perf_counter()
            pool = stack.enter_context(ProcessPoolExecutor(workers,
                                                           mp_context=get_context("spawn")))
            run_sweep(warm_up, 1, executor=pool, use_cache=False, progress=False)
            name = f"process pool, {workers} worker(s)"
            executors[name], started[name] = {"executor": pool}, time.perf_counter() - start
        for workers in (1, 2):
            start = time.perf_counter()
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True,
                dashboard_address=None, host="127.0.0.1"))
            run_sweep(warm_up, 1, scheduler=cluster.scheduler_address, use_cache=False,
                      progress=False)
            name = f"Dask LocalCluster, {workers} worker(s)"
            executors[name] = {"scheduler": cluster.scheduler_address}
            started[name] = time.perf_counter() - start

        best, shares = dict.fromkeys(executors, float("inf")), {}
        reference = None
        for _ in range(args.repeats):  # interleaved, so a burst of load hits every executor
            for name, how in executors.items():
                start = time.perf_counter()
                sweep = run_sweep(todo, 0, use_cache=False, progress=False, **how)
                seconds = time.perf_counter() - start
                values = [r["value"] for r in sweep.raise_if_failed().results]
                reference = reference or values
                assert values == reference, f"{name} changed the numbers"
                if seconds < best[name]:
                    best[name] = seconds
                    shares[name] = np.mean([r["cpu_share"] for r in sweep.results])

    serial = best["serial, in process"]
    print(f"{'executor':<32}{'sweep s':>9}{'start-up s':>12}{'vs serial':>11}"
          f"{'core share/job':>16}")
    for name, seconds in best.items():
        print(f"{name:<32}{seconds:>9.2f}{started.get(name, 0.0):>12.2f}"
              f"{serial / seconds:>11.2f}{shares[name]:>16.2f}")
    pool_1, pool_2, dask_1, dask_2 = (best[name] for name in list(best)[1:])
    print(f"speed-up 2 vs 1 worker:  Dask LocalCluster {dask_1 / dask_2:.2f}x   "
          f"process pool {pool_1 / pool_2:.2f}x   (ideal 2.00x)")
    print(f"Dask 2 workers against the 2-process pool: {pool_2 / dask_2:.2f}x; "
          f"load average {os.getloadavg()[0]:.2f} after the run")


if __name__ == "__main__":
    main()
