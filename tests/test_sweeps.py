"""Sweeps: identical numbers on every executor, a cache that resumes killed sweeps, checkpoints."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import hosekit
from hosekit.checkpoint import Checkpoint
from hosekit.sweeps import Job, SweepError, canonical, grid, job_rng, job_seed, jobs, run_sweep

# One xdist worker runs this module, so the Dask cluster is started once.
pytestmark = pytest.mark.xdist_group("sweeps")

TESTS = Path(__file__).resolve().parent
DIE_AFTER_ENV = "HOSEKIT_TEST_DIE_AFTER"
SLEEP_ENV = "HOSEKIT_TEST_SLEEP"


@dataclass(frozen=True)
class ToyConfig:
    size: int = 4
    scale: float = 1.0
    fail: bool = False


def draw(config, rng):
    """A job: a few normal numbers, or a deliberate failure."""
    if config.fail:
        raise ValueError(f"deliberate failure at scale {config.scale}")
    return config.scale * rng.standard_normal(config.size)


def logged_draw(config, rng):
    """A job that logs each computation to ``config['log']``; with ``$HOSEKIT_TEST_DIE_AFTER``
    set to k, the process dies abruptly (no cleanup) when asked for a (k+1)-th job; with
    ``$HOSEKIT_TEST_SLEEP`` it takes that many seconds (outside the configuration, so the
    numbers do not change)."""
    log = Path(config["log"])
    done = log.read_text().split() if log.exists() else []
    die_after = os.environ.get(DIE_AFTER_ENV)
    if die_after is not None and len(done) >= int(die_after):
        os._exit(3)
    with open(log, "a") as file:
        file.write(f"{config['index']}\n")
    time.sleep(float(os.environ.get(SLEEP_ENV, 0.0)))
    return rng.integers(0, 2**62, size=3)


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert (x is None and y is None) or np.array_equal(x, y)


def _toy_jobs(n_replicates=2):
    configs = grid(ToyConfig(), scale=[1.0, 2.0, 3.0], size=[2, 5])
    return jobs(draw, configs, n_replicates)


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host="127.0.0.1") as local:
        yield local


# --- seeds and keys ------------------------------------------------------------------------

def test_seed_depends_on_content_not_position():
    configs = grid(ToyConfig(), scale=[1.0, 2.0, 3.0])
    forward = run_sweep(jobs(draw, configs, 2), 7, executor="serial", use_cache=False,
                        progress=False)
    backward = run_sweep(jobs(draw, configs[::-1], 2), 7, executor="serial", use_cache=False,
                         progress=False)
    by_job = {(j.config, j.replicate): r for j, r in backward.done()}
    for job, result in forward.done():
        assert np.array_equal(result, by_job[(job.config, job.replicate)])
        assert np.array_equal(result, draw(job.config, job_rng(7, job.config, job.replicate)))
    assert not np.array_equal(forward.results[0], forward.results[1])  # replicates differ
    other_root = run_sweep(jobs(draw, configs[:1]), 8, executor="serial", use_cache=False,
                           progress=False)
    assert not np.array_equal(other_root.results[0], forward.results[0])


def test_seed_is_the_documented_seed_sequence():
    import hashlib

    config = {"b": 2, "a": [1.0, "x"]}
    digest = hashlib.sha256(canonical(config).encode()).digest()
    words = tuple(int.from_bytes(digest[i:i + 4], "little") for i in range(0, 16, 4))
    expected = np.random.SeedSequence(5, spawn_key=(*words, 3))
    assert np.array_equal(job_seed(5, config, 3).generate_state(4), expected.generate_state(4))
    assert canonical({"a": [1.0, "x"], "b": 2}) == canonical(config)  # key order is irrelevant
    assert canonical({"a": 1}) != canonical({"a": 1.0})
    assert canonical(ToyConfig()) != canonical({"size": 4, "scale": 1.0, "fail": False})


# --- executors -----------------------------------------------------------------------------

def test_dask_cluster_gives_the_local_executors_numbers(cluster, tmp_path):
    todo = _toy_jobs()
    serial = run_sweep(todo, 11, executor="serial", use_cache=False, progress=False)
    processes = run_sweep(todo, 11, executor="processes", workers=2, use_cache=False,
                          progress=False)
    on_dask = run_sweep(todo, 11, scheduler=cluster.scheduler_address,
                        cache_dir=tmp_path, progress=False)
    assert on_dask.backend.startswith("dask(") and processes.backend == "processes(2)"
    assert on_dask.ok and on_dask.computed == len(todo)
    _same(on_dask.results, serial.results)
    _same(processes.results, serial.results)
    _same([job.run(11) for job in todo], serial.results)
    again = run_sweep(todo, 11, scheduler=cluster.scheduler_address, cache_dir=tmp_path,
                      progress=False)
    assert again.computed == 0 and again.backend == "cache"
    _same(again.results, serial.results)


def test_scheduler_from_environment_and_failures_on_dask(cluster, tmp_path, monkeypatch):
    monkeypatch.setenv("HOSEKIT_SCHEDULER", cluster.scheduler_address)
    todo = jobs(draw, [ToyConfig(scale=1.0), ToyConfig(scale=2.0, fail=True),
                       ToyConfig(scale=3.0)])
    result = run_sweep(todo, 0, cache_dir=tmp_path, progress=False)
    assert result.backend == f"dask({cluster.scheduler_address})"
    assert [f.job.config for f in result.failures] == [ToyConfig(scale=2.0, fail=True)]
    assert "deliberate failure at scale 2.0" in result.failures[0].error
    assert result.results[1] is None and result.results[0] is not None
    assert result.results[2] is not None


# --- failures and the cache ----------------------------------------------------------------

def test_failed_job_is_reported_and_keeps_the_others(tmp_path, capsys):
    todo = jobs(draw, [ToyConfig(scale=1.0), ToyConfig(scale=2.0, fail=True),
                       ToyConfig(scale=3.0)], n_replicates=2)
    with pytest.raises(SweepError) as caught:
        run_sweep(todo, 1, executor="serial", cache_dir=tmp_path, progress=False,
                  raise_on_error=True)
    failed = caught.value.result
    assert "2 of 6 job(s) failed" in str(caught.value) and "scale=2.0" in str(caught.value)
    assert "deliberate failure" in failed.failures[0].traceback
    assert len(list(tmp_path.glob("*.pkl"))) == 4  # the others were cached anyway
    assert "fail=True" in capsys.readouterr().err
    rerun = run_sweep(todo, 1, executor="serial", cache_dir=tmp_path, progress=False)
    assert rerun.cached == 4 and rerun.computed == 0 and len(rerun.failures) == 2
    assert [job.config.scale for job, _ in rerun.done()] == [1.0, 1.0, 3.0, 3.0]


def unpicklable(config, rng):
    """A job whose result cannot be cached."""
    import threading

    return threading.Lock() if config["lock"] else 1


def test_unpicklable_result_is_a_failure_not_a_crash(tmp_path):
    result = run_sweep(jobs(unpicklable, [{"lock": True}, {"lock": False}]), 0,
                       executor="serial", cache_dir=tmp_path, progress=False)
    assert result.results == [None, 1] and len(list(tmp_path.glob("*.pkl"))) == 1
    assert "cannot be pickled" in result.failures[0].error
    assert [p.name for p in tmp_path.iterdir() if p.suffix == ".tmp"] == []


def test_cached_rerun_is_fast_and_keys_cover_version_and_function(tmp_path, monkeypatch):
    todo = jobs(draw, grid(ToyConfig(), scale=list(np.linspace(0.5, 5.0, 50))), 4)
    first = run_sweep(todo, 2, executor="serial", cache_dir=tmp_path, progress=False)
    assert first.computed == 200
    start = time.perf_counter()
    second = run_sweep(todo, 2, executor="processes", cache_dir=tmp_path, progress=False)
    assert time.perf_counter() - start < 3.0
    assert second.computed == 0 and second.cached == 200 and second.backend == "cache"
    _same(second.results, first.results)
    assert run_sweep(todo[:3], 3, executor="serial", cache_dir=tmp_path,
                     progress=False).computed == 3  # another root seed
    same_config_other_fn = [Job(logged_draw, {"log": str(tmp_path / "log"), "index": 0})]
    assert same_config_other_fn[0].key(2) != Job(draw, same_config_other_fn[0].config).key(2)
    monkeypatch.setattr(hosekit, "__version__", "99.0")
    assert run_sweep(todo[:3], 2, executor="serial", cache_dir=tmp_path,
                     progress=False).computed == 3


def test_duplicate_and_damaged_entries(tmp_path):
    todo = [Job(draw, ToyConfig()), Job(draw, ToyConfig()), Job(draw, ToyConfig(scale=2.0))]
    result = run_sweep(todo, 0, executor="serial", cache_dir=tmp_path, progress=False)
    assert result.computed == 2 and np.array_equal(result.results[0], result.results[1])
    (tmp_path / f"{todo[2].key(0)}.pkl").write_bytes(b"not a pickle")
    again = run_sweep(todo, 0, executor="serial", cache_dir=tmp_path, progress=False)
    assert again.computed == 1
    _same(again.results, result.results)


def checkpointed_training(config, rng, checkpoint=None):
    """A job training a table over episodes, resuming from its checkpoint; logs where it
    started; dies abruptly after episode ``$HOSEKIT_TEST_DIE_AFTER``."""
    saved = None if checkpoint is None else checkpoint.load(rng)
    table = np.zeros(3) if saved is None else saved.arrays["table"]
    start = 0 if saved is None else saved.step
    with open(config["log"], "a") as file:
        file.write(f"{start}\n")
    die_after = os.environ.get(DIE_AFTER_ENV)
    for episode in range(start, config["episodes"]):
        if die_after is not None and episode == int(die_after):
            os._exit(3)
        table += rng.random(3)
        if checkpoint is not None:
            checkpoint.maybe_save(episode + 1, {"table": table}, rng)
    return table


def _subprocess_sweep(cache, log, n, executor, sleep=0.0, die_after=None, **popen):
    """Start ``resumable_sweep`` in a fresh Python process."""
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(TESTS)!r})
        import test_sweeps
        if __name__ == "__main__":
            test_sweeps.resumable_sweep({str(cache)!r}, {str(log)!r}, {n}, {executor!r})
        """)
    env = {**os.environ}
    env.pop("HOSEKIT_SCHEDULER", None)
    env[SLEEP_ENV] = str(sleep)
    if die_after is not None:
        env[DIE_AFTER_ENV] = str(die_after)
    path = Path(cache).parent / "sweep_script.py"
    path.write_text(script)
    return subprocess.Popen([sys.executable, str(path)], env=env, **popen)


