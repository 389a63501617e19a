"""The numba warm-up the runner starts on an empty cache: it knows when the cache is empty, and
every one of its tiny jobs runs (a job that failed would leave its kernels to the notebooks)."""

from hosekit import warmup


def test_the_cache_is_cold_until_a_kernel_is_stored(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    assert warmup.cache_is_cold()
    (tmp_path / "numba").mkdir()
    assert warmup.cache_is_cold()
    (tmp_path / "numba" / "kernel.py.nbi").write_bytes(b"")
    assert not warmup.cache_is_cold()


def test_every_warm_up_job_runs():
    names = [name for name, _, _ in warmup.workloads()]
    done = warmup.warm()
    assert [name for name, _ in done] == names
    assert len(names) == 6 and all(seconds >= 0 for _, seconds in done)