def _resumable_jobs(log, n):
    return jobs(logged_draw, [{"log": str(log), "index": i} for i in range(n)])


def _training_jobs(log):
    return [Job(checkpointed_training, {"log": str(log), "episodes": 30})]


def resumable_sweep(cache, log, n, executor):
    """Body of the subprocess the kill tests start (``n=0``: the checkpointed training)."""
    todo = _resumable_jobs(log, n) if n else _training_jobs(log)
    run_sweep(todo, 42, executor=executor, workers=2, cache_dir=cache, checkpoint_every=5,
              progress=False)


def test_sweep_that_died_resumes_with_only_missing_jobs(tmp_path):
    cache, log, n = tmp_path / "cache", tmp_path / "jobs.log", 8
    process = _subprocess_sweep(cache, log, n, "serial", die_after=3)
    assert process.wait(timeout=60) == 3  # died abruptly while starting its 4th job
    assert len(list(cache.glob("*.pkl"))) == 3
    log.write_text("")
    resumed = run_sweep(_resumable_jobs(log, n), 42, executor="serial", cache_dir=cache,
                        progress=False)
    assert resumed.cached == 3 and resumed.computed == n - 3
    assert sorted(map(int, log.read_text().split())) == list(range(3, n))
    reference = run_sweep(_resumable_jobs(log, n), 42, executor="serial", use_cache=False,
                          progress=False)
    _same(resumed.results, reference.results)


def test_job_killed_mid_training_resumes_from_its_checkpoint(tmp_path):
    cache, log = tmp_path / "cache", tmp_path / "starts.log"
    process = _subprocess_sweep(cache, log, 0, "serial", die_after=17)
    assert process.wait(timeout=60) == 3
    assert len(list((cache / "checkpoints").glob("*.npz"))) == 1
    resumed = run_sweep(_training_jobs(log), 42, executor="serial", cache_dir=cache,
                        checkpoint_every=5, progress=False)
    assert log.read_text().split() == ["0", "15"]  # killed at 17, resumed from the save at 15
    uninterrupted = run_sweep(_training_jobs(log), 42, executor="serial", use_cache=False,
                              progress=False)
    _same(resumed.results, uninterrupted.results)
    assert not list((cache / "checkpoints").glob("*.npz"))  # cleared once the result is cached


def test_dead_worker_process_fails_its_jobs_not_the_sweep(tmp_path, monkeypatch):
    cache, log, n = tmp_path / "cache", tmp_path / "jobs.log", 8
    monkeypatch.setenv(DIE_AFTER_ENV, "3")  # inherited by the pool's worker processes
    broken = run_sweep(_resumable_jobs(log, n), 42, executor="processes", workers=2,
                       cache_dir=cache, progress=False)
    assert broken.failures and all("worker process died" in f.error for f in broken.failures)
    assert broken.computed + len(broken.failures) == n
    assert len(list(cache.glob("*.pkl"))) == broken.computed  # what finished is kept
    monkeypatch.delenv(DIE_AFTER_ENV)
    resumed = run_sweep(_resumable_jobs(log, n), 42, executor="serial", cache_dir=cache,
                        progress=False)
    assert resumed.ok and resumed.computed == len(broken.failures)


def test_sweep_killed_from_outside_resumes(tmp_path):
    cache, log, n, sleep = tmp_path / "cache", tmp_path / "jobs.log", 10, 0.2
    process = _subprocess_sweep(cache, log, n, "processes", sleep, start_new_session=True)
    deadline = time.monotonic() + 60
    while len(list(cache.glob("*.pkl"))) < 3 and time.monotonic() < deadline:
        assert process.poll() is None, "the sweep ended before it could be killed"
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGKILL)  # the runner and its worker processes
    process.wait(timeout=10)
    done_before = {p.stem for p in cache.glob("*.pkl")}
    assert 3 <= len(done_before) < n
    resumed = run_sweep(_resumable_jobs(log, n), 42, executor="serial", cache_dir=cache,
                        progress=False)
    assert resumed.cached == len(done_before) and resumed.computed == n - len(done_before)
    reference = run_sweep(_resumable_jobs(log, n), 42, executor="serial", use_cache=False,
                          progress=False)
    _same(resumed.results, reference.results)


# --- bad input -----------------------------------------------------------------------------

def test_bad_sweep_input_is_refused_before_running(tmp_path):
    log = tmp_path / "jobs.log"
    good = _resumable_jobs(log, 2)

    def local_function(config, rng):
        return 0

    with pytest.raises(ValueError, match="module-level"):
        run_sweep(good + [Job(lambda c, r: 0, {})], 0, executor="serial", cache_dir=tmp_path)
    with pytest.raises(ValueError, match="module-level"):
        jobs(local_function, [{}])
    with pytest.raises(ValueError, match="stable key"):
        run_sweep(good + [Job(draw, {"x": object()})], 0, cache_dir=tmp_path)
    with pytest.raises(ValueError, match="root_seed"):
        run_sweep(good, -1, cache_dir=tmp_path)
    with pytest.raises(ValueError, match="executor"):
        run_sweep(good, 0, executor="threads", cache_dir=tmp_path)
    with pytest.raises(ValueError, match="scheduler"):
        run_sweep(good, 0, executor="dask", cache_dir=tmp_path)
    with pytest.raises(ValueError, match="workers"):
        run_sweep(good, 0, workers=0, cache_dir=tmp_path)
    with pytest.raises(ValueError, match="no field"):
        grid(ToyConfig(), nope=[1])
    assert not log.exists() and not list(tmp_path.glob("*.pkl"))


# --- checkpoints ---------------------------------------------------------------------------

def _train(checkpoint, n_episodes, rng, stop_after=None):
    """A toy training: every episode adds random numbers to a table."""
    saved = checkpoint.load(rng)
    table = np.zeros((3, 2)) if saved is None else saved.arrays["table"]
    start = 0 if saved is None else saved.step
    for episode in range(start, n_episodes):
        if episode == stop_after:
            raise KeyboardInterrupt
        table += rng.random(table.shape)
        checkpoint.maybe_save(episode + 1, {"table": table}, rng)
    return table


def test_checkpoint_resumes_to_the_uninterrupted_numbers(tmp_path):
    whole = _train(Checkpoint(tmp_path / "whole", every=5), 20, np.random.default_rng(4))
    part = Checkpoint(tmp_path / "part.npz", every=5, key="config-a")
    with pytest.raises(KeyboardInterrupt):
        _train(part, 20, np.random.default_rng(4), stop_after=13)
    assert part.load().step == 10
    resumed = _train(part, 20, np.random.default_rng(999))  # state comes from the file
    assert np.array_equal(resumed, whole)
    with pytest.raises(ValueError, match="key"):
        Checkpoint(tmp_path / "part.npz", key="config-b").load()
    with pytest.raises(ValueError, match="every"):
        Checkpoint(tmp_path / "x", every=0)


def test_checkpoint_write_is_atomic(tmp_path, monkeypatch):
    checkpoint = Checkpoint(tmp_path / "c.npz")
    checkpoint.save(1, {"table": np.arange(3)})

    def torn_write(file, **arrays):
        file.write(b"half a file")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", torn_write)
    with pytest.raises(OSError):
        checkpoint.save(2, {"table": np.arange(5)})
    monkeypatch.undo()
    saved = checkpoint.load()
    assert saved.step == 1 and np.array_equal(saved.arrays["table"], np.arange(3))
    assert [p.name for p in tmp_path.iterdir()] == ["c.npz"]


def test_a_run_holding_the_agents_settings_reads_them_through():
    """LearningRun holds an AgentSettings: its fields read through the run and change with
    ``replace``, and the whole settings object enters the seed and cache texts, as every other
    field does, at its default too (``call_budget``)."""
    import dataclasses

    from hosekit.agents import AgentSettings
    from hosekit.deploy import TaskConfig
    from hosekit.experiment import LearningRun

    run = LearningRun(task=TaskConfig())
    text = canonical(run)
    assert "agent=AgentSettings(alpha=1.0," in text and "call_budget=0" in text
    assert canonical(run, seed=True) == text
    assert run.replace(alpha=0.1).alpha == 0.1 and run.replace(alpha=0.1).agent.alpha == 0.1
    assert "agent=AgentSettings(alpha=0.1," in canonical(run.replace(alpha=0.1))
    assert canonical(run.replace(q_init=1.0)) != text
    assert run.settings() == dataclasses.replace(run.agent, max_steps=run.task.step_limit)
    with pytest.raises(ValueError, match="agent must be an AgentSettings"):
        LearningRun(task=TaskConfig(), agent={"alpha": 1.0})
    assert isinstance(run.agent, AgentSettings)
    budgeted = run.replace(call_budget=500)
    assert job_seed(0, budgeted).spawn_key != job_seed(0, run).spawn_key
    with pytest.raises(ValueError, match="call_budget"):
        run.replace(call_budget=-1)
